//! The simulator at swarm scale (figures in docs/PERFORMANCE.md, "Swarm scale").
//!
//! For 10, 100, 1,000, 3,000 and 10,000 holonomic robots, each scene runs a whole session
//! (vision with its default noise, the runtime, physics) for `SWARM_SECONDS` simulated seconds
//! (default 10) and prints robot-steps per second, the real-time factor, the cost of one
//! robot-step, percentiles of the wall time of one session step, the share of it the world's
//! physics takes (the same scene stepped by the world alone), and the peak memory.
//!
//! - `free`: robots on a 0.6 m grid, all under one uniform field of 0.05 m/s: no contact is
//!   ever possible, every step is free flight.
//! - `crowded`: robots on a 0.25 m grid (0.07 m gaps), all pulled to the centre at 0.3 m/s:
//!   they pile into each other, and rapier runs at nearly every step.
//!
//! Each scene runs in a child process of its own, so that its peak resident memory (VmHWM) is
//! its own. `SWARM_SIZES=100,3000` and `SWARM_SCENES=free` pick scenes. A harness of its own,
//! not criterion: one run of a 10,000-robot scene takes seconds, and the percentiles are of
//! the steps within it.

use std::process::Command;
use std::time::{Duration, Instant};

use easyrobots::config::{parse_str, Origin};
use easyrobots::core::model::Application;
use easyrobots::core::Twist;
use easyrobots::sim::World;
use easyrobots_sim::Session;

/// The application file of a scene: `n` holonomic robots on a square grid.
fn scene(n: usize, crowded: bool) -> String {
    let side = (n as f64).sqrt().ceil() as usize;
    let pitch = if crowded { 0.25 } else { 0.6 };
    let size = side as f64 * pitch + 4.0;
    let mut x = String::from(
        r#"<application name="swarm" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
"#,
    );
    for i in 0..n {
        x.push_str(&format!(
            "  <entity xsi:type=\"AbstractRobot\" id=\"r{i}\" positionId=\"vision\" />\n"
        ));
    }
    x.push_str("  <strategy xsi:type=\"PotentialFieldsStrategy\" id=\"go\">\n");
    for i in 0..n {
        x.push_str(&format!("    <controlledRobot>r{i}</controlledRobot>\n"));
    }
    x.push_str(if crowded {
        r#"    <field xsi:type="FieldCircle" minWidth="0" maxWidth="1000" powStart="-0.3" powEnd="-0.3"><dot><position>0</position><position>0</position></dot></field>
"#
    } else {
        "    <field xsi:type=\"FieldUniform\" vX=\"0.05\" vY=\"0\" />\n"
    });
    x.push_str(&format!(
        "  </strategy>\n  <simulation seed=\"1\" fieldLength=\"{size}\" fieldWidth=\"{size}\">\n"
    ));
    let half = (side - 1) as f64 / 2.0;
    for i in 0..n {
        let (r, c) = (i / side, i % side);
        x.push_str(&format!(
            "    <place entity=\"r{i}\" x=\"{:.3}\" y=\"{:.3}\" />\n",
            (c as f64 - half) * pitch,
            (r as f64 - half) * pitch
        ));
    }
    x.push_str("  </simulation>\n</application>\n");
    x
}

fn app(n: usize, crowded: bool) -> Application {
    parse_str(&scene(n, crowded), &Origin::named("swarm.xml"))
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app
}

