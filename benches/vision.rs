//! One SSL-Vision frame of 12 robots and a ball through everything before a behaviour sees it
//! (figures in docs/PERFORMANCE.md). Target: ≤ 5 µs.
//!
//! `vision/frame_12_robots_ball`: the datagram (as SSL-Vision sends it: 6 blue, 6 yellow and a
//! ball, one camera) is decoded and checked, merged, mapped onto our clock and onto the
//! entities by `SslFeed` (the receiver thread's work), and its 13 measurements are handed to
//! the runtime, which files them and runs the 13 `KalmanSensorFusion`s they feed, one per
//! entity (the control thread's work). Each iteration is the next frame, 16 ms later, with every
//! object moved, so each filter takes one measurement and runs once.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use easyrobots::config::{parse_str, Origin};
use easyrobots::core::model::{Application, GlobalSource, SensorKind};
use easyrobots::io::feed::SslFeed;
use easyrobots::io::ssl::{self, Ball, Detection, Packet, Robot, Team};
use easyrobots::runtime::{NoSink, Runtime};

const FRAME: Duration = Duration::from_millis(16);

/// 12 robots (blue 0–5, yellow 0–5) and a ball, each believed through its own Kalman fusion of
/// the one `SslVisionClient`.
fn app() -> Application {
    let mut xml = String::from(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="SslVisionClient" id="ssl" period="16ms">
    <track entity="ball" ball="true" />
"#,
    );
    let robots: Vec<(String, &str, u32)> = (0..12)
        .map(|i| {
            let team = if i < 6 { "blue" } else { "yellow" };
            (format!("{team}{}", i % 6), team, i % 6)
        })
        .collect();
    for (id, team, n) in &robots {
        xml += &format!("    <track entity=\"{id}\" team=\"{team}\" robot=\"{n}\" />\n");
    }
    xml += "  </sensor>\n";
    for id in robots.iter().map(|r| r.0.as_str()).chain(["ball"]) {
        let kind = if id == "ball" {
            "Entity"
        } else {
            "AbstractRobot"
        };
        xml += &format!(
            "  <sensor xsi:type=\"KalmanSensorFusion\" id=\"kf_{id}\" managedEntityId=\"{id}\" period=\"16ms\"><fusionedSensorId>ssl</fusionedSensorId></sensor>\n  <entity xsi:type=\"{kind}\" id=\"{id}\" positionId=\"kf_{id}\" />\n"
        );
    }
    xml += "</application>\n";
    parse_str(&xml, &Origin::named("vision-bench.xml"))
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app
}

/// Frame `n` as the sender's bytes: every object a little further along x.
fn datagram(n: u32) -> Vec<u8> {
    let t = 1.7e9 + f64::from(n) * FRAME.as_secs_f64();
    let dx = f64::from(n % 400) * 0.016;
    let robots = (0..12)
        .map(|i| Robot {
            team: if i < 6 { Team::Blue } else { Team::Yellow },
            id: i % 6,
            confidence: 0.95,
            x_m: -4.0 + dx * 0.5 + f64::from(i % 6) * 0.5,
            y_m: if i < 6 { -2.0 } else { 2.0 },
            orientation_rad: Some(0.1 * f64::from(i)),
        })
        .collect();
    ssl::encode(&Packet {
        detection: Some(Detection {
            camera_id: 0,
            frame_number: n,
            t_capture_s: t,
            t_sent_s: t + 0.001,
            balls: vec![Ball {
                confidence: 0.9,
                x_m: -3.0 + dx,
                y_m: 0.5,
                z_m: None,
            }],
            robots,
        }),
        geometry: None,
    })
}

fn frame(c: &mut Criterion) {
    let app = app();
    let ssl_sensor = app.sensors.find("ssl").unwrap();
    let SensorKind::Global(GlobalSource::SslVision { tracks, .. }) = &app.sensors[ssl_sensor].kind
    else {
        unreachable!("ssl is an SslVisionClient")
    };
    let mut feed = SslFeed::new(ssl_sensor, tracks);
    let mut runtime = Runtime::new(app.clone());
    let generation = runtime.generation();
    // Each datagram is made outside the timing (encoding is the sender's cost, not ours), and
    // each is the next frame: the sender's clock and ours advance together, as on a real link.
    let mut n = 0u32;
    let mut now = Duration::ZERO;
    let mut taken = 0usize;
    let mut g = c.benchmark_group("vision");
    g.throughput(Throughput::Elements(13));
    g.bench_function("frame_12_robots_ball", |b| {
        b.iter_batched(
            || {
                n += 1;
                datagram(n)
            },
            |bytes| {
                now += FRAME;
                let ms = feed.datagram(black_box(&bytes), now);
                taken += ms.len();
                for m in ms {
                    let _ = runtime.measure(generation, m, now);
                }
                runtime.advance(now, &mut NoSink);
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
    // Every frame gave its 13 measurements: the path measured is the whole one, never a refusal.
    assert_eq!(taken, 13 * n as usize, "{:?}", feed.stats());
    // Every object was believed, through its filter.
    for (h, e) in app.entities.iter() {
        assert!(
            runtime.observation(h).is_some(),
            "{} has no pose after {n} frames",
            e.id
        );
    }
}

criterion_group!(benches, frame);
criterion_main!(benches);
