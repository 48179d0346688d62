//! `sim --vision-out`: the simulator as an SSL-Vision server. Each capture instant of the
//! simulated vision goes out as one `SSL_WrapperPacket` detection frame, with a geometry packet
//! first and then every simulated second, so that SSL tools and our own `run` can watch a
//! simulated run. The rules (which entity is which object, the timestamps) are in
//! docs/protocols.md ("Sending"); this module is the glue between the session and
//! [`easyrobots_io::ssl::server`].

use std::net::{Ipv4Addr, SocketAddr};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use easyrobots_core::model::Application;
use easyrobots_io::ssl::server::{self, Framer, Objects, Sender};
use easyrobots_io::ssl::Packet;
use easyrobots_sim::{BodyKind, Session};

use crate::report;

/// How often the geometry packet is repeated, in simulated time.
pub const GEOMETRY_EVERY: Duration = Duration::from_secs(1);

/// The command-line options.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct Args {
    /// Also send the simulated vision as SSL-Vision packets to this UDP address: a multicast
    /// group (SSL-Vision's is 224.5.23.2:10006) or a unicast address. Implies `--realtime`.
    #[arg(long = "vision-out", value_name = "ADDR:PORT", value_parser = parse_destination)]
    pub to: Option<SocketAddr>,
    /// The local IPv4 address of the network interface a multicast `--vision-out` leaves by
    /// (default: the system's choice; 127.0.0.1 keeps it on this machine).
    #[arg(long = "vision-out-interface", value_name = "IPV4", requires = "to")]
    pub interface: Option<Ipv4Addr>,
}

/// Whether to pace the run against the wall clock: as `--realtime` says when it is given,
/// else only with `--vision-out` (a viewer needs the packets at the pace of the run, not a
/// 20 s run in 50 ms).
pub fn realtime(explicit: Option<bool>, args: &Args) -> bool {
    explicit.unwrap_or(args.to.is_some())
}

/// `ADDR:PORT`: an IP address (IPv6 in brackets) and a port other than 0.
pub fn parse_destination(s: &str) -> Result<SocketAddr, String> {
    let hint = "an IP address and a port, such as 224.5.23.2:10006 or 127.0.0.1:10020";
    match s.trim().parse::<SocketAddr>() {
        Ok(a) if a.port() == 0 => Err(format!("{s:?} has port 0, which cannot be sent to")),
        Ok(a) if a.ip().is_unspecified() => Err(format!(
            "{s:?} is the unspecified address, which cannot be sent to ({hint})"
        )),
        Ok(a) => Ok(a),
        Err(_) => Err(format!("{s:?} is not ADDR:PORT ({hint})")),
    }
}

/// A running vision server: reads the session's captures after every step and sends them.
pub struct VisionOut {
    sender: Sender,
    objects: Objects,
    framer: Framer,
    /// Sensor index → the confidence its detections are sent with.
    confidence: Vec<f64>,
    geometry: Option<Packet>,
    next_geometry: Duration,
    /// Sequence number of the next capture to read.
    next_capture: u64,
    /// Captures that left the session's log before they were read.
    missed: u64,
    frames: u64,
    warned_send: bool,
    warned_range: bool,
}

