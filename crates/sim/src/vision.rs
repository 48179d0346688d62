//! Simulated vision: every measuring sensor (plain or global) sees its entities' ground truth
//! from the [`World`], with Gaussian noise, latency and drop-outs (SPEC §9, §12).
//!
//! Vision is pulled, not pushed: the driver asks [`Vision::next_due`] when the next capture or
//! delivery falls, steps the world to then, and calls [`Vision::poll`]. Capture and delivery are
//! separate events so that a latency delays delivery exactly, and `measured_at` stays the
//! capture time, as a real camera's timestamp does.
//!
//! All randomness comes from one seeded ChaCha8 generator, drawn in a fixed order: captures in
//! time order (ties by sensor order), entities in entity order, and for each measurement always
//! the drop draw and the three noise draws, dropped or not. So the same seed gives the same
//! measurements, and changing one sensor's drop rate does not change the noise of the others.

use std::collections::VecDeque;
use std::time::Duration;

use easyrobots_core::geometry::wrap_angle;
use easyrobots_core::model::{Application, EntityHandle, Measurement, SensorHandle, Simulation};
use easyrobots_core::Pose;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::World;

/// Position noise (standard deviation) of a sensor without a `<vision>` entry, metres.
pub const DEFAULT_NOISE_M: f64 = 0.002;
/// Heading noise (standard deviation) of a sensor without a `<vision>` entry, radians.
pub const DEFAULT_ANGLE_NOISE_RAD: f64 = 0.005;
/// Shortest capture period: nothing runs faster than 1 kHz (SPEC §2). The seed's
/// `period="0.03"` (0.03 ms) captures every millisecond.
pub const MIN_PERIOD: Duration = Duration::from_millis(1);
/// How many captures [`Vision::captures_since`] keeps: the latest ones. An observer that reads
/// after every step needs only the few of one instant.
pub const CAPTURE_LOG: usize = 256;
/// The most measurements the kept captures hold together, beyond the latest
/// [`CAPTURE_LOG_MIN`] captures: a camera over 10,000 robots keeps a few captures, not 256
/// (which would be 120 MB).
pub const CAPTURE_LOG_MEASUREMENTS: usize = 65_536;
/// Captures kept whatever their size: an observer reading after every step needs the few of
/// one instant.
pub const CAPTURE_LOG_MIN: usize = 4;

/// What one camera saw at one capture, after noise and drop-outs, in capture order: for an
/// observer that forwards simulated vision elsewhere (`sim --vision-out`).
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    /// Its sequence number: 0 for the session's first capture, then counting up.
    pub seq: u64,
    /// The sensor that captured.
    pub sensor: SensorHandle,
    /// When.
    pub at: Duration,
    /// What it saw, in entity order; a dropped entity is missing.
    pub seen: Vec<Measurement>,
}

/// One simulated camera: a measuring sensor and the entities it sees.
#[derive(Debug, Clone)]
struct Camera {
    sensor: SensorHandle,
    period: Duration,
    entities: Vec<EntityHandle>,
    noise_m: f64,
    angle_noise_rad: f64,
    latency: Duration,
    drop_rate: f64,
    next_capture: Duration,
    delivered: u64,
    dropped: u64,
}

/// A measurement captured and waiting for its latency to pass.
#[derive(Debug, Clone, Copy)]
struct Pending {
    deliver_at: Duration,
    camera: usize,
    measurement: Measurement,
}

/// Simulated vision for every measuring sensor of an application.
#[derive(Debug, Clone)]
pub struct Vision {
    rng: ChaCha8Rng,
    /// Measuring sensors, in sensor order.
    cameras: Vec<Camera>,
    /// Sensor index → camera index.
    by_sensor: Vec<Option<usize>>,
    /// Captured, not yet delivered, ordered by delivery time then capture order.
    pending: VecDeque<Pending>,
    /// The latest captures, at most [`CAPTURE_LOG`], oldest first.
    log: VecDeque<Capture>,
    /// Captures taken so far: the next one's sequence number.
    taken: u64,
    /// Measurements in `log`.
    logged: usize,
}

