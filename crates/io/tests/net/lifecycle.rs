//! Opening, failing to open, and stopping receivers.

use crate::*;
use std::io::ErrorKind;

#[test]
fn a_port_in_use_is_an_error_that_names_the_endpoint() {
    let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port();
    let err = try_listen(&ssl_source(endpoint("127.0.0.1", port)))
        .err()
        .expect("a second socket bound the same port");
    assert_eq!(err.kind(), ErrorKind::AddrInUse);
    assert_eq!(
        err.to_string(),
        format!("cannot bind 127.0.0.1:{port}: address in use (another program listens on it)")
    );
}

#[test]
fn an_address_no_interface_has_is_an_error_that_names_it() {
    // 192.0.2.0/24 is TEST-NET-1, documentation only: no interface of a test machine has
    // 192.0.2.77 unless someone configured exactly that.
    let err = try_listen(&ssl_source(endpoint("192.0.2.77", 10_006)))
        .err()
        .expect("bound an address this machine does not have");
    assert_eq!(err.kind(), ErrorKind::AddrNotAvailable);
    assert!(
        err.to_string()
            .starts_with("cannot bind 192.0.2.77:10006: address not available"),
        "{err}"
    );
}

#[test]
fn a_bare_source_and_an_ipv6_group_are_refused() {
    let err = try_listen(&GlobalSource::Bare).err().unwrap();
    assert_eq!(err.kind(), ErrorKind::InvalidInput);
    let err = try_listen(&ssl_source(endpoint("ff02::1:6", 10_006)))
        .err()
        .unwrap();
    assert_eq!(err.kind(), ErrorKind::Unsupported);
    assert!(
        err.to_string()
            .starts_with("cannot listen on [ff02::1:6]:10006: IPv6 multicast"),
        "{err}"
    );
}

/// Dropping the receiver joins its thread: the closure (holding the channel's sender) is gone
/// when `drop` returns, and the port is free again.
#[test]
fn dropping_a_receiver_stops_its_thread_and_frees_its_port() {
    let port = free_port("127.0.0.1");
    let l = listen(&ssl_source(endpoint("127.0.0.1", port)));
    let Listening { receiver, rx, .. } = l;
    drop(receiver);
    assert_eq!(rx.try_recv(), Err(mpsc::TryRecvError::Disconnected));
    UdpSocket::bind(("127.0.0.1", port)).expect("the port is still held");
}

/// A closure that returns false (the driver is gone) ends the thread after that delivery.
#[test]
fn a_closure_that_returns_false_ends_the_thread() {
    let (tx, rx) = mpsc::channel();
    let port = free_port("127.0.0.1");
    let source = ssl_source(endpoint("127.0.0.1", port));
    let r = easyrobots_io::spawn(
        SENSOR,
        &source,
        LocalClock::new(),
        Box::new(move |d| {
            tx.send(d).unwrap();
            false
        }),
    )
    .unwrap();
    let s = sender(r.local_addr());
    let frame = |n| {
        let mut f = crate::wire::Frame::new(0, 0.0, 0.0);
        f.number = n;
        f.balls.push(crate::wire::ball(0.5, 0.0, 0.0));
        f.datagram()
    };
    s.send_to(&frame(1), r.local_addr()).unwrap();
    let first = rx.recv_timeout(WAIT).expect("no first delivery");
    assert_eq!(first.stats.datagrams, 1);
    // The thread ended, dropping the closure: no second delivery can come.
    s.send_to(&frame(2), r.local_addr()).unwrap();
    assert_eq!(
        rx.recv_timeout(WAIT),
        Err(mpsc::RecvTimeoutError::Disconnected)
    );
}

/// A multicast group joined on a given interface: loopback works, an address no interface has
/// is an error naming the group and the interface.
#[test]
fn a_given_multicast_interface_is_used_or_named_in_the_error() {
    let port = free_port("0.0.0.0");
    let on = |interface: &str| Endpoint {
        interface: Some(interface.parse().unwrap()),
        ..endpoint("224.5.23.2", port)
    };
    let l = try_listen(&ssl_source(on("127.0.0.1")))
        .unwrap_or_else(|e| panic!("this machine refuses to join 224.5.23.2 on loopback: {e}"));
    let err = try_listen(&ssl_source(on("192.0.2.77"))).err().unwrap();
    assert!(
        err.to_string().starts_with(&format!(
            "cannot join multicast group 224.5.23.2:{port} on interface 192.0.2.77: "
        )),
        "{err}"
    );
    drop(l);
}

/// `is_finished` tells the driver a receiver whose closure gave up; the wait is bounded.
#[test]
fn is_finished_reports_a_thread_that_ended() {
    let port = free_port("127.0.0.1");
    let r = easyrobots_io::spawn(
        SENSOR,
        &ssl_source(endpoint("127.0.0.1", port)),
        LocalClock::new(),
        Box::new(|_| false),
    )
    .unwrap();
    assert!(!r.is_finished());
    let mut f = crate::wire::Frame::new(0, 0.0, 0.0);
    f.balls.push(crate::wire::ball(0.5, 0.0, 0.0));
    sender(r.local_addr())
        .send_to(&f.datagram(), r.local_addr())
        .unwrap();
    for _ in 0..500 {
        if r.is_finished() {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("the thread still runs 5 s after its closure returned false");
}
