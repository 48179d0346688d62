//! `easyrobots run` on the wall clock, fed over a real loopback socket with SSL-Vision
//! datagrams assembled byte by byte here (no code shared with the crate's decoder or encoder),
//! stopped with a real SIGINT.

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use serde_json::Value;

use crate::util::{root, TempFile};

/// Bounds every wait for the child; generous, since a debug build on a loaded 2-core machine
/// can be slow to start. Never an assertion about speed.
const PATIENCE: Duration = Duration::from_secs(60);

/// A minimal protobuf writer: varint keys, fixed32 floats, fixed64 doubles, nested messages.
#[derive(Default, Clone)]
struct Pb(Vec<u8>);

impl Pb {
    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.0.push(v as u8 | 0x80);
            v >>= 7;
        }
        self.0.push(v as u8);
    }
    fn key(mut self, field: u64, wire: u64) -> Pb {
        self.varint(field << 3 | wire);
        self
    }
    fn uint(self, field: u64, v: u64) -> Pb {
        let mut m = self.key(field, 0);
        m.varint(v);
        m
    }
    fn float(self, field: u64, v: f32) -> Pb {
        let mut m = self.key(field, 5);
        m.0.extend_from_slice(&v.to_le_bytes());
        m
    }
    fn double(self, field: u64, v: f64) -> Pb {
        let mut m = self.key(field, 1);
        m.0.extend_from_slice(&v.to_le_bytes());
        m
    }
    fn msg(self, field: u64, inner: &Pb) -> Pb {
        let mut m = self.key(field, 2);
        m.varint(inner.0.len() as u64);
        m.0.extend_from_slice(&inner.0);
        m
    }
}

/// `SSL_DetectionRobot` (confidence 1, robot_id 2, x 3, y 4, orientation 5, pixel_x 6, pixel_y 7).
fn robot(id: u64, x_mm: f32, y_mm: f32, theta: f32) -> Pb {
    Pb::default()
        .float(1, 0.9)
        .uint(2, id)
        .float(3, x_mm)
        .float(4, y_mm)
        .float(5, theta)
        .float(6, 100.0)
        .float(7, 100.0)
}

/// `SSL_DetectionBall` (confidence 1, x 3, y 4, pixel_x 6, pixel_y 7).
fn ball(x_mm: f32, y_mm: f32) -> Pb {
    Pb::default()
        .float(1, 0.8)
        .float(3, x_mm)
        .float(4, y_mm)
        .float(6, 1.0)
        .float(7, 1.0)
}

/// A sender clock three hours ahead of anything of ours (Unix time, as SSL-Vision sends).
const SENDER_EPOCH_S: f64 = 1_765_000_000.0 + 3.0 * 3600.0;

/// `SSL_WrapperPacket{detection: SSL_DetectionFrame}` (frame_number 1, t_capture 2, t_sent 3,
/// camera_id 4, balls 5, robots_yellow 6, robots_blue 7) of camera 0.
fn frame(n: u64, balls: &[Pb], yellow: &[Pb], blue: &[Pb]) -> Vec<u8> {
    let t = SENDER_EPOCH_S + n as f64 * 0.016;
    let mut f = Pb::default()
        .uint(1, n)
        .double(2, t)
        .double(3, t + 0.002)
        .uint(4, 0);
    for b in balls {
        f = f.msg(5, b);
    }
    for r in yellow {
        f = f.msg(6, r);
    }
    for r in blue {
        f = f.msg(7, r);
    }
    Pb::default().msg(1, &f).0
}

/// A free UDP port on 127.0.0.1 (bound and released; the child binds it again).
fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .expect("a free port")
        .port()
}

/// A chase whose vision is an `SslVisionClient` on `127.0.0.1:port`: blue 3 is the striker.
fn chase(port: u16, track_ball: bool) -> String {
    let ball_track = if track_ball {
        r#"<track entity="ball" ball="true" />"#
    } else {
        ""
    };
    format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" staleAfter="2s" commandTimeout="2s">
  <sensor xsi:type="SslVisionClient" id="vision" period="16ms" address="127.0.0.1" port="{port}">
    <track entity="striker" team="blue" robot="3" />
    {ball_track}
  </sensor>
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="OmnidirectionalRobot" id="striker" positionId="vision">
    <maxspeed>1</maxspeed><maxspeed>1</maxspeed><maxspeed>2</maxspeed>
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="PotentialFieldsStrategy" id="chase" period="16ms">
    <controlledRobot>striker</controlledRobot>
    <referencedEntity>ball</referencedEntity>
    <field xsi:type="FieldCircle" minWidth="0.1" maxWidth="20" powStart="-1" powEnd="-1">
      <dot><id>ball</id></dot>
    </field>
  </strategy>
</application>
"#
    )
}

