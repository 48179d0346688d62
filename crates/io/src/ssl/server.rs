//! The sending side of SSL-Vision: measurements of our entities as `SSL_WrapperPacket`s, so
//! that other SSL tools (viewers, autorefs) and our own `run` can watch a simulated run.
//!
//! Three parts, pure before I/O: [`Objects`] says which entity is which SSL object (from an
//! `SslVisionClient`'s `<track>`s, or a default numbering); [`Framer`] turns one instant's
//! measurements into a packet that [`super::decode`] accepts, by construction (an object it
//! could not accept, such as one beyond ±[`super::MAX_COORDINATE_M`], is left out and
//! reported); [`Sender`] is the UDP socket. docs/protocols.md ("Sending") gives the rules.

use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};
use std::time::Duration;

use easyrobots_core::model::{
    Application, EntityHandle, GlobalSource, Measurement, SensorHandle, SensorKind, SslObject,
    Team as ModelTeam,
};
use thiserror::Error;

use super::{
    encode, Ball, Detection, FieldSize, Packet, Robot, Team, MAX_COORDINATE_M,
    MAX_FIELD_DIMENSION_MM,
};

/// Robots per team in the default numbering (ids 0..=15).
const PER_TEAM: usize = super::MAX_ROBOT_ID as usize + 1;

/// Which entity is which SSL object, and whose measurements are sent.
#[derive(Debug, Clone, PartialEq)]
pub struct Objects {
    /// Entity index → its object.
    by_entity: Vec<Option<SslObject>>,
    /// Sensor index → whether its measurements are sent.
    source: Vec<bool>,
    /// Robots that have no object, in entity order.
    unsent: Vec<EntityHandle>,
    /// True when the objects come from `SslVisionClient` tracks.
    from_tracks: bool,
}

impl Objects {
    /// The objects of an application.
    ///
    /// If a sensor is an `SslVisionClient` with `<track>`s, its tracks say which entity is
    /// which object, and only such clients' measurements are sent: a run then sends what its
    /// SSL-Vision would. Several clients' tracks are taken in sensor order; an entity or an
    /// object already taken keeps its first track.
    ///
    /// Otherwise every measuring sensor's measurements are sent, robots numbered in
    /// declaration order: the first 16 blue 0..15, the next 16 yellow 0..15, and the rest not
    /// at all ([`Objects::unsent`]); `ball`, when given and not a robot, is the ball (the
    /// simulator knows which entity has a ball's body).
    pub fn new(app: &Application, ball: Option<EntityHandle>) -> Objects {
        let mut by_entity = vec![None; app.entities.len()];
        let mut source = vec![false; app.sensors.len()];
        for (h, sensor) in app.sensors.iter() {
            let SensorKind::Global(GlobalSource::SslVision { tracks, .. }) = &sensor.kind else {
                continue;
            };
            if tracks.is_empty() {
                continue;
            }
            source[h.index()] = true;
            for t in tracks {
                let taken = by_entity.contains(&Some(t.object));
                let slot = &mut by_entity[t.entity.index()];
                if slot.is_none() && !taken {
                    *slot = Some(t.object);
                }
            }
        }
        let from_tracks = source.contains(&true);
        if !from_tracks {
            for (h, sensor) in app.sensors.iter() {
                source[h.index()] = sensor.is_measuring();
            }
            for (n, (h, _, _)) in app.robots().enumerate() {
                let (team, number) = match n {
                    n if n < PER_TEAM => (ModelTeam::Blue, n),
                    n if n < 2 * PER_TEAM => (ModelTeam::Yellow, n - PER_TEAM),
                    _ => continue,
                };
                by_entity[h.index()] = Some(SslObject::Robot {
                    team,
                    number: number as u8,
                });
            }
            if let Some(b) = ball.filter(|b| app.entities[*b].robot().is_none()) {
                by_entity[b.index()] = Some(SslObject::Ball);
            }
        }
        let unsent = app
            .robots()
            .map(|(h, _, _)| h)
            .filter(|h| by_entity[h.index()].is_none())
            .collect();
        Objects {
            by_entity,
            source,
            unsent,
            from_tracks,
        }
    }

    /// The object an entity is sent as, if any.
    pub fn object(&self, entity: EntityHandle) -> Option<SslObject> {
        self.by_entity.get(entity.index()).copied().flatten()
    }

    /// Whether a sensor's measurements are sent.
    pub fn is_source(&self, sensor: SensorHandle) -> bool {
        self.source.get(sensor.index()).copied().unwrap_or(false)
    }

