//! The driver's wake-up: from a datagram sent on loopback to the control loop having its
//! measurement in the runtime (figures in docs/PERFORMANCE.md).
//!
//! A real `easyrobots run` set-up in one process: an `SslVisionClient` on 127.0.0.1 and the
//! driver on the wall-clock plant on a control thread, the datagram read either by a receiver
//! thread that puts its measurements on the inbox, or by the plant itself (what `run` does). The main thread
//! sends one SSL-Vision frame at a time, the robot's x carrying the frame's number, and notes
//! the instant before `send_to`; the control thread notes the instant its turn has taken the
//! new pose in. A frame is sent every 2 ms, so each wakes a sleeping loop (the case that
//! matters: the loop sleeps between ticks). A plain harness for the percentiles.

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use easyrobots::config::{parse_str, Origin};
use easyrobots::io::ssl::{self, Detection, Packet, Robot, Team};
use easyrobots::io::{net, realtime, Listener, LocalClock, RealTime};
use easyrobots::runtime::driver::{Driver, Input};
use easyrobots::runtime::{NoSink, Runtime};

const FRAMES: u32 = 5_000;
const GAP: Duration = Duration::from_millis(2);

fn app(port: u16) -> easyrobots::core::model::Application {
    let xml = format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="SslVisionClient" id="vision" address="127.0.0.1" port="{port}">
    <track entity="r" team="blue" robot="0" />
  </sensor>
  <entity xsi:type="AbstractRobot" id="r" positionId="vision" />
</application>"#
    );
    parse_str(&xml, &Origin::named("wakeup.xml"))
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app
}

fn datagram(n: u32, t0: f64) -> Vec<u8> {
    let t = t0 + f64::from(n) * 0.002;
    ssl::encode(&Packet {
        detection: Some(Detection {
            camera_id: 0,
            frame_number: n,
            t_capture_s: t,
            t_sent_s: t,
            balls: vec![],
            robots: vec![Robot {
                team: Team::Blue,
                id: 0,
                confidence: 1.0,
                x_m: f64::from(n) / 1000.0,
                y_m: 0.0,
                orientation_rad: Some(0.0),
            }],
        }),
        geometry: None,
    })
}

/// Where the datagram is read: by a receiver thread that puts its measurements on the
/// inbox, or by the plant on the control thread (what `easyrobots run` does).
#[derive(Clone, Copy)]
enum Reader {
    Thread,
    Plant,
}

fn measure(reader: Reader, frames: u32) -> (Vec<Duration>, usize) {
    let port = UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .expect("a free port")
        .port();
    let runtime = Runtime::new(app(port));
    let (vision, robot) = (
        runtime.app().sensors.find("vision").unwrap(),
        runtime.app().entities.find("r").unwrap(),
    );
    let generation = runtime.generation();
    let clock = LocalClock::new();
    let (inbox, mailbox) = realtime::inbox().expect("an inbox");
    let source = match &runtime.app().sensors[vision].kind {
        easyrobots::core::model::SensorKind::Global(g) => g.clone(),
        _ => unreachable!(),
    };
    let mut plant = RealTime::new(clock, inbox.clone(), mailbox, NoSink);
    let receiver = match reader {
        Reader::Thread => {
            let to_driver = inbox.clone();
            Some(
                net::spawn(
                    vision,
                    &source,
                    clock,
                    Box::new(move |d: net::Delivery| {
                        d.measurements.is_empty()
                            || to_driver.send(Input::Measurements {
                                generation,
                                measurements: d.measurements,
                                arrived: d.arrived,
                            })
                    }),
                )
                .expect("listen"),
            )
        }
        Reader::Plant => {
            let intake = net::Intake::open(vision, &source).expect("listen");
            plant.listen(Listener::new(intake, generation).expect("non-blocking"));
            None
        }
    };
    let control = std::thread::spawn(move || {
        let mut driver = Driver::new(runtime, plant);
        let mut seen = vec![None; frames as usize];
        driver.run_until(Duration::MAX, |d| {
            if let Some(o) = d.runtime().observation(robot) {
                let n = (o.pose.x * 1000.0).round() as usize;
                if n < seen.len() && seen[n].is_none() {
                    seen[n] = Some(Instant::now());
                }
            }
        });
        seen
    });
    let socket = UdpSocket::bind("127.0.0.1:0").expect("a sending socket");
    let t0 = 1.7e9;
    let mut sent = Vec::with_capacity(frames as usize);
    for n in 0..frames {
        std::thread::sleep(GAP);
        sent.push(Instant::now());
        socket
            .send_to(&datagram(n, t0), ("127.0.0.1", port))
            .expect("send");
    }
    std::thread::sleep(Duration::from_millis(50));
    inbox.send(Input::Shutdown);
    let seen = control.join().expect("the control thread");
    drop(receiver);
    let mut lat: Vec<Duration> = sent
        .iter()
        .zip(&seen)
        .filter_map(|(s, r)| r.map(|r| r.saturating_duration_since(*s)))
        .collect();
    let lost = frames as usize - lat.len();
    lat.sort();
    (lat, lost)
}

fn main() {
    // `cargo bench` passes `--bench`; without it (`cargo test --all-targets`) a smoke run.
    let bench = std::env::args().any(|a| a == "--bench");
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    if !args.is_empty() && !args.iter().any(|a| "wakeup".contains(a.as_str())) {
        return;
    }
    let frames = if bench { FRAMES } else { 50 };
    for (reader, name) in [
        (Reader::Thread, "a receiver thread → inbox"),
        (Reader::Plant, "read on the control thread"),
    ] {
        let (lat, lost) = measure(reader, frames);
        if !bench {
            assert!(!lat.is_empty(), "{name}: no frame reached the runtime");
            continue;
        }
        let p = |q: f64| lat[((lat.len() - 1) as f64 * q).round() as usize];
        let us = |d: Duration| format!("{:.1} µs", d.as_secs_f64() * 1e6);
        println!(
            "wakeup, {name}: datagram sent → runtime has it, {} frames ({lost} not seen): p50 {}, p90 {}, p99 {}, p99.9 {}, max {}",
            lat.len(),
            us(p(0.5)),
            us(p(0.9)),
            us(p(0.99)),
            us(p(0.999)),
            us(*lat.last().unwrap())
        );
    }
}
