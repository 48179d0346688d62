//! The bridge: frames in over TCP, LEGO telegrams out on pseudo-terminals.

use super::*;
use std::os::fd::AsFd;
use std::time::{Duration, Instant};

fn spec(mac: &str, pty: &Pty, opts: &str) -> BridgeRobot {
    robot(&format!("{mac}={} {opts}", pty.path.display()))
}

fn lines_with(lines: &Arc<Mutex<Vec<String>>>, text: &str) -> Vec<String> {
    lines
        .lock()
        .unwrap()
        .iter()
        .filter(|l| l.contains(text))
        .cloned()
        .collect()
}

fn wait_log(lines: &Arc<Mutex<Vec<String>>>, text: &str) -> String {
    let deadline = Instant::now() + PATIENCE;
    loop {
        if let Some(l) = lines_with(lines, text).pop() {
            return l;
        }
        assert!(
            Instant::now() < deadline,
            "no log line with {text:?}: {:?}",
            lines.lock().unwrap()
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn frames_become_one_set_output_state_per_motor_with_hand_computed_powers() {
    let pty = Pty::new();
    let (b, _) = bridge(
        vec![spec(
            "00:16:53:01:4E:3B",
            &pty,
            "fullSpeed=10,deadBand=5,signs=+-+",
        )],
        Duration::from_secs(5),
    );
    // Opening the device stops the brick first.
    assert_eq!(only(&pty.wait_for(3)), stop());
    let mut c = RawClient::connect(&b, 1);
    // 1 rad/s of 10 at full power → 10 (0x0a: a '\n' that a terminal not in raw mode would
    // send as "\r\n"); 2.5 → 25, its sign − → −25; 0.3 → 3, inside the dead band → 0.
    c.send(&speeds(0, 0, &[(MAC_A, &[1.0, 2.5, 0.3])]));
    let t = pty.wait_for(6);
    assert_eq!(only(&t[3..]), vec![raw(0, 10), raw(1, -25), raw(2, 0)]);
    // 15 → 150, clamped to 100; −0.96 → −9.6 → −10, sign − → +10; −0.75 → −7.5, rounded
    // away from zero → −8.
    c.send(&speeds(1, 50_000, &[(MAC_A, &[15.0, -0.96, -0.75])]));
    let t = pty.wait_for(9);
    assert_eq!(only(&t[6..]), vec![raw(0, 100), raw(1, 10), raw(2, -8)]);
    // The bytes themselves, for the first command on A: length 12, then the telegram.
    let bytes = pty.received.lock().unwrap().bytes.clone();
    assert_eq!(
        bytes[42..56].to_vec(),
        vec![12, 0, 0x80, 0x04, 0, 10, 0x03, 0x00, 0, 0x20, 0, 0, 0, 0]
    );
    // The client leaves: the robot is stopped at once (the timeout is 5 s).
    drop(c);
    let t = pty.wait_for(12);
    assert_eq!(only(&t[9..]), stop());
    assert!(t[11].0.duration_since(t[8].0) < Duration::from_secs(4));
}

#[test]
fn wheels_go_to_the_outputs_ports_names_and_missing_wheels_get_zero() {
    let pty = Pty::new();
    let (b, _) = bridge(
        vec![spec("00:16:53:01:4E:3B", &pty, "ports=CA fullSpeed=20")],
        Duration::from_secs(5),
    );
    pty.wait_for(3);
    let mut c = RawClient::connect(&b, 1);
    // Wheel 1 → C, wheel 2 → A; a third speed has no output and is not sent.
    c.send(&speeds(0, 0, &[(MAC_A, &[2.0, -4.0, 9.0])]));
    assert_eq!(only(&pty.wait_for(5)[3..]), vec![raw(2, 10), raw(0, -20)]);
    // A frame with one wheel: the other output gets 0.
    c.send(&speeds(1, 0, &[(MAC_A, &[-1.0])]));
    assert_eq!(only(&pty.wait_for(7)[5..]), vec![raw(2, -5), raw(0, 0)]);
}

#[test]
fn a_robot_whose_frames_stop_is_stopped_within_the_documented_bound() {
    // docs/protocols.md: stopped within the timeout plus 100 ms. Asserted with a generous
    // margin (a busy machine), and never before the timeout.
    let timeout = Duration::from_millis(300);
    let pty = Pty::new();
    let (b, lines) = bridge(vec![spec("00:16:53:01:4E:3B", &pty, "")], timeout);
    pty.wait_for(3);
    let mut c = RawClient::connect(&b, 1);
    let sent = Instant::now();
    c.send(&speeds(0, 0, &[(MAC_A, &[5.0, 5.0, 5.0])]));
    let t = pty.wait_for(9);
    assert_eq!(only(&t[6..]), stop(), "{t:?}");
    let reaction = t[8].0.duration_since(sent);
    assert!(reaction >= timeout, "stopped after {reaction:?}");
    assert!(
        reaction < timeout + Duration::from_secs(1),
        "stopped after {reaction:?}"
    );
    wait_log(&lines, "stopped: no frame within the timeout");
    // The connection is still up: the next frame drives the robot again.
    c.send(&speeds(1, 0, &[(MAC_A, &[0.0, 5.0, 0.0])]));
    assert_eq!(only(&pty.wait_for(12)[9..])[1].power, 28); // 5 / 17.8 × 100 = 28.07
}

#[test]
fn a_client_of_another_version_is_refused_with_a_message() {
    let pty = Pty::new();
    let (b, lines) = bridge(
        vec![spec("00:16:53:01:4E:3B", &pty, "")],
        Duration::from_secs(1),
    );
    let mut c = RawClient::connect(&b, 2);
    // Whatever it sends after its hello is not read.
    let _ = c.stream.write_all(&speeds(0, 0, &[(MAC_A, &[5.0])]));
    let text = error_text(&c.read_to_end());
    assert_eq!(
        text,
        "protocol version 2 is not supported: this bridge speaks version 1"
    );
    wait_log(&lines, "closed: protocol version 2 is not supported");
    // Nothing but the stop on opening reached the brick.
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(only(&pty.telegrams()), stop());
}

#[test]
fn a_stranger_is_sent_our_hello_and_an_error_then_closed() {
    let (b, _) = bridge(vec![], Duration::from_secs(1));
    let mut s = TcpStream::connect(b.local_addr()).unwrap();
    s.set_read_timeout(Some(PATIENCE)).unwrap();
    s.write_all(b"GET / HTTP/1.1\r\n\r\n").unwrap();
    let mut out = Vec::new();
    s.read_to_end(&mut out).unwrap();
    assert_eq!(out[..8].to_vec(), hello(1));
    assert_eq!(
        error_text(&out[8..]),
        "not an NXT bridge peer (it began with 47)"
    );
}

#[test]
fn a_client_that_sends_no_hello_is_closed_after_two_seconds() {
    let (b, _) = bridge(vec![], Duration::from_secs(1));
    let mut s = TcpStream::connect(b.local_addr()).unwrap();
    s.set_read_timeout(Some(PATIENCE)).unwrap();
    let start = Instant::now();
    let mut out = Vec::new();
    s.read_to_end(&mut out).unwrap();
    assert!(start.elapsed() >= Duration::from_secs(2));
    assert_eq!(error_text(&out[8..]), "no hello within 2 s");
}

#[test]
fn a_bad_frame_closes_the_client_with_the_reason_and_stops_its_robot() {
    let pty = Pty::new();
    let (b, lines) = bridge(
        vec![spec("00:16:53:01:4E:3B", &pty, "")],
        Duration::from_secs(5),
    );
    pty.wait_for(3);
    let mut c = RawClient::connect(&b, 1);
    c.send(&speeds(0, 0, &[(MAC_A, &[5.0, 5.0, 5.0])]));
    pty.wait_for(6);
    c.send(&[1, 0, 9]);
    assert_eq!(
        error_text(&c.read_to_end()),
        "a bad frame: unknown frame kind 9"
    );
    assert_eq!(only(&pty.wait_for(9)[6..]), stop());
    wait_log(&lines, "stopped: its client left");
}

#[test]
fn speeds_for_a_robot_the_bridge_does_not_drive_are_ignored_and_logged_once() {
    let pty = Pty::new();
    let (b, lines) = bridge(
        vec![spec("00:16:53:01:4E:3B", &pty, "")],
        Duration::from_secs(5),
    );
    pty.wait_for(3);
    let mut c = RawClient::connect(&b, 1);
    c.send(&speeds(0, 0, &[(MAC_B, &[5.0])]));
    c.send(&speeds(1, 0, &[(MAC_B, &[5.0])]));
    c.send(&speeds(
        2,
        0,
        &[(MAC_B, &[1.0]), (MAC_A, &[0.0, 0.0, 17.8])],
    ));
    assert_eq!(
        only(&pty.wait_for(6)[3..]),
        vec![raw(0, 0), raw(1, 0), raw(2, 100)]
    );
    let ignored = lines_with(&lines, "which this bridge does not drive (ignored)");
    assert_eq!(ignored.len(), 1, "{ignored:?}");
    assert!(ignored[0].contains("speeds for 00:16:53:0A:0B:0C"));
}

#[test]
fn with_two_clients_the_latest_frame_wins_and_one_leaving_stops_only_its_own() {
    let pty = Pty::new();
    let (b, _) = bridge(
        vec![spec("00:16:53:01:4E:3B", &pty, "fullSpeed=10")],
        Duration::from_secs(5),
    );
    pty.wait_for(3);
    let mut one = RawClient::connect(&b, 1);
    let mut two = RawClient::connect(&b, 1);
    one.send(&speeds(0, 0, &[(MAC_A, &[1.0])]));
    assert_eq!(pty.wait_for(6)[3].1, raw(0, 10));
    two.send(&speeds(0, 0, &[(MAC_A, &[2.0])]));
    assert_eq!(pty.wait_for(9)[6].1, raw(0, 20));
    // The latest is two's: one leaving changes nothing.
    drop(one);
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(pty.telegrams().len(), 9, "{:?}", pty.telegrams());
    drop(two);
    assert_eq!(only(&pty.wait_for(12)[9..]), stop());
}

#[test]
fn shutting_the_bridge_down_stops_every_robot() {
    let (a, bb) = (Pty::new(), Pty::new());
    let (b, _) = bridge(
        vec![
            spec("00:16:53:01:4E:3B", &a, ""),
            spec("00:16:53:0A:0B:0C", &bb, ""),
        ],
        Duration::from_secs(5),
    );
    let mut c = RawClient::connect(&b, 1);
    a.wait_for(3);
    bb.wait_for(3);
    c.send(&speeds(0, 0, &[(MAC_A, &[5.0]), (MAC_B, &[-5.0])]));
    a.wait_for(6);
    bb.wait_for(6);
    b.shutdown();
    // Stopped once when the client was closed, and again on the way out; nothing else.
    for pty in [&a, &bb] {
        let after = only(&pty.wait_for(9)[6..]);
        std::thread::sleep(Duration::from_millis(20));
        let after_all = only(&pty.telegrams()[6..]);
        assert!(after_all.len() >= after.len() && after_all.len() % 3 == 0);
        for chunk in after_all.chunks(3) {
            assert_eq!(chunk.to_vec(), stop());
        }
    }
    // The client was closed.
    let rest = c.read_to_end();
    assert_eq!(error_text(&rest), "the bridge is shutting down");
}

#[test]
fn a_device_that_vanishes_is_reopened_and_the_others_keep_being_served() {
    let dir = std::env::temp_dir().join(format!("er-nxt-vanish-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let link = dir.join("rfcomm0");
    let _ = std::fs::remove_file(&link);
    let first = Pty::new();
    std::os::unix::fs::symlink(&first.path, &link).unwrap();
    let other = Pty::new();
    let (b, lines) = bridge(
        vec![
            robot(&format!("00:16:53:01:4E:3B={}", link.display())),
            spec("00:16:53:0A:0B:0C", &other, ""),
        ],
        Duration::from_secs(5),
    );
    // A client that keeps driving both robots.
    let stop_sending = Arc::new(AtomicBool::new(false));
    let sender = {
        let mut c = RawClient::connect(&b, 1);
        let stop_sending = stop_sending.clone();
        std::thread::spawn(move || {
            let mut seq = 0;
            while !stop_sending.load(Ordering::SeqCst) {
                c.send(&speeds(seq, 0, &[(MAC_A, &[8.9]), (MAC_B, &[8.9])]));
                seq += 1;
                std::thread::sleep(Duration::from_millis(10));
            }
        })
    };
    first.wait_for(6);
    // The brick's link goes: the pseudo-terminal is closed and the link left dangling.
    drop(first);
    std::fs::remove_file(&link).unwrap();
    wait_log(&lines, "writing to the device");
    let n = other.telegrams().len();
    other.wait_for(n + 30);
    wait_log(&lines, "cannot open the device");
    // It comes back under the same name.
    let second = Pty::new();
    std::os::unix::fs::symlink(&second.path, &link).unwrap();
    let t = second.wait_for(6);
    // Reopened: stopped first, then driven by the frames that keep coming (8.9 / 17.8 → 50).
    assert_eq!(only(&t[..3]), stop());
    assert_eq!(t[3].1, raw(0, 50));
    wait_log(&lines, "device open");
    stop_sending.store(true, Ordering::SeqCst);
    sender.join().unwrap();
    drop(b);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_client_more_than_the_limit_is_refused_with_a_message() {
    // Nobody is stale (silent past the 30 s timeout) or idle (60 s) while this runs: no slot
    // frees itself, and the one more is refused.
    let (b, lines) = bridge_idle(vec![], Duration::from_secs(30), Duration::from_secs(60));
    let clients: Vec<RawClient> = (0..easyrobots_io::nxt::bridge::MAX_CLIENTS)
        .map(|_| RawClient::connect(&b, 1))
        .collect();
    let deadline = Instant::now() + PATIENCE;
    while b.clients() < clients.len() as u64 {
        assert!(Instant::now() < deadline, "{} clients", b.clients());
        std::thread::sleep(Duration::from_millis(2));
    }
    let mut s = TcpStream::connect(b.local_addr()).unwrap();
    s.set_read_timeout(Some(PATIENCE)).unwrap();
    let mut out = Vec::new();
    s.read_to_end(&mut out).unwrap();
    assert_eq!(out[..8].to_vec(), hello(1));
    assert_eq!(
        error_text(&out[8..]),
        "the bridge already serves 16 clients"
    );
    wait_log(&lines, "refused, 16 already");
    // They leave: there is room again, and the next one is served.
    drop(clients);
    let deadline = Instant::now() + PATIENCE;
    while b.clients() > 0 {
        assert!(Instant::now() < deadline);
        std::thread::sleep(Duration::from_millis(2));
    }
    let _c = RawClient::connect(&b, 1);
    while b.clients() != 1 {
        assert!(Instant::now() < deadline, "{} clients", b.clients());
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn a_device_that_stops_taking_bytes_is_given_up_and_the_others_keep_being_served() {
    // A pseudo-terminal nobody reads: once its buffers are full, writes would block forever.
    let stuck = nix::pty::openpty(None, None).unwrap();
    let stuck_path = nix::unistd::ttyname(stuck.slave.as_fd()).unwrap();
    let other = Pty::new();
    let (b, lines) = bridge(
        vec![
            robot(&format!("00:16:53:01:4E:3B={}", stuck_path.display())),
            spec("00:16:53:0A:0B:0C", &other, ""),
        ],
        Duration::from_secs(5),
    );
    let stop_sending = Arc::new(AtomicBool::new(false));
    let sender = {
        let mut c = RawClient::connect(&b, 1);
        let stop_sending = stop_sending.clone();
        std::thread::spawn(move || {
            let mut seq = 0u32;
            while !stop_sending.load(Ordering::SeqCst) {
                let w = (seq % 50) as f32 / 10.0;
                c.send(&speeds(seq, 0, &[(MAC_A, &[w, w, w]), (MAC_B, &[w])]));
                seq += 1;
                std::thread::sleep(Duration::from_micros(200));
            }
        })
    };
    let given_up = wait_log(&lines, "the device took nothing for 200 ms; reopening");
    assert_eq!(
        given_up,
        format!(
            "robot 00:16:53:01:4E:3B ({}): writing to the device: the device took nothing \
             for 200 ms; reopening",
            stuck_path.display()
        )
    );
    // The other brick is still driven while the first one's thread waits and retries.
    let n = other.telegrams().len();
    other.wait_for(n + 30);
    stop_sending.store(true, Ordering::SeqCst);
    sender.join().unwrap();
    drop(b);
    drop(stuck);
}

/// Issue 17: a client that sends the hello and then no frame, or a frame and then nothing,
/// holds a slot no longer than the idle time; it is told why.
#[test]
fn issue_17_a_client_that_sends_no_frame_is_closed_after_the_idle_time() {
    let (b, lines) = bridge_idle(vec![], Duration::from_secs(30), Duration::from_millis(300));
    let mut quiet = RawClient::connect(&b, 1);
    let mut once = RawClient::connect(&b, 1);
    once.send(&speeds(0, 0, &[]));
    let start = Instant::now();
    assert_eq!(error_text(&quiet.read_to_end()), "no frame within 300 ms");
    assert_eq!(error_text(&once.read_to_end()), "no frame within 300 ms");
    assert!(start.elapsed() >= Duration::from_millis(250));
    wait_log(&lines, "closed: no frame within 300 ms");
    let deadline = Instant::now() + PATIENCE;
    while b.clients() > 0 {
        assert!(Instant::now() < deadline, "{} clients", b.clients());
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Issue 17: sixteen connections that sent only the hello hold every slot. Once they have been
/// silent for longer than the robots' timeout they are stale, and the controller's connection
/// from the same host takes one of their slots at once (the idle time here is a minute, so it
/// is not what frees it). The timeout is 2 s, so that none goes stale while the sixteen
/// connect one after the other.
#[test]
fn issue_17_a_reconnection_from_the_same_host_replaces_a_stale_connection() {
    let pty = Pty::new();
    let (b, lines) = bridge_idle(
        vec![spec("00:16:53:01:4E:3B", &pty, "")],
        Duration::from_secs(2),
        Duration::from_secs(60),
    );
    pty.wait_for(3);
    let squatters: Vec<RawClient> = (0..easyrobots_io::nxt::bridge::MAX_CLIENTS)
        .map(|_| RawClient::connect(&b, 1))
        .collect();
    let deadline = Instant::now() + PATIENCE;
    while b.clients() < squatters.len() as u64 {
        assert!(Instant::now() < deadline, "{} clients", b.clients());
        std::thread::sleep(Duration::from_millis(2));
    }
    // Silent for longer than the timeout: stale.
    std::thread::sleep(Duration::from_millis(2500));
    let mut controller = RawClient::connect(&b, 1);
    // 8.9 rad/s of the default 17.8 at full power: power 50 on A.
    controller.send(&speeds(0, 0, &[(MAC_A, &[8.9])]));
    let t = pty.wait_for(6);
    assert_eq!(only(&t[3..6]), vec![raw(0, 50), raw(1, 0), raw(2, 0)]);
    wait_log(
        &lines,
        "closed: replaced by a new connection from the same host",
    );
    assert_eq!(lines_with(&lines, "replaced by 127.0.0.1:").len(), 1);
    // Fifteen squatters and the controller.
    let deadline = Instant::now() + PATIENCE;
    while b.clients() != 16 {
        assert!(Instant::now() < deadline, "{} clients", b.clients());
        std::thread::sleep(Duration::from_millis(2));
    }
    drop(squatters);
}

/// Issue 17, the hole replacement could open: connections from another host, however stale,
/// are not replaced by a newcomer; only the idle time frees their slots.
#[test]
fn issue_17_a_connection_from_another_host_does_not_replace_stale_ones() {
    let (b, lines) = bridge_idle(vec![], Duration::from_secs(2), Duration::from_secs(60));
    // 127.0.0.2 is another address of the loopback interface: another host, as the bridge sees it.
    let others: Vec<RawClient> = (0..easyrobots_io::nxt::bridge::MAX_CLIENTS)
        .map(|_| RawClient::connect_from(&b, "127.0.0.2"))
        .collect();
    let deadline = Instant::now() + PATIENCE;
    while b.clients() < others.len() as u64 {
        assert!(Instant::now() < deadline, "{} clients", b.clients());
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(2500));
    let mut s = TcpStream::connect(b.local_addr()).unwrap();
    s.set_read_timeout(Some(PATIENCE)).unwrap();
    let mut out = Vec::new();
    s.read_to_end(&mut out).unwrap();
    assert_eq!(
        error_text(&out[8..]),
        "the bridge already serves 16 clients"
    );
    assert!(lines_with(&lines, "replaced by").is_empty());
    drop(others);
}
