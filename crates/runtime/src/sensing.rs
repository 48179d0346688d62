//! What the runtime believes of each entity, and the sensors that compute from other sensors.
//!
//! Every measurement is kept as the latest of its (sensor, entity) pair; an entity's believed
//! pose is the latest measurement of the sensor named by its `positionId`. Fusions and
//! predictors run on their own periods, read those latest measurements, and publish their
//! result as a measurement of their own — so fusions of fusions, and entities that follow a
//! fusion, need nothing special. Fusions run inputs-first (by depth in the sensor graph). The
//! Kalman fusion is the exception that reads more than the latest: it is handed every
//! measurement of its inputs as it arrives ([`kalman`]).
//!
//! A predicted pose keeps the measurement time of the pose it was predicted from: prediction
//! fills the gaps between measurements, it never makes a lost sensor look alive to the safety
//! rule.
//!
//! A measurement's time is the source's claim; the runtime's own time is when it arrived. A
//! measurement stamped later than its arrival is taken as measured at its arrival and counted:
//! a network camera's clock is another machine's, and a pose dated in the future would look
//! fresh for as long as that clock is ahead, keeping a robot driving on it after the camera
//! went dark. Clamping rather than refusing keeps a source whose clock runs slightly ahead
//! usable, and no pose ever looks younger than the moment we got it.

mod kalman;

use std::time::Duration;

pub use kalman::Counts as FilterCounts;

use easyrobots_core::behaviour::Observation;
use easyrobots_core::geometry::wrap_angle;
use easyrobots_core::model::{
    Application, EntityHandle, FusionMethod, Kalman, Measurement, SensorHandle, SensorKind,
};
use easyrobots_core::{Pose, Twist};

use crate::MIN_PERIOD;

/// What a sensor has delivered: a sensor's health, in numbers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SensorStats {
    /// Measurements taken in.
    pub delivered: u64,
    /// Of those, how many were stamped later than they arrived and were taken as measured at
    /// their arrival instead.
    pub future_stamped: u64,
    /// Measurements ignored because a later one of the same entity had already arrived.
    pub out_of_order: u64,
    /// Measurements refused because their pose was not finite.
    pub non_finite: u64,
    /// When the last measurement was taken in; for a fusion or a predictor, the capture time
    /// of the newest data behind its last output that was fresh (not `stale_after` old).
    pub last_delivery: Option<Duration>,
}

/// What became of one measurement.
pub(crate) struct Taken {
    /// By how much its stamp was ahead of its arrival, if it was.
    pub(crate) ahead: Option<Duration>,
}

pub(crate) struct Sensing {
    entities: usize,
    observations: Vec<Option<Observation>>,
    commanded: Vec<Option<Twist>>,
    /// Latest measurement per (sensor, entity): index sensor × entities + entity.
    latest: Vec<Option<Slot>>,
    /// Fusions and predictors, inputs first.
    computed: Vec<Computed>,
    stats: Vec<SensorStats>,
    healthy: Vec<bool>,
    /// Health changes not yet published, each with the instant it happened, in time order.
    health_changes: Vec<(SensorHandle, bool, Duration)>,
    /// The filters of the Kalman fusions.
    kalmans: Vec<KalmanFusion>,
    /// Per sensor: the Kalman fusions it feeds, with the entity each manages (indices into
    /// `kalmans`; the entity beside the index, so that finding a measurement's filters reads
    /// one short array, not every filter).
    feeds: Vec<Vec<(EntityHandle, usize)>>,
    /// Per sensor: its filter, if it is a Kalman fusion.
    kalman_of: Vec<Option<usize>>,
}

/// A Kalman fusion's filter and what it assumes of each fused sensor.
struct KalmanFusion {
    /// Per fused sensor: variances of position (m²) and heading (rad²).
    inputs: Vec<(SensorHandle, f64, f64)>,
    track: kalman::Track,
}