    /// The robots that are not sent, in entity order: beyond the 32 of the default numbering,
    /// or not tracked by the `SslVisionClient`.
    pub fn unsent(&self) -> &[EntityHandle] {
        &self.unsent
    }

    /// True when the objects come from `SslVisionClient` tracks, false for the default.
    pub fn from_tracks(&self) -> bool {
        self.from_tracks
    }
}

/// One instant's packet, and what could not go in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Framed {
    /// The packet: a detection frame.
    pub packet: Packet,
    /// Entities measured with a position SSL-Vision cannot carry (beyond
    /// ±[`MAX_COORDINATE_M`], or not finite), left out.
    pub out_of_range: Vec<EntityHandle>,
}

/// Numbers and stamps the frames of one SSL camera.
#[derive(Debug, Clone, PartialEq)]
pub struct Framer {
    camera_id: u32,
    epoch_s: f64,
    next_frame: u32,
}

impl Framer {
    /// Frames of camera `camera_id`, numbered from 0, whose run time `t` is stamped `epoch_s +
    /// t` seconds (SSL senders stamp Unix time; a negative or non-finite epoch counts as 0).
    pub fn new(camera_id: u32, epoch_s: f64) -> Framer {
        Framer {
            camera_id,
            epoch_s: if epoch_s.is_finite() {
                epoch_s.max(0.0)
            } else {
                0.0
            },
            next_frame: 0,
        }
    }

    /// The frame number the next frame gets (it wraps after `u32::MAX`, as on the wire).
    pub fn next_frame(&self) -> u32 {
        self.next_frame
    }

    /// One frame of what was measured at `captured_at`, sent at `sent_at`: `seen` holds the
    /// measurements with the confidence each is sent with (clamped to [0, 1]). Only sources'
    /// measurements of entities with an object go in; of several of one object, the most
    /// confident wins, ties to the first. Robots come out yellow first, then by number.
    pub fn frame(
        &mut self,
        objects: &Objects,
        captured_at: Duration,
        sent_at: Duration,
        seen: impl IntoIterator<Item = (Measurement, f64)>,
    ) -> Framed {
        let mut best: Vec<(SslObject, Measurement, f64)> = Vec::new();
        let mut out_of_range = Vec::new();
        for (m, confidence) in seen {
            if !objects.is_source(m.sensor) {
                continue;
            }
            let Some(object) = objects.object(m.entity) else {
                continue;
            };
            if !(sendable(m.pose.x) && sendable(m.pose.y)) {
                if !out_of_range.contains(&m.entity) {
                    out_of_range.push(m.entity);
                }
                continue;
            }
            let confidence = if confidence.is_nan() {
                0.0
            } else {
                confidence.clamp(0.0, 1.0)
            };
            match best.iter_mut().find(|b| b.0 == object) {
                Some(b) if b.2 < confidence => *b = (object, m, confidence),
                Some(_) => {}
                None => best.push((object, m, confidence)),
            }
        }
        let mut balls = Vec::new();
        let mut robots = Vec::new();
        for (object, m, confidence) in best {
            match object {
                SslObject::Ball => balls.push(Ball {
                    confidence,
                    x_m: m.pose.x,
                    y_m: m.pose.y,
                    z_m: None,
                }),
                SslObject::Robot { team, number } => robots.push(Robot {
                    team: match team {
                        ModelTeam::Blue => Team::Blue,
                        ModelTeam::Yellow => Team::Yellow,
                    },
                    id: u32::from(number),
                    confidence,
                    x_m: m.pose.x,
                    y_m: m.pose.y,
                    // Simulated headings are wrapped to [-π, π]; NaN, or beyond a turn, is no
                    // angle to send.
                    orientation_rad: (m.pose.theta.abs() <= super::MAX_ORIENTATION_RAD)
                        .then_some(m.pose.theta),
                }),
            }
        }
        robots.sort_by_key(|r| (r.team, r.id));
        let frame_number = self.next_frame;
        self.next_frame = self.next_frame.wrapping_add(1);
        Framed {
            packet: Packet {
                detection: Some(Detection {
                    camera_id: self.camera_id,
                    frame_number,
                    t_capture_s: self.epoch_s + captured_at.as_secs_f64(),
                    t_sent_s: self.epoch_s + sent_at.max(captured_at).as_secs_f64(),
                    balls,
                    robots,
                }),
                geometry: None,
            },
            out_of_range,
        }
    }
}

/// True when a coordinate in metres survives the trip to f32 millimetres within the limit
/// [`super::decode`] checks.
fn sendable(m: f64) -> bool {
    m.is_finite() && f64::from((m * 1000.0) as f32).abs() <= MAX_COORDINATE_M * 1000.0
}

