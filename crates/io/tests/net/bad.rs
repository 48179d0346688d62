//! Bad datagrams among good ones on a real socket: each bad one is dropped and counted by
//! kind, and every good one still arrives, in order.

use crate::wire::{robot, Frame, Msg};
use crate::*;
use easyrobots_io::SourceCounts;

/// Blue 0 at `x_mm`, camera 0, on a sender clock 1000 s ahead of `now`.
fn frame(now: Duration, x_mm: f32) -> Frame {
    let t = 1000.0 + now.as_secs_f64();
    let mut f = Frame::new(0, t - 0.001, t);
    f.blue.push(robot(0.9, 0, x_mm, 0.0, Some(0.0)));
    f
}

#[test]
fn ssl_garbage_interleaved_with_valid_frames_is_counted_and_blocks_nothing() {
    let l = listen(&ssl_source(endpoint("127.0.0.1", free_port("127.0.0.1"))));
    let s = sender(l.target());
    let now = || l.clock.now();
    let valid = frame(now(), 100.0).datagram();
    let mut truncated = frame(now(), 5.0).datagram();
    truncated.truncate(truncated.len() - 3);
    let nan = frame(now(), f32::NAN).datagram();
    let huge = frame(now(), 1.0e9).datagram();
    let mut id16 = frame(now(), 0.0);
    id16.blue = vec![robot(0.9, 16, 0.0, 0.0, Some(0.0))];
    let mut future = frame(now(), 0.0);
    future.t_capture = future.t_sent + 5.0;
    let mut untracked = frame(now(), 0.0);
    untracked.blue = vec![robot(0.9, 7, 0.0, 0.0, Some(0.0))];
    // Field number 0, which protobuf forbids; field 1 with wire type 7, which does not exist.
    let field_zero = Msg::default().uint(0, 0).bytes();
    let wire_type_7 = vec![1 << 3 | 7, 0];
    let datagrams: Vec<(Vec<u8>, Option<f64>)> = vec![
        (valid, Some(0.1)),
        (vec![0xff; 40], None),
        (truncated, None),
        (frame(now(), 200.0).datagram(), Some(0.2)),
        (nan, None),
        (huge, None),
        (id16.datagram(), None),
        (future.datagram(), None),
        (Vec::new(), None),
        (field_zero, None),
        (wire_type_7, None),
        (b"GET / HTTP/1.1\r\n\r\n".to_vec(), None),
        (untracked.datagram(), None),
        (frame(now(), 300.0).datagram(), Some(0.3)),
    ];
    let n = datagrams.len() as u64;
    let mut want_x = Vec::new();
    for (bytes, x) in &datagrams {
        s.send_to(bytes, l.target()).unwrap();
        want_x.extend(*x);
    }
    // The last datagram is valid, so the delivery that accounts for all of them carries it.
    let mut got_x = Vec::new();
    let last = loop {
        let d = l.until(|_| true);
        got_x.extend(d.measurements.iter().map(|m| m.pose.x));
        if d.stats.datagrams == n {
            break d;
        }
    };
    assert_eq!(got_x, want_x);
    let want = SourceCounts {
        datagrams: n,
        // 0xff…, the truncated frame, the empty datagram, field 0, wire type 7, the HTTP line.
        malformed: 6,
        // NaN, 10⁹ mm, robot 16, captured 5 s after it was sent.
        absurd: 4,
        untracked: 1,
        headless: 0,
        clock_resets: 0,
        last_datagram: Some(last.arrived),
    };
    assert_eq!(last.stats, want);
    assert_eq!(l.receiver.stats(), want);
}

/// Refused datagrams alone still reach the driver, as counters, once they stop coming.
#[test]
fn refused_datagrams_alone_are_delivered_as_counters() {
    let l = listen(&ssl_source(endpoint("::1", free_port("::1"))));
    let s = sender(l.target());
    // Longer than any IPv4 datagram (65 507 bytes), possible over IPv6.
    s.send_to(&vec![0u8; 65_520], l.target()).unwrap();
    s.send_to(b"\x08", l.target()).unwrap();
    let d = l.until(|d| d.stats.datagrams == 2);
    assert!(d.measurements.is_empty());
    assert_eq!((d.stats.malformed, d.stats.absurd), (2, 0));
}

#[test]
fn doraemon_garbage_interleaved_with_valid_frames_is_counted_and_blocks_nothing() {
    let source = GlobalSource::Doraemon {
        endpoint: endpoint("127.0.0.1", free_port("127.0.0.1")),
        tracks: vec![Track {
            object: "r".to_owned(),
            entity: BLUE0,
        }],
    };
    let l = listen(&source);
    let s = sender(l.target());
    let valid = |x: u32| format!("1 {x}\n0 0 0\nr 1 {x} 0 0 0\n").into_bytes();
    let datagrams: Vec<Vec<u8>> = vec![
        valid(100),
        vec![0x00, 0xff, 0x10],
        b"2 5\n0 0 0\nr 1 1 0 0 0\n".to_vec(), // announces 2 objects: truncated
        "1 5\n0 0 0\nr 1 1 0 0 0 é\n".as_bytes().to_vec(),
        valid(200),
        b"1 5\n0 0 0\nr 1 nan 0 0 0\n".to_vec(),
        b"1 5\n0 0 0\nr 1 0 0 0 7\n".to_vec(), // 7 rad: more than a turn
        b"1 5\n0 0 0\nq 1 0 0 0 0\n".to_vec(),
        Vec::new(),
        valid(300),
    ];
    let n = datagrams.len() as u64;
    for d in &datagrams {
        s.send_to(d, l.target()).unwrap();
    }
    let mut got_x = Vec::new();
    let last = loop {
        let d = l.until(|_| true);
        got_x.extend(d.measurements.iter().map(|m| m.pose.x));
        if d.stats.datagrams == n {
            break d;
        }
    };
    assert_eq!(got_x, [0.1, 0.2, 0.3]);
    let want = SourceCounts {
        datagrams: n,
        malformed: 4,
        absurd: 2,
        untracked: 1,
        last_datagram: Some(last.arrived),
        ..SourceCounts::default()
    };
    assert_eq!(last.stats, want);
}