impl KalmanFusion {
    /// Per fused sensor: `noise²`, or else `σ₀² / confidence` (infinite, i.e. ignored, at
    /// confidence 0), for position and heading.
    fn variances(
        app: &Application,
        fused: &[SensorHandle],
        k: &Kalman,
    ) -> Vec<(SensorHandle, f64, f64)> {
        fused
            .iter()
            .enumerate()
            .map(|(i, &s)| {
                let noise = k.noise.get(i).copied().unwrap_or_default();
                let c = app.sensors[s].confidence;
                let var = |given: Option<f64>, default: f64| match given {
                    Some(n) => n * n,
                    None if c > 0.0 => default * default / c,
                    None => f64::INFINITY,
                };
                (
                    s,
                    var(noise.position_m, Kalman::DEFAULT_NOISE_M),
                    var(noise.angle_rad, Kalman::DEFAULT_ANGLE_NOISE_RAD),
                )
            })
            .collect()
    }
}

/// The latest measurement of one (sensor, entity) pair, and the velocity its measurements show.
#[derive(Clone, Copy)]
struct Slot {
    pose: Pose,
    at: Duration,
    /// When `pose` was true: `at` for a measurement, the run time for a predictor's or a
    /// Kalman fusion's estimate (whose `at` stays the age of their information).
    valid_at: Duration,
    /// From the last two measurements of different times; a predictor's is the velocity it
    /// extrapolated with, never one read off its own extrapolations.
    rate: Twist,
}

struct Computed {
    sensor: SensorHandle,
    period: Duration,
    next_run: Duration,
}

impl Sensing {
    pub(crate) fn new(app: &Application) -> Sensing {
        let n = app.entities.len();
        let mut depth = vec![None; app.sensors.len()];
        let mut computed: Vec<(usize, Computed)> = app
            .sensors
            .iter()
            .filter(|(_, s)| !s.is_measuring())
            .map(|(h, s)| {
                let c = Computed {
                    sensor: h,
                    period: s.period.max(MIN_PERIOD),
                    next_run: Duration::ZERO,
                };
                (sensor_depth(app, h, &mut depth, 0), c)
            })
            .collect();
        computed.sort_by_key(|(d, c)| (*d, c.sensor));
        let mut kalmans = Vec::new();
        let mut feeds = vec![Vec::new(); app.sensors.len()];
        let mut kalman_of = vec![None; app.sensors.len()];
        for (h, s) in app.sensors.iter() {
            if let SensorKind::Fusion(f) = &s.kind {
                if let FusionMethod::Kalman(k) = &f.method {
                    for &input in &f.fused {
                        feeds[input.index()].push((f.managed, kalmans.len()));
                    }
                    kalman_of[h.index()] = Some(kalmans.len());
                    kalmans.push(KalmanFusion {
                        inputs: KalmanFusion::variances(app, &f.fused, k),
                        track: kalman::Track::new(kalman::Params::new(k, app.safety.stale_after)),
                    });
                }
            }
        }
        Sensing {
            kalmans,
            feeds,
            kalman_of,
            entities: n,
            observations: vec![None; n],
            commanded: vec![None; n],
            latest: vec![None; n * app.sensors.len()],
            computed: computed.into_iter().map(|(_, c)| c).collect(),
            stats: vec![SensorStats::default(); app.sensors.len()],
            healthy: vec![false; app.sensors.len()],
            health_changes: Vec::new(),
        }
    }

    /// Schedules every fusion and predictor to run first at `t` (a runtime that starts late,
    /// after a new application was loaded, does not replay the past).
    pub(crate) fn start_at(&mut self, t: Duration) {
        for c in &mut self.computed {
            c.next_run = t;
        }
    }

    pub(crate) fn observation(&self, entity: EntityHandle) -> Option<Observation> {
        self.observations.get(entity.index()).copied().flatten()
    }

    pub(crate) fn healthy(&self, sensor: SensorHandle) -> bool {
        self.healthy.get(sensor.index()).copied().unwrap_or(false)
    }

    pub(crate) fn stats(&self, sensor: SensorHandle) -> Option<SensorStats> {
        self.stats.get(sensor.index()).copied()
    }