impl Vision {
    /// A camera for every measuring sensor (`Sensor::is_measuring`) that measures at least one
    /// entity (`Application::measured_by`), set up from its `<vision>` entry in `settings` or
    /// the defaults (noise 0.002 m, 0.005 rad, no latency, no drop-outs), with noise and
    /// drop-outs drawn from `settings.seed`. Every camera first captures at time zero, then
    /// every `period` (at least [`MIN_PERIOD`]).
    pub fn new(app: &Application, settings: &Simulation) -> Vision {
        let mut by_sensor = vec![None; app.sensors.len()];
        let mut cameras = Vec::new();
        for (h, sensor) in app.sensors.iter() {
            if !sensor.is_measuring() {
                continue;
            }
            let entry = settings.vision.iter().find(|v| v.sensor == h);
            let std_dev = |v: Option<f64>, default: f64| match v {
                Some(v) if v.is_finite() && v >= 0.0 => v,
                Some(_) => 0.0,
                None => default,
            };
            by_sensor[h.index()] = Some(cameras.len());
            cameras.push(Camera {
                sensor: h,
                period: sensor.period.max(MIN_PERIOD),
                entities: app.measured_by(h),
                noise_m: std_dev(entry.map(|e| e.noise_m), DEFAULT_NOISE_M),
                angle_noise_rad: std_dev(entry.map(|e| e.angle_noise_rad), DEFAULT_ANGLE_NOISE_RAD),
                latency: entry.map_or(Duration::ZERO, |e| e.latency),
                drop_rate: clamp_rate(entry.map_or(0.0, |e| e.drop_rate)),
                next_capture: Duration::ZERO,
                delivered: 0,
                dropped: 0,
            });
        }
        Vision {
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
            cameras,
            by_sensor,
            pending: VecDeque::new(),
            log: VecDeque::new(),
            taken: 0,
            logged: 0,
        }
    }

    /// Time of the next capture: the next time the world's true poses are needed;
    /// `Duration::MAX` when there is nothing to see.
    pub fn next_capture_at(&self) -> Duration {
        self.cameras
            .iter()
            .filter(|c| !c.entities.is_empty())
            .map(|c| c.next_capture)
            .min()
            .unwrap_or(Duration::MAX)
    }

    /// Time of the next capture or delivery, for the driver's event scheduling;
    /// `Duration::MAX` when there is nothing to see.
    pub fn next_due(&self) -> Duration {
        let capture = self.next_capture_at();
        let delivery = self.pending.front().map_or(Duration::MAX, |p| p.deliver_at);
        capture.min(delivery)
    }

    /// Captures every frame due at or before `now` (truth from `world` as it is now, plus
    /// Gaussian noise, or dropped with the drop rate) and appends to `out` every measurement
    /// whose capture time + latency <= now, in delivery order (ties in capture order, then
    /// sensor order, then entity order). `measured_at` is the capture time.
    ///
    /// The driver should step the world to [`Vision::next_due`] before polling; a late poll
    /// still captures every missed frame, each with the current truth.
    pub fn poll(&mut self, world: &World, now: Duration, out: &mut Vec<Measurement>) {
        while let Some(i) = self.next_capture(now) {
            self.capture(i, world);
        }
        while self.pending.front().is_some_and(|p| p.deliver_at <= now) {
            let p = self.pending.pop_front().expect("checked");
            self.cameras[p.camera].delivered += 1;
            out.push(p.measurement);
        }
    }

    /// Starts every camera at `t` instead of 0: cameras made for an application that replaced
    /// another mid-run capture from then on, not every frame since the start.
    pub fn start_at(&mut self, t: Duration) {
        for c in &mut self.cameras {
            c.next_capture = t;
        }
    }

