//! Wheel kinematics and speed limits (SPEC §4).
//!
//! A robot's [`Drive`] turns a body-frame twist into wheel speeds (inverse kinematics) and wheel
//! speeds back into a twist (forward kinematics, what the simulator uses to move a robot, so a
//! wrong wheel declaration shows). [`Drive::command`] is the whole per-robot step of a tick:
//! body twist → `maxspeed` → wheel speeds → `maxwheelrotation`, with one scale factor for both
//! limits so that the direction of motion is never changed.
//!
//! The omnidirectional model is the general one of SPEC §4: each wheel has its own position
//! (γ, d), axle direction β, roller angle α and radius r. The map from twist to wheel speeds is
//! a fixed n×3 matrix, computed once at load together with its SVD pseudo-inverse.

use nalgebra::DMatrix;
use smallvec::SmallVec;

use crate::geometry::{wrap_angle, Twist};

/// Wheel speeds in rad/s, one per wheel in declaration order (inline up to four).
pub type WheelSpeeds = SmallVec<[f64; 4]>;

/// |sin α| below this makes a wheel useless (rollers parallel to the axle): a load error.
pub const MIN_SIN_ALPHA: f64 = 1e-3;

/// Singular values below this fraction of the largest count as zero in the rank check.
const RANK_TOLERANCE: f64 = 1e-6;

/// One omnidirectional wheel (SPEC §4, seed §7.1.3). Angles in radians, lengths in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheel {
    /// Angular position of the wheel centre around the centre of mass.
    pub gamma: f64,
    /// Direction of the wheel's axle; a positive speed spins about it by the right-hand rule.
    pub beta: f64,
    /// Angle of the passive rollers' axis from the axle.
    pub alpha: f64,
    /// Distance of the wheel centre from the centre of mass.
    pub d_m: f64,
    /// Wheel radius.
    pub radius_m: f64,
}

impl Wheel {
    /// The row of the inverse-kinematics matrix: φ̇ = row · (vx, vy, ω).
    fn row(&self) -> [f64; 3] {
        let k = 1.0 / (self.radius_m * self.alpha.sin());
        let ba = self.beta - self.alpha;
        [
            k * ba.cos(),
            k * ba.sin(),
            k * self.d_m * (ba - self.gamma).sin(),
        ]
    }
}

/// Why a set of wheels cannot drive a robot in every direction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// Fewer than three wheels.
    #[error("an omnidirectional robot needs at least 3 wheels, this one has {0}")]
    TooFewWheels(usize),
    /// A wheel whose rollers are parallel to its axle.
    #[error("wheel {index} has sin(alpha) = {sin_alpha:.2e}: its rollers are parallel to its axle, so it cannot drive")]
    RollersAlongAxle {
        /// Zero-based wheel index.
        index: usize,
        /// The offending sin α.
        sin_alpha: f64,
    },
    /// The wheels cannot produce every plane motion.
    #[error("the wheels can only produce a {rank}-dimensional set of motions, not every (vx, vy, omega): the wheel Jacobian has rank {rank} < 3")]
    RankDeficient {
        /// The rank found.
        rank: usize,
    },
}

/// An omnidirectional robot's wheels with the matrices derived from them.
#[derive(Debug, Clone, PartialEq)]
pub struct Omni {
    wheels: Vec<Wheel>,
    /// n rows of the inverse map.
    jacobian: Vec<[f64; 3]>,
    /// The 3×n pseudo-inverse, row-major: twist = pinv · φ̇.
    pinv: [Vec<f64>; 3],
}