    pub(crate) fn set_commanded(&mut self, robot: EntityHandle, twist: Twist) {
        self.commanded[robot.index()] = Some(twist);
        if let Some(o) = self.observations[robot.index()].as_mut() {
            o.twist = twist;
        }
    }

    /// The latest pose a sensor gave of an entity, and its time.
    pub(crate) fn latest(
        &self,
        sensor: SensorHandle,
        entity: EntityHandle,
    ) -> Option<(Pose, Duration)> {
        self.slot(sensor, entity).map(|s| (s.pose, s.at))
    }

    fn slot(&self, sensor: SensorHandle, entity: EntityHandle) -> Option<Slot> {
        if sensor.index() * self.entities >= self.latest.len() || entity.index() >= self.entities {
            return None;
        }
        self.latest[sensor.index() * self.entities + entity.index()]
    }

    /// What a Kalman fusion's filter did with its measurements; `None` for other sensors.
    pub(crate) fn filter_counts(&self, sensor: SensorHandle) -> Option<FilterCounts> {
        let k = (*self.kalman_of.get(sensor.index())?)?;
        Some(self.kalmans[k].track.counts())
    }

    /// Records a measurement that arrived at `arrived`; appends the entities whose belief
    /// changed. The caller has checked that its handles belong to `app`. `rate` is the
    /// velocity a predictor extrapolated with; `None` estimates it from the measurements.
    pub(crate) fn measure(
        &mut self,
        app: &Application,
        m: Measurement,
        arrived: Duration,
        rate: Option<Twist>,
        changed: &mut Vec<(EntityHandle, Observation)>,
    ) -> Taken {
        self.take(app, m, arrived, rate, None, changed)
    }

    /// [`measure`](Sensing::measure), for a pose that was true at `valid_at` rather than at its
    /// `measured_at` (an estimate).
    fn take(
        &mut self,
        app: &Application,
        mut m: Measurement,
        arrived: Duration,
        rate: Option<Twist>,
        valid_at: Option<Duration>,
        changed: &mut Vec<(EntityHandle, Observation)>,
    ) -> Taken {
        let (s, e) = (m.sensor.index(), m.entity.index());
        let mut taken = Taken { ahead: None };
        if s >= app.sensors.len() || e >= self.entities {
            return taken;
        }
        let stats = &mut self.stats[s];
        if !pose_is_finite(m.pose) {
            stats.non_finite += 1;
            return taken;
        }
        if m.measured_at > arrived {
            taken.ahead = Some(m.measured_at - arrived);
            stats.future_stamped += 1;
            m.measured_at = arrived;
        }
        let computed = valid_at.is_some();
        let valid_at = valid_at.unwrap_or(m.measured_at).min(arrived);
        // A Kalman fusion takes every measurement, even one older than this sensor's latest:
        // it files it in its place in time.
        for &(managed, k) in &self.feeds[s] {
            if managed != m.entity {
                continue;
            }
            let kf = &mut self.kalmans[k];
            for &(_, var_position, var_heading) in kf.inputs.iter().filter(|i| i.0 == m.sensor) {
                let input = kalman::Input {
                    pose: m.pose,
                    at: valid_at,
                    stamp: m.measured_at,
                    var_position,
                    var_heading,
                };
                kf.track.add(input, arrived);
            }
        }
        let stats = &mut self.stats[s];
        let slot = &mut self.latest[s * self.entities + e];
        if slot.is_some_and(|p| p.at > m.measured_at) {
            stats.out_of_order += 1;
            return taken;
        }
        let estimated = rate.unwrap_or(match *slot {
            Some(p) if m.measured_at > p.at => {
                let dt = (m.measured_at - p.at).as_secs_f64();
                Twist::new(
                    (m.pose.x - p.pose.x) / dt,
                    (m.pose.y - p.pose.y) / dt,
                    wrap_angle(m.pose.theta - p.pose.theta) / dt,
                )
            }
            Some(p) => p.rate,
            None => Twist::ZERO,
        });
        *slot = Some(Slot {
            pose: m.pose,
            at: m.measured_at,
            valid_at,
            rate: estimated,
        });
        stats.delivered += 1;
        // A fusion or a predictor runs on its own period whatever its inputs do, so what tells
        // its health is the age of the data behind its output, not that it ran: a predictor
        // whose source went quiet goes unhealthy when its base is `stale_after` old, though
        // it goes on extrapolating.
        let fresh_since = if computed { m.measured_at } else { arrived };
        if arrived.saturating_sub(fresh_since) <= app.safety.stale_after {
            stats.last_delivery = Some(
                stats
                    .last_delivery
                    .map_or(fresh_since, |d| d.max(fresh_since)),
            );
            if !std::mem::replace(&mut self.healthy[s], true) {
                self.health_changes.push((m.sensor, true, arrived));
            }
        }
        if app.entities[m.entity].sensor != m.sensor {
            return taken;
        }
        let twist = self.commanded[e].unwrap_or(estimated);
        let obs = Observation {
            pose: m.pose,
            twist,
            measured_at: m.measured_at,
        };
        self.observations[e] = Some(obs);
        changed.push((m.entity, obs));
        taken
    }