impl VisionOut {
    /// Opens the socket for `--vision-out`, if it was given; a socket that cannot be set up
    /// (an interface that is not local, one given for a unicast address) is an error message.
    /// Nothing is sent before the first [`step`](VisionOut::step).
    pub fn open(args: &Args, session: &Session) -> Result<Option<VisionOut>, String> {
        let Some(to) = args.to else {
            return Ok(None);
        };
        let sender = Sender::new(to, args.interface).map_err(|e| format!("--vision-out: {e}"))?;
        let app = session.runtime().app();
        let ball = app
            .entities
            .handles()
            .find(|&h| session.world().kind(h) == BodyKind::Ball);
        let objects = Objects::new(app, ball);
        note_unsent(app, &objects);
        let (length, width) = session.world().field();
        let geometry = server::geometry(length, width);
        if geometry.is_none() {
            eprintln!(
                "warning: --vision-out: a field of {} × {} m is beyond what SSL-Vision's \
                 geometry carries; no geometry is sent",
                easyrobots_core::text::significant(length, 6),
                easyrobots_core::text::significant(width, 6)
            );
        }
        // Unix time now, plus simulated time: what a receiver compares with its own clock is
        // then right at the start, and stays right when the run is paced in real time.
        let epoch_s = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64());
        Ok(Some(VisionOut {
            sender,
            objects,
            framer: Framer::new(0, epoch_s),
            confidence: app.sensors.iter().map(|(_, s)| s.confidence).collect(),
            geometry,
            next_geometry: Duration::ZERO,
            next_capture: 0,
            missed: 0,
            frames: 0,
            warned_send: false,
            warned_range: false,
        }))
    }

    /// Sends what the session captured since the last call: the geometry when it is due,
    /// then one frame per capture instant.
    pub fn step(&mut self, s: &Session) {
        let now = s.now();
        if now >= self.next_geometry {
            if let Some(g) = self.geometry.clone() {
                self.send(&g);
            }
            self.next_geometry = now + GEOMETRY_EVERY;
        }
        let mut caps = s.vision().captures_since(self.next_capture).peekable();
        if let Some(first) = caps.peek() {
            self.missed += first.seq.saturating_sub(self.next_capture);
        }
        let mut instant: Option<Duration> = None;
        let mut seen = Vec::new();
        for c in caps {
            self.next_capture = c.seq + 1;
            if !self.objects.is_source(c.sensor) {
                continue;
            }
            if instant.is_some_and(|t| t != c.at) {
                self.frame(instant.take().expect("checked"), now, &mut seen, s);
            }
            instant = Some(c.at);
            let conf = |m: &easyrobots_core::model::Measurement| {
                self.confidence
                    .get(m.sensor.index())
                    .copied()
                    .unwrap_or(1.0)
            };
            seen.extend(c.seen.iter().map(|m| (*m, conf(m))));
        }
        if let Some(t) = instant {
            self.frame(t, now, &mut seen, s);
        }
    }

    fn frame(
        &mut self,
        at: Duration,
        now: Duration,
        seen: &mut Vec<(easyrobots_core::model::Measurement, f64)>,
        s: &Session,
    ) {
        let framed = self.framer.frame(&self.objects, at, now, seen.drain(..));
        if !framed.out_of_range.is_empty() && !self.warned_range {
            self.warned_range = true;
            let app = s.runtime().app();
            let ids = framed
                .out_of_range
                .iter()
                .map(|&h| format!("{:?}", report::short(&app.entities[h].id)));
            eprintln!(
                "warning: --vision-out: {} beyond ±{} m, where SSL-Vision's coordinates end: \
                 not sent while there",
                easyrobots_core::text::list(ids, 8),
                easyrobots_io::ssl::MAX_COORDINATE_M
            );
        }
        self.frames += 1;
        self.send(&framed.packet);
    }

    fn send(&mut self, packet: &Packet) {
        if let Err(e) = self.sender.send(packet) {
            if !self.warned_send {
                self.warned_send = true;
                let hint = if e.kind() == std::io::ErrorKind::ConnectionRefused {
                    " (nothing listens there yet?)"
                } else {
                    ""
                };
                eprintln!(
                    "warning: --vision-out: cannot send to {}: {e}{hint}; the run goes on, and \
                     further failures are counted",
                    self.sender.to()
                );
            }
        }
    }

    /// Says on stderr what was sent, and what failed.
    pub fn finish(self) {
        let (sent, failed) = (self.sender.sent(), self.sender.failed());
        let mut line = format!(
            "vision out: {} to {}, {} sent",
            easyrobots_core::text::plural(self.frames as usize, "frame"),
            self.sender.to(),
            easyrobots_core::text::plural(sent as usize, "datagram"),
        );
        if failed > 0 {
            line += &format!(", {failed} could not be sent");
        }
        if self.missed > 0 {
            // Only if more cameras captured at one instant than the session's log keeps.
            line += &format!(
                ", {} missed",
                easyrobots_core::text::plural(self.missed as usize, "capture")
            );
        }
        eprintln!("{line}");
    }
}

/// Says once which robots have no SSL object.
fn note_unsent(app: &Application, objects: &Objects) {
    let unsent = objects.unsent();
    if unsent.is_empty() {
        return;
    }
    let ids = unsent
        .iter()
        .map(|&h| format!("{:?}", report::short(&app.entities[h].id)));
    let why = if objects.from_tracks() {
        "the SslVisionClient does not track them"
    } else {
        "SSL-Vision numbers 16 robots per team, and the first 32 are blue 0-15 and yellow 0-15"
    };
    eprintln!(
        "note: --vision-out does not send {}: {why}",
        easyrobots_core::text::list(ids, 8)
    );
}