impl Omni {
    /// Builds the kinematics of a set of wheels, refusing sets that cannot drive a robot in
    /// every direction.
    pub fn new(wheels: Vec<Wheel>) -> Result<Omni, KinematicsError> {
        if wheels.len() < 3 {
            return Err(KinematicsError::TooFewWheels(wheels.len()));
        }
        for (index, w) in wheels.iter().enumerate() {
            let sin_alpha = w.alpha.sin();
            if sin_alpha.abs() < MIN_SIN_ALPHA {
                return Err(KinematicsError::RollersAlongAxle { index, sin_alpha });
            }
        }
        let jacobian: Vec<[f64; 3]> = wheels.iter().map(Wheel::row).collect();
        let n = wheels.len();
        let j = DMatrix::from_fn(n, 3, |r, c| jacobian[r][c]);
        let svd = j.svd(true, true);
        let sigma_max = svd.singular_values.max();
        let rank = svd
            .singular_values
            .iter()
            .filter(|&&s| s > RANK_TOLERANCE * sigma_max)
            .count();
        if rank < 3 || !sigma_max.is_finite() {
            return Err(KinematicsError::RankDeficient { rank });
        }
        let p = svd
            .pseudo_inverse(RANK_TOLERANCE * sigma_max)
            .expect("U and V were computed");
        let pinv = [0, 1, 2].map(|r| (0..n).map(|c| p[(r, c)]).collect());
        Ok(Omni {
            wheels,
            jacobian,
            pinv,
        })
    }

    /// The wheels, in declaration order.
    pub fn wheels(&self) -> &[Wheel] {
        &self.wheels
    }

    /// Wheel speeds (rad/s) for a body-frame twist.
    pub fn inverse(&self, t: Twist) -> WheelSpeeds {
        self.jacobian
            .iter()
            .map(|r| r[0] * t.vx + r[1] * t.vy + r[2] * t.omega)
            .collect()
    }

    /// The body-frame twist that best explains the wheel speeds, in the least-squares sense.
    pub fn forward(&self, speeds: &[f64]) -> Twist {
        let dot = |row: &Vec<f64>| row.iter().zip(speeds).map(|(a, b)| a * b).sum::<f64>();
        Twist::new(dot(&self.pinv[0]), dot(&self.pinv[1]), dot(&self.pinv[2]))
    }
}

/// A differential-drive robot's geometry (`BiWheeledRobot`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Differential {
    /// Distance of each wheel from the centre (`robotRadius`), metres.
    pub track_radius_m: f64,
    /// Wheel radius (`robotWheelRadius`), metres.
    pub wheel_radius_m: f64,
}

impl Differential {
    /// How hard a differential robot turns towards a requested sideways motion: rad/s of turn
    /// per radian of heading error.
    pub const TURN_GAIN: f64 = 3.0;

    /// Below this requested speed (m/s) a differential robot does not turn towards it, so that
    /// a vanishing request near a goal does not spin the robot.
    pub const MIN_STEER_SPEED: f64 = 1e-3;

    /// The motion a differential robot makes for a requested body-frame twist: it cannot move
    /// sideways, so it turns towards the requested direction (ω gains `TURN_GAIN` × heading error)
    /// and drives forward by the part of the request along its heading, never backwards.
    pub fn achievable(&self, t: Twist) -> Twist {
        let speed = t.linear().norm();
        if speed < Self::MIN_STEER_SPEED {
            return Twist::new(0.0, 0.0, t.omega);
        }
        let error = wrap_angle(t.vy.atan2(t.vx));
        Twist::new(t.vx.max(0.0), 0.0, t.omega + Self::TURN_GAIN * error)
    }

    /// Wheel speeds [left, right] (rad/s, positive forward) for a forward speed and turn rate.
    pub fn inverse(&self, t: Twist) -> WheelSpeeds {
        let (r, big_r) = (self.wheel_radius_m, self.track_radius_m);
        smallvec::smallvec![(t.vx - t.omega * big_r) / r, (t.vx + t.omega * big_r) / r]
    }

    /// The body twist that wheel speeds [left, right] produce.
    pub fn forward(&self, speeds: &[f64]) -> Twist {
        let (r, big_r) = (self.wheel_radius_m, self.track_radius_m);
        let (l, rt) = (speeds[0], speeds[1]);
        Twist::new(r * (l + rt) / 2.0, 0.0, r * (rt - l) / (2.0 * big_r))
    }
}

/// Speed limits (SPEC §4). `None` means no limit.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Limits {
    /// Largest |vx|, |vy|, |ω| in the robot's body frame (m/s, m/s, rad/s).
    pub max_speed: Option<Twist>,
    /// Largest wheel rim speed |φ̇|·r, m/s (`maxwheelrotation`; absent or 0 means no limit).
    pub max_wheel_rim_m_s: Option<f64>,
}

