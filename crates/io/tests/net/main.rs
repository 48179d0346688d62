//! The receivers on real loopback sockets, fed datagrams assembled by hand. Each test listens
//! on its own free port, so they run in parallel. Waits are bounded by generous timeouts that
//! only ever cut short a test that is failing anyway.

mod bad;
mod doraemon;
mod lifecycle;
mod plant;
mod ssl;
mod wire;

use easyrobots_core::model::{
    Endpoint, EntityHandle, GlobalSource, SensorHandle, SslObject, Team, Track,
};
use easyrobots_io::{Delivery, LocalClock, Receiver};
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::mpsc;
use std::time::Duration;

pub const SENSOR: SensorHandle = SensorHandle::from_index(1);
pub const BLUE0: EntityHandle = EntityHandle::from_index(0);
pub const YELLOW3: EntityHandle = EntityHandle::from_index(1);
pub const BALL: EntityHandle = EntityHandle::from_index(2);
/// How long a test waits for one delivery before it fails.
pub const WAIT: Duration = Duration::from_secs(5);

/// A port nobody listens on now (the system's pick for port 0, released).
pub fn free_port(ip: &str) -> u16 {
    UdpSocket::bind((ip, 0))
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

pub fn endpoint(ip: &str, port: u16) -> Endpoint {
    Endpoint {
        address: ip.parse().unwrap(),
        port,
        interface: None,
    }
}

/// Tracks blue 0, yellow 3 and the ball.
pub fn ssl_source(endpoint: Endpoint) -> GlobalSource {
    let robot = |team, number, entity| Track {
        object: SslObject::Robot { team, number },
        entity,
    };
    GlobalSource::SslVision {
        endpoint,
        tracks: vec![
            robot(Team::Blue, 0, BLUE0),
            robot(Team::Yellow, 3, YELLOW3),
            Track {
                object: SslObject::Ball,
                entity: BALL,
            },
        ],
    }
}

/// A running receiver whose deliveries arrive on a channel.
pub struct Listening {
    pub receiver: Receiver,
    pub rx: mpsc::Receiver<Delivery>,
    pub clock: LocalClock,
}

pub fn listen(source: &GlobalSource) -> Listening {
    try_listen(source).unwrap_or_else(|e| panic!("cannot listen: {e}"))
}

pub fn try_listen(source: &GlobalSource) -> std::io::Result<Listening> {
    let clock = LocalClock::new();
    let (tx, rx) = mpsc::channel();
    let receiver =
        easyrobots_io::spawn(SENSOR, source, clock, Box::new(move |d| tx.send(d).is_ok()))?;
    Ok(Listening {
        receiver,
        rx,
        clock,
    })
}

impl Listening {
    /// The next delivery that carries measurements.
    pub fn measured(&self) -> Delivery {
        self.until(|d| !d.measurements.is_empty())
    }

    /// The first delivery that satisfies `done`; the loop is bounded by the timeout.
    pub fn until(&self, done: impl Fn(&Delivery) -> bool) -> Delivery {
        loop {
            let d = self
                .rx
                .recv_timeout(WAIT)
                .unwrap_or_else(|e| panic!("no delivery within {WAIT:?}: {e}"));
            assert_eq!(d.sensor, SENSOR);
            if done(&d) {
                return d;
            }
        }
    }

    /// Where to send to reach it on loopback.
    pub fn target(&self) -> SocketAddr {
        self.receiver.local_addr()
    }
}

/// A sender on loopback of the receiver's address family.
pub fn sender(to: SocketAddr) -> UdpSocket {
    let local: IpAddr = match to {
        SocketAddr::V4(_) => "127.0.0.1".parse().unwrap(),
        SocketAddr::V6(_) => "::1".parse().unwrap(),
    };
    UdpSocket::bind((local, 0)).unwrap()
}

#[track_caller]
pub fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b} (±{tol})");
}
