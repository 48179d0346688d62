//! `easyrobots sim --vision-out`: the simulator as an SSL-Vision server, received on real
//! loopback sockets (unicast, and multicast joined on 127.0.0.1) and read with a protobuf
//! reader written here, independent of prost and of `easyrobots_io::ssl::decode`.

use std::ffi::OsStr;
use std::net::{Ipv4Addr, SocketAddr, UdpSocket};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use serde_json::Value;

use crate::util::*;

// ---------------------------------------------------------------------------------------------
// A protobuf reader: tag = (field << 3) | wire type; 0 varint, 1 fixed64, 2 length-delimited,
// 5 fixed32 (the protobuf encoding spec). Only what SSL_WrapperPacket uses.

#[derive(Debug, Clone)]
enum Wire {
    Varint(u64),
    Fixed64([u8; 8]),
    Bytes(Vec<u8>),
    Fixed32([u8; 4]),
}

fn read_varint(b: &[u8], at: &mut usize) -> u64 {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = b[*at];
        *at += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte < 0x80 {
            return v;
        }
    }
    panic!("varint longer than 10 bytes")
}

/// Every (field number, value) of one message, in order.
fn fields(b: &[u8]) -> Vec<(u64, Wire)> {
    let mut at = 0;
    let mut out = Vec::new();
    while at < b.len() {
        let tag = read_varint(b, &mut at);
        let value = match tag & 7 {
            0 => Wire::Varint(read_varint(b, &mut at)),
            1 => {
                at += 8;
                Wire::Fixed64(b[at - 8..at].try_into().unwrap())
            }
            2 => {
                let len = read_varint(b, &mut at) as usize;
                at += len;
                Wire::Bytes(b[at - len..at].to_vec())
            }
            5 => {
                at += 4;
                Wire::Fixed32(b[at - 4..at].try_into().unwrap())
            }
            t => panic!("wire type {t}"),
        };
        out.push((tag >> 3, value));
    }
    out
}

fn all(m: &[(u64, Wire)], field: u64) -> Vec<&Wire> {
    m.iter().filter(|f| f.0 == field).map(|f| &f.1).collect()
}

fn one(m: &[(u64, Wire)], field: u64) -> Option<&Wire> {
    let found = all(m, field);
    assert!(found.len() <= 1, "field {field} {} times", found.len());
    found.first().copied()
}

fn uint(m: &[(u64, Wire)], field: u64) -> u64 {
    match one(m, field) {
        Some(Wire::Varint(v)) => *v,
        other => panic!("field {field}: {other:?}"),
    }
}

fn double(m: &[(u64, Wire)], field: u64) -> f64 {
    match one(m, field) {
        Some(Wire::Fixed64(b)) => f64::from_le_bytes(*b),
        other => panic!("field {field}: {other:?}"),
    }
}

fn float(m: &[(u64, Wire)], field: u64) -> Option<f32> {
    match one(m, field) {
        Some(Wire::Fixed32(b)) => Some(f32::from_le_bytes(*b)),
        None => None,
        other => panic!("field {field}: {other:?}"),
    }
}

fn sub(w: &Wire) -> Vec<(u64, Wire)> {
    match w {
        Wire::Bytes(b) => fields(b),
        other => panic!("not a message: {other:?}"),
    }
}

/// An SSL_DetectionRobot or SSL_DetectionBall: (id, x mm, y mm, orientation, confidence).
#[derive(Debug, Clone, Copy)]
struct Seen {
    id: Option<u64>,
    x_mm: f32,
    y_mm: f32,
    orientation: Option<f32>,
    confidence: f32,
}

fn seen(m: &[(u64, Wire)], is_robot: bool) -> Seen {
    Seen {
        id: is_robot.then(|| uint(m, 2)),
        x_mm: float(m, 3).expect("x"),
        y_mm: float(m, 4).expect("y"),
        orientation: if is_robot { float(m, 5) } else { None },
        confidence: float(m, 1).expect("confidence"),
    }
}

#[derive(Debug)]
struct Frame {
    number: u64,
    t_capture: f64,
    t_sent: f64,
    camera: u64,
    balls: Vec<Seen>,
    yellow: Vec<Seen>,
    blue: Vec<Seen>,
}

#[derive(Debug)]
enum Datagram {
    Frame(Frame),
    /// Field length and width, mm, and goal width, goal depth, boundary.
    Geometry([i64; 5]),
}

