//! From datagrams to measurements: the pure half of a receiver.
//!
//! A feed is handed one datagram's bytes and the local time it arrived, and returns the
//! measurements it yields on our clock, counting what it refuses. It opens no socket and reads
//! no clock (the thread in [`crate::net`] does both), so tests drive it with hand-made values.
//!
//! - [`SslFeed`]: decodes, maps each camera's clock onto ours ([`ClockMap`]), merges the
//!   cameras' frames of one instant as they arrive, and maps robots and the ball to entities.
//! - [`DoraemonFeed`]: parses and maps names to entities; Doraemon sends no timestamp, so a
//!   measurement is dated by its arrival.

use crate::clock::ClockMap;
use crate::{doraemon, ssl};
use easyrobots_core::geometry::Pose;
use easyrobots_core::model::{
    EntityHandle, Measurement, SensorHandle, SslObject, Team as ModelTeam, Track,
};
use easyrobots_runtime::driver::SourceCounts;
use std::collections::{BTreeMap, HashMap};
use std::time::Duration;

/// Largest camera id accepted. ssl-vision numbers its cameras from 0 and the largest SSL
/// setups use 8; each camera id keeps its own clock estimate, so the bound also bounds memory
/// against a sender that numbers every frame differently.
pub const MAX_CAMERA_ID: u32 = 31;
/// Frames of different cameras whose capture times (on our clock) are this close show the
/// same instant, and their detections of one object are merged: half a 60 Hz frame.
pub const SAME_INSTANT: Duration = Duration::from_millis(8);

/// SSL-Vision datagrams to measurements.
///
/// **Several cameras.** Each camera's frame is delivered as soon as it arrives: waiting for the
/// other cameras would add their lag to every measurement. A frame is merged ([`ssl::merge`])
/// with the latest frame of each other camera that shows the same instant ([`SAME_INSTANT`]),
/// and only the objects this frame wins are delivered. So when a more confident camera's frame
/// comes second its detection replaces the first one, and when it came first the less confident
/// one is not delivered: after each frame, the last measurement of each object is the most
/// confident detection of its instant so far. A replacement dated up to [`SAME_INSTANT`] before
/// the detection it replaces takes that one's time, so the runtime (which keeps the newest
/// measurement) does not take it for an out-of-order one.
///
/// **Heading.** `orientation` is optional on the wire. A robot detected without one keeps the
/// last heading this feed saw for it; before any, it is not delivered and counts as
/// [`SourceCounts::headless`]: a made-up heading of 0 would turn every command the robot gets.
/// The ball's pose has heading 0.
#[derive(Debug, Clone)]
pub struct SslFeed {
    sensor: SensorHandle,
    /// The entity of each object, by [`slot`]: the ball, then blue 0–15, then yellow 0–15. A
    /// flat table rather than a hash map: one frame looks every detection up twice.
    tracks: [Option<EntityHandle>; SLOTS],
    cameras: BTreeMap<u32, Camera>,
    /// Per object slot: the last heading seen.
    headings: [Option<f64>; SLOTS],
    /// Per object slot: the time and camera of the last measurement delivered.
    delivered: [Option<(Duration, u32)>; SLOTS],
    field: Option<ssl::FieldSize>,
    stats: SourceCounts,
}

/// The ball and 16 robots per team.
const SLOTS: usize = 1 + 2 * (SslObject::MAX_ROBOT as usize + 1);

/// An object's index in the feed's tables.
fn slot(o: SslObject) -> usize {
    match o {
        SslObject::Ball => 0,
        SslObject::Robot { team, number } => {
            let team = match team {
                ModelTeam::Blue => 0,
                ModelTeam::Yellow => 1,
            };
            1 + team * (SslObject::MAX_ROBOT as usize + 1) + usize::from(number)
        }
    }
}

#[derive(Debug, Clone, Default)]
struct Camera {
    clock: ClockMap,
    /// Its newest frame, with the capture time on our clock.
    latest: Option<(Duration, ssl::Detection)>,
}

