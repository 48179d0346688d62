//! The GrSimController on real loopback sockets. What it sends is read by a protobuf decoder
//! written here (a varint and tag reader; neither prost nor the crate's structs) and checked
//! field by field — numbers and wire types from grSim's and the SSL simulation protocol's
//! published `.proto` files — against values computed by hand. Each test listens on its own
//! free port, so they run in parallel; waits are bounded by generous timeouts that only ever
//! cut short a test that is failing anyway.

use std::net::UdpSocket;
use std::sync::mpsc;
use std::time::Duration;

use easyrobots_core::kinematics::{Wheel, WheelCommand};
use easyrobots_core::model::{Controller, ControllerKind, GrSimMode, GrSimProtocol, SimTeam};
use easyrobots_core::Twist;
use easyrobots_io::actuate::{ControllerThread, Health, Slots};
use easyrobots_io::grsim::{spawn, GrSimRobot};
use easyrobots_io::LocalClock;

/// How long a test waits for one datagram or report before it fails.
const WAIT: Duration = Duration::from_secs(5);

// --- An independent protobuf reader. ---

#[derive(Debug, Clone, PartialEq)]
enum Value {
    Varint(u64),
    Fixed64([u8; 8]),
    Fixed32([u8; 4]),
    Bytes(Vec<u8>),
}

impl Value {
    fn varint(&self) -> u64 {
        match self {
            Value::Varint(v) => *v,
            other => panic!("expected a varint, got {other:?}"),
        }
    }
    fn float(&self) -> f32 {
        match self {
            Value::Fixed32(b) => f32::from_le_bytes(*b),
            other => panic!("expected a 32-bit float, got {other:?}"),
        }
    }
    fn double(&self) -> f64 {
        match self {
            Value::Fixed64(b) => f64::from_le_bytes(*b),
            other => panic!("expected a 64-bit double, got {other:?}"),
        }
    }
    fn message(&self) -> Fields {
        match self {
            Value::Bytes(b) => parse(b),
            other => panic!("expected a length-delimited field, got {other:?}"),
        }
    }
}

/// A message's fields in wire order: (number, value).
type Fields = Vec<(u64, Value)>;

fn read_varint(b: &[u8], at: &mut usize) -> u64 {
    let (mut v, mut shift) = (0u64, 0);
    loop {
        let byte = b[*at];
        *at += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte < 0x80 {
            return v;
        }
        shift += 7;
        assert!(shift < 64, "varint too long");
    }
}

fn parse(b: &[u8]) -> Fields {
    let mut at = 0;
    let mut out = Vec::new();
    while at < b.len() {
        let key = read_varint(b, &mut at);
        let (field, wire) = (key >> 3, key & 7);
        let value = match wire {
            0 => Value::Varint(read_varint(b, &mut at)),
            1 => {
                at += 8;
                Value::Fixed64(b[at - 8..at].try_into().unwrap())
            }
            5 => {
                at += 4;
                Value::Fixed32(b[at - 4..at].try_into().unwrap())
            }
            2 => {
                let n = read_varint(b, &mut at) as usize;
                at += n;
                Value::Bytes(b[at - n..at].to_vec())
            }
            w => panic!("wire type {w} of field {field}"),
        };
        out.push((field, value));
    }
    out
}

/// The one value of field `n`.
fn one(fields: &Fields, n: u64) -> &Value {
    let all: Vec<&Value> = fields
        .iter()
        .filter(|(f, _)| *f == n)
        .map(|(_, v)| v)
        .collect();
    assert_eq!(all.len(), 1, "field {n} in {fields:?}");
    all[0]
}

fn all(fields: &Fields, n: u64) -> Vec<&Value> {
    fields
        .iter()
        .filter(|(f, _)| *f == n)
        .map(|(_, v)| v)
        .collect()
}

fn numbers(fields: &Fields) -> Vec<u64> {
    fields.iter().map(|(f, _)| *f).collect()
}

// --- Helpers. ---

fn command(body: (f64, f64, f64), limited: &[f64]) -> WheelCommand {
    WheelCommand {
        body: Twist::new(body.0, body.1, body.2),
        wheels: limited.iter().copied().collect(),
        limited: limited.iter().copied().collect(),
        scale: 1.0,
    }
}

fn listener() -> (UdpSocket, u16) {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(WAIT)).unwrap();
    let port = s.local_addr().unwrap().port();
    (s, port)
}