fn datagram(bytes: &[u8]) -> Datagram {
    let wrapper = fields(bytes);
    if let Some(g) = one(&wrapper, 2) {
        assert!(one(&wrapper, 1).is_none(), "geometry and a frame in one");
        let field = sub(one(&sub(g), 1).expect("SSL_GeometryData.field"));
        return Datagram::Geometry([1, 2, 3, 4, 5].map(|n| uint(&field, n) as i64));
    }
    let f = sub(one(&wrapper, 1).expect("a detection frame"));
    let list = |n, robot| {
        all(&f, n)
            .into_iter()
            .map(|w| seen(&sub(w), robot))
            .collect()
    };
    Datagram::Frame(Frame {
        number: uint(&f, 1),
        t_capture: double(&f, 2),
        t_sent: double(&f, 3),
        camera: uint(&f, 4),
        balls: list(5, false),
        yellow: list(6, true),
        blue: list(7, true),
    })
}

// ---------------------------------------------------------------------------------------------

/// `n` datagrams from `socket`, each waited for at most 5 s; then nothing more is waiting.
fn receive(socket: &UdpSocket, n: usize) -> Vec<Datagram> {
    socket
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let mut buf = vec![0u8; 65_536];
    let mut out = Vec::new();
    for i in 0..n {
        let len = socket
            .recv(&mut buf)
            .unwrap_or_else(|e| panic!("datagram {i} of {n}: {e}"));
        out.push(datagram(&buf[..len]));
    }
    socket.set_nonblocking(true).unwrap();
    let extra = socket.recv(&mut buf);
    assert!(extra.is_err(), "more than {n} datagrams");
    out
}

fn run(args: &[&OsStr]) -> std::process::Output {
    easyrobots(args.iter().copied())
}

fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

/// Two robots (one touring, one still, turned), a rolling ball; a 20 ms camera without noise.
const TWO_ROBOTS: &str = r#"<application name="out" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor id="cam" period="20ms" confidence="0.8" />
  <entity xsi:type="AbstractRobot" id="mover" positionId="cam" />
  <entity xsi:type="AbstractRobot" id="still" positionId="cam" />
  <entity xsi:type="Entity" id="ball" positionId="cam" />
  <strategy xsi:type="WaypointsStrategy" id="go" epsilon="0.05" laps="1" speed="1.0" period="16ms">
    <controlledRobot>mover</controlledRobot>
    <waypoint><position>1</position><position>1</position></waypoint>
  </strategy>
  <simulation seed="1" fieldLength="6" fieldWidth="4">
    <place entity="mover" x="-1" y="-0.5" />
    <place entity="still" x="1.5" y="-1" theta="-2.5" />
    <place entity="ball" x="0" y="1" vx="0.7" vy="-0.2" />
    <vision sensor="cam" noise="0" angleNoise="0" />
  </simulation>
</application>
"#;

/// The trace's lines by time in whole microseconds.
fn trace_by_time(path: &std::path::Path) -> std::collections::HashMap<u64, Value> {
    std::fs::read_to_string(path)
        .expect("the trace was written")
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            ((v["t"].as_f64().unwrap() * 1e6).round() as u64, v)
        })
        .collect()
}

fn close_angle(a: f64, b: f64) -> bool {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d) < 1e-6
}