impl SslFeed {
    /// A feed for `sensor` mapping the objects `tracks` names.
    pub fn new(sensor: SensorHandle, tracks: &[Track<SslObject>]) -> Self {
        let mut table = [None; SLOTS];
        for t in tracks {
            table[slot(t.object)] = Some(t.entity);
        }
        SslFeed {
            sensor,
            tracks: table,
            cameras: BTreeMap::new(),
            headings: [None; SLOTS],
            delivered: [None; SLOTS],
            field: None,
            stats: SourceCounts::default(),
        }
    }

    /// Counts, decodes and maps one datagram that arrived at `arrived` (local time).
    pub fn datagram(&mut self, bytes: &[u8], arrived: Duration) -> Vec<Measurement> {
        self.stats.datagrams += 1;
        self.stats.last_datagram = Some(arrived);
        match ssl::decode(bytes) {
            Ok(packet) => self.packet(packet, arrived),
            Err(e) => {
                match e {
                    ssl::SslError::NotFinite { .. }
                    | ssl::SslError::OutOfRange { .. }
                    | ssl::SslError::RobotId { .. } => self.stats.absurd += 1,
                    _ => self.stats.malformed += 1,
                }
                Vec::new()
            }
        }
    }

    /// Maps one decoded packet (the pure twin of [`SslFeed::datagram`], which also counts the
    /// datagram and its decoding errors).
    pub fn packet(&mut self, packet: ssl::Packet, arrived: Duration) -> Vec<Measurement> {
        if let Some(g) = packet.geometry {
            self.field = Some(g);
        }
        let Some(frame) = packet.detection else {
            return Vec::new();
        };
        if frame.camera_id > MAX_CAMERA_ID {
            self.stats.absurd += 1;
            return Vec::new();
        }
        let camera = self.cameras.entry(frame.camera_id).or_default();
        let resets = camera.clock.resets();
        let mapped = camera.clock.map(frame.t_capture_s, frame.t_sent_s, arrived);
        self.stats.clock_resets += camera.clock.resets() - resets;
        let Ok(captured) = mapped else {
            self.stats.absurd += 1;
            return Vec::new();
        };
        let tracked = |o: SslObject| self.tracks[slot(o)].is_some();
        let untracked = frame
            .balls
            .iter()
            .filter(|_| !tracked(SslObject::Ball))
            .count()
            + frame.robots.iter().filter(|r| !tracked(object(r))).count();
        self.stats.untracked += untracked as u64;

        // The frame becomes its camera's latest unless that one is newer; the merge reads the
        // frames in place.
        let camera_id = frame.camera_id;
        let newest = camera.latest.as_ref().is_none_or(|(t, _)| *t <= captured);
        let spare = if newest {
            camera.latest = Some((captured, frame));
            None
        } else {
            Some(frame)
        };
        let this = match &spare {
            Some(f) => f,
            None => {
                &self.cameras[&camera_id]
                    .latest
                    .as_ref()
                    .expect("just stored")
                    .1
            }
        };
        let others = self.cameras.iter().filter_map(|(&id, c)| match &c.latest {
            Some((t, f)) if id != camera_id && t.abs_diff(captured) <= SAME_INSTANT => Some(f),
            _ => None,
        });
        let merged = ssl::merge(std::iter::once(this).chain(others));

        let mut out = Vec::with_capacity(merged.robots.len() + 1);
        let won = |camera: u32| camera == camera_id;
        if let Some(ball) = merged.ball.filter(|b| won(b.camera_id)) {
            if let Some(entity) = self.tracks[slot(SslObject::Ball)] {
                let pose = Pose::new(ball.detection.x_m, ball.detection.y_m, 0.0);
                out.push(self.measurement(
                    slot(SslObject::Ball),
                    entity,
                    pose,
                    captured,
                    camera_id,
                ));
            }
        }
        for s in merged.robots.iter().filter(|s| won(s.camera_id)) {
            let r = s.detection;
            let k = slot(object(&r));
            let Some(entity) = self.tracks[k] else {
                continue;
            };
            let theta = match r.orientation_rad {
                Some(o) => {
                    self.headings[k] = Some(o);
                    o
                }
                None => match self.headings[k] {
                    Some(h) => h,
                    None => {
                        self.stats.headless += 1;
                        continue;
                    }
                },
            };
            let pose = Pose::new(r.x_m, r.y_m, theta);
            out.push(self.measurement(k, entity, pose, captured, camera_id));
        }
        out
    }