fn recv(s: &UdpSocket) -> (Vec<u8>, std::net::SocketAddr) {
    let mut buf = vec![0; 65_536];
    let (n, from) = s.recv_from(&mut buf).expect("a datagram within the wait");
    buf.truncate(n);
    (buf, from)
}

/// Whether a datagram is waiting now (after the sender's thread was joined, everything it
/// sent on loopback is already queued).
fn nothing_more(s: &UdpSocket) -> bool {
    s.set_nonblocking(true).unwrap();
    let mut buf = [0; 16];
    let r = s.recv(&mut buf);
    s.set_nonblocking(false).unwrap();
    matches!(r, Err(e) if e.kind() == std::io::ErrorKind::WouldBlock)
}

fn controller(port: Option<u16>, protocol: GrSimProtocol) -> Controller {
    Controller {
        id: "gr".into(),
        kind: ControllerKind::GrSim {
            address: "127.0.0.1".into(),
            port,
            protocol,
        },
    }
}

/// grSim's default robot geometry (SPEC §8) with the radii given, wheels in grSim's order.
fn grsim_wheels(radii: [f64; 4]) -> Vec<Wheel> {
    [60.0f64, 135.0, 225.0, 300.0]
        .iter()
        .zip(radii)
        .map(|(g, r)| {
            let g = g.to_radians();
            Wheel {
                gamma: g,
                beta: g + std::f64::consts::PI,
                alpha: std::f64::consts::FRAC_PI_2,
                d_m: 0.09,
                radius_m: r,
            }
        })
        .collect()
}

fn robot(team: SimTeam, id: u8, mode: GrSimMode) -> GrSimRobot {
    GrSimRobot {
        team,
        id,
        mode,
        wheels: grsim_wheels([0.027; 4]),
    }
}

struct Running {
    slots: Slots,
    thread: Option<ControllerThread>,
    health: mpsc::Receiver<Health>,
    clock: LocalClock,
}

fn start(c: &Controller, robots: Vec<GrSimRobot>) -> Running {
    let slots = Slots::new(robots.len());
    let (tx, health) = mpsc::channel();
    let clock = LocalClock::new();
    let thread = spawn(
        c,
        robots,
        slots.clone(),
        clock,
        Box::new(move |h| tx.send(h).is_ok()),
    )
    .unwrap();
    Running {
        slots,
        thread: Some(thread),
        health,
        clock,
    }
}

impl Running {
    /// Waits for a report that satisfies `f`.
    fn health_until(&self, what: &str, f: impl Fn(&Health) -> bool) -> Health {
        let deadline = std::time::Instant::now() + WAIT;
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            match self.health.recv_timeout(left) {
                Ok(h) if f(&h) => return h,
                Ok(_) => {}
                Err(_) => panic!("no report with {what} within {WAIT:?}"),
            }
        }
    }

    fn stop(&mut self) {
        self.thread.take();
    }
}

/// A grSim robot command's fields: (id, veltangent, velnormal, velangular, wheelsspeed,
/// [wheel1..4] if present), after checking that the 8 required fields are there, once each,
/// with the kick speeds 0 and the spinner off.
fn grsim_robot(fields: &Fields) -> (u64, [f32; 3], bool, Option<[f32; 4]>) {
    for n in 1..=8 {
        one(fields, n);
    }
    assert_eq!(one(fields, 2).float(), 0.0, "kickspeedx");
    assert_eq!(one(fields, 3).float(), 0.0, "kickspeedz");
    assert_eq!(one(fields, 7).varint(), 0, "spinner");
    let wheels = if all(fields, 9).is_empty() {
        assert!(
            all(fields, 10).is_empty() && all(fields, 11).is_empty() && all(fields, 12).is_empty()
        );
        None
    } else {
        Some([9, 10, 11, 12].map(|n| one(fields, n).float()))
    };
    (
        one(fields, 1).varint(),
        [4, 5, 6].map(|n| one(fields, n).float()),
        one(fields, 8).varint() == 1,
        wheels,
    )
}

/// A grSim datagram: (timestamp, isteamyellow, robot commands).
fn grsim_packet(bytes: &[u8]) -> (f64, bool, Vec<Fields>) {
    let packet = parse(bytes);
    assert_eq!(numbers(&packet), [1], "grSim_Packet carries only commands");
    let commands = one(&packet, 1).message();
    let robots = all(&commands, 3).into_iter().map(Value::message).collect();
    (
        one(&commands, 1).double(),
        one(&commands, 2).varint() == 1,
        robots,
    )
}