/// A geometry packet for a field of `length_m` × `width_m` (goal lines and touch lines), with
/// no goals and no boundary (our walls stand on the lines); `None` when SSL-Vision cannot
/// carry that size (under 1 mm, over [`MAX_FIELD_DIMENSION_MM`], or not finite).
pub fn geometry(length_m: f64, width_m: f64) -> Option<Packet> {
    let fits = |m: f64| {
        let mm = (m * 1000.0).round();
        mm.is_finite() && (1.0..=f64::from(MAX_FIELD_DIMENSION_MM)).contains(&mm)
    };
    (fits(length_m) && fits(width_m)).then_some(Packet {
        detection: None,
        geometry: Some(FieldSize {
            field_length_m: length_m,
            field_width_m: width_m,
            goal_width_m: 0.0,
            goal_depth_m: 0.0,
            boundary_width_m: 0.0,
        }),
    })
}

/// Why a [`Sender`] could not be made.
#[derive(Debug, Error)]
pub enum SenderError {
    /// An address that cannot be sent to: port 0, or an unspecified address (0.0.0.0, ::).
    #[error("{0} is not a destination: it needs an address and a port other than 0")]
    NotADestination(SocketAddr),
    /// An interface given for a destination that is not an IPv4 multicast group.
    #[error("an interface is only for an IPv4 multicast group, and {0} is not one")]
    InterfaceWithoutGroup(SocketAddr),
    /// The socket could not be set up (an interface that is not a local address, …).
    #[error("cannot send to {to}: {source}")]
    Socket {
        /// The destination.
        to: SocketAddr,
        /// The system's reason.
        source: io::Error,
    },
}

/// A UDP socket sending packets to one destination, unicast or multicast, counting what it
/// sent and what failed. It never blocks: a datagram the system cannot take now fails.
#[derive(Debug)]
pub struct Sender {
    socket: UdpSocket,
    to: SocketAddr,
    sent: u64,
    failed: u64,
}

impl Sender {
    /// A sender to `to`. A multicast group is sent to with loopback on (a receiver on this
    /// machine hears it) and TTL 1 (it stays on the local network), out of `interface` (the
    /// local IPv4 address of a network interface) or the system's choice.
    ///
    /// The socket is connected, so that the system reports a unicast destination where nothing
    /// listens (`ConnectionRefused`) on a later send: counted as a failure, a hint for a
    /// user whose viewer is not running.
    pub fn new(to: SocketAddr, interface: Option<Ipv4Addr>) -> Result<Sender, SenderError> {
        if to.port() == 0 || to.ip().is_unspecified() {
            return Err(SenderError::NotADestination(to));
        }
        let group_v4 = matches!(to.ip(), IpAddr::V4(ip) if ip.is_multicast());
        if interface.is_some() && !group_v4 {
            return Err(SenderError::InterfaceWithoutGroup(to));
        }
        let fail = |source| SenderError::Socket { to, source };
        let domain = socket2::Domain::for_address(to);
        let socket =
            socket2::Socket::new(domain, socket2::Type::DGRAM, Some(socket2::Protocol::UDP))
                .map_err(fail)?;
        if group_v4 {
            socket.set_multicast_loop_v4(true).map_err(fail)?;
            socket.set_multicast_ttl_v4(1).map_err(fail)?;
            if let Some(interface) = interface {
                socket.set_multicast_if_v4(&interface).map_err(fail)?;
            }
        } else if to.is_ipv6() && to.ip().is_multicast() {
            socket.set_multicast_loop_v6(true).map_err(fail)?;
            socket.set_multicast_hops_v6(1).map_err(fail)?;
        }
        socket.set_nonblocking(true).map_err(fail)?;
        socket.connect(&to.into()).map_err(fail)?;
        Ok(Sender {
            socket: socket.into(),
            to,
            sent: 0,
            failed: 0,
        })
    }

    /// Encodes and sends one packet; a failure is counted and returned.
    pub fn send(&mut self, packet: &Packet) -> io::Result<()> {
        self.send_bytes(&encode(packet))
    }

    /// Sends one datagram as it is; a failure is counted and returned.
    pub fn send_bytes(&mut self, datagram: &[u8]) -> io::Result<()> {
        match self.socket.send(datagram) {
            Ok(_) => {
                self.sent += 1;
                Ok(())
            }
            Err(e) => {
                self.failed += 1;
                Err(e)
            }
        }
    }

    /// The destination.
    pub fn to(&self) -> SocketAddr {
        self.to
    }

    /// Datagrams sent.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// Datagrams that could not be sent.
    pub fn failed(&self) -> u64 {
        self.failed
    }
}

#[cfg(test)]
mod tests;
