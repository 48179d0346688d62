//! The NXTController's thread against a server written here by hand, and against the bridge.

use super::*;
use easyrobots_core::kinematics::WheelCommand;
use easyrobots_core::model::{Controller, ControllerKind, MacAddress};
use easyrobots_core::Twist;
use easyrobots_io::actuate::{ControllerThread, Health, Slots};
use easyrobots_io::LocalClock;
use std::sync::mpsc;

const PERIOD: Duration = Duration::from_millis(20);

fn controller(port: u16) -> Controller {
    controller_every(port, PERIOD)
}

fn controller_every(port: u16, period: Duration) -> Controller {
    Controller {
        id: "nxt".into(),
        kind: ControllerKind::Nxt {
            host: "127.0.0.1".into(),
            port,
            period,
        },
    }
}

fn command(w: &[f64]) -> WheelCommand {
    WheelCommand {
        body: Twist::new(0.0, 0.0, 0.0),
        wheels: w.iter().copied().collect(),
        limited: w.iter().copied().collect(),
        scale: 1.0,
    }
}

fn put(slots: &Slots, clock: &LocalClock, i: usize, w: &[f64]) {
    slots.put(i, &command(w), clock.now());
    slots.wake();
}

/// A client on `port` driving MAC_A and MAC_B; its health reports on the receiver.
fn start(port: u16) -> (ControllerThread, Slots, LocalClock, mpsc::Receiver<Health>) {
    start_every(port, PERIOD)
}

fn start_every(
    port: u16,
    period: Duration,
) -> (ControllerThread, Slots, LocalClock, mpsc::Receiver<Health>) {
    let slots = Slots::new(2);
    let clock = LocalClock::new();
    let (tx, rx) = mpsc::channel();
    let t = easyrobots_io::nxt::spawn(
        &controller_every(port, period),
        vec![MacAddress(MAC_A), MacAddress(MAC_B)],
        slots.clone(),
        clock,
        Box::new(move |h| tx.send(h).is_ok()),
    )
    .unwrap();
    (t, slots, clock, rx)
}

fn wait_health(rx: &mpsc::Receiver<Health>, what: &str, pred: impl Fn(&Health) -> bool) -> Health {
    let deadline = Instant::now() + PATIENCE;
    let mut last = None;
    while Instant::now() < deadline {
        match rx.recv_timeout(Duration::from_millis(50)) {
            Ok(h) if pred(&h) => return h,
            Ok(h) => last = Some(h),
            Err(_) => {}
        }
    }
    panic!("health never {what}; last {last:?}");
}

/// One speeds frame read by hand: (seq, time µs, [(mac, speeds)]); `None` at the end.
type Speeds = (u32, u64, Vec<([u8; 6], Vec<f32>)>);

fn read_frame(s: &mut TcpStream) -> Option<Speeds> {
    let mut len = [0u8; 2];
    s.read_exact(&mut len).ok()?;
    let mut body = vec![0u8; usize::from(u16::from_le_bytes(len))];
    s.read_exact(&mut body).ok()?;
    assert_eq!(body[0], 1, "a speeds frame");
    let seq = u32::from_le_bytes(body[1..5].try_into().unwrap());
    let time = u64::from_le_bytes(body[5..13].try_into().unwrap());
    let mut robots = Vec::new();
    let mut at = 14;
    for _ in 0..body[13] {
        let mac: [u8; 6] = body[at..at + 6].try_into().unwrap();
        let n = usize::from(body[at + 6]);
        at += 7;
        let w = (0..n)
            .map(|i| f32::from_le_bytes(body[at + 4 * i..at + 4 * i + 4].try_into().unwrap()))
            .collect();
        at += 4 * n;
        robots.push((mac, w));
    }
    assert_eq!(at, body.len(), "the frame holds what it declares");
    Some((seq, time, robots))
}

/// Accepts one client, checks its hello and answers with `version`'s.
fn accept(l: &TcpListener, version: u16) -> TcpStream {
    let (mut s, _) = l.accept().unwrap();
    s.set_read_timeout(Some(PATIENCE)).unwrap();
    let mut h = [0u8; 8];
    s.read_exact(&mut h).unwrap();
    assert_eq!(h.to_vec(), hello(1), "the client's hello");
    s.write_all(&hello(version)).unwrap();
    s
}

/// Reads frames until one carries a robot, returning it.
fn next_with_robots(s: &mut TcpStream) -> Speeds {
    for _ in 0..1000 {
        let f = read_frame(s).expect("a frame");
        if !f.2.is_empty() {
            return f;
        }
    }
    panic!("no robot in 1000 frames");
}