#[test]
fn grsim_one_datagram_per_team_per_batch_in_velocity_and_wheels_mode() {
    let (rx, port) = listener();
    let mut r = start(
        &controller(Some(port), GrSimProtocol::GrSim),
        vec![
            robot(SimTeam::Blue, 0, GrSimMode::Velocity),
            robot(SimTeam::Yellow, 1, GrSimMode::Velocity),
            robot(SimTeam::Blue, 3, GrSimMode::Wheels),
            robot(SimTeam::Yellow, 7, GrSimMode::Wheels), // never commanded: never sent
            robot(SimTeam::Blue, 15, GrSimMode::Velocity),
        ],
    );
    let c0 = command((0.5, -0.25, 1.5), &[1.0, 2.0, 3.0, 4.0]);
    let c1 = command((-1.0, 0.75, -0.5), &[]);
    let c3 = command((9.0, 9.0, 9.0), &[1.0, -2.0, 3.5, -4.25]);
    let c15 = command((0.0, 2.0, 0.0), &[]);
    let before = r.clock.now().as_secs_f64();
    r.slots.put(0, &c0, Duration::ZERO);
    r.slots.put(1, &c1, Duration::ZERO);
    r.slots.put(2, &c3, Duration::ZERO);
    r.slots.put(4, &c15, Duration::ZERO);
    r.slots.wake();
    let mut got: Vec<(f64, bool, Vec<Fields>)> =
        (0..2).map(|_| grsim_packet(&recv(&rx).0)).collect();
    let after = r.clock.now().as_secs_f64();
    got.sort_by_key(|g| g.1); // blue first
    let (t_blue, yellow, blue) = &got[0];
    assert!(!yellow);
    assert!(
        (before..=after).contains(t_blue),
        "{before} ≤ {t_blue} ≤ {after}"
    );
    let blue: Vec<_> = blue.iter().map(grsim_robot).collect();
    assert_eq!(
        blue,
        [
            (0, [0.5, -0.25, 1.5], false, None),
            // Wheels: the limited speeds as wheel1..4, the velocities zero.
            (3, [0.0, 0.0, 0.0], true, Some([1.0, -2.0, 3.5, -4.25])),
            (15, [0.0, 2.0, 0.0], false, None),
        ]
    );
    let (t_yellow, yellow, ys) = &got[1];
    assert!(yellow);
    assert!((before..=after).contains(t_yellow));
    let ys: Vec<_> = ys.iter().map(grsim_robot).collect();
    assert_eq!(ys, [(1, [-1.0, 0.75, -0.5], false, None)]);

    // A second batch with only one blue robot new: the latest of every robot goes again, one
    // datagram per team.
    r.slots
        .put(4, &command((0.0, -2.0, 0.0), &[]), Duration::ZERO);
    r.slots.wake();
    let mut got: Vec<_> = (0..2).map(|_| grsim_packet(&recv(&rx).0)).collect();
    got.sort_by_key(|g| g.1);
    assert_eq!(got[0].2.len(), 3);
    assert_eq!(grsim_robot(&got[0].2[2]).1, [0.0, -2.0, 0.0]);
    assert_eq!(got[1].2.len(), 1);
    // At close the latest goes once more: two datagrams, then nothing.
    r.stop();
    let last: Vec<_> = (0..2).map(|_| grsim_packet(&recv(&rx).0)).collect();
    assert_eq!(last.iter().map(|l| l.2.len()).sum::<usize>(), 4);
    assert!(nothing_more(&rx));
    let h = r.health.try_iter().last().expect("reports");
    assert_eq!((h.sent, h.dropped, h.connected), (6, 0, true));
    assert_eq!(h.last_error, None);
}

#[test]
fn closing_sends_the_latest_zeros_once_more() {
    let (rx, port) = listener();
    let mut r = start(
        &controller(Some(port), GrSimProtocol::GrSim),
        vec![robot(SimTeam::Yellow, 4, GrSimMode::Wheels)],
    );
    r.slots.put(
        0,
        &command((1.0, 0.0, 0.0), &[-32.0, -26.0, 26.0, 32.0]),
        Duration::ZERO,
    );
    r.slots.wake();
    let (_, yellow, robots) = grsim_packet(&recv(&rx).0);
    assert!(yellow);
    assert_eq!(grsim_robot(&robots[0]).3, Some([-32.0, -26.0, 26.0, 32.0]));
    // The end of a run: zeros put, not woken, then the slots closed.
    r.slots
        .put(0, &command((0.0, 0.0, 0.0), &[0.0; 4]), Duration::ZERO);
    r.stop();
    let (_, _, robots) = grsim_packet(&recv(&rx).0);
    assert_eq!(grsim_robot(&robots[0]), (4, [0.0; 3], true, Some([0.0; 4])));
    assert!(nothing_more(&rx));
}

