//! The per-tick round trip of a JavaStrategy (figures in docs/PERFORMANCE.md, "User code"):
//! [`BehaviourLogic::tick`] from the call to its return, which is encoding the `T` line,
//! writing it to the child JVM, getSpeeds, and reading and parsing the `S` line. For 1 robot
//! and for 12, each chasing a ball that moves every tick. A plain harness rather than
//! criterion, because the interesting figures are the percentiles (a GC pause, the scheduler),
//! not the mean.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use easyrobots_core::behaviour::{Commands, Observation, Snapshot, Tick};
use easyrobots_core::geometry::{Pose, Twist};
use easyrobots_core::model::Application;
use easyrobots_user::java;

const WARM_UP: usize = 5_000;
const ITERATIONS: usize = 20_000;

const CHASE: &str = r#"import java.util.HashMap;
import java.util.Map;

public class Chase extends com.easyRobots.engine.strategy.AbstractStrategy {
  @Override
  public Map<String, double[]> getSpeeds(Map<String, double[]> positions, Map<String, double[]> speeds) {
    Map<String, double[]> out = new HashMap<>();
    double[] ball = positions.get("ball");
    for (String robot : getControlledRobots()) {
      double[] p = positions.get(robot);
      double dx = ball[0] - p[0], dy = ball[1] - p[1];
      double d = Math.hypot(dx, dy);
      out.put(robot, d < 0.1 ? new double[] {0, 0, 0} : new double[] {0.5 * dx / d, 0.5 * dy / d, 0});
    }
    return out;
  }
}
"#;

fn application(dir: &std::path::Path, robots: usize) -> Application {
    std::fs::write(dir.join("Chase.java"), CHASE).unwrap();
    let controlled: String = (1..=robots)
        .map(|i| format!("<controlledRobot>robot{i}</controlledRobot>"))
        .collect();
    let entities: String = (1..=robots)
        .map(|i| {
            format!(r#"<entity xsi:type="AbstractRobot" id="robot{i}" positionId="vision" />"#)
        })
        .collect();
    let xml = format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <strategy xsi:type="JavaStrategy" id="chase" filePath="./Chase.java">
    {controlled}<referencedEntity>ball</referencedEntity>
  </strategy>
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  {entities}
  <sensor id="vision" />
</application>"#
    );
    let path = dir.join("app.xml");
    std::fs::write(&path, xml).unwrap();
    easyrobots_config::load(&path)
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app
}

fn run(dir: &std::path::Path, robots: usize, warm_up: usize, iterations: usize) {
    let app = application(dir, robots);
    let spec = &app.behaviours[app.behaviours.find("chase").unwrap()];
    let mut logic = java::build(spec, &app).unwrap_or_else(|e| panic!("{e}"));
    let ball = app.entities.find("ball").unwrap();
    let mut world = Snapshot::new(Duration::ZERO, app.entities.len());
    for (i, &r) in spec.controlled.iter().enumerate() {
        let o = Observation {
            pose: Pose::new(-3.0 + 0.4 * i as f64, -2.0, 0.0),
            twist: Twist::ZERO,
            measured_at: Duration::ZERO,
        };
        world.set(r, Some(o));
    }
    let mut out = Commands::new();
    let mut samples = Vec::with_capacity(iterations);
    for i in 0..warm_up + iterations {
        let k = (i % 1000) as f64 * 1e-3;
        let o = Observation {
            pose: Pose::new(2.0 * k, 1.5 - k, 0.0),
            twist: Twist::new(0.1, -0.1, 0.0),
            measured_at: Duration::ZERO,
        };
        world.set(ball, Some(o));
        let tick = Tick {
            world: &world,
            period: spec.period,
            controlled: &spec.controlled,
        };
        out.clear();
        let start = Instant::now();
        logic.tick(&tick, &mut out).unwrap();
        let took = start.elapsed();
        assert_eq!(out.len(), robots);
        black_box(&out);
        if i >= warm_up {
            samples.push(took);
        }
    }
    samples.sort();
    let pct = |p: f64| samples[((samples.len() - 1) as f64 * p).round() as usize];
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    let mean = samples.iter().sum::<Duration>() / samples.len() as u32;
    println!(
        "java round trip, {robots:>2} robot(s) + ball, {iterations} ticks: p50 {:.1} µs, \
         p90 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs, mean {:.1} µs",
        us(pct(0.5)),
        us(pct(0.9)),
        us(pct(0.99)),
        us(pct(0.999)),
        us(*samples.last().unwrap()),
        us(mean),
    );
}

fn main() {
    // `cargo bench` passes `--bench`; without it (`cargo test --all-targets`) this is a smoke
    // test of the harness: a few ticks, no figures worth reading. A filter naming another bench
    // means "not me".
    let bench = std::env::args().any(|a| a == "--bench");
    let (warm_up, iterations) = if bench {
        (WARM_UP, ITERATIONS)
    } else {
        (5, 20)
    };
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    if !args.is_empty() && !args.iter().any(|a| "java".contains(a.as_str())) {
        return;
    }
    let dir: PathBuf =
        std::env::temp_dir().join(format!("easyrobots-java-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for robots in [1, 12] {
        run(&dir, robots, warm_up, iterations);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
