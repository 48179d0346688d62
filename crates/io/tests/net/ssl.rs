//! SSL-Vision receivers: several cameras, a sender clock hours away, geometry, multicast on
//! loopback, IPv6.

use crate::wire::{ball, geometry, robot, Frame};
use crate::*;
use easyrobots_core::geometry::Pose;
use easyrobots_io::ssl::FieldSize;
use socket2::{Domain, Protocol, Socket, Type};
use std::net::{Ipv4Addr, SocketAddrV4};

const US: Duration = Duration::from_micros(1);

/// The pose delivered for each entity, in the order delivered.
fn poses(d: &Delivery) -> Vec<(EntityHandle, Pose)> {
    d.measurements.iter().map(|m| (m.entity, m.pose)).collect()
}

#[track_caller]
fn pose_is(got: Pose, x: f64, y: f64, theta: f64) {
    close(got.x, x, 1e-12);
    close(got.y, y, 1e-12);
    // Orientation travels as f32.
    close(got.theta, theta, 1e-6);
}

/// Every measurement of `d` was captured `latency` before some instant between `sent` (just
/// before the test stamped `t_sent`) and its arrival.
/// Lets a fresh clock pass the latencies a test uses, as a running driver's has: a capture
/// before the clock started reads as 0.
fn let_the_clock_run(l: &Listening) {
    std::thread::sleep(Duration::from_millis(50).saturating_sub(l.clock.now()));
}

#[track_caller]
fn captured_before_sending(d: &Delivery, sent: Duration, latency: Duration) {
    for m in &d.measurements {
        assert!(
            m.measured_at + latency + US >= sent && m.measured_at + latency <= d.arrived + US,
            "measured at {:?}: not within [{sent:?}, {:?}] − {latency:?}",
            m.measured_at,
            d.arrived
        );
    }
}

/// Two cameras see blue 0 in their overlap; camera 0 also sees yellow 3 and the ball. The
/// sender's clock is a Unix epoch, 56 years from ours.
#[test]
fn two_cameras_overlapping_robot_most_confident_wins_in_metres() {
    let l = listen(&ssl_source(endpoint("127.0.0.1", free_port("127.0.0.1"))));
    let s = sender(l.target());
    let epoch = 1_765_000_000.0;
    let latency = Duration::from_millis(4);
    let sender_now = || epoch + l.clock.now().as_secs_f64();
    let_the_clock_run(&l);

    // Instant 1: the less confident camera first.
    let sent = l.clock.now();
    let t_capture = epoch + sent.as_secs_f64() - latency.as_secs_f64();
    let mut f0 = Frame::new(0, t_capture, sender_now());
    f0.balls.push(ball(0.9, 120.0, -40.0));
    f0.blue.push(robot(0.6, 0, 1000.0, -500.0, Some(0.5)));
    f0.yellow.push(robot(0.8, 3, -2500.0, 1250.5, Some(-1.0)));
    s.send_to(&f0.datagram(), l.target()).unwrap();
    let d = l.measured();
    let got = poses(&d);
    assert_eq!(
        got.iter().map(|g| g.0).collect::<Vec<_>>(),
        [BALL, YELLOW3, BLUE0]
    );
    pose_is(got[0].1, 0.12, -0.04, 0.0);
    pose_is(got[1].1, -2.5, 1.2505, -1.0);
    pose_is(got[2].1, 1.0, -0.5, 0.5);
    captured_before_sending(&d, sent, latency);

    let mut f1 = Frame::new(1, t_capture, sender_now());
    f1.blue.push(robot(0.9, 0, 1010.0, -490.0, Some(0.52)));
    s.send_to(&f1.datagram(), l.target()).unwrap();
    let d = l.measured();
    let got = poses(&d);
    assert_eq!(got.len(), 1, "{got:?}");
    assert_eq!(got[0].0, BLUE0);
    pose_is(got[0].1, 1.01, -0.49, 0.52);
    captured_before_sending(&d, sent, latency);

    // Instant 2, well clear of the first (frames within 8 ms are one instant): the more
    // confident camera first, so camera 0's blue 0 is not delivered, its yellow 3 is.
    std::thread::sleep(Duration::from_millis(30));
    let sent = l.clock.now();
    let t_capture = epoch + sent.as_secs_f64() - latency.as_secs_f64();
    let mut f1 = Frame::new(1, t_capture, sender_now());
    f1.blue.push(robot(0.9, 0, 1100.0, -400.0, Some(0.6)));
    s.send_to(&f1.datagram(), l.target()).unwrap();
    let mut f0 = Frame::new(0, t_capture, sender_now());
    f0.blue.push(robot(0.6, 0, 1090.0, -410.0, Some(0.61)));
    f0.yellow.push(robot(0.8, 3, -2400.0, 1200.0, Some(-1.1)));
    s.send_to(&f0.datagram(), l.target()).unwrap();
    let d = l.measured();
    let got = poses(&d);
    assert_eq!(got.len(), 1, "{got:?}");
    assert_eq!(got[0].0, BLUE0);
    pose_is(got[0].1, 1.1, -0.4, 0.6);
    let d = l.measured();
    let got = poses(&d);
    assert_eq!(got.len(), 1, "{got:?}");
    assert_eq!(got[0].0, YELLOW3);
    pose_is(got[0].1, -2.4, 1.2, -1.1);
    captured_before_sending(&d, sent, latency);

    let stats = l.receiver.stats();
    assert_eq!((stats.datagrams, stats.malformed, stats.absurd), (4, 0, 0));
    assert_eq!((stats.untracked, stats.clock_resets), (0, 0));
}

