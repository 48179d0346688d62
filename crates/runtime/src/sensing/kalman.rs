//! `KalmanSensorFusion`'s filter: position, heading and their rates of one entity, from the
//! measurements of several sensors.
//!
//! **Model.** Constant velocity, driven by white-noise acceleration, separately along x, along
//! y and in θ: three 2-state filters `[value, rate]`. A 6-state filter over `[x, y, θ, vx, vy,
//! ω]` with these matrices is block-diagonal — an omnidirectional robot's (or a ball's)
//! acceleration along x tells nothing of y or of its turning, and cameras measure x, y and θ
//! with independent errors — so it splits exactly into these three, and 2 × 2 algebra in
//! closed form needs no matrix library. The continuous-time noise model
//! (`Q = q·[dt³/3, dt²/2; dt²/2, dt]`, `q = acceleration² × 1 s`) is used because predicting
//! over `dt₁` then `dt₂` is then the same as over `dt₁ + dt₂`: the result does not depend on
//! how often the fusion runs or how measurements are spaced.
//!
//! **Time.** The filter runs in measurement time (a pose's capture time), never in arrival
//! time: a camera's latency is compensated by predicting the estimate from the newest
//! measurement's capture time to the instant the fusion publishes. Measurements are kept, in
//! time order, for one `staleAfter`, each with the state after it; a measurement older than
//! the newest one (a lagging camera behind a quicker one, a reordered datagram) is inserted in
//! its place and the filter is re-run from there, so the estimate is the one that the
//! measurements in time order would have given. A measurement already older than
//! `staleAfter` when it arrives, or older than all that is kept, is dropped and counted.
//!
//! **Outliers.** A measurement's position is refused when its Mahalanobis distance to the
//! prediction is beyond the χ² quantile of the `gate` probability (2 degrees of freedom), its
//! heading likewise (1 degree, on its own: a vision system that flips a robot's heading has
//! not misplaced it). After `resetAfter` refusals in a row, or when the last accepted one is
//! older than `staleAfter`, that part of the filter starts again from the measurement, so a
//! robot that was carried elsewhere is found again. The count is shared by all sensors, so one
//! sensor that is consistently wrong is refused for as long as another one agrees with the
//! filter.

use std::collections::VecDeque;
use std::time::Duration;

use easyrobots_core::geometry::wrap_angle;
use easyrobots_core::model::Kalman;
use easyrobots_core::{Pose, Twist};

/// At most this many measurements are kept for re-running (two 100 Hz cameras for over a
/// second), whatever `staleAfter` is: re-running is bounded.
const MAX_HISTORY: usize = 256;

/// 1σ of the velocity of an entity when the filter (re)starts, m/s: fast enough for a kicked
/// ball, so the first measurements decide its speed.
const START_SPEED_M_S: f64 = 5.0;
/// 1σ of the angular velocity when the filter (re)starts, rad/s.
const START_TURN_RAD_S: f64 = 10.0;

/// Smallest measurement variance used, so that a filter fed by a noise-free sensor never
/// divides by zero.
const MIN_VARIANCE: f64 = 1e-12;

/// What the filter was told in the file, turned into the numbers it uses.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Params {
    /// Process noise intensity along x and y, m²/s³.
    q_position: f64,
    /// Process noise intensity of θ, rad²/s³.
    q_heading: f64,
    /// χ² threshold of the position's Mahalanobis distance (2 degrees of freedom).
    gate_position: f64,
    /// χ² threshold of the heading's (1 degree of freedom).
    gate_heading: f64,
    reset_after: u32,
    /// How long measurements are kept, and how old the last accepted one may be.
    window: Duration,
}

impl Params {
    pub(crate) fn new(k: &Kalman, stale_after: Duration) -> Params {
        Params {
            q_position: k.acceleration * k.acceleration,
            q_heading: k.angular_acceleration * k.angular_acceleration,
            gate_position: chi_square_2(k.gate),
            gate_heading: chi_square_1(k.gate),
            reset_after: k.reset_after.max(1),
            window: stale_after,
        }
    }
}

