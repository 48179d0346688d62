//! How fast the simulator runs. Targets (SPEC performance notes): a world step of 10
//! omnidirectional robots at dt = 10 ms in < 3.8 µs (≥ 2.6 M robot-steps/s), and 600 simulated
//! seconds of 6 robots and a ball, vision included, ≥ 2000× real time (< 300 ms).
//!
//! Two kinds of scene: robots cruising apart (free flight, rapier skipped) and robots crowding
//! the ball (contacts every step, rapier runs), so both paths are measured.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use easyrobots_core::model::EntityHandle;
use easyrobots_core::{Pose, Twist};
use easyrobots_sim::World;

#[path = "../tests/sim/common.rs"]
mod common;
use common::{seed_omni, Scene};

const DT: Duration = Duration::from_millis(10);

/// `n` omni robots on a grid 1.6 m apart and a ball, each robot commanded to circle
/// (0.3 m/s, 1 rad/s: radius 0.3 m, so they never touch).
fn circling(n: usize) -> (Scene, World, Vec<EntityHandle>, EntityHandle) {
    let mut s = Scene::new();
    let robots: Vec<_> = (0..n)
        .map(|i| {
            let (c, r) = ((i % 5) as f64, (i / 5) as f64);
            let pose = Pose::new(-3.2 + 1.6 * c, -1.5 + 1.6 * r, 0.0);
            s.robot(&format!("r{i}"), seed_omni(0.0), Some(pose))
        })
        .collect();
    let ball = s.object("ball", Some(Pose::new(0.0, 2.5, 0.0)));
    let mut w = s.world();
    for &r in &robots {
        let drive = &s.app.entities[r].robot().unwrap().drive;
        w.command_wheels(r, &drive.inverse(Twist::new(0.3, 0.0, 1.0)));
    }
    (s, w, robots, ball)
}

/// Every robot drives at the ball at up to 1.5 m/s, as a potential field would: they crowd
/// it, push it and each other, and pin it against walls.
fn chase(s: &Scene, w: &mut World, robots: &[EntityHandle], ball: EntityHandle) {
    let target = w.pose(ball).position();
    for &r in robots {
        let p = w.pose(r);
        let to = target - p.position();
        let v = to * (1.5 / to.norm().max(0.1)).min(3.0);
        let drive = &s.app.entities[r].robot().unwrap().drive;
        w.command_wheels(
            r,
            &drive.inverse(Twist::new(v.x, v.y, 0.5).to_body(p.theta)),
        );
    }
}

fn world_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("world");
    g.throughput(Throughput::Elements(10));
    let (_s, mut w, _, _) = circling(10);
    g.bench_function("step_10_omni_apart", |b| b.iter(|| w.step(black_box(DT))));
    let (_s, mut w, _, _) = circling(10);
    w.set_free_flight(false);
    g.bench_function("step_10_omni_apart_rapier_always", |b| {
        b.iter(|| w.step(black_box(DT)))
    });
    let (s, mut w, robots, ball) = circling(10);
    g.bench_function("step_10_omni_crowding_ball", |b| {
        b.iter(|| {
            chase(&s, &mut w, &robots, ball);
            w.step(black_box(DT))
        })
    });
    g.finish();
}

/// 600 s at dt = 10 ms with vision polled every step, as the runtime's loop will.
fn run_600s(crowd: bool) -> (Pose, (u64, u64)) {
    let (mut s, mut w, robots, ball) = circling(6);
    let mut vision = s.seeded_vision(7);
    let mut out = Vec::with_capacity(64);
    while w.time() < Duration::from_secs(600) {
        if crowd {
            chase(&s, &mut w, &robots, ball);
        }
        w.step(DT);
        vision.poll(&w, w.time(), &mut out);
        black_box(&out);
        out.clear();
    }
    (w.pose(robots[0]), w.step_counts())
}

fn whole_run(c: &mut Criterion) {
    let mut g = c.benchmark_group("run_600s_6_robots_ball_vision");
    g.sample_size(10);
    for (name, crowd) in [("apart", false), ("crowding_ball", true)] {
        let (_, (rapier, free)) = run_600s(crowd);
        eprintln!("{name}: {rapier} rapier steps, {free} free-flight steps");
        g.bench_function(name, |b| b.iter(|| black_box(run_600s(crowd))));
    }
    g.finish();
}

criterion_group!(benches, world_step, whole_run);
criterion_main!(benches);