/// A running `easyrobots run`, its stderr read line by line on a thread.
struct Run {
    child: Child,
    stderr: Receiver<String>,
    trace: TempFile,
    _file: TempFile,
}

impl Run {
    /// Starts `run FILE --trace T` and waits for its "listening" line.
    fn start(name: &str, xml: &str) -> Run {
        let file = TempFile::with(&format!("{name}.xml"), xml);
        let trace = TempFile::new(&format!("{name}.jsonl"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
            .args(["run".as_ref(), file.path().as_os_str()])
            .args(["--trace".as_ref(), trace.path().as_os_str()])
            .current_dir(root())
            .env("NO_COLOR", "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start easyrobots run");
        let (tx, rx) = std::sync::mpsc::channel();
        let err = child.stderr.take().expect("piped stderr");
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let run = Run {
            child,
            stderr: rx,
            trace,
            _file: file,
        };
        let deadline = Instant::now() + PATIENCE;
        loop {
            match run
                .stderr
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            {
                Ok(line) if line.starts_with("listening: ") => return run,
                Ok(_) => {}
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => {
                    panic!("`easyrobots run` never said it was listening")
                }
            }
        }
    }

    /// The trace's lines so far.
    fn lines(&self) -> Vec<Value> {
        read_lines(self.trace.path())
    }

    /// Sends `datagram` to `port` every 16 ms until the trace satisfies `done`.
    fn feed_until(
        &self,
        port: u16,
        datagram: impl Fn(u64) -> Vec<u8>,
        mut done: impl FnMut(&[Value]) -> bool,
    ) {
        let socket = UdpSocket::bind("127.0.0.1:0").expect("a sending socket");
        let deadline = Instant::now() + PATIENCE;
        let mut n = 0;
        while !done(&self.lines()) {
            assert!(
                Instant::now() < deadline,
                "the trace never showed what was sent"
            );
            socket
                .send_to(&datagram(n), ("127.0.0.1", port))
                .expect("send a datagram");
            n += 1;
            std::thread::sleep(Duration::from_millis(16));
        }
    }

    /// Sends SIGINT, as Ctrl-C does, and waits for the exit: (status, stdout, stderr).
    fn interrupt(self) -> (Option<i32>, String, String, Vec<Value>) {
        let Run {
            child,
            stderr,
            trace,
            _file,
        } = self;
        let pid = child.id().to_string();
        let sent = Command::new("kill").args(["-INT", &pid]).status();
        assert!(sent.is_ok_and(|s| s.success()), "kill -INT {pid} failed");
        let out = child.wait_with_output().expect("wait for easyrobots run");
        // The reader thread ends with the child's stderr.
        let stderr: Vec<String> = stderr.iter().collect();
        let lines = read_lines(trace.path());
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr.join("\n"),
            lines,
        )
    }
}

fn read_lines(path: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    // The last line may be half written while the run goes on: only whole lines count.
    text.split_inclusive('\n')
        .filter(|l| l.ends_with('\n'))
        .map(|l| serde_json::from_str(l).expect("a trace line is JSON"))
        .collect()
}

fn commanded(line: &Value, robot: &str) -> [f64; 3] {
    let c = &line["commanded"][robot];
    [0, 1, 2].map(|i| c[i].as_f64().expect("a number"))
}

#[test]
fn run_believes_ssl_vision_drives_towards_the_ball_and_stops_the_robot_on_ctrl_c() {
    let port = free_port();
    let run = Run::start("run-ctrl-c", &chase(port, true));
    // The striker at (-1, 0) m facing +x, the ball at (1, 0.5) m: in millimetres on the wire.
    let datagram = |n| {
        frame(
            n,
            &[ball(1000.0, 500.0)],
            &[],
            &[robot(3, -1000.0, 0.0, 0.0)],
        )
    };
    let moving = |lines: &[Value]| {
        lines.iter().any(|l| {
            l["commanded"]["striker"][0]
                .as_f64()
                .is_some_and(|v| v != 0.0)
        })
    };
    run.feed_until(port, datagram, moving);
    let (status, stdout, stderr, lines) = run.interrupt();
    assert_eq!(status, Some(0), "stdout:\n{stdout}\nstderr:\n{stderr}");
    assert!(stdout.contains("stopped by Ctrl-C"), "{stdout}");
    // Millimetres to metres, exactly (1000 and 500 are exact in f32), and the ball's heading 0.
    let believed = lines
        .iter()
        .find(|l| l["believed"]["ball"].is_array() && l["believed"]["striker"].is_array())
        .expect("a line that believes both");
    assert_eq!(
        believed["believed"]["ball"],
        serde_json::json!([1.0, 0.5, 0.0])
    );
    assert_eq!(
        believed["believed"]["striker"],
        serde_json::json!([-1.0, 0.0, 0.0])
    );
    assert!(!believed.as_object().unwrap().contains_key("truth"));
    // Driven straight at the ball: direction atan2(0.5, 2) in the global frame.
    let driving = lines
        .iter()
        .map(|l| commanded(l, "striker"))
        .find(|c| c[0] != 0.0)
        .expect("a command towards the ball");
    let heading = driving[1].atan2(driving[0]);
    let towards = 0.5f64.atan2(2.0);
    assert!(
        (heading - towards).abs() < 1e-6,
        "drove at {heading} rad, the ball is at {towards} rad"
    );
    // The last line is the robot as the run left it: sent zero.
    let last = lines.last().expect("a trace");
    assert_eq!(commanded(last, "striker"), [0.0; 3], "{last}");
}

#[test]
fn run_drops_and_counts_bad_datagrams_and_takes_the_good_ones_around_them() {
    let port = free_port();
    // Only the robot is tracked: the ball and yellow robot 5 are untracked detections.
    let run = Run::start("run-bad", &chase(port, false));
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let send = |bytes: &[u8]| {
        socket.send_to(bytes, ("127.0.0.1", port)).unwrap();
    };
    let good = |n, x: f32| frame(n, &[], &[], &[robot(3, x, 250.0, 0.5)]);
    send(&good(0, 100.0));
    let valid = good(1, 999.0);
    send(b"hello, robots");
    send(&valid[..valid.len() - 3]); // truncated
    send(&[0xff; 40]); // garbage
                       // Well formed but absurd: x is NaN.
    send(&frame(2, &[], &[], &[robot(3, f32::NAN, 0.0, 0.0)]));
    // The second good one, with an untracked yellow robot and an untracked ball beside it.
    let last = frame(
        3,
        &[ball(0.0, 0.0)],
        &[robot(5, 10.0, 10.0, 0.0)],
        &[robot(3, 2000.0, -250.0, 1.0)],
    );
    let seen = |lines: &[Value]| {
        lines
            .iter()
            .any(|l| l["believed"]["striker"][0].as_f64() == Some(2.0))
    };
    let deadline = Instant::now() + PATIENCE;
    send(&last);
    while !seen(&run.lines()) {
        assert!(
            Instant::now() < deadline,
            "the last good datagram never arrived"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let (status, stdout, stderr, _) = run.interrupt();
    assert_eq!(status, Some(0), "stdout:\n{stdout}\nstderr:\n{stderr}");
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("vision"))
        .unwrap_or_else(|| panic!("no vision line in:\n{stdout}"));
    // 6 datagrams: 2 good, 3 unreadable, 1 absurd; 2 untracked detections in the last one.
    for part in [
        "2 measurements",
        "4 dropped",
        "3 malformed",
        "6 datagrams",
        "1 absurd",
        "2 untracked",
    ] {
        assert!(line.contains(part), "{part:?} missing from {line:?}");
    }
}

#[test]
fn run_with_its_port_taken_says_which_sensor_and_address_and_exits_2() {
    let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port();
    let file = TempFile::with("run-taken.xml", &chase(port, true));
    let out = crate::util::easyrobots([
        "run".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "1s".as_ref(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("sensor \"vision\" cannot listen"),
        "{stderr}"
    );
    assert!(stderr.contains(&format!("127.0.0.1:{port}")), "{stderr}");
}

/// `run` with two cameras on two ports feeding an average fusion, and a predictor carrying the
/// ball through an outage. Numbers by hand: the robot is seen at x = 1 m by `camA`
/// (confidence 0.75) and at x = 2 m by `camB` (0.25), so the fusion believes
/// 0.75·1 + 0.25·2 = 1.25 m. The ball rolls at 1 m/s along x on camA until camA loses it; then
/// the predictor moves it on at 1 m/s from the last pose seen: at age a of that pose, a
/// prediction made at most one predictor period (5 ms) earlier puts it between
/// x_last + 1·(a − 0.005) and x_last + 1·a.
#[test]
fn run_fuses_two_cameras_by_confidence_and_predicts_the_ball_through_an_outage() {
    let (pa, pb) = (free_port(), free_port());
    let xml = format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" staleAfter="2s">
  <sensor xsi:type="SslVisionClient" id="camA" confidence="0.75" address="127.0.0.1" port="{pa}">
    <track entity="r" team="blue" robot="1" />
    <track entity="ball" ball="true" />
  </sensor>
  <sensor xsi:type="SslVisionClient" id="camB" confidence="0.25" address="127.0.0.1" port="{pb}">
    <track entity="r" team="blue" robot="1" />
  </sensor>
  <sensor xsi:type="AverageSensorFusion" id="fused" managedEntityId="r" period="10ms">
    <fusionedSensorId>camA</fusionedSensorId>
    <fusionedSensorId>camB</fusionedSensorId>
  </sensor>
  <sensor xsi:type="PredictionSensor" id="pred" managedEntityId="ball" referenceSensorId="camA" period="5ms" />
  <entity xsi:type="AbstractRobot" id="r" positionId="fused" />
  <entity xsi:type="Entity" id="ball" positionId="pred" />
</application>
"#
    );
    let run = Run::start("run-fusion", &xml);
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let ball_x_mm = |n: u64| -2000.0 + 16.0 * n as f32;
    let n = std::cell::Cell::new(0u64);
    let send = |with_ball: bool| {
        let k = n.get();
        let balls = if with_ball {
            vec![ball(ball_x_mm(k), 300.0)]
        } else {
            vec![]
        };
        let a = frame(k, &balls, &[], &[robot(1, 1000.0, 0.0, 0.0)]);
        let b = frame(k, &[], &[], &[robot(1, 2000.0, 0.0, 0.0)]);
        socket.send_to(&a, ("127.0.0.1", pa)).unwrap();
        socket.send_to(&b, ("127.0.0.1", pb)).unwrap();
        n.set(k + 1);
        std::thread::sleep(Duration::from_millis(16));
    };
    // Both cameras and the rolling ball, until the fusion has both and the ball has rolled a
    // while.
    let deadline = Instant::now() + PATIENCE;
    let fused = |l: &Value| {
        l["believed"]["r"][0]
            .as_f64()
            .is_some_and(|x| (x - 1.25).abs() < 1e-9)
    };
    let mut rolled = 0;
    while rolled < 20 {
        assert!(
            Instant::now() < deadline,
            "the fusion never saw both cameras"
        );
        send(true);
        if run.lines().iter().any(fused) {
            rolled += 1;
        }
    }
    let last_seen = n.get() - 1;
    // The outage: camA goes on seeing the robot, but no ball, for about 300 ms.
    for _ in 0..20 {
        send(false);
    }
    let (status, stdout, stderr, lines) = run.interrupt();
    assert_eq!(status, Some(0), "stdout:\n{stdout}\nstderr:\n{stderr}");
    let last = lines
        .iter()
        .rev()
        .find(|l| l["believed"]["r"].is_array())
        .unwrap();
    assert!(fused(last), "{last}");
    assert_eq!(last["believed"]["r"][1], 0.0);
    let x_last = f64::from(ball_x_mm(last_seen)) / 1000.0;
    let mut bridged = 0;
    for l in &lines {
        let (Some(x), Some(age)) = (l["believed"]["ball"][0].as_f64(), l["age"]["ball"].as_f64())
        else {
            continue;
        };
        if age <= 0.2 {
            continue;
        }
        bridged += 1;
        // 2 mm for the sender-clock mapping, which can shift the two capture times the
        // velocity comes from by a few microseconds.
        let (low, high) = (x_last + (age - 0.005) - 0.002, x_last + age + 0.002);
        assert!(
            (low..=high).contains(&x),
            "at age {age} s the ball is believed at x = {x}, not in [{low}, {high}]"
        );
        assert_eq!(l["believed"]["ball"][1], 0.3, "{l}");
    }
    assert!(bridged > 0, "the outage never lasted 200 ms in the trace");
}

/// `run` watching `sim --vision-out`: two processes, one file. The simulator sends what its
/// cameras see as SSL-Vision frames to the port the file's `SslVisionClient` listens on; `run`
/// believes them. At the end `run` believes where the simulated robot and ball really were,
/// within what one frame's motion (1.5 m/s × 16 ms) and the simulated noise (2 mm) allow.
#[test]
fn run_believes_what_sim_vision_out_sends() {
    let port = free_port();
    let example = std::fs::read_to_string(root().join("examples/ssl-chase.xml")).unwrap();
    let xml = example.replace(
        r#"<sensor xsi:type="SslVisionClient" id="vision" confidence="0.9" period="16ms">"#,
        &format!(
            r#"<sensor xsi:type="SslVisionClient" id="vision" confidence="0.9" period="16ms" address="127.0.0.1" port="{port}">"#
        ),
    );
    assert_ne!(xml, example, "the example's sensor line changed");
    let run = Run::start("run-vs-sim", &xml);
    let file = TempFile::with("run-vs-sim-sim.xml", &xml);
    let sim_trace = TempFile::new("run-vs-sim-sim.jsonl");
    let sim = crate::util::easyrobots([
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "1500ms".as_ref(),
        "--vision-out".as_ref(),
        format!("127.0.0.1:{port}").as_ref(),
        "--trace".as_ref(),
        sim_trace.path().as_os_str(),
    ]);
    assert!(sim.status.success(), "{}", crate::util::describe(&sim));
    let truth = read_lines(sim_trace.path());
    let end = &truth.last().unwrap()["truth"];
    // Until `run` has taken in the last frames (they are on their way, or already in).
    let deadline = Instant::now() + PATIENCE;
    let close = |lines: &[Value]| {
        lines.last().is_some_and(|l| {
            ["striker", "ball"].iter().all(|id| {
                let (b, t) = (&l["believed"][id], &end[id]);
                match (b[0].as_f64(), b[1].as_f64()) {
                    (Some(x), Some(y)) => {
                        let (tx, ty) = (t[0].as_f64().unwrap(), t[1].as_f64().unwrap());
                        (x - tx).hypot(y - ty) < 0.03
                    }
                    _ => false,
                }
            })
        })
    };
    while !close(&run.lines()) {
        assert!(
            Instant::now() < deadline,
            "run never believed the simulation's end {end}: last line {:?}",
            run.lines().last()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let (status, stdout, stderr, _) = run.interrupt();
    assert_eq!(status, Some(0), "stdout:\n{stdout}\nstderr:\n{stderr}");
    // Every frame the simulator sent arrived over loopback and none was refused.
    let sent: u64 = String::from_utf8_lossy(&sim.stderr)
        .split_whitespace()
        .collect::<Vec<_>>()
        .windows(2)
        .find(|w| w[1] == "datagrams")
        .map(|w| w[0].parse().unwrap())
        .expect("the simulator says how many datagrams it sent");
    assert!(
        stdout.contains(&format!("; {sent} datagrams")),
        "sent {sent}, run says:\n{stdout}"
    );
    assert!(
        !stdout.contains("malformed") && !stdout.contains("absurd"),
        "{stdout}"
    );
    // The geometry the simulator sent: its 9 m × 6 m field, whose walls are the edge.
    assert!(
        stdout.contains(
            "SSL-Vision geometry: the field is 9 m × 6 m (between the lines; no boundary)"
        ),
        "{stdout}"
    );
}

/// Ctrl-C in `sim` ends it as the end of `--for` does: every robot sent zero, the summary
/// printed, status 0. A real-time run of 60 s is interrupted once its trace shows the robot
/// driving.
#[test]
fn ctrl_c_stops_a_simulation_and_still_prints_its_summary() {
    let trace = TempFile::new("sim-ctrl-c.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .args([
            "sim",
            "examples/chase.xml",
            "--for",
            "60s",
            "--realtime",
            "--trace",
        ])
        .arg(trace.path())
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start easyrobots sim");
    let deadline = Instant::now() + PATIENCE;
    // The trace is written through a buffer: wait until some of it reached the file.
    while std::fs::metadata(trace.path()).map_or(0, |m| m.len()) < 64 * 1024 {
        assert!(Instant::now() < deadline, "the simulation never got going");
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    // Nobody reads its stdout any more: the summary meets a closed pipe, which is no error.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("stopped by Ctrl-C at"), "{stderr}");
    let lines = read_lines(trace.path());
    let last_t = lines.last().unwrap()["t"].as_f64().unwrap();
    assert!(last_t < 60.0, "ran to the end: {last_t}");
}

/// Hot reload in `run`: saving the script swaps the new version in while the robot drives; a
/// broken edit is reported with the script's line and the running version goes on; the fixed
/// edit takes over. The robot is holonomic, so the commanded (global) twist is the script's.
#[test]
fn run_reloads_an_edited_script_and_keeps_the_running_one_on_a_broken_edit() {
    let port = free_port();
    let script =
        |body: &str| format!("-- reload test\nfunction speeds(positions, speeds)\n  {body}\nend\n");
    let xml = format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" staleAfter="2s" commandTimeout="2s">
  <sensor xsi:type="SslVisionClient" id="vision" address="127.0.0.1" port="{port}">
    <track entity="striker" team="blue" robot="3" />
  </sensor>
  <entity xsi:type="AbstractRobot" id="striker" positionId="vision" />
  <strategy xsi:type="ScriptStrategy" id="drive" filePath="run-reload.lua">
    <controlledRobot>striker</controlledRobot>
  </strategy>
</application>
"#
    );
    let lua = crate::util::temp_path("run-reload.xml")
        .parent()
        .unwrap()
        .join("run-reload.lua");
    std::fs::write(&lua, script("return {striker = {0.25, 0, 0}}")).unwrap();
    let run = Run::start("run-reload", &xml);
    // One frame counter over the whole run, so the sender's clock only goes forward.
    let count = std::cell::Cell::new(0);
    let datagram = |_| {
        count.set(count.get() + 1);
        frame(count.get(), &[], &[], &[robot(3, 0.0, 0.0, 0.0)])
    };
    let commanding = |v: [f64; 3]| {
        move |lines: &[Value]| lines.last().is_some_and(|l| commanded(l, "striker") == v)
    };
    run.feed_until(port, datagram, commanding([0.25, 0.0, 0.0]));
    std::fs::write(&lua, script("return {striker = {0, 0.5, 0}}")).unwrap();
    run.feed_until(port, datagram, commanding([0.0, 0.5, 0.0]));
    // Line 3 opens a brace it never closes: Lua finds out at line 4 and says where it opened.
    // Reported, and the robot goes on at the version before.
    std::fs::write(&lua, script("return {striker = {0, 0.5, 0}")).unwrap();
    let mut said = Vec::new();
    run.feed_until(port, datagram, |_| {
        said.extend(run.stderr.try_iter());
        said.iter().any(|l| l.contains("cannot be used"))
    });
    said.extend(run.stderr.try_iter());
    let report = said.join("\n");
    assert!(
        report.contains("run-reload.lua:4: syntax error: '}' expected (to close '{' at line 3)"),
        "{report}"
    );
    assert!(
        run.lines()
            .last()
            .is_some_and(|l| commanded(l, "striker") == [0.0, 0.5, 0.0]),
        "the old version stopped"
    );
    std::fs::write(&lua, script("return {striker = {-0.125, 0, 0}}")).unwrap();
    run.feed_until(port, datagram, commanding([-0.125, 0.0, 0.0]));
    let (status, stdout, stderr, _) = run.interrupt();
    let _ = std::fs::remove_file(&lua);
    assert_eq!(status, Some(0), "{stdout}\n{stderr}");
    let all = format!("{report}\n{stderr}");
    assert_eq!(all.matches("reloaded \"drive\"").count(), 2, "{all}");
    let drive = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("drive "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        drive.contains("active") && drive.contains("0 failures"),
        "{drive}"
    );
    assert!(!stdout.contains("dropped"), "{stdout}");
}