/// One measurement as the filter takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Input {
    pub(crate) pose: Pose,
    /// When the pose was true.
    pub(crate) at: Duration,
    /// The age it gives the estimate (its `measured_at`; the same as `at` unless it is
    /// itself a prediction).
    pub(crate) stamp: Duration,
    /// Variance of x and of y, m².
    pub(crate) var_position: f64,
    /// Variance of θ, rad².
    pub(crate) var_heading: f64,
}

/// What the filter believes at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Estimate {
    pub(crate) pose: Pose,
    pub(crate) twist: Twist,
    /// The newest accepted measurement's stamp: how old the estimate's information is.
    pub(crate) stamp: Duration,
}

/// What a `KalmanSensorFusion`'s filter did with the measurements it was given.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Positions refused by the outlier gate.
    pub rejected: u64,
    /// Times the position estimate started again from a measurement: the first one, after
    /// `resetAfter` refusals in a row, or after `staleAfter` without an accepted one.
    pub restarts: u64,
    /// Measurements dropped because they arrived older than `staleAfter`, or older than every
    /// measurement still kept for re-running.
    pub too_late: u64,
}

/// One of the three filters: a value and its rate.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    value: f64,
    rate: f64,
    p00: f64,
    p01: f64,
    p11: f64,
}

impl Axis {
    fn start(value: f64, var: f64, var_rate: f64) -> Axis {
        Axis {
            value,
            rate: 0.0,
            p00: var,
            p01: 0.0,
            p11: var_rate,
        }
    }

    /// `x ← F x`, `P ← F P Fᵀ + Q(dt)`.
    fn predict(&mut self, dt: f64, q: f64) {
        self.value += self.rate * dt;
        self.p00 += dt * (2.0 * self.p01 + dt * self.p11) + q * dt * dt * dt / 3.0;
        self.p01 += dt * self.p11 + q * dt * dt / 2.0;
        self.p11 += q * dt;
    }

    /// The update by an innovation `y` of variance `s = P₀₀ + r`.
    fn update(&mut self, y: f64, s: f64) {
        let (k0, k1) = (self.p00 / s, self.p01 / s);
        self.value += k0 * y;
        self.rate += k1 * y;
        // (I − K H) P, term by term; p01 is read before it changes.
        self.p11 -= k1 * self.p01;
        self.p01 -= k0 * self.p01;
        self.p00 -= k0 * self.p00;
    }
}