#[test]
fn unicast_frames_carry_the_traced_poses_in_millimetres_and_the_field_size() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = rx.local_addr().unwrap().to_string();
    let file = TempFile::with("vision-out.xml", TWO_ROBOTS);
    let trace = TempFile::new("vision-out.jsonl");
    let before = unix_now();
    let out = run(&[
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "1.1s".as_ref(),
        "--realtime=false".as_ref(),
        "--trace".as_ref(),
        trace.path().as_os_str(),
        "--vision-out".as_ref(),
        to.as_ref(),
    ]);
    let after = unix_now();
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    // Captures at 0, 20, …, 1100 ms: 56 frames; geometry at 0 and 1 s, before that instant's
    // frame: 58 datagrams.
    let got = receive(&rx, 58);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("vision out: 56 frames to {to}, 58 datagrams sent")),
        "{stderr}"
    );
    let geometry_at: Vec<usize> = got
        .iter()
        .enumerate()
        .filter(|(_, d)| matches!(d, Datagram::Geometry(_)))
        .map(|(i, _)| i)
        .collect();
    // First; then after the 50 frames of 0 … 980 ms, before the frame of t = 1 s.
    assert_eq!(geometry_at, [0, 51]);
    for i in geometry_at {
        let Datagram::Geometry(g) = got[i] else {
            unreachable!()
        };
        assert_eq!(g, [6000, 4000, 0, 0, 0], "6 m × 4 m, no goals, no boundary");
    }
    let frames: Vec<&Frame> = got
        .iter()
        .filter_map(|d| match d {
            Datagram::Frame(f) => Some(f),
            _ => None,
        })
        .collect();
    assert_eq!(frames.len(), 56);
    let epoch = frames[0].t_capture;
    assert!(
        (before..=after).contains(&epoch),
        "t_capture of t = 0 is Unix time at the start: {epoch} not in [{before}, {after}]"
    );
    let trace = trace_by_time(trace.path());
    let mut mover_moved = 0.0f64;
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f.number, k as u64);
        assert_eq!(f.camera, 0);
        let t = k as f64 * 0.020;
        assert!(
            (f.t_capture - epoch - t).abs() < 1e-5,
            "frame {k}: t_capture {} is not epoch + {t}",
            f.t_capture
        );
        assert_eq!(f.t_sent, f.t_capture, "sent at the instant of capture");
        let line = &trace[&(k as u64 * 20_000)];
        assert!(f.yellow.is_empty());
        assert_eq!(f.blue.len(), 2, "frame {k}: {f:?}");
        assert_eq!(f.balls.len(), 1);
        for (seen, id, want_id) in [
            (f.blue[0], "mover", Some(0)),
            (f.blue[1], "still", Some(1)),
            (f.balls[0], "ball", None),
        ] {
            let truth = &line["truth"][id];
            let (x, y, theta) = (
                truth[0].as_f64().unwrap(),
                truth[1].as_f64().unwrap(),
                truth[2].as_f64().unwrap(),
            );
            assert_eq!(seen.id, want_id, "{id}");
            // f32 millimetres: a few thousand mm carry about 0.0002 mm of rounding.
            assert!(
                (f64::from(seen.x_mm) - x * 1000.0).abs() < 0.001
                    && (f64::from(seen.y_mm) - y * 1000.0).abs() < 0.001,
                "frame {k} {id}: ({}, {}) mm vs the trace's ({x}, {y}) m",
                seen.x_mm,
                seen.y_mm
            );
            assert_eq!(seen.confidence, 0.8f32);
            if want_id.is_some() {
                let o = f64::from(seen.orientation.expect("robots have an orientation"));
                assert!(close_angle(o, theta), "{id}: {o} vs {theta}");
            }
            if id == "mover" {
                mover_moved = mover_moved.max((x + 1.0).hypot(y + 0.5));
            }
        }
    }
    assert!(mover_moved > 0.5, "the frames follow a moving robot");
    let last = frames.last().unwrap();
    assert_eq!(
        (last.blue[1].x_mm, last.blue[1].y_mm),
        (1500.0, -1000.0),
        "the still robot stays where it was placed"
    );
}