/// A RobotControl's commands: (id, move kind field number, the move's fields).
fn robot_control(bytes: &[u8]) -> Vec<(u64, u64, Fields)> {
    let control = parse(bytes);
    assert!(numbers(&control).iter().all(|&n| n == 1), "{control:?}");
    all(&control, 1)
        .into_iter()
        .map(|c| {
            let c = c.message();
            assert_eq!(numbers(&c), [1, 2], "id and move_command only");
            let m = one(&c, 2).message();
            assert_eq!(m.len(), 1, "one move of the oneof");
            (one(&c, 1).varint(), m[0].0, m[0].1.message())
        })
        .collect()
}

#[test]
fn simulation_protocol_local_and_wheel_velocities_and_a_response_error_in_health() {
    let (rx, port) = listener();
    let r = start(
        &controller(Some(port), GrSimProtocol::Simulation),
        vec![
            robot(SimTeam::Blue, 2, GrSimMode::Velocity),
            GrSimRobot {
                team: SimTeam::Blue,
                id: 5,
                mode: GrSimMode::Wheels,
                wheels: grsim_wheels([0.5, 0.25, 2.0, 4.0]),
            },
        ],
    );
    r.slots
        .put(0, &command((0.5, -0.25, 1.5), &[]), Duration::ZERO);
    r.slots.put(
        1,
        &command((9.0, 9.0, 9.0), &[1.0, -2.0, 3.0, -4.0]),
        Duration::ZERO,
    );
    r.slots.wake();
    let (bytes, from) = recv(&rx);
    let got = robot_control(&bytes);
    assert_eq!(got.len(), 2);
    // Robot 2: local_velocity = 2 { forward = 1, left = 2, angular = 3 }.
    assert_eq!((got[0].0, got[0].1), (2, 2));
    assert_eq!(numbers(&got[0].2), [1, 2, 3]);
    assert_eq!(
        [1, 2, 3].map(|n| one(&got[0].2, n).float()),
        [0.5, -0.25, 1.5]
    );
    // Robot 5: wheel_velocity = 1 { front_right = 1, back_right = 2, back_left = 3,
    // front_left = 4 }, rim speeds in m/s. Its wheels at 60° (front left, r 0.5), 135° (back
    // left, r 0.25), 225° (back right, r 2), 300° (front right, r 4) turn at 1, -2, 3, -4
    // rad/s: front right -4 × 4 = -16, back right 3 × 2 = 6, back left -2 × 0.25 = -0.5,
    // front left 1 × 0.5 = 0.5.
    assert_eq!((got[1].0, got[1].1), (5, 1));
    assert_eq!(numbers(&got[1].2), [1, 2, 3, 4]);
    assert_eq!(
        [1, 2, 3, 4].map(|n| one(&got[1].2, n).float()),
        [-16.0, 6.0, -0.5, 0.5]
    );
    r.health_until("the link up", |h| h.connected);

    // The simulator answers: RobotControlResponse { errors = 1 { code = 1 "E42", message = 2
    // "wheel_velocity unsupported" }, feedback = 2 { id = 1 { id = 1: 5 } } }, by hand.
    let mut error = vec![0x0a, 3];
    error.extend_from_slice(b"E42");
    error.extend_from_slice(&[0x12, 26]);
    error.extend_from_slice(b"wheel_velocity unsupported");
    let mut response = vec![0x0a, error.len() as u8];
    response.extend_from_slice(&error);
    response.extend_from_slice(&[0x12, 4, 0x0a, 2, 0x08, 5]);
    rx.send_to(&response, from).unwrap();
    let h = r.health_until("the simulator's error", |h| h.last_error.is_some());
    assert_eq!(
        h.last_error.as_deref(),
        Some("simulator error E42: wheel_velocity unsupported (1 since the link came up)")
    );
    assert!(h.connected, "a simulator error does not take the link down");
    // Garbage back is counted as an error too.
    rx.send_to(&[0xff, 0xff], from).unwrap();
    let h = r.health_until("the garbage", |h| {
        h.last_error
            .as_deref()
            .is_some_and(|e| e.contains("not a RobotControlResponse"))
    });
    assert!(h
        .last_error
        .unwrap()
        .ends_with("(2 since the link came up)"));
}