    pub(crate) fn next_due(&self) -> Option<Duration> {
        self.computed.iter().map(|c| c.next_run).min()
    }

    /// Runs every fusion and predictor due at `t`, inputs first.
    pub(crate) fn run_due(
        &mut self,
        app: &Application,
        t: Duration,
        changed: &mut Vec<(EntityHandle, Observation)>,
    ) {
        for i in 0..self.computed.len() {
            if self.computed[i].next_run > t {
                continue;
            }
            let c = &mut self.computed[i];
            c.next_run += c.period;
            if c.next_run <= t {
                c.next_run = t + c.period;
            }
            let sensor = c.sensor;
            if let Some((m, rate, valid_at)) = self.compute(app, sensor, t) {
                // Computed from measurements already clamped to their arrival: never ahead.
                self.take(app, m, t, rate, Some(valid_at), changed);
            }
        }
    }

    /// A fusion's or predictor's measurement at `t`, for a predictor or a Kalman fusion the
    /// velocity it estimated with, and the instant its pose is true.
    fn compute(
        &self,
        app: &Application,
        sensor: SensorHandle,
        t: Duration,
    ) -> Option<(Measurement, Option<Twist>, Duration)> {
        match &app.sensors[sensor].kind {
            SensorKind::Fusion(f) if matches!(f.method, FusionMethod::Kalman(_)) => {
                // The filter's estimate predicted to now (what compensates the latency), dated
                // by the newest measurement it holds, so that a lost sensor still goes stale.
                let k = (*self.kalman_of.get(sensor.index())?)?;
                let e = self.kalmans[k].track.estimate(t)?;
                let m = Measurement {
                    sensor,
                    entity: f.managed,
                    pose: e.pose,
                    measured_at: e.stamp,
                };
                Some((m, Some(e.twist), t))
            }
            SensorKind::Fusion(f) => {
                let inputs = f.fused.iter().filter_map(|&s| {
                    self.latest(s, f.managed)
                        .map(|(p, at)| (p, at, app.sensors[s].confidence))
                });
                let (pose, measured_at) = match f.method {
                    FusionMethod::FirstFresh { check_threshold } => inputs
                        .map(|(p, at, _)| (p, at))
                        .find(|(_, at)| t.saturating_sub(*at) < check_threshold)?,
                    FusionMethod::Average => {
                        let fresh: Vec<(Pose, Duration, f64)> = inputs
                            .filter(|(_, at, _)| t.saturating_sub(*at) <= app.safety.stale_after)
                            .collect();
                        average(&fresh)?
                    }
                    FusionMethod::Kalman(_) => return None, // handled above
                };
                let m = Measurement {
                    sensor,
                    entity: f.managed,
                    pose,
                    measured_at,
                };
                Some((m, None, measured_at))
            }
            SensorKind::Prediction(p) => {
                // The velocity comes from measurements, never from this predictor's own
                // extrapolations (their differences lag a non-robot's true speed); a robot
                // goes where it was commanded.
                // It extrapolates from when the base pose was true (an estimate's run time, a
                // measurement's capture time) and keeps the base's age.
                let (base, at, valid_at, rate) = match p.reference {
                    Some(r) => self
                        .slot(r, p.managed)
                        .map(|s| (s.pose, s.at, s.valid_at, s.rate))?,
                    None => self.observation(p.managed).map(|o| {
                        let own = self.slot(app.entities[p.managed].sensor, p.managed);
                        let valid_at = own
                            .filter(|s| s.pose == o.pose)
                            .map_or(o.measured_at, |s| s.valid_at);
                        (o.pose, o.measured_at, valid_at, o.twist)
                    })?,
                };
                let twist = self.commanded[p.managed.index()].unwrap_or(rate);
                let dt = t.saturating_sub(valid_at).as_secs_f64();
                let pose = Pose::new(
                    base.x + twist.vx * dt,
                    base.y + twist.vy * dt,
                    wrap_angle(base.theta + twist.omega * dt),
                );
                let m = Measurement {
                    sensor,
                    entity: p.managed,
                    pose,
                    measured_at: at,
                };
                Some((m, Some(twist), t))
            }
            SensorKind::Plain | SensorKind::Global(_) => None,
        }
    }