/// Peak resident memory of this process, from /proc (kB); 0 where there is none.
fn peak_rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// One scene, in this process: prints one line of the table.
fn one(n: usize, crowded: bool, seconds: f64) {
    let app = app(n, crowded);
    let end = Duration::from_secs_f64(seconds);

    // The world alone, commanded as the behaviour would command it, for physics' share.
    let settings = app.simulation.clone().expect("a <simulation>");
    let mut world = World::new(&app, &settings);
    let robots: Vec<_> = app.robots().map(|(h, _, _)| h).collect();
    let dt = Duration::from_millis(16);
    let world_steps = (end.as_secs_f64() / dt.as_secs_f64()).round() as u32;
    let start = Instant::now();
    for _ in 0..world_steps {
        for &h in &robots {
            let t = if crowded {
                let p = world.pose(h);
                let d = p.x.hypot(p.y).max(1e-9);
                Twist::new(-0.3 * p.x / d, -0.3 * p.y / d, 0.0).to_body(p.theta)
            } else {
                Twist::new(0.05, 0.0, 0.0)
            };
            world.command_twist(h, t);
        }
        world.step(dt);
    }
    let world_wall = start.elapsed() / world_steps;
    drop(world);

    let mut s = Session::new(app, None);
    s.activate("go").expect("activates");
    let mut steps: Vec<Duration> = Vec::new();
    let start = Instant::now();
    let mut last = start;
    s.run_until(end, |_| {
        let now = Instant::now();
        steps.push(now - last);
        last = now;
    });
    let wall = start.elapsed();
    let (rapier, free) = s.world().step_counts();
    steps.sort();
    let robot_steps = (n as u64 * s.steps()) as f64;
    let per_step = wall / s.steps() as u32;
    println!(
        "{:>7} {:>7} {:>12.0} {:>8.2}x {:>7.0} ns {:>7.2} {:>7.2} {:>7.2} ms {:>5.0} % {:>6} {:>6} {:>6.0} MB",
        n,
        if crowded { "crowded" } else { "free" },
        robot_steps / wall.as_secs_f64(),
        s.now().as_secs_f64() / wall.as_secs_f64(),
        wall.as_secs_f64() * 1e9 / robot_steps,
        percentile(&steps, 0.5).as_secs_f64() * 1e3,
        percentile(&steps, 0.9).as_secs_f64() * 1e3,
        steps.last().map_or(0.0, |d| d.as_secs_f64() * 1e3),
        (100.0 * world_wall.as_secs_f64() / per_step.as_secs_f64()).min(100.0),
        rapier,
        free,
        peak_rss_kb() as f64 / 1024.0
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = std::env::var("SWARM_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    if let Some(i) = args.iter().position(|a| a == "--one") {
        let n = args[i + 1].parse().expect("a robot count");
        one(n, args[i + 2] == "crowded", seconds);
        return;
    }
    // `cargo test --benches` runs this with no `--bench`: a smoke run of the smallest scenes.
    let smoke = !args.iter().any(|a| a == "--bench");
    let sizes: Vec<usize> = match std::env::var("SWARM_SIZES") {
        Ok(s) => s.split(',').filter_map(|n| n.trim().parse().ok()).collect(),
        Err(_) if smoke => vec![10],
        Err(_) => vec![10, 100, 1000, 3000, 10_000],
    };
    let scenes: Vec<String> = std::env::var("SWARM_SCENES")
        .map(|s| s.split(',').map(str::to_owned).collect())
        .unwrap_or_else(|_| vec!["free".into(), "crowded".into()]);
    println!(
        "{seconds} simulated s per scene; one session step is up to 16 ms simulated (a behaviour tick)"
    );
    println!(
        "{:>7} {:>7} {:>12} {:>9} {:>10} {:>7} {:>7} {:>10} {:>7} {:>6} {:>6} {:>9}",
        "robots",
        "scene",
        "robot-st/s",
        "realtime",
        "per r-st",
        "p50",
        "p90",
        "max",
        "physics",
        "rapier",
        "free",
        "peak RSS"
    );
    let me = std::env::current_exe().expect("the bench's own path");
    for scene in &scenes {
        for &n in &sizes {
            let status = Command::new(&me)
                .args(["--one", &n.to_string(), scene])
                .env("SWARM_SECONDS", seconds.to_string())
                .status()
                .expect("run one scene");
            assert!(status.success(), "{n} {scene}: {status}");
        }
    }
}