    fn measurement(
        &mut self,
        k: usize,
        entity: EntityHandle,
        pose: Pose,
        captured: Duration,
        camera: u32,
    ) -> Measurement {
        let measured_at = match self.delivered[k] {
            Some((prev, by))
                if by != camera && prev > captured && prev - captured <= SAME_INSTANT =>
            {
                prev
            }
            _ => captured,
        };
        let last = self.delivered[k].get_or_insert((measured_at, camera));
        if last.0 <= measured_at {
            *last = (measured_at, camera);
        }
        Measurement {
            sensor: self.sensor,
            entity,
            pose,
            measured_at,
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> SourceCounts {
        self.stats
    }

    /// The field size of the latest geometry packet, once one came.
    pub fn field(&self) -> Option<ssl::FieldSize> {
        self.field
    }
}

fn object(r: &ssl::Robot) -> SslObject {
    SslObject::Robot {
        team: match r.team {
            ssl::Team::Blue => ModelTeam::Blue,
            ssl::Team::Yellow => ModelTeam::Yellow,
        },
        // The decoder refused ids above 15, so this fits.
        number: r.id as u8,
    }
}

/// Doraemon datagrams to measurements.
///
/// Doraemon's header carries the time since the previous frame but no absolute time, so there
/// is nothing to map: a measurement is dated by its datagram's arrival, and the sensor's
/// latency, if any, is the fusion's to compensate. A found object's velocity and the camera's
/// position are not measurements and are ignored; a lost object yields nothing.
#[derive(Debug, Clone)]
pub struct DoraemonFeed {
    sensor: SensorHandle,
    tracks: HashMap<String, EntityHandle>,
    stats: SourceCounts,
}

impl DoraemonFeed {
    /// A feed for `sensor` mapping the names `tracks` gives.
    pub fn new(sensor: SensorHandle, tracks: &[Track<String>]) -> Self {
        DoraemonFeed {
            sensor,
            tracks: tracks
                .iter()
                .map(|t| (t.object.clone(), t.entity))
                .collect(),
            stats: SourceCounts::default(),
        }
    }

    /// Counts, parses and maps one datagram that arrived at `arrived` (local time).
    pub fn datagram(&mut self, bytes: &[u8], arrived: Duration) -> Vec<Measurement> {
        self.stats.datagrams += 1;
        self.stats.last_datagram = Some(arrived);
        let frame = match doraemon::parse(bytes) {
            Ok(frame) => frame,
            Err(doraemon::DoraemonError::OutOfRange { .. }) => {
                self.stats.absurd += 1;
                return Vec::new();
            }
            Err(_) => {
                self.stats.malformed += 1;
                return Vec::new();
            }
        };
        let mut out = Vec::new();
        for o in &frame.objects {
            let Some(seen) = o.seen else { continue };
            match self.tracks.get(&o.name) {
                Some(&entity) => out.push(Measurement {
                    sensor: self.sensor,
                    entity,
                    pose: Pose::new(seen.position.x_m, seen.position.y_m, seen.orientation_rad),
                    measured_at: arrived,
                }),
                None => self.stats.untracked += 1,
            }
        }
        out
    }

    /// The counters so far.
    pub fn stats(&self) -> SourceCounts {
        self.stats
    }
}

#[cfg(test)]
mod tests;