    /// The next instant a healthy sensor goes unhealthy: just after its last delivery is
    /// `stale_after` old (the stale rule's "older than"), `epsilon` later.
    pub(crate) fn next_expiry(&self, stale_after: Duration, epsilon: Duration) -> Option<Duration> {
        self.stats
            .iter()
            .zip(&self.healthy)
            .filter(|(_, &healthy)| healthy)
            .filter_map(|(s, _)| s.last_delivery)
            .min()
            .map(|at| at + stale_after + epsilon)
    }

    /// Marks unhealthy, each at its own instant, every sensor whose last delivery is older
    /// than `stale_after` at `now`.
    pub(crate) fn expire(&mut self, now: Duration, stale_after: Duration, epsilon: Duration) {
        while let Some(at) = self
            .next_expiry(stale_after, epsilon)
            .filter(|&at| at <= now)
        {
            for i in 0..self.healthy.len() {
                let due = self.stats[i]
                    .last_delivery
                    .is_some_and(|d| d + stale_after + epsilon == at);
                if self.healthy[i] && due {
                    self.healthy[i] = false;
                    self.health_changes
                        .push((SensorHandle::from_index(i), false, at));
                }
            }
        }
    }

    /// The health changes since the last call, in time order, each with its instant.
    pub(crate) fn take_health_changes(&mut self) -> Vec<(SensorHandle, bool, Duration)> {
        std::mem::take(&mut self.health_changes)
    }
}

fn pose_is_finite(p: Pose) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.theta.is_finite()
}

/// Confidence-weighted mean of poses (headings averaged on the circle), stamped with the
/// confidence-weighted mean of their times: for an entity moving at constant velocity the
/// weighted mean of positions measured at t_i *is* its position at the weighted mean of the
/// t_i, so that is when the fused pose was true — what the stale rule, the twist estimate and
/// prediction all need. The oldest input's time made a pose fed by a lagging camera look
/// older than it is; the newest's would make it look younger.
pub(crate) fn average(inputs: &[(Pose, Duration, f64)]) -> Option<(Pose, Duration)> {
    let total: f64 = inputs.iter().map(|i| i.2).sum();
    if inputs.is_empty() || total <= 0.0 {
        return None;
    }
    let (mut x, mut y, mut s, mut c) = (0.0, 0.0, 0.0, 0.0);
    for (p, _, w) in inputs {
        x += w * p.x;
        y += w * p.y;
        s += w * p.theta.sin();
        c += w * p.theta.cos();
    }
    let oldest = inputs.iter().map(|i| i.1).min()?;
    let newest = inputs.iter().map(|i| i.1).max()?;
    // Offsets from the oldest, in nanoseconds: exact in an f64 for spans up to 104 days.
    let offset: f64 = inputs
        .iter()
        .map(|(_, at, w)| w * (*at - oldest).as_nanos() as f64)
        .sum::<f64>()
        / total;
    let at = (oldest + Duration::from_nanos(offset.round() as u64)).clamp(oldest, newest);
    Some((Pose::new(x / total, y / total, s.atan2(c)), at))
}