#[test]
fn a_simulator_that_is_not_running_is_counted_not_fatal_and_found_when_it_starts() {
    // A port nobody listens on: each datagram draws an ICMP port unreachable.
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let r = start(
        &controller(Some(port), GrSimProtocol::GrSim),
        vec![robot(SimTeam::Blue, 0, GrSimMode::Velocity)],
    );
    let c = command((0.1, 0.0, 0.0), &[]);
    let mut refused = None;
    for _ in 0..1000 {
        r.slots.put(0, &c, Duration::ZERO);
        r.slots.wake();
        std::thread::sleep(Duration::from_millis(5));
        refused = r.health.try_iter().find(|h| {
            !h.connected
                && h.last_error
                    .as_deref()
                    .is_some_and(|e| e.contains("refused"))
        });
        if refused.is_some() {
            break;
        }
    }
    let h = refused.expect("the refusal reported");
    assert!(
        h.last_error
            .as_deref()
            .unwrap()
            .starts_with(&format!("sending to 127.0.0.1:{port}: ")),
        "{h:?}"
    );
    // The simulator starts: the thread, still alive, reaches it and the link comes up once
    // sends have gone through for ERROR_HOLD.
    let rx = UdpSocket::bind(("127.0.0.1", port)).unwrap();
    rx.set_read_timeout(Some(WAIT)).unwrap();
    let mut up = None;
    for _ in 0..1000 {
        r.slots.put(0, &c, Duration::ZERO);
        r.slots.wake();
        std::thread::sleep(Duration::from_millis(5));
        up = r.health.try_iter().find(|h| h.connected);
        if up.is_some() {
            break;
        }
    }
    let up = up.expect("the link up again");
    assert_eq!(up.last_error, None);
    assert_eq!(up.connects, h.connects + 1);
    assert!(
        up.dropped >= h.dropped && up.sent > h.sent,
        "{h:?} then {up:?}"
    );
    let (_, _, robots) = grsim_packet(&recv(&rx).0);
    assert_eq!(grsim_robot(&robots[0]).1, [0.1, 0.0, 0.0]);
}