#[test]
fn every_period_a_frame_carries_the_latest_speeds_of_each_robot_that_has_one() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let (_t, slots, clock, rx) = start(l.local_addr().unwrap().port());
    let mut s = accept(&l, 1);
    let h = wait_health(&rx, "connected", |h| h.connected);
    assert_eq!((h.connects, h.last_error), (1, None));
    // Nothing to send yet: frames with no robot, numbered from 0.
    let (seq0, t0, r0) = read_frame(&mut s).unwrap();
    assert_eq!((seq0, r0.len()), (0, 0));
    put(&slots, &clock, 0, &[1.5, -2.0, 0.25]);
    let (seq, t, robots) = next_with_robots(&mut s);
    assert_eq!(robots, vec![(MAC_A, vec![1.5, -2.0, 0.25])]);
    assert!(t > t0);
    // The latest only: once 3.0 has replaced 9.0, 9.0 never goes out again.
    slots.put(1, &command(&[9.0]), clock.now());
    slots.put(1, &command(&[3.0]), clock.now());
    slots.wake();
    let mut last = seq;
    let mut seen_three = 0;
    for _ in 0..1000 {
        let (n, _, r) = read_frame(&mut s).unwrap();
        assert_eq!(n, last + 1, "frames numbered one by one");
        last = n;
        if r.len() == 2 && r[1].1 == [3.0] {
            assert_eq!(r, vec![(MAC_A, vec![1.5, -2.0, 0.25]), (MAC_B, vec![3.0])]);
            seen_three += 1;
        } else {
            assert_eq!(seen_three, 0, "{r:?} after 3.0");
        }
        if seen_three == 3 {
            break;
        }
    }
    assert_eq!(seen_three, 3);
}

#[test]
fn a_refused_connection_is_reported_commands_are_dropped_and_only_fresh_ones_follow() {
    let port = {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let (_t, slots, clock, rx) = start(port);
    let h = wait_health(&rx, "refused", |h| h.last_error.is_some());
    assert_eq!(
        h.last_error.as_deref(),
        Some(format!("connecting to 127.0.0.1:{port}: connection refused").as_str())
    );
    assert!(!h.connected);
    put(&slots, &clock, 0, &[7.0]);
    wait_health(&rx, "dropping", |h| h.dropped >= 1);
    // The server comes up: the client finds it (backoff at most 500 ms) and never sends 7.
    let l = TcpListener::bind(("127.0.0.1", port)).unwrap();
    let mut s = accept(&l, 1);
    wait_health(&rx, "connected", |h| h.connected && h.last_error.is_none());
    for _ in 0..5 {
        assert_eq!(read_frame(&mut s).unwrap().2, vec![]);
    }
    put(&slots, &clock, 1, &[2.0]);
    assert_eq!(next_with_robots(&mut s).2, vec![(MAC_B, vec![2.0])]);
}

#[test]
fn the_client_reconnects_after_the_server_closes_and_never_replays() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    let (_t, slots, clock, rx) = start(port);
    let mut s = accept(&l, 1);
    wait_health(&rx, "connected", |h| h.connected);
    put(&slots, &clock, 0, &[4.0]);
    assert_eq!(next_with_robots(&mut s).2, vec![(MAC_A, vec![4.0])]);
    drop(s);
    let h = wait_health(&rx, "disconnected", |h| !h.connected);
    let e = h.last_error.unwrap();
    assert!(e.contains(&format!("127.0.0.1:{port}")), "{e}");
    let mut s = accept(&l, 1);
    let h = wait_health(&rx, "reconnected", |h| h.connected);
    assert_eq!(h.connects, 2);
    // 4.0 was put before the reconnect: not sent again.
    for _ in 0..5 {
        assert_eq!(read_frame(&mut s).unwrap().2, vec![]);
    }
    put(&slots, &clock, 0, &[5.0]);
    assert_eq!(next_with_robots(&mut s).2, vec![(MAC_A, vec![5.0])]);
}

#[test]
fn a_server_of_another_version_is_reported_and_retried() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    let (_t, _slots, _clock, rx) = start(port);
    let _first = accept(&l, 2);
    let h = wait_health(&rx, "refusing version 2", |h| h.last_error.is_some());
    assert_eq!(
        h.last_error.unwrap(),
        format!("127.0.0.1:{port} speaks NXT bridge protocol version 2; this program speaks 1")
    );
    assert!(!h.connected && h.connects == 0);
    // It tries again.
    let _second = accept(&l, 1);
    wait_health(&rx, "connected", |h| h.connected);
}