/// How a robot turns a twist into motion.
#[derive(Debug, Clone, PartialEq)]
pub enum Drive {
    /// Takes plane velocities directly (on-board kinematics, or a simulator): no wheels.
    Holonomic,
    /// Three or more omnidirectional (or mecanum) wheels.
    Omni(Omni),
    /// Two wheels, differential drive.
    Differential(Differential),
}

/// The result of one robot's step from a requested twist to wheel speeds.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelCommand {
    /// The body twist the robot will make, after its drive's constraints and the limits.
    pub body: Twist,
    /// Wheel speeds (rad/s) for the achievable twist before any limit.
    pub wheels: WheelSpeeds,
    /// Wheel speeds after the limits: `wheels × scale`.
    pub limited: WheelSpeeds,
    /// The one factor, in [0, 1], that brought the worst component to its limit (1: none hit).
    pub scale: f64,
}

impl Drive {
    /// Number of wheels (0 for holonomic).
    pub fn wheel_count(&self) -> usize {
        match self {
            Drive::Holonomic => 0,
            Drive::Omni(o) => o.wheels.len(),
            Drive::Differential(_) => 2,
        }
    }

    /// Radius of each wheel in metres, in wheel order.
    pub fn wheel_radii(&self) -> WheelSpeeds {
        match self {
            Drive::Holonomic => WheelSpeeds::new(),
            Drive::Omni(o) => o.wheels.iter().map(|w| w.radius_m).collect(),
            Drive::Differential(d) => smallvec::smallvec![d.wheel_radius_m; 2],
        }
    }

    /// The largest rim speed |φ̇|·r among wheel speeds `speeds`, m/s.
    pub fn fastest_rim(&self, speeds: &[f64]) -> f64 {
        let rim = |(s, r): (&f64, f64)| (s * r).abs();
        match self {
            Drive::Holonomic => 0.0,
            Drive::Omni(o) => speeds
                .iter()
                .zip(o.wheels.iter().map(|w| w.radius_m))
                .map(rim)
                .fold(0.0, f64::max),
            Drive::Differential(d) => speeds
                .iter()
                .map(|s| (s * d.wheel_radius_m).abs())
                .fold(0.0, f64::max),
        }
    }

    /// The body twist this drive can actually make for a requested one: the request itself,
    /// except for a differential robot (see [`Differential::achievable`]).
    pub fn achievable(&self, requested: Twist) -> Twist {
        match self {
            Drive::Differential(d) => d.achievable(requested),
            Drive::Holonomic | Drive::Omni(_) => requested,
        }
    }

    /// Wheel speeds for an achievable body twist (empty for holonomic).
    pub fn inverse(&self, body: Twist) -> WheelSpeeds {
        match self {
            Drive::Holonomic => WheelSpeeds::new(),
            Drive::Omni(o) => o.inverse(body),
            Drive::Differential(d) => d.inverse(body),
        }
    }

    /// The body twist produced by wheel speeds. A holonomic robot has no wheels: `None`.
    pub fn forward(&self, speeds: &[f64]) -> Option<Twist> {
        match self {
            Drive::Holonomic => None,
            Drive::Omni(o) => Some(o.forward(speeds)),
            Drive::Differential(d) => Some(d.forward(speeds)),
        }
    }

    /// The whole per-robot step: requested body twist → what the drive can do → `maxspeed` →
    /// wheel speeds → `maxwheelrotation`, scaled as a whole by one factor.
    pub fn command(&self, requested: Twist, limits: &Limits) -> WheelCommand {
        let body = self.achievable(requested);
        let wheels = self.inverse(body);
        // Wheel speeds are linear in the twist, so the rim limit is checked on the wheel speeds
        // already scaled by the speed limit, and the two factors multiply.
        let speed = speed_scale(body, limits.max_speed);
        let rim = match limits.max_wheel_rim_m_s {
            Some(max) => limit_factor(self.fastest_rim(&wheels) * speed, max),
            None => 1.0,
        };
        let scale = speed * rim;
        let limited = wheels.iter().map(|w| w * scale).collect();
        WheelCommand {
            body: body.scaled(scale),
            wheels,
            limited,
            scale,
        }
    }
}

