//! The waypoint tour (SPEC §6, the seed's pseudocode in §4.3.6) as a per-robot state machine.
//!
//! Arrival without orbiting or oscillating: the robot always heads straight at its waypoint,
//! and its speed is capped so that one control period never carries it past the point where
//! the waypoint counts as reached (half of `epsilon` short of it). However long the period is
//! next to `epsilon`, the robot enters the `epsilon` circle and never overshoots it.

use std::time::Duration;

use crate::geometry::{Twist, Vec2};
use crate::model::{Dot, Waypoints};

/// Where one robot is in its tour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Progress {
    /// Index of the waypoint it is driving to.
    pub next: usize,
    /// Laps completed.
    pub laps_done: u32,
    /// Waypoints reached so far, over all laps.
    pub reached: u64,
    /// True once the last lap is done (never, when looping).
    pub finished: bool,
}

impl Progress {
    /// The state at the start of a tour: a tour of zero laps is finished before it starts.
    pub fn start(spec: &Waypoints) -> Progress {
        Progress {
            finished: !spec.looping && spec.laps == 0,
            ..Progress::default()
        }
    }

    /// Advances past reached waypoints and returns the global twist towards the current one.
    /// `robot` is the robot's position, `dot_at` resolves waypoints, `period` is the control
    /// period. An entity waypoint with no position yet holds the robot still.
    pub fn step(
        &mut self,
        spec: &Waypoints,
        robot: Vec2,
        dot_at: impl Fn(&Dot) -> Option<Vec2>,
        period: Duration,
    ) -> Twist {
        let n = spec.waypoints.len();
        // At most one full lap of advances per tick, in case several waypoints coincide.
        for _ in 0..n {
            if self.finished {
                return Twist::ZERO;
            }
            let Some(target) = dot_at(&spec.waypoints[self.next]) else {
                return Twist::ZERO;
            };
            let to_target = target - robot;
            let distance = to_target.norm();
            if distance >= spec.epsilon {
                let dt = period.as_secs_f64();
                let reach = (distance - spec.epsilon / 2.0) / dt;
                let speed = if dt > 0.0 {
                    spec.speed.min(reach)
                } else {
                    spec.speed
                };
                let v = to_target.normalized() * speed;
                return Twist::new(v.x, v.y, 0.0);
            }
            self.advance(spec);
        }
        Twist::ZERO
    }

    fn advance(&mut self, spec: &Waypoints) {
        self.reached += 1;
        self.next += 1;
        if self.next == spec.waypoints.len() {
            self.next = 0;
            if !spec.looping {
                self.laps_done += 1;
                if self.laps_done >= spec.laps {
                    // Stay on the last waypoint's index: the robot stops there.
                    self.next = spec.waypoints.len() - 1;
                    self.finished = true;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(laps: u32, looping: bool) -> Waypoints {
        Waypoints {
            epsilon: 0.1,
            laps,
            looping,
            speed: 1.0,
            waypoints: vec![
                Dot::Static(Vec2::new(1.0, 0.0)),
                Dot::Static(Vec2::new(1.0, 1.0)),
                Dot::Static(Vec2::new(0.0, 1.0)),
            ],
        }
    }

    fn statics(d: &Dot) -> Option<Vec2> {
        match d {
            Dot::Static(p) => Some(*p),
            Dot::Entity(_) => None,
        }
    }

    /// Drives a point robot that moves exactly as commanded; returns the visiting order.
    fn drive(spec: &Waypoints, period: Duration, ticks: usize) -> (Vec<usize>, Progress, Vec2) {
        let mut p = Progress::start(spec);
        let mut pos = Vec2::ZERO;
        let mut visits = Vec::new();
        for _ in 0..ticks {
            let before = p.reached;
            let v = p.step(spec, pos, statics, period);
            if p.reached > before {
                visits.push(((p.reached - 1) % spec.waypoints.len() as u64) as usize);
            }
            pos += v.linear() * period.as_secs_f64();
        }
        (visits, p, pos)
    }

    #[test]
    fn heads_straight_at_the_first_waypoint_at_speed() {
        let spec = square(1, false);
        let mut p = Progress::start(&spec);
        let v = p.step(
            &spec,
            Vec2::new(-1.0, 0.0),
            statics,
            Duration::from_millis(16),
        );
        assert_eq!(v, Twist::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn one_lap_in_order_then_stops_at_the_last() {
        let spec = square(1, false);
        let (visits, p, pos) = drive(&spec, Duration::from_millis(16), 2000);
        assert_eq!(visits, vec![0, 1, 2]);
        assert!(p.finished);
        assert!(pos.distance(Vec2::new(0.0, 1.0)) < spec.epsilon);
    }

    #[test]
    fn laps_are_counted() {
        let spec = square(3, false);
        let (visits, p, _) = drive(&spec, Duration::from_millis(16), 5000);
        assert_eq!(visits, vec![0, 1, 2, 0, 1, 2, 0, 1, 2]);
        assert_eq!(p.laps_done, 3);
    }

    #[test]
    fn looping_never_finishes() {
        let spec = square(1, true);
        let (visits, p, _) = drive(&spec, Duration::from_millis(16), 5000);
        assert!(visits.len() > 20, "{}", visits.len());
        assert!(!p.finished);
    }

    #[test]
    fn zero_laps_does_nothing() {
        let spec = square(0, false);
        let mut p = Progress::start(&spec);
        assert_eq!(
            p.step(&spec, Vec2::ZERO, statics, Duration::from_millis(16)),
            Twist::ZERO
        );
    }

    #[test]
    fn long_period_does_not_overshoot() {
        // One period at speed covers 0.5 m, five times epsilon.
        let spec = square(1, false);
        let period = Duration::from_millis(500);
        let mut p = Progress::start(&spec);
        let mut pos = Vec2::new(0.6, 0.0);
        let v = p.step(&spec, pos, statics, period);
        pos += v.linear() * 0.5;
        // 0.4 m away, 0.5 m per period at speed: capped to land epsilon/2 short, at x = 0.95.
        assert!((pos.x - 0.95).abs() < 1e-12, "{pos:?}");
        let (visits, p, _) = drive(&spec, period, 40);
        assert_eq!(visits, vec![0, 1, 2]);
        assert!(p.finished);
    }
}