    /// The camera whose capture is next, if it is due by `now` (ties: sensor order).
    fn next_capture(&self, now: Duration) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (i, c) in self.cameras.iter().enumerate() {
            if c.entities.is_empty() || c.next_capture > now {
                continue;
            }
            if best.is_none_or(|b| c.next_capture < self.cameras[b].next_capture) {
                best = Some(i);
            }
        }
        best
    }

    fn capture(&mut self, i: usize, world: &World) {
        let cam = &mut self.cameras[i];
        let at = cam.next_capture;
        cam.next_capture += cam.period;
        let deliver_at = at + cam.latency;
        // Every capture of one camera has the same latency, so its measurements go after
        // everything that is delivered no later.
        let slot = self.pending.partition_point(|p| p.deliver_at <= deliver_at);
        // The oldest entry's vector is reused once the log is full: no allocation per capture.
        let full = self.log.len() >= CAPTURE_LOG
            || (self.log.len() >= CAPTURE_LOG_MIN
                && self.logged + cam.entities.len() > CAPTURE_LOG_MEASUREMENTS);
        let mut logged = if full {
            let oldest = self.log.pop_front().expect("full");
            self.logged -= oldest.seen.len();
            oldest
        } else {
            Capture {
                seq: 0,
                sensor: cam.sensor,
                at,
                seen: Vec::with_capacity(cam.entities.len()),
            }
        };
        logged.seq = self.taken;
        logged.sensor = cam.sensor;
        logged.at = at;
        logged.seen.clear();
        self.taken += 1;
        // What is delivered later than this capture is set aside and put back after it: one
        // move per capture, not one per measurement (a swarm seen by cameras of different
        // latencies would otherwise shift the queue once per robot).
        let later = self.pending.split_off(slot);
        for &entity in &cam.entities {
            let drop: f64 = self.rng.random();
            let z: [f64; 3] = [0; 3].map(|_| self.rng.sample(StandardNormal));
            if drop < cam.drop_rate {
                cam.dropped += 1;
                continue;
            }
            let truth = world.pose(entity);
            let pose = Pose::new(
                truth.x + cam.noise_m * z[0],
                truth.y + cam.noise_m * z[1],
                wrap_angle(truth.theta + cam.angle_noise_rad * z[2]),
            );
            let measurement = Measurement {
                sensor: cam.sensor,
                entity,
                pose,
                measured_at: at,
            };
            self.pending.push_back(Pending {
                deliver_at,
                camera: i,
                measurement,
            });
            logged.seen.push(measurement);
        }
        self.pending.extend(later);
        self.logged += logged.seen.len();
        self.log.push_back(logged);
    }

    /// The captures kept (the latest [`CAPTURE_LOG`], fewer when they are large) whose sequence number is at least `seq`,
    /// oldest first. An observer keeps the next number it wants; a gap between it and the
    /// first capture returned is what it missed by reading too rarely.
    pub fn captures_since(&self, seq: u64) -> impl Iterator<Item = &Capture> {
        let skip = self.log.front().map_or(0, |c| {
            seq.saturating_sub(c.seq).min(self.log.len() as u64) as usize
        });
        self.log.range(skip..)
    }

    /// How many captures were taken so far: the sequence number of the next one.
    pub fn captures_taken(&self) -> u64 {
        self.taken
    }

    /// Changes a sensor's drop rate from now on (clamped to [0, 1]); tests use 1 to make vision
    /// stop. Ignored for a sensor that is not simulated.
    pub fn set_drop_rate(&mut self, sensor: SensorHandle, rate: f64) {
        if let Some(c) = self.camera_mut(sensor) {
            c.drop_rate = clamp_rate(rate);
        }
    }

    /// How many measurements of this sensor were dropped.
    pub fn dropped(&self, sensor: SensorHandle) -> u64 {
        self.camera(sensor).map_or(0, |c| c.dropped)
    }

    /// How many measurements of this sensor were delivered.
    pub fn delivered(&self, sensor: SensorHandle) -> u64 {
        self.camera(sensor).map_or(0, |c| c.delivered)
    }

    /// The capture period actually used for a sensor (its period, at least [`MIN_PERIOD`]).
    pub fn period(&self, sensor: SensorHandle) -> Option<Duration> {
        self.camera(sensor).map(|c| c.period)
    }

    /// The entities a sensor sees, in entity order (empty if it is not simulated).
    pub fn entities(&self, sensor: SensorHandle) -> &[EntityHandle] {
        self.camera(sensor).map_or(&[], |c| &c.entities)
    }

    fn camera(&self, sensor: SensorHandle) -> Option<&Camera> {
        let i = (*self.by_sensor.get(sensor.index())?)?;
        Some(&self.cameras[i])
    }

    fn camera_mut(&mut self, sensor: SensorHandle) -> Option<&mut Camera> {
        let i = (*self.by_sensor.get(sensor.index())?)?;
        Some(&mut self.cameras[i])
    }
}

/// A probability in [0, 1]; NaN counts as 0.
fn clamp_rate(rate: f64) -> f64 {
    if rate.is_nan() {
        0.0
    } else {
        rate.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_are_probabilities() {
        assert_eq!(clamp_rate(f64::NAN), 0.0);
        assert_eq!(clamp_rate(-1.0), 0.0);
        assert_eq!(clamp_rate(2.0), 1.0);
        assert_eq!(clamp_rate(0.25), 0.25);
    }

    #[test]
    fn no_measuring_sensor_means_nothing_due() {
        let v = Vision::new(&Application::default(), &Simulation::default());
        assert_eq!(v.next_due(), Duration::MAX);
    }
}