#[test]
fn a_driver_that_is_gone_ends_the_thread() {
    let (rx, port) = listener();
    let slots = Slots::new(1);
    let (tx, called) = mpsc::channel();
    let thread = spawn(
        &controller(Some(port), GrSimProtocol::GrSim),
        vec![robot(SimTeam::Blue, 0, GrSimMode::Velocity)],
        slots.clone(),
        LocalClock::new(),
        Box::new(move |_| {
            let _ = tx.send(());
            false
        }),
    )
    .unwrap();
    // The first report (made before any batch) is refused: the thread returns without
    // looking at the slots again, and the fast path with it, so what is put after it goes
    // nowhere.
    called.recv_timeout(WAIT).expect("a first report");
    let deadline = std::time::Instant::now() + WAIT;
    while !thread.is_finished() {
        assert!(
            std::time::Instant::now() < deadline,
            "the thread did not end"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    slots.put(0, &command((1.0, 0.0, 0.0), &[]), Duration::ZERO);
    slots.wake();
    drop(thread);
    assert!(nothing_more(&rx));
}

#[test]
fn spawn_refuses_what_it_cannot_send() {
    let slots = Slots::new(1);
    let nxt = Controller {
        id: "nxt".into(),
        kind: ControllerKind::Nxt {
            host: "127.0.0.1".into(),
            port: 1,
            period: Duration::from_millis(50),
        },
    };
    let report = || -> Box<dyn FnMut(Health) -> bool + Send> { Box::new(|_| true) };
    let e = spawn(&nxt, vec![], slots.clone(), LocalClock::new(), report())
        .err()
        .unwrap();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
    assert_eq!(e.to_string(), "`nxt` is not a GrSimController");

    let mut three = robot(SimTeam::Yellow, 9, GrSimMode::Wheels);
    three.wheels.pop();
    let e = spawn(
        &controller(None, GrSimProtocol::GrSim),
        vec![three],
        slots.clone(),
        LocalClock::new(),
        report(),
    )
    .err()
    .unwrap();
    assert_eq!(e.to_string(), "`gr`: yellow robot 9 has 3 wheels, not 4");

    let mut axis = robot(SimTeam::Blue, 1, GrSimMode::Wheels);
    axis.wheels[0].gamma = 0.0;
    let e = spawn(
        &controller(None, GrSimProtocol::Simulation),
        vec![axis],
        slots,
        LocalClock::new(),
        report(),
    )
    .err()
    .unwrap();
    assert!(
        e.to_string()
            .starts_with("`gr`: blue robot 1 wheel 1 is on an axis"),
        "{e}"
    );
}

#[test]
fn robots_of_lists_a_controllers_robots_in_file_order() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/grsim.xml");
    let text = std::fs::read_to_string(&file).unwrap();
    // The example's robot, plus a yellow one on the same controller and one on another.
    let text = text.replace(
        "  <strategy ",
        "  <physicalController xsi:type=\"GrSimController\" id=\"other\" port=\"20012\" />\n  \
         <entity xsi:type=\"AbstractRobot\" id=\"y3\" positionId=\"vision\">\n    \
         <physicalRobot xsi:type=\"GrSimRobot\" physicalControllerId=\"grsim\" team=\"yellow\" robot=\"3\" />\n  </entity>\n  \
         <entity xsi:type=\"AbstractRobot\" id=\"elsewhere\" positionId=\"vision\">\n    \
         <physicalRobot xsi:type=\"GrSimRobot\" physicalControllerId=\"other\" team=\"blue\" robot=\"1\" />\n  </entity>\n  <strategy ",
    );
    let loaded = easyrobots_config::parse_str(&text, &easyrobots_config::Origin::named("t.xml"))
        .unwrap_or_else(|e| panic!("{}", e.render(false)));
    let app = &loaded.app;
    let got = easyrobots_io::grsim::robots_of(app, app.controllers.find("grsim").unwrap());
    let ids: Vec<(&str, SimTeam, u8, GrSimMode, usize)> = got
        .iter()
        .map(|(h, r)| {
            (
                app.entities[*h].id.as_str(),
                r.team,
                r.id,
                r.mode,
                r.wheels.len(),
            )
        })
        .collect();
    assert_eq!(
        ids,
        [
            ("blue0", SimTeam::Blue, 0, GrSimMode::Wheels, 4),
            ("y3", SimTeam::Yellow, 3, GrSimMode::Velocity, 0)
        ]
    );
    // The example's wheels, as declared: gamma 60° first (written to 7 decimals), radius 0.027.
    assert!((got[0].1.wheels[0].gamma - std::f64::consts::FRAC_PI_3).abs() < 1e-7);
    assert_eq!(got[0].1.wheels[3].radius_m, 0.027);
}

#[test]
fn once_the_link_is_up_a_batch_leaves_from_the_waking_thread_itself() {
    let (rx, port) = listener();
    let slots = Slots::new(1);
    // The controller's thread reports, then is held inside its report until released: while
    // it is held it can send nothing, so whatever arrives meanwhile was sent by `wake`.
    let (reports, health) = mpsc::channel();
    let (release, held) = mpsc::channel::<()>();
    let _thread = spawn(
        &controller(Some(port), GrSimProtocol::GrSim),
        vec![robot(SimTeam::Blue, 2, GrSimMode::Velocity)],
        slots.clone(),
        LocalClock::new(),
        Box::new(move |h| {
            let _ = reports.send(h);
            held.recv().is_ok()
        }),
    )
    .unwrap();
    // Declared after the thread, so dropped before it if the test fails: the held thread is
    // then let go and ends, and the join at the thread's drop does not hang.
    let release = release;
    let first = health.recv_timeout(WAIT).expect("a first report");
    assert!(first.connected, "{first:?}");
    for vx in [0.25f32, -0.5, 1.0] {
        slots.put(0, &command((vx.into(), 0.0, 0.0), &[]), Duration::ZERO);
        slots.wake();
        let (_, yellow, robots) = grsim_packet(&recv(&rx).0);
        assert!(!yellow);
        assert_eq!(grsim_robot(&robots[0]), (2, [vx, 0.0, 0.0], false, None));
    }
    // Released, the thread still owns the link's health: it reports what the fast path sent.
    release.send(()).unwrap();
    let h = health.recv_timeout(WAIT).expect("a second report");
    assert_eq!((h.sent, h.dropped, h.connected), (3, 0, true));
}
