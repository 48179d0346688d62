//! How fast the simulator runs: one world step of 10 omnidirectional robots, and a whole
//! 600-second run of 6 robots and a ball with simulated vision.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use easyrobots_core::{Pose, Twist};
use easyrobots_sim::{Vision, World};

#[path = "../tests/sim/common.rs"]
mod common;
use common::{seed_omni, Scene};

/// `n` omni robots on a grid, each commanded to circle (0.3 m/s, 1 rad/s: radius 0.3 m).
fn circling(n: usize, ball: bool) -> (Scene, World, Vec<easyrobots_core::model::EntityHandle>) {
    let mut s = Scene::new();
    let robots: Vec<_> = (0..n)
        .map(|i| {
            let (c, r) = ((i % 5) as f64, (i / 5) as f64);
            let pose = Pose::new(-3.2 + 1.6 * c, -1.5 + 1.6 * r, 0.0);
            s.robot(&format!("r{i}"), seed_omni(0.0), Some(pose))
        })
        .collect();
    if ball {
        s.object("ball", Some(Pose::new(0.0, 2.5, 0.0)));
    }
    let mut w = s.world();
    for &r in &robots {
        let drive = &s.app.entities[r].robot().unwrap().drive;
        w.command_wheels(r, &drive.inverse(Twist::new(0.3, 0.0, 1.0)));
    }
    (s, w, robots)
}

fn world_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("world");
    let (_s, mut w, _) = circling(10, false);
    g.throughput(Throughput::Elements(10));
    g.bench_function("step_10_omni_dt10ms", |b| {
        b.iter(|| w.step(black_box(Duration::from_millis(10))))
    });
    g.finish();
}

fn whole_run(c: &mut Criterion) {
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    g.bench_function("600s_6_robots_ball_vision", |b| {
        b.iter(|| {
            let (s, mut w, robots) = circling(6, true);
            let mut vision = Vision::new(&s.app, &s.sim, 7);
            let mut out = Vec::new();
            let dt = Duration::from_millis(10);
            while w.time() < Duration::from_secs(600) {
                w.step(dt);
                vision.poll(&w, w.time(), &mut out);
                out.clear();
            }
            black_box(w.pose(robots[0]))
        })
    });
    g.finish();
}

criterion_group!(benches, world_step, whole_run);
criterion_main!(benches);
