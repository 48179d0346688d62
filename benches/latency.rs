//! In-process latency from a new measurement to the wheel speeds it causes (figures in
//! docs/PERFORMANCE.md).
//!
//! `examples/chase.xml` (one omni robot, six potential fields) with its behaviour active: each
//! iteration hands the runtime a fresh pose of the robot with [`Runtime::measure`] at the
//! behaviour's next tick time and calls [`Runtime::advance`] to that time; the latency is from
//! just before `measure` to the moment the sink's `send` is called. A plain harness rather than
//! criterion, because the interesting figures are the percentiles, not the mean.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use easyrobots::config::load;
use easyrobots::core::kinematics::WheelCommand;
use easyrobots::core::model::{EntityHandle, Measurement};
use easyrobots::core::Pose;
use easyrobots::runtime::{Runtime, WheelSink};

const WARM_UP: usize = 10_000;
const ITERATIONS: usize = 100_000;

/// Notes when the first command of an iteration arrives.
#[derive(Default)]
struct Stopwatch {
    sent_at: Option<Instant>,
    wheels: f64,
}

impl WheelSink for Stopwatch {
    fn send(&mut self, _: EntityHandle, command: &WheelCommand, _: Duration) {
        if self.sent_at.is_none() {
            self.sent_at = Some(Instant::now());
        }
        self.wheels += command.limited.first().copied().unwrap_or(0.0);
    }
}

fn main() {
    // `cargo bench` passes `--bench`; without it (`cargo test --all-targets`) this is a smoke
    // test of the harness: a few iterations, no figures. A filter naming another bench means
    // "not me".
    let bench = std::env::args().any(|a| a == "--bench");
    let (warm_up, iterations) = if bench {
        (WARM_UP, ITERATIONS)
    } else {
        (10, 100)
    };
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    if !args.is_empty() && !args.iter().any(|a| "latency".contains(a.as_str())) {
        return;
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/chase.xml");
    let app = load(&path)
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app;
    let vision = app.sensors.find("vision").unwrap();
    let striker = app.entities.find("striker").unwrap();
    let ball = app.entities.find("ball").unwrap();
    let mut rt = Runtime::new(app);
    let generation = rt.generation();
    rt.activate("chaseBall").unwrap();
    let mut sink = Stopwatch::default();

    let mut samples = Vec::with_capacity(iterations);
    for i in 0..warm_up + iterations {
        let t = rt.next_due().expect("the behaviour is scheduled");
        // The ball's pose arrives outside the timed part: only the robot's is "the" measurement.
        rt.measure(
            generation,
            Measurement {
                sensor: vision,
                entity: ball,
                pose: Pose::new(2.0, 1.5, 0.0),
                measured_at: t,
            },
            t,
        )
        .unwrap();
        let k = (i % 1000) as f64 * 1e-3;
        let m = Measurement {
            sensor: vision,
            entity: striker,
            pose: Pose::new(-3.0 + 4.0 * k, -2.0 + 2.0 * k, 0.5 + k),
            measured_at: t,
        };
        sink.sent_at = None;
        let start = Instant::now();
        rt.measure(generation, m, t).unwrap();
        rt.advance(t, &mut sink);
        let sent = sink.sent_at.expect("a tick sends the robot's wheel speeds");
        if i >= warm_up {
            samples.push(sent - start);
        }
    }
    black_box(sink.wheels);

    samples.sort();
    let pct = |p: f64| samples[((samples.len() - 1) as f64 * p).round() as usize];
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    let mean = samples.iter().sum::<Duration>() / samples.len() as u32;
    println!(
        "latency measure -> send, {iterations} iterations (1 robot, 6 fields): \
         p50 {:.2} µs, p90 {:.2} µs, p99 {:.2} µs, p99.9 {:.2} µs, max {:.2} µs, mean {:.2} µs",
        us(pct(0.5)),
        us(pct(0.9)),
        us(pct(0.99)),
        us(pct(0.999)),
        us(*samples.last().unwrap()),
        us(mean),
    );
}