/// The factor that brings the worst body component within `maxspeed`.
fn speed_scale(t: Twist, max: Option<Twist>) -> f64 {
    let Some(max) = max else { return 1.0 };
    [(t.vx, max.vx), (t.vy, max.vy), (t.omega, max.omega)]
        .into_iter()
        .map(|(v, m)| limit_factor(v.abs(), m))
        .fold(1.0, f64::min)
}

fn limit_factor(value: f64, max: f64) -> f64 {
    if value > max {
        max / value
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol)
    }

    /// The seed's three-wheel robot (§7.1.3) with α = π/2 exactly, β = γ = 0, 2π/3, 4π/3.
    fn seed_three_wheel() -> Omni {
        let wheel = |g: f64| Wheel {
            gamma: g,
            beta: g,
            alpha: FRAC_PI_2,
            d_m: 0.05,
            radius_m: 0.032,
        };
        Omni::new(vec![
            wheel(0.0),
            wheel(2.0 * PI / 3.0),
            wheel(4.0 * PI / 3.0),
        ])
        .unwrap()
    }

    #[test]
    fn seed_three_wheel_inverse_matches_hand_values() {
        let o = seed_three_wheel();
        // φ̇ = (vx sin β − vy cos β − d ω) / r with r = 0.032, d = 0.05:
        // sin(2π/3)/0.032 = 27.0633, cos(2π/3)/0.032 = −15.625, d/r = 1.5625.
        assert!(close(
            &o.inverse(Twist::new(1.0, 0.0, 0.0)),
            &[0.0, 27.0633, -27.0633],
            1e-4
        ));
        assert!(close(
            &o.inverse(Twist::new(0.0, 1.0, 0.0)),
            &[-31.25, 15.625, 15.625],
            1e-9
        ));
        assert!(close(
            &o.inverse(Twist::new(0.0, 0.0, 1.0)),
            &[-1.5625; 3],
            1e-12
        ));
    }

    /// Mecanum: r = 0.5, wheels FL, FR, RR, RL at (±0.5, ±0.5), β = π/2,
    /// α = −π/4 (FL, RR), +π/4 (FR, RL).
    fn mecanum() -> Omni {
        let d = 0.5f64.hypot(0.5);
        let wheel = |x: f64, y: f64, alpha: f64| Wheel {
            gamma: y.atan2(x),
            beta: FRAC_PI_2,
            alpha,
            d_m: d,
            radius_m: 0.5,
        };
        Omni::new(vec![
            wheel(0.5, 0.5, -FRAC_PI_4),
            wheel(0.5, -0.5, FRAC_PI_4),
            wheel(-0.5, -0.5, -FRAC_PI_4),
            wheel(-0.5, 0.5, FRAC_PI_4),
        ])
        .unwrap()
    }

    #[test]
    fn mecanum_inverse_matches_hand_values() {
        let m = mecanum();
        assert!(close(
            &m.inverse(Twist::new(1.0, 0.0, 0.0)),
            &[2.0, 2.0, 2.0, 2.0],
            1e-9
        ));
        assert!(close(
            &m.inverse(Twist::new(0.0, 1.0, 0.0)),
            &[-2.0, 2.0, -2.0, 2.0],
            1e-9
        ));
        assert!(close(
            &m.inverse(Twist::new(0.0, 0.0, 1.0)),
            &[-2.0, 2.0, 2.0, -2.0],
            1e-9
        ));
    }

    #[test]
    fn mecanum_with_equal_roller_signs_is_rank_deficient() {
        let d = 0.5f64.hypot(0.5);
        let wheel = |x: f64, y: f64| Wheel {
            gamma: y.atan2(x),
            beta: FRAC_PI_2,
            alpha: FRAC_PI_4,
            d_m: d,
            radius_m: 0.5,
        };
        let e = Omni::new(vec![
            wheel(0.5, 0.5),
            wheel(0.5, -0.5),
            wheel(-0.5, -0.5),
            wheel(-0.5, 0.5),
        ]);
        assert_eq!(e, Err(KinematicsError::RankDeficient { rank: 2 }));
    }

    #[test]
    fn rollers_along_axle_and_too_few_wheels_are_refused() {
        let w = Wheel {
            gamma: 0.0,
            beta: 0.0,
            alpha: 0.0,
            d_m: 0.1,
            radius_m: 0.03,
        };
        assert_eq!(Omni::new(vec![w; 2]), Err(KinematicsError::TooFewWheels(2)));
        let good = Wheel {
            alpha: FRAC_PI_2,
            ..w
        };
        let e = Omni::new(vec![good, w, good]).unwrap_err();
        assert!(matches!(
            e,
            KinematicsError::RollersAlongAxle { index: 1, .. }
        ));
    }

    #[test]
    fn forward_of_seed_wheels_recovers_the_twist() {
        let o = seed_three_wheel();
        // Every wheel at −1.5625 rad/s is a pure +1 rad/s rotation.
        let t = o.forward(&[-1.5625; 3]);
        assert!((t.vx).abs() < 1e-9 && (t.vy).abs() < 1e-9 && (t.omega - 1.0).abs() < 1e-9);
    }

    #[test]
    fn differential_wheels_by_hand() {
        let d = Differential {
            track_radius_m: 0.1,
            wheel_radius_m: 0.032,
        };
        // v = 0.5, ω = 1: left = (0.5 − 0.1)/0.032 = 12.5, right = (0.5 + 0.1)/0.032 = 18.75.
        let w = d.inverse(Twist::new(0.5, 0.0, 1.0));
        assert!(close(&w, &[12.5, 18.75], 1e-9));
        let t = d.forward(&w);
        assert!((t.vx - 0.5).abs() < 1e-12 && (t.omega - 1.0).abs() < 1e-12);
    }

    #[test]
    fn differential_turns_towards_sideways_requests_without_reversing() {
        let d = Differential {
            track_radius_m: 0.1,
            wheel_radius_m: 0.032,
        };
        // Straight left: no forward part, turn at gain × π/2.
        let t = d.achievable(Twist::new(0.0, 1.0, 0.0));
        assert_eq!(t.vx, 0.0);
        assert!((t.omega - Differential::TURN_GAIN * FRAC_PI_2).abs() < 1e-12);
        // Behind: turn in place, never drive backwards.
        let t = d.achievable(Twist::new(-1.0, -0.1, 0.0));
        assert_eq!(t.vx, 0.0);
        assert!(t.omega < 0.0);
    }

    #[test]
    fn one_scale_for_both_limits() {
        let o = seed_three_wheel();
        let limits = Limits {
            max_speed: Some(Twist::new(0.5, 0.7, 1.5)),
            max_wheel_rim_m_s: Some(0.4),
        };
        // (1, 0, 0): maxspeed gives 0.5; wheels then 13.5316 rad/s × 0.032 = 0.43301 m/s rim,
        // over 0.4 by 0.4/0.43301 = 0.92376; total 0.46188.
        let c = Drive::Omni(o).command(Twist::new(1.0, 0.0, 0.0), &limits);
        assert!((c.scale - 0.5 * 0.4 / (0.5 * (3f64.sqrt() / 2.0))).abs() < 1e-9);
        assert!((c.scale - 0.461_880).abs() < 1e-6);
        assert!(close(&c.wheels, &[0.0, 27.0633, -27.0633], 1e-4));
        assert!((c.body.vx - c.scale).abs() < 1e-12 && c.body.vy == 0.0);
    }

    #[test]
    fn holonomic_only_applies_maxspeed() {
        let limits = Limits {
            max_speed: Some(Twist::new(1.0, 1.0, 1.0)),
            max_wheel_rim_m_s: Some(0.1),
        };
        let c = Drive::Holonomic.command(Twist::new(2.0, 1.0, 0.0), &limits);
        assert_eq!(c.scale, 0.5);
        assert!(c.wheels.is_empty());
        assert_eq!(c.body, Twist::new(1.0, 0.5, 0.0));
    }
}