/// Accepted, refused, or the start of a part of the filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    Accepted,
    Rejected,
    Started,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Outcome {
    position: Verdict,
    heading: Verdict,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct State {
    at: Duration,
    x: Axis,
    y: Axis,
    theta: Axis,
    /// When a position, and a heading, were last accepted.
    position_seen: Duration,
    heading_seen: Duration,
    position_refused: u32,
    heading_refused: u32,
    stamp: Duration,
}

impl State {
    fn start(m: &Input) -> State {
        let (vp, vh) = (m.var_position, m.var_heading);
        let v0 = START_SPEED_M_S * START_SPEED_M_S;
        State {
            at: m.at,
            x: Axis::start(m.pose.x, vp, v0),
            y: Axis::start(m.pose.y, vp, v0),
            theta: Axis::start(
                wrap_angle(m.pose.theta),
                vh,
                START_TURN_RAD_S * START_TURN_RAD_S,
            ),
            position_seen: m.at,
            heading_seen: m.at,
            position_refused: 0,
            heading_refused: 0,
            stamp: m.stamp,
        }
    }

    /// This state moved to `at` (no earlier than its own time).
    fn predicted(mut self, at: Duration, p: &Params) -> State {
        let dt = at.saturating_sub(self.at).as_secs_f64();
        self.x.predict(dt, p.q_position);
        self.y.predict(dt, p.q_position);
        self.theta.predict(dt, p.q_heading);
        self.theta.value = wrap_angle(self.theta.value);
        self.at = self.at.max(at);
        self
    }
}

/// The state after `m`, given the state before it (`None`: nothing yet).
fn step(before: Option<State>, m: &Input, p: &Params) -> (State, Outcome) {
    let Some(s) = before else {
        let started = Outcome {
            position: Verdict::Started,
            heading: Verdict::Started,
        };
        return (State::start(m), started);
    };
    let mut s = s.predicted(m.at, p);
    let fresh = State::start(m);

    let (rx, ry) = (m.var_position + s.x.p00, m.var_position + s.y.p00);
    let (ix, iy) = (m.pose.x - s.x.value, m.pose.y - s.y.value);
    let position = if m.at.saturating_sub(s.position_seen) > p.window {
        Verdict::Started
    } else if ix * ix / rx + iy * iy / ry <= p.gate_position {
        s.x.update(ix, rx);
        s.y.update(iy, ry);
        Verdict::Accepted
    } else if s.position_refused + 1 >= p.reset_after {
        Verdict::Started
    } else {
        s.position_refused += 1;
        Verdict::Rejected
    };
    match position {
        Verdict::Started => (s.x, s.y) = (fresh.x, fresh.y),
        Verdict::Accepted | Verdict::Rejected => {}
    }
    if position != Verdict::Rejected {
        s.position_refused = 0;
        s.position_seen = m.at;
    }

    let rt = m.var_heading + s.theta.p00;
    let it = wrap_angle(m.pose.theta - s.theta.value);
    let heading = if m.at.saturating_sub(s.heading_seen) > p.window {
        Verdict::Started
    } else if it * it / rt <= p.gate_heading {
        s.theta.update(it, rt);
        s.theta.value = wrap_angle(s.theta.value);
        Verdict::Accepted
    } else if s.heading_refused + 1 >= p.reset_after {
        Verdict::Started
    } else {
        s.heading_refused += 1;
        Verdict::Rejected
    };
    if heading == Verdict::Started {
        s.theta = fresh.theta;
    }
    if heading != Verdict::Rejected {
        s.heading_refused = 0;
        s.heading_seen = m.at;
    }
    if position != Verdict::Rejected || heading != Verdict::Rejected {
        s.stamp = s.stamp.max(m.stamp);
    }
    (s, Outcome { position, heading })
}

struct Entry {
    input: Input,
    after: State,
    outcome: Outcome,
}

/// The filter of one entity, with the measurements it may still have to re-run.
pub(crate) struct Track {
    params: Params,
    /// The state before the oldest kept measurement.
    base: Option<State>,
    /// Kept measurements in time order (ties: arrival order), each with the state after it.
    history: VecDeque<Entry>,
    counts: Counts,
}

impl Track {
    pub(crate) fn new(params: Params) -> Track {
        Track {
            params,
            base: None,
            history: VecDeque::new(),
            counts: Counts::default(),
        }
    }

    pub(crate) fn counts(&self) -> Counts {
        self.counts
    }

    /// Takes in a measurement that arrived at `now`.
    pub(crate) fn add(&mut self, m: Input, now: Duration) {
        let var_ok = |v: f64| v.is_finite() && v >= 0.0;
        if !var_ok(m.var_position) || !var_ok(m.var_heading) {
            return; // confidence 0: no weight, as in the average
        }
        let m = Input {
            var_position: m.var_position.max(MIN_VARIANCE),
            var_heading: m.var_heading.max(MIN_VARIANCE),
            ..m
        };
        let older_than_kept = self.base.is_some_and(|b| m.at < b.at);
        if now.saturating_sub(m.stamp) > self.params.window || older_than_kept {
            self.counts.too_late += 1;
            return;
        }
        let k = self.history.partition_point(|e| e.input.at <= m.at);
        let placeholder = Outcome {
            position: Verdict::Started,
            heading: Verdict::Started,
        };
        self.history.insert(
            k,
            Entry {
                input: m,
                after: State::start(&m),
                outcome: placeholder,
            },
        );
        let mut before = match k {
            0 => self.base,
            _ => Some(self.history[k - 1].after),
        };
        for i in k..self.history.len() {
            let e = &mut self.history[i];
            if i != k {
                tally(&mut self.counts, e.outcome, false);
            }
            let (after, outcome) = step(before, &e.input, &self.params);
            (e.after, e.outcome) = (after, outcome);
            tally(&mut self.counts, outcome, true);
            before = Some(after);
        }
        let newest = self.history.back().map_or(m.at, |e| e.input.at);
        while self.history.len() > MAX_HISTORY
            || self
                .history
                .front()
                .is_some_and(|e| e.input.at.saturating_add(self.params.window) < newest)
        {
            let e = self.history.pop_front().expect("not empty");
            self.base = Some(e.after);
        }
    }

    /// The estimate at `t`: the newest state predicted to `t`; `None` before the first
    /// measurement or once the newest accepted one is older than `staleAfter`.
    pub(crate) fn estimate(&self, t: Duration) -> Option<Estimate> {
        let s = self.history.back().map(|e| e.after).or(self.base)?;
        if t.saturating_sub(s.stamp) > self.params.window {
            return None;
        }
        let s = s.predicted(t, &self.params);
        Some(Estimate {
            pose: Pose::new(s.x.value, s.y.value, s.theta.value),
            twist: Twist::new(s.x.rate, s.y.rate, s.theta.rate),
            stamp: s.stamp,
        })
    }
}

/// Adds (or takes back) an outcome to the counts.
fn tally(c: &mut Counts, o: Outcome, add: bool) {
    let delta = |n: &mut u64, yes: bool| {
        if yes {
            *n = if add { *n + 1 } else { n.saturating_sub(1) };
        }
    };
    delta(&mut c.rejected, o.position == Verdict::Rejected);
    delta(&mut c.restarts, o.position == Verdict::Started);
}

/// The χ² quantile of probability `p` for 2 degrees of freedom, in closed form:
/// `−2 ln(1 − p)`. Infinite for `p = 1` (nothing is refused).
pub(crate) fn chi_square_2(p: f64) -> f64 {
    -2.0 * (1.0 - p.clamp(0.0, 1.0)).ln()
}

/// The χ² quantile of probability `p` for 1 degree of freedom: the square of the normal
/// quantile of `(1 + p) / 2`.
pub(crate) fn chi_square_1(p: f64) -> f64 {
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let z = normal_quantile((1.0 + p.max(0.0)) / 2.0);
    z * z
}

/// The standard normal quantile, by Acklam's rational approximation (relative error below
/// 1.2e-9), for `p` in (0, 1).
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    const LOW: f64 = 0.02425;
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    fn params() -> Params {
        Params::new(&Kalman::new(0), ms(250))
    }

    /// A measurement of (x, y, θ) at `t` ms with 1σ of 1 cm and 0.03 rad.
    fn input(x: f64, y: f64, theta: f64, t: u64) -> Input {
        Input {
            pose: Pose::new(x, y, theta),
            at: ms(t),
            stamp: ms(t),
            var_position: 1e-4,
            var_heading: 9e-4,
        }
    }

    #[test]
    fn chi_square_quantiles_match_the_tables() {
        // Table values: χ²₂(0.99) = 9.2103, χ²₁(0.99) = 6.6349, χ²₁(0.95) = 3.8415.
        assert!((chi_square_2(0.99) - 9.2103).abs() < 1e-4);
        assert!((chi_square_1(0.99) - 6.6349).abs() < 1e-4);
        assert!((chi_square_1(0.95) - 3.8415).abs() < 1e-4);
        assert_eq!(chi_square_1(1.0), f64::INFINITY);
        assert_eq!(chi_square_2(1.0), f64::INFINITY);
    }

    #[test]
    fn one_measurement_is_the_estimate_at_rest() {
        let mut k = Track::new(params());
        assert_eq!(k.estimate(ms(0)), None);
        k.add(input(1.5, -2.0, 0.7, 10), ms(10));
        let e = k.estimate(ms(10)).unwrap();
        assert_eq!(e.pose, Pose::new(1.5, -2.0, 0.7));
        assert_eq!(e.twist, Twist::ZERO);
        assert_eq!(e.stamp, ms(10));
        // Later, at zero velocity, it stays where it was.
        assert_eq!(k.estimate(ms(40)).unwrap().pose, Pose::new(1.5, -2.0, 0.7));
    }

    #[test]
    fn two_equal_sensors_at_one_instant_give_their_mean() {
        // The first starts the filter with variance r; the second has gain r / 2r = ½.
        let mut k = Track::new(params());
        k.add(input(1.0, 2.0, 3.1, 0), ms(0));
        k.add(input(1.02, 1.98, -3.1, 0), ms(0));
        let e = k.estimate(ms(0)).unwrap();
        assert!((e.pose.x - 1.01).abs() < 1e-12, "{e:?}");
        assert!((e.pose.y - 1.99).abs() < 1e-12, "{e:?}");
        // 3.1 and −3.1 are 0.083 rad apart across ±π: their mean is π.
        assert!(
            (e.pose.theta.abs() - std::f64::consts::PI).abs() < 1e-9,
            "{e:?}"
        );
    }

    #[test]
    fn unequal_variances_weigh_like_confidences() {
        // Variances r and r/3 (confidences 1/3 and 1 of the same σ): weights 1/4 and 3/4.
        let mut k = Track::new(params());
        k.add(input(0.0, 0.0, 0.0, 0), ms(0));
        let mut second = input(0.02, 0.0, 0.0, 0);
        second.var_position /= 3.0;
        k.add(second, ms(0));
        assert!((k.estimate(ms(0)).unwrap().pose.x - 0.015).abs() < 1e-12);
    }

    #[test]
    fn a_five_metre_jump_is_refused_until_it_persists() {
        let p = params();
        let mut k = Track::new(p);
        for t in 0..10 {
            k.add(input(0.0, 0.0, 0.0, t * 10), ms(t * 10));
        }
        // Position σ ≈ 1 cm: 5 m is hundreds of σ away. Refused: the estimate stays at 0.
        k.add(input(5.0, 0.0, 0.0, 100), ms(100));
        let e = k.estimate(ms(100)).unwrap();
        assert!(e.pose.x.abs() < 0.01, "{e:?}");
        assert_eq!(k.counts().rejected, 1);
        // The default resetAfter is 5: the fifth refusal in a row starts again from it.
        for t in 11..14 {
            k.add(input(5.0, 0.0, 0.0, t * 10), ms(t * 10));
            assert!(k.estimate(ms(t * 10)).unwrap().pose.x.abs() < 0.01);
        }
        assert_eq!(k.counts().rejected, 4);
        k.add(input(5.0, 0.0, 0.0, 140), ms(140));
        let e = k.estimate(ms(140)).unwrap();
        assert_eq!(e.pose.x, 5.0);
        assert_eq!(e.twist.vx, 0.0);
        assert_eq!(k.counts().restarts, 2);
    }

    #[test]
    fn an_accepted_measurement_between_outliers_resets_the_count() {
        let mut k = Track::new(params());
        for t in 0..5 {
            k.add(input(0.0, 0.0, 0.0, t * 10), ms(t * 10));
        }
        // Outlier, good, outlier … : never five in a row, never a restart.
        for t in 5..25 {
            let x = if t % 2 == 0 { 5.0 } else { 0.0 };
            k.add(input(x, 0.0, 0.0, t * 10), ms(t * 10));
        }
        assert!(k.estimate(ms(240)).unwrap().pose.x.abs() < 0.01);
        assert_eq!(k.counts().restarts, 1);
        assert_eq!(k.counts().rejected, 10);
    }

    #[test]
    fn a_late_measurement_is_filtered_in_its_place_in_time() {
        // The same four measurements, in time order and with the 20 ms one arriving last:
        // the re-run makes the estimates equal to the last bit.
        let ms_in = [input(0.0, 0.0, 0.0, 0), input(0.011, 0.0, 0.01, 10)];
        let late = input(0.019, 0.001, 0.02, 20);
        let last = input(0.031, -0.001, 0.03, 30);
        let mut ordered = Track::new(params());
        for m in ms_in.iter().chain([&late, &last]) {
            ordered.add(*m, m.at);
        }
        let mut shuffled = Track::new(params());
        for m in ms_in.iter().chain([&last]) {
            shuffled.add(*m, m.at);
        }
        shuffled.add(late, ms(45));
        assert_eq!(ordered.estimate(ms(50)), shuffled.estimate(ms(50)));
        assert_ne!(ordered.estimate(ms(50)), None);
    }

    #[test]
    fn a_measurement_older_than_stale_after_is_dropped_and_counted() {
        let mut k = Track::new(params());
        k.add(input(0.0, 0.0, 0.0, 300), ms(300));
        let before = k.estimate(ms(300));
        // Captured at 40 ms, arriving at 300 ms: 260 ms old, staleAfter is 250 ms.
        k.add(input(1.0, 0.0, 0.0, 40), ms(300));
        assert_eq!(k.estimate(ms(300)), before);
        assert_eq!(k.counts().too_late, 1);
    }

    #[test]
    fn the_estimate_at_now_is_predicted_from_the_capture_time() {
        // A target at 1 m/s along x, seen without noise every 10 ms, each pose arriving 50 ms
        // after its capture. Once the velocity has converged the estimate at the arrival of
        // the pose of t is the truth at t + 50 ms, not the pose of t.
        let mut k = Track::new(params());
        for i in 0..200u64 {
            let t = i * 10;
            k.add(input(t as f64 / 1000.0, 0.0, 0.0, t), ms(t + 50));
        }
        let e = k.estimate(ms(1990 + 50)).unwrap();
        assert!((e.pose.x - 2.04).abs() < 1e-6, "{e:?}");
        // Its information is as old as the last capture.
        assert_eq!(e.stamp, ms(1990));
    }

    #[test]
    fn the_velocity_of_a_constant_velocity_target_converges_to_its_speed() {
        // 0.5 m/s along x, −0.3 m/s along y and −0.2 rad/s, seen without noise every 10 ms; the
        // filter starts believing it still. A ramp is what the constant-velocity model
        // predicts exactly, so the estimation error obeys the filter's homogeneous error
        // dynamics and shrinks geometrically (the poles of an α-β filter with these gains lie
        // well inside the unit circle): after 300 updates it is far below 1e-6. A wrong
        // prediction or gain leaves a lasting bias instead.
        let mut k = Track::new(params());
        for i in 0..300u64 {
            let t = i * 10;
            let secs = t as f64 / 1000.0;
            k.add(input(0.5 * secs, 1.0 - 0.3 * secs, -0.2 * secs, t), ms(t));
        }
        let e = k.estimate(ms(2990)).unwrap();
        assert!((e.twist.vx - 0.5).abs() < 1e-6, "{e:?}");
        assert!((e.twist.vy + 0.3).abs() < 1e-6, "{e:?}");
        assert!((e.twist.omega + 0.2).abs() < 1e-6, "{e:?}");
        // At 2.99 s: x = 1.495, y = 1 − 0.897.
        assert!((e.pose.x - 1.495).abs() < 1e-6 && (e.pose.y - 0.103).abs() < 1e-6);
    }

    fn poses() -> impl Strategy<Value = Vec<(f64, f64, f64)>> {
        prop::collection::vec((-0.05..0.05f64, -0.05..0.05f64, -3.2..3.2f64), 2..20)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

        /// Measurements of distinct times arriving in any order (within `staleAfter`) give
        /// the estimate, and the counts, of the same measurements in time order.
        #[test]
        fn arrival_order_does_not_change_the_estimate(
            (poses, order) in poses().prop_flat_map(|p| {
                let n = p.len();
                (Just(p), Just((0..n).collect::<Vec<_>>()).prop_shuffle())
            })
        ) {
            let at = |i: usize| i as u64 * 7;
            let m = |i: usize| input(poses[i].0, poses[i].1, poses[i].2, at(i));
            let mut sorted = Track::new(params());
            let mut shuffled = Track::new(params());
            for i in 0..poses.len() {
                sorted.add(m(i), ms(200));
            }
            for &i in &order {
                shuffled.add(m(i), ms(200));
            }
            prop_assert_eq!(sorted.estimate(ms(200)), shuffled.estimate(ms(200)));
            prop_assert_eq!(sorted.counts(), shuffled.counts());
        }

        /// Whatever finite poses, times and variances come in, the estimate is finite.
        #[test]
        fn the_estimate_stays_finite(
            ms_in in prop::collection::vec(
                (-1e4..1e4f64, -1e4..1e4f64, -1e3..1e3f64, 0..2_000u64, 0.0..1e4f64),
                1..40,
            )
        ) {
            let mut k = Track::new(params());
            let mut now = 0;
            for (x, y, theta, t, var) in ms_in {
                now = now.max(t);
                let mut i = input(x, y, theta, t);
                i.var_position = var;
                i.var_heading = var;
                k.add(i, ms(now));
            }
            if let Some(e) = k.estimate(ms(now)) {
                let all = [e.pose.x, e.pose.y, e.pose.theta, e.twist.vx, e.twist.vy, e.twist.omega];
                prop_assert!(all.iter().all(|v| v.is_finite()), "{:?}", e);
                prop_assert!(e.pose.theta.abs() <= std::f64::consts::PI);
            }
        }
    }
}