#[test]
fn an_error_frame_from_the_server_is_reported() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    let (_t, _slots, _clock, rx) = start(port);
    let mut s = accept(&l, 1);
    wait_health(&rx, "connected", |h| h.connected);
    s.write_all(&[9, 0, 2, b't', b'o', b'o', b' ', b'm', b'a', b'n', b'y'])
        .unwrap();
    let h = wait_health(&rx, "told", |h| !h.connected);
    assert_eq!(
        h.last_error.unwrap(),
        format!("127.0.0.1:{port}: the bridge says: too many")
    );
}

#[test]
fn closing_sends_the_latest_once_more_and_ends() {
    // A period of a minute: after the first frame (at the connection), only the close can
    // send anything within the test.
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let (t, slots, clock, rx) =
        start_every(l.local_addr().unwrap().port(), Duration::from_secs(60));
    let mut s = accept(&l, 1);
    wait_health(&rx, "connected", |h| h.connected);
    let (seq, _, robots) = read_frame(&mut s).unwrap();
    assert_eq!((seq, robots), (0, vec![]));
    put(&slots, &clock, 0, &[0.0, 0.0, 0.0]);
    put(&slots, &clock, 1, &[0.0]);
    let closing = Instant::now();
    drop(t); // closes the slots and joins the thread
    assert!(
        closing.elapsed() < Duration::from_secs(30),
        "the close did not wake it"
    );
    let (seq, _, robots) = read_frame(&mut s).expect("the last frame");
    assert_eq!(seq, 1);
    assert_eq!(
        robots,
        vec![(MAC_A, vec![0.0, 0.0, 0.0]), (MAC_B, vec![0.0])]
    );
    // Then the end of the stream.
    let mut rest = Vec::new();
    s.read_to_end(&mut rest).unwrap();
    assert!(rest.is_empty());
}

#[test]
fn the_thread_ends_when_the_driver_is_gone() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let slots = Slots::new(1);
    let _t = easyrobots_io::nxt::spawn(
        &controller(l.local_addr().unwrap().port()),
        vec![MacAddress(MAC_A)],
        slots,
        LocalClock::new(),
        Box::new(|_| false),
    )
    .unwrap();
    let mut s = accept(&l, 1);
    // Its first report (connected) is refused: it closes the connection (an end of stream,
    // not the read timeout, which would be an error here).
    let mut buf = [0u8; 256];
    for _ in 0..10_000 {
        match s.read(&mut buf) {
            Ok(0) => return,
            Ok(_) => {}
            Err(e) => panic!("no end of stream: {e}"),
        }
    }
    panic!("still sending");
}

#[test]
fn speeds_put_in_the_slots_reach_the_brick_through_the_bridge() {
    let pty = Pty::new();
    let (b, _) = bridge(
        vec![robot(&format!(
            "00:16:53:01:4E:3B={} fullSpeed=10",
            pty.path.display()
        ))],
        Duration::from_secs(5),
    );
    pty.wait_for(3);
    let (_t, slots, clock, rx) = start(b.local_addr().port());
    wait_health(&rx, "connected", |h| h.connected);
    put(&slots, &clock, 0, &[1.0, -2.0, 10.0]);
    let t = pty.wait_until("driven", |t| t.len() >= 6);
    assert_eq!(only(&t[3..6]), vec![raw(0, 10), raw(1, -20), raw(2, 100)]);
}

#[test]
fn a_server_that_sends_no_hello_or_not_ours_is_reported_and_retried() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    let (_t, _slots, _clock, rx) = start(port);
    // Silent: the hello times out after 500 ms.
    let (_silent, _) = l.accept().unwrap();
    let h = wait_health(&rx, "timed out", |h| h.last_error.is_some());
    assert_eq!(
        h.last_error.unwrap(),
        format!("127.0.0.1:{port} sent no hello within 500 ms")
    );
    // Something else: refused at its first byte.
    let (mut web, _) = l.accept().unwrap();
    web.write_all(b"HTTP/1.1 400 Bad Request\r\n\r\n").unwrap();
    let h = wait_health(&rx, "refused", |h| {
        h.last_error
            .as_deref()
            .is_some_and(|e| e.contains("not an NXT"))
    });
    assert_eq!(
        h.last_error.unwrap(),
        format!("127.0.0.1:{port}: not an NXT bridge peer (it began with 48)")
    );
    // And it keeps trying.
    let _third = accept(&l, 1);
    wait_health(&rx, "connected", |h| h.connected);
}