/// The sender's clock is 3 h and 123 ms ahead of ours; each frame is captured 20 ms before
/// it is sent. Every measurement is dated 20 ms before a moment between the send and the
/// arrival: the offset of hours is gone.
#[test]
fn a_sender_clock_hours_ahead_maps_onto_arrival_minus_latency() {
    let l = listen(&ssl_source(endpoint("127.0.0.1", free_port("127.0.0.1"))));
    let s = sender(l.target());
    let ahead = 3.0 * 3600.0 + 0.123;
    let latency = Duration::from_millis(20);
    let_the_clock_run(&l);
    for i in 0..5u64 {
        let sent = l.clock.now();
        let t_sent = ahead + sent.as_secs_f64();
        let mut f = Frame::new(2, t_sent - latency.as_secs_f64(), t_sent);
        f.number = 100 + i;
        f.blue.push(robot(0.9, 0, 100.0 * i as f32, 0.0, Some(0.0)));
        s.send_to(&f.datagram(), l.target()).unwrap();
        let d = l.measured();
        assert_eq!(d.measurements.len(), 1);
        pose_is(d.measurements[0].pose, 0.1 * i as f64, 0.0, 0.0);
        captured_before_sending(&d, sent, latency);
        assert_eq!(d.stats.datagrams, i + 1);
    }
    assert_eq!(l.receiver.stats().clock_resets, 0);
}

#[test]
fn the_geometry_packets_field_size_is_kept_and_exposed() {
    let l = listen(&ssl_source(endpoint("127.0.0.1", free_port("127.0.0.1"))));
    let s = sender(l.target());
    assert_eq!(l.receiver.field(), None);
    s.send_to(&geometry([12_000, 9_000, 1_800, 180, 300]), l.target())
        .unwrap();
    let d = l.until(|d| d.field.is_some());
    let want = FieldSize {
        field_length_m: 12.0,
        field_width_m: 9.0,
        goal_width_m: 1.8,
        goal_depth_m: 0.18,
        boundary_width_m: 0.3,
    };
    assert_eq!(d.field, Some(want));
    assert!(d.measurements.is_empty());
    assert_eq!(l.receiver.field(), Some(want));
    // Later deliveries carry it too.
    let t = l.clock.now().as_secs_f64();
    let mut f = Frame::new(0, t, t);
    f.balls.push(ball(0.5, 0.0, 0.0));
    s.send_to(&f.datagram(), l.target()).unwrap();
    assert_eq!(l.measured().field, Some(want));
}

/// Two receivers join 224.5.23.2 on one port (address reuse) and both hear a sender on this
/// machine that sends on loopback with multicast loop on. A machine that refuses loopback
/// multicast fails this test, saying so.
#[test]
fn multicast_on_loopback_reaches_every_listener() {
    let group = Ipv4Addr::new(224, 5, 23, 2);
    let port = free_port("0.0.0.0");
    let source = ssl_source(endpoint("224.5.23.2", port));
    let refused = |e| panic!("this machine refuses to join {group} on loopback: {e}");
    let a = try_listen(&source).unwrap_or_else(refused);
    let b = try_listen(&source).unwrap_or_else(refused);
    if cfg!(unix) {
        assert_eq!(a.target(), SocketAddr::from((group, port)));
    }

    let s = Socket::new(Domain::IPV4, Type::DGRAM, Some(Protocol::UDP)).unwrap();
    s.set_multicast_if_v4(&Ipv4Addr::LOCALHOST).unwrap();
    s.set_multicast_loop_v4(true).unwrap();
    let t = a.clock.now().as_secs_f64();
    let mut f = Frame::new(0, t, t);
    f.blue.push(robot(0.9, 0, 750.0, -1250.0, Some(3.0)));
    s.send_to(&f.datagram(), &SocketAddrV4::new(group, port).into())
        .unwrap();
    for l in [&a, &b] {
        let d = l.rx.recv_timeout(WAIT).unwrap_or_else(|e| {
            panic!("no multicast datagram on loopback within {WAIT:?} ({e}): the receiver did not join on loopback, or this machine drops loopback multicast")
        });
        assert_eq!(d.measurements.len(), 1);
        assert_eq!(d.measurements[0].entity, BLUE0);
        pose_is(d.measurements[0].pose, 0.75, -1.25, 3.0);
    }
}

#[test]
fn an_ipv6_unicast_address_is_bound() {
    let l = listen(&ssl_source(endpoint("::1", free_port("::1"))));
    assert!(l.target().is_ipv6());
    let s = sender(l.target());
    let t = 42.0 + l.clock.now().as_secs_f64();
    let mut f = Frame::new(0, t, t);
    f.balls.push(ball(0.7, -3000.0, 2000.0));
    s.send_to(&f.datagram(), l.target()).unwrap();
    let d = l.measured();
    assert_eq!(d.measurements.len(), 1);
    assert_eq!(d.measurements[0].entity, BALL);
    pose_is(d.measurements[0].pose, -3.0, 2.0, 0.0);
}