#[test]
fn multicast_on_loopback_reaches_a_member_of_the_group() {
    let group = Ipv4Addr::new(224, 5, 23, 2);
    let rx = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).unwrap();
    rx.join_multicast_v4(&group, &Ipv4Addr::LOCALHOST)
        .expect("join the group on loopback");
    let to = SocketAddr::from((group, rx.local_addr().unwrap().port())).to_string();
    let file = TempFile::with("vision-out-mc.xml", TWO_ROBOTS);
    let out = run(&[
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "0.1s".as_ref(),
        "--realtime=false".as_ref(),
        "--vision-out".as_ref(),
        to.as_ref(),
        // Never out of a real interface from a test.
        "--vision-out-interface".as_ref(),
        "127.0.0.1".as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    // Geometry, then frames at 0, 20, …, 100 ms.
    let got = receive(&rx, 7);
    assert!(matches!(got[0], Datagram::Geometry([6000, 4000, 0, 0, 0])));
    for (k, d) in got[1..].iter().enumerate() {
        let Datagram::Frame(f) = d else {
            panic!("{d:?}")
        };
        assert_eq!(f.number, k as u64);
        assert_eq!((f.blue.len(), f.balls.len()), (2, 1));
    }
}

#[test]
fn an_ssl_client_tracks_say_which_robot_is_which_and_the_untracked_are_named() {
    let xml = r#"<application name="ssl" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="SslVisionClient" id="ssl" period="25ms" confidence="0.5">
    <track entity="rover" team="yellow" robot="3" />
    <track entity="puck" ball="true" />
  </sensor>
  <sensor id="odo" period="10ms" />
  <entity xsi:type="AbstractRobot" id="rover" positionId="ssl" />
  <entity xsi:type="AbstractRobot" id="other" positionId="odo" />
  <entity xsi:type="Entity" id="puck" positionId="ssl" />
  <simulation fieldLength="6" fieldWidth="4">
    <place entity="rover" x="0.25" y="-0.5" />
    <place entity="other" x="-2" y="1" />
    <place entity="puck" body="ball" x="1" y="1.25" />
    <vision sensor="ssl" noise="0" angleNoise="0" />
  </simulation>
</application>
"#;
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = rx.local_addr().unwrap().to_string();
    let file = TempFile::with("vision-out-ssl.xml", xml);
    let out = run(&[
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "50ms".as_ref(),
        "--realtime=false".as_ref(),
        "--vision-out".as_ref(),
        to.as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(
            "note: --vision-out does not send \"other\": the SslVisionClient does not track them"
        ),
        "{stderr}"
    );
    // Only the client's captures (0, 25, 50 ms), not odo's every 10 ms; geometry first.
    let got = receive(&rx, 4);
    for d in &got[1..] {
        let Datagram::Frame(f) = d else {
            panic!("{d:?}")
        };
        assert!(f.blue.is_empty());
        assert_eq!(f.yellow.len(), 1);
        let r = f.yellow[0];
        assert_eq!(
            (r.id, r.x_mm, r.y_mm, r.confidence),
            (Some(3), 250.0, -500.0, 0.5)
        );
        assert_eq!(
            (f.balls.len(), f.balls[0].x_mm, f.balls[0].y_mm),
            (1, 1000.0, 1250.0)
        );
    }
}

#[test]
fn robots_beyond_32_are_named_and_not_sent() {
    let mut xml = String::from(
        r#"<application name="many" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor id="cam" period="20ms" />
"#,
    );
    for i in 0..34 {
        xml += &format!("  <entity xsi:type=\"AbstractRobot\" id=\"r{i}\" positionId=\"cam\" />\n");
    }
    xml += r#"  <simulation fieldLength="20" fieldWidth="20">"#;
    for i in 0..34 {
        // A column per team of 16, robot i at y = i / 2 m (metres exact in f32 mm).
        xml += &format!(
            "<place entity=\"r{i}\" x=\"{}\" y=\"{}\" />",
            (i / 16) as f64 * 2.0 - 2.0,
            (i % 16) as f64 * 0.5 - 4.0
        );
    }
    xml += "<vision sensor=\"cam\" noise=\"0\" angleNoise=\"0\" /></simulation></application>";
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = rx.local_addr().unwrap().to_string();
    let file = TempFile::with("vision-out-many.xml", &xml);
    let out = run(&[
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "0s".as_ref(),
        "--realtime=false".as_ref(),
        "--vision-out".as_ref(),
        to.as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr.matches("does not send").count(),
        1,
        "said once: {stderr}"
    );
    assert!(
        stderr.contains("note: --vision-out does not send \"r32\", \"r33\": SSL-Vision numbers 16 robots per team"),
        "{stderr}"
    );
    // A run of 0 s: the geometry and the frame of t = 0.
    let got = receive(&rx, 2);
    let Datagram::Frame(f) = &got[1] else {
        panic!("{:?}", got[1])
    };
    assert_eq!((f.blue.len(), f.yellow.len()), (16, 16));
    for (n, r) in f.blue.iter().enumerate() {
        assert_eq!(r.id, Some(n as u64));
        assert_eq!((r.x_mm, r.y_mm), (-2000.0, n as f32 * 500.0 - 4000.0));
    }
    for (n, r) in f.yellow.iter().enumerate() {
        assert_eq!(r.id, Some(n as u64));
        assert_eq!((r.x_mm, r.y_mm), (0.0, n as f32 * 500.0 - 4000.0));
    }
}

#[test]
fn what_ssl_vision_cannot_carry_is_left_out_with_one_warning() {
    // 400 m × 10 m: beyond the 100 m of SSL-Vision's coordinates and geometry.
    let xml = r#"<application name="far" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor id="cam" period="20ms" />
  <entity xsi:type="AbstractRobot" id="near" positionId="cam" />
  <entity xsi:type="AbstractRobot" id="far" positionId="cam" />
  <simulation fieldLength="400" fieldWidth="10">
    <place entity="near" x="3" y="0" />
    <place entity="far" x="150" y="0" />
    <vision sensor="cam" noise="0" angleNoise="0" />
  </simulation>
</application>
"#;
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = rx.local_addr().unwrap().to_string();
    let file = TempFile::with("vision-out-far.xml", xml);
    let out = run(&[
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "40ms".as_ref(),
        "--realtime=false".as_ref(),
        "--vision-out".as_ref(),
        to.as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("warning: --vision-out: a field of 400 × 10 m is beyond what SSL-Vision's geometry carries; no geometry is sent"),
        "{stderr}"
    );
    assert_eq!(
        stderr
            .matches("warning: --vision-out: \"far\" beyond ±100 m, where SSL-Vision's coordinates end: not sent while there")
            .count(),
        1,
        "{stderr}"
    );
    // Frames at 0, 20, 40 ms, no geometry; only `near`.
    for d in receive(&rx, 3) {
        let Datagram::Frame(f) = d else {
            panic!("{d:?}")
        };
        assert_eq!(f.blue.len(), 1);
        assert_eq!((f.blue[0].id, f.blue[0].x_mm), (Some(0), 3000.0));
    }
}

#[test]
fn bad_destinations_are_usage_errors() {
    let file = TempFile::with("vision-out-bad.xml", TWO_ROBOTS);
    for (args, message) in [
        (
            &["--vision-out", "localhost"][..],
            "\"localhost\" is not ADDR:PORT (an IP address and a port",
        ),
        (&["--vision-out", "127.0.0.1:0"], "has port 0"),
        (
            &["--vision-out", "0.0.0.0:10006"],
            "is the unspecified address",
        ),
        (
            &[
                "--vision-out",
                "127.0.0.1:10020",
                "--vision-out-interface",
                "127.0.0.1",
            ],
            "an interface is only for an IPv4 multicast group, and 127.0.0.1:10020 is not one",
        ),
        // TEST-NET-3: no interface of this machine has it; refused before anything is sent.
        (
            &[
                "--vision-out",
                "224.5.23.2:10006",
                "--vision-out-interface",
                "203.0.113.7",
            ],
            "--vision-out: cannot send to 224.5.23.2:10006:",
        ),
        (
            &["--vision-out-interface", "127.0.0.1"],
            "--vision-out <ADDR:PORT>",
        ),
    ] {
        let mut all: Vec<&OsStr> = vec!["sim".as_ref(), file.path().as_os_str()];
        all.extend(args.iter().map(OsStr::new));
        let out = run(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", describe(&out));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert!(
            out.stdout.is_empty(),
            "{args:?}: nothing ran: {}",
            describe(&out)
        );
    }
}

#[test]
fn a_destination_where_nothing_listens_is_reported_once_and_the_run_goes_on() {
    // A port that was just free: nothing listens there, so loopback answers with ICMP port
    // unreachable, which the connected socket reports on a later send.
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let to = format!("127.0.0.1:{port}");
    let file = TempFile::with("vision-out-refused.xml", TWO_ROBOTS);
    let out = run(&[
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "0.5s".as_ref(),
        "--realtime=false".as_ref(),
        "--vision-out".as_ref(),
        to.as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr.matches("warning: --vision-out: cannot send").count(),
        1,
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!("cannot send to {to}: "))
            && stderr.contains("the run goes on, and further failures are counted"),
        "{stderr}"
    );
    // 26 frames and 1 geometry packet tried; some could not go.
    let summary = stderr
        .lines()
        .find(|l| l.starts_with("vision out: 26 frames to"))
        .unwrap_or_else(|| panic!("{stderr}"));
    assert!(summary.contains("could not be sent"), "{summary}");
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("simulated 500 ms"),
        "{}",
        describe(&out)
    );
}

#[test]
fn vision_out_paces_the_run_in_real_time_unless_told_otherwise() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = rx.local_addr().unwrap().to_string();
    let file = TempFile::with("vision-out-paced.xml", TWO_ROBOTS);
    let started = Instant::now();
    let out = run(&[
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "300ms".as_ref(),
        "--vision-out".as_ref(),
        to.as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    // A lower bound only: paced, 300 ms of simulation cannot take less than 300 ms of wall
    // time, however busy the machine.
    assert!(started.elapsed() >= Duration::from_millis(300));
    let got = receive(&rx, 17);
    let Datagram::Frame(last) = &got[16] else {
        panic!("{:?}", got[16])
    };
    assert_eq!(last.number, 15, "frames at 0, 20, …, 300 ms");
}

#[test]
fn the_capture_log_keeps_what_each_camera_saw_and_its_latest_captures() {
    let mut s = session(TWO_ROBOTS);
    let cam = sensor(&s, "cam");
    let ids = ["mover", "still", "ball"].map(|id| entity(&s, id));
    // Session::new has taken the capture of t = 0.
    let first: Vec<_> = s.vision().captures_since(0).collect();
    assert_eq!(first.len(), 1);
    assert_eq!(
        (first[0].seq, first[0].sensor, first[0].at),
        (0, cam, secs(0.0))
    );
    let seen: Vec<_> = first[0].seen.iter().map(|m| m.entity).collect();
    assert_eq!(seen, ids);
    assert_eq!(first[0].seen[1].pose, s.world().pose(ids[1]));
    // 6 s at 20 ms: 300 more captures, of which the log keeps the latest 256.
    s.run_until(secs(6.0), |_| {});
    assert_eq!(s.vision().captures_taken(), 301);
    let kept: Vec<u64> = s.vision().captures_since(0).map(|c| c.seq).collect();
    assert_eq!(kept, (45..=300).collect::<Vec<u64>>());
    assert_eq!(
        easyrobots_sim::vision::CAPTURE_LOG,
        256,
        "the numbers above assume it"
    );
    let last = s.vision().captures_since(300).next().expect("the latest");
    assert_eq!(last.at, secs(6.0));
    assert_eq!(last.seen[1].pose, s.world().pose(ids[1]), "no noise");
    assert_eq!(s.vision().captures_since(301).count(), 0);
}

#[test]
fn realtime_alone_still_means_true_and_other_values_are_refused() {
    let file = TempFile::with("vision-out-rt.xml", TWO_ROBOTS);
    let path = file.path().as_os_str();
    let started = Instant::now();
    let out = run(&[
        "sim".as_ref(),
        path,
        "--realtime".as_ref(),
        "--for".as_ref(),
        "100ms".as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    assert!(started.elapsed() >= Duration::from_millis(100), "paced");
    let out = run(&["sim".as_ref(), path, "--realtime=maybe".as_ref()]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("invalid value 'maybe' for '--realtime"),
        "{}",
        describe(&out)
    );
}

#[test]
fn captures_beyond_the_log_of_one_instant_are_counted_as_missed() {
    // 260 cameras capturing at t = 0, one robot each: the log keeps the latest 256, so the
    // first 4 (r0 … r3, blue 0 … 3) are missed.
    let mut xml = String::from(
        r#"<application name="crowd" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">"#,
    );
    for i in 0..260 {
        xml += &format!(
            "<sensor id=\"s{i}\" period=\"1s\" /><entity xsi:type=\"AbstractRobot\" id=\"r{i}\" positionId=\"s{i}\" />\n"
        );
    }
    xml += r#"<simulation fieldLength="40" fieldWidth="40" /></application>"#;
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = rx.local_addr().unwrap().to_string();
    let file = TempFile::with("vision-out-crowd.xml", &xml);
    let out = run(&[
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "0s".as_ref(),
        "--realtime=false".as_ref(),
        "--vision-out".as_ref(),
        to.as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!(
            "vision out: 1 frame to {to}, 2 datagrams sent, 4 captures missed"
        )),
        "{stderr}"
    );
    let got = receive(&rx, 2);
    let Datagram::Frame(f) = &got[1] else {
        panic!("{:?}", got[1])
    };
    let blue: Vec<u64> = f.blue.iter().map(|r| r.id.unwrap()).collect();
    assert_eq!(blue, (4..16).collect::<Vec<u64>>());
    assert_eq!(f.yellow.len(), 16);
}
