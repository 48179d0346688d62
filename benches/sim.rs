//! Simulator speed, end to end (figures in docs/PERFORMANCE.md).
//!
//! - `session/team_600s`: `examples/team.xml` — six omni robots and a ball, three chasing the
//!   ball under potential fields while repelling each other, three on a looping waypoint tour —
//!   run for 600 simulated seconds by [`Session::run_until`], vision, runtime and physics
//!   included. Target: ≥ 2,000× real time (< 300 ms per run). The real-time factor is printed.
//! - `session/scrum_600s`: the same team without the attackers' wall fields
//!   (`benches/data/scrum.xml`): they pin the ball in a corner, so contacts are resolved by
//!   rapier at nearly every step — the expensive case.
//! - `world/step_10_omni_commanded`: ten omni robots cruising apart at dt = 10 ms with their
//!   wheel speeds recomputed and sent every step, as the runtime does. Target: ≥ 2.6 M
//!   robot-steps/s (criterion reports elements/s; one element is one robot-step). The sim
//!   crate's own bench (`crates/sim/benches/world.rs`) covers the contact-heavy scenes.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use easyrobots::config::{load, parse_str, Origin};
use easyrobots::core::model::{Application, EntityHandle};
use easyrobots::core::Twist;
use easyrobots::sim::World;
use easyrobots_sim::Session;

const SIMULATED: Duration = Duration::from_secs(600);

fn team() -> Application {
    app("examples/team.xml")
}

fn app(file: &str) -> Application {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    load(&path)
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app
}

/// One whole run; returns the session so the caller can look at what happened.
fn run_team(app: &Application) -> Session {
    let mut s = Session::new(app.clone(), None);
    s.activate("attack").unwrap();
    s.activate("patrol").unwrap();
    s.run_until(SIMULATED, |_| {});
    s
}

/// A few timed runs outside criterion, for the real-time factor and the step mix.
fn report(name: &str, app: &Application) {
    let mut walls: Vec<Duration> = (0..5)
        .map(|_| {
            let start = Instant::now();
            let s = black_box(run_team(app));
            let wall = start.elapsed();
            let (rapier, free) = s.world().step_counts();
            eprintln!(
                "{name} 600 s: {:.1} ms wall, {:.0}x real time; {} session steps ({rapier} rapier, {free} free flight)",
                wall.as_secs_f64() * 1e3,
                SIMULATED.as_secs_f64() / wall.as_secs_f64(),
                s.steps(),
            );
            wall
        })
        .collect();
    walls.sort();
    eprintln!(
        "{name} 600 s: median {:.1} ms, {:.0}x real time",
        walls[2].as_secs_f64() * 1e3,
        SIMULATED.as_secs_f64() / walls[2].as_secs_f64()
    );
}

fn session(c: &mut Criterion) {
    let team = team();
    let scrum = app("benches/data/scrum.xml");
    report("team", &team);
    report("scrum", &scrum);
    let mut g = c.benchmark_group("session");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(8));
    g.bench_function("team_600s", |b| b.iter(|| black_box(run_team(&team)).now()));
    g.bench_function("scrum_600s", |b| {
        b.iter(|| black_box(run_team(&scrum)).now())
    });
    g.finish();
}

/// Ten three-wheel omni robots on a grid 1.6 m apart, nothing placed near them.
fn ten_apart() -> Application {
    let mut x = String::from(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
"#,
    );
    let mut places = String::new();
    for i in 0..10 {
        x.push_str(&format!(
            r#"  <entity xsi:type="OmnidirectionalRobot" id="r{i}" positionId="vision">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
"#
        ));
        let (c, r) = ((i % 5) as f64, (i / 5) as f64);
        places.push_str(&format!(
            r#"    <place entity="r{i}" x="{}" y="{}" />
"#,
            -3.2 + 1.6 * c,
            -1.5 + 1.6 * r
        ));
    }
    x.push_str(&format!(
        r#"  <simulation seed="1" fieldLength="9" fieldWidth="6">
{places}  </simulation>
</application>
"#
    ));
    parse_str(&x, &Origin::named("ten.xml"))
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app
}

fn world(c: &mut Criterion) {
    let app = ten_apart();
    let settings = app.simulation.clone().unwrap();
    let robots: Vec<(EntityHandle, _)> =
        app.robots().map(|(h, _, r)| (h, r.drive.clone())).collect();
    let mut w = World::new(&app, &settings);
    let dt = Duration::from_millis(10);
    let mut g = c.benchmark_group("world");
    g.throughput(Throughput::Elements(robots.len() as u64));
    // Each robot circles (0.3 m/s, 1 rad/s: radius 0.3 m), so they never touch.
    let circle = Twist::new(0.3, 0.0, 1.0);
    g.bench_function("step_10_omni_commanded", |b| {
        b.iter(|| {
            for (h, drive) in &robots {
                w.command_wheels(*h, &drive.inverse(black_box(circle)));
            }
            w.step(dt)
        })
    });
    g.finish();
    let (rapier, free) = w.step_counts();
    eprintln!("step_10_omni_commanded: {rapier} rapier steps, {free} free-flight steps");
}

criterion_group!(benches, session, world);
criterion_main!(benches);