/// Longest chain of computed sensors below `h` (0 for measuring sensors). The loader has
/// rejected cycles; `guard` bounds the recursion anyway.
fn sensor_depth(
    app: &Application,
    h: SensorHandle,
    memo: &mut Vec<Option<usize>>,
    guard: usize,
) -> usize {
    if let Some(d) = memo[h.index()] {
        return d;
    }
    if guard > app.sensors.len() {
        return guard;
    }
    let inputs: Vec<SensorHandle> = match &app.sensors[h].kind {
        SensorKind::Fusion(f) => f.fused.clone(),
        SensorKind::Prediction(p) => p.reference.into_iter().collect(),
        SensorKind::Plain | SensorKind::Global(_) => Vec::new(),
    };
    let d = inputs
        .iter()
        .map(|&i| 1 + sensor_depth(app, i, memo, guard + 1))
        .max()
        .unwrap_or(0);
    memo[h.index()] = Some(d);
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn average_weights_by_confidence_and_averages_headings_on_the_circle() {
        let t1 = Duration::from_millis(10);
        let t2 = Duration::from_millis(20);
        // Weights 0.75 and 0.25: x = 0.75·0 + 0.25·4 = 1.
        let (p, at) = average(&[
            (Pose::new(0.0, 0.0, 3.0), t2, 0.75),
            (Pose::new(4.0, 8.0, -3.0), t1, 0.25),
        ])
        .unwrap();
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 2.0).abs() < 1e-12);
        // 3 and −3 rad straddle ±π: their mean is near π, not 0.
        assert!(p.theta.abs() > 3.0, "{}", p.theta);
        // Stamp: 0.75·20 ms + 0.25·10 ms = 17.5 ms.
        assert_eq!(at, Duration::from_micros(17_500));
        assert_eq!(average(&[]), None);
    }

    fn input() -> impl Strategy<Value = (Pose, Duration, f64)> {
        (
            -10.0..10.0f64,
            -10.0..10.0f64,
            -3.2..3.2f64,
            0..1_000u64,
            0.0..1.0f64,
        )
            .prop_map(|(x, y, theta, ms, w)| (Pose::new(x, y, theta), Duration::from_millis(ms), w))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        /// A fused pose lies within its inputs: each coordinate of the weighted mean is between
        /// the smallest and the largest input, and so is its time.
        #[test]
        fn average_lies_within_its_inputs(inputs in prop::collection::vec(input(), 1..8)) {
            let total: f64 = inputs.iter().map(|i| i.2).sum();
            prop_assume!(total > 0.0);
            let (p, at) = average(&inputs).unwrap();
            let slack = 1e-12;
            for (value, pick) in [(p.x, 0), (p.y, 1)] {
                let coord = |i: &(Pose, Duration, f64)| if pick == 0 { i.0.x } else { i.0.y };
                let lo = inputs.iter().map(coord).fold(f64::INFINITY, f64::min);
                let hi = inputs.iter().map(coord).fold(f64::NEG_INFINITY, f64::max);
                prop_assert!(value >= lo - slack && value <= hi + slack, "{value} outside [{lo}, {hi}]");
            }
            prop_assert!(p.theta.abs() <= std::f64::consts::PI);
            prop_assert!(Some(at) >= inputs.iter().map(|i| i.1).min());
            prop_assert!(Some(at) <= inputs.iter().map(|i| i.1).max());
        }
    }
}
