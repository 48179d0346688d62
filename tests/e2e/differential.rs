//! A differential-drive robot that starts facing away from its target turns round and reaches
//! it, never moving sideways.

use easyrobots_runtime::BehaviourState;

use crate::util::*;

const TARGET: (f64, f64) = (2.0, 1.0);
const EPSILON: f64 = 0.05;
/// The tour decides on the believed position: vision noise (σ = 2 mm) and one 16 ms frame at
/// up to 0.6 m/s (10 mm) of lag.
const TOLERANCE: f64 = 0.02;

const XML: &str = r#"<application name="differential" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="BiWheeledRobot" id="tank" positionId="vision"
          robotRadius="0.06" robotWheelRadius="0.028" maxwheelrotation="0.8" />
  <strategy xsi:type="WaypointsStrategy" id="goTo" epsilon="0.05" laps="1" speed="0.6">
    <controlledRobot>tank</controlledRobot>
    <waypoint><position>2</position><position>1</position></waypoint>
  </strategy>
  <simulation seed="3">
    <place entity="tank" x="-1" y="0" theta="3.14159265" />
  </simulation>
</application>
"#;

/// From (−1, 0) facing −X (θ = π) to (2, 1), 3.16 m behind it. The robot can only drive along
/// its heading, so it must turn by about π − atan2(1, 3) ≈ 2.82 rad before it gets closer; it
/// then arrives within epsilon (+ vision tolerance) of the target and the tour finishes. At no
/// step does its true velocity have a sideways component (differential drive, no contacts).
#[test]
fn a_differential_robot_facing_away_turns_round_and_reaches_its_target() {
    let mut s = session(XML);
    let robot = entity(&s, "tank");
    let start = s.world().pose(robot);
    assert!((start.theta.abs() - std::f64::consts::PI).abs() < 1e-3);
    let start_distance = dist_to(start, TARGET);
    assert!((start_distance - 10f64.sqrt()).abs() < 1e-9);
    s.activate("goTo").expect("activate");
    let mut worst_sideways: f64 = 0.0;
    let mut closest = start_distance;
    let mut finished_at = None;
    let mut heading = start.theta;
    s.run_until(secs(20.0), |s| {
        let p = s.world().pose(robot);
        let v = s.world().twist(robot);
        // Velocity across the heading the step started with (the simulator sets a robot's
        // velocity from its heading before each step, then integrates): −vx·sin θ + vy·cos θ.
        worst_sideways = worst_sideways.max((-v.vx * heading.sin() + v.vy * heading.cos()).abs());
        heading = p.theta;
        closest = closest.min(dist_to(p, TARGET));
        if finished_at.is_none() && s.runtime().behaviours()[0].state == BehaviourState::Finished {
            finished_at = Some(p);
        }
    });
    let done = finished_at.expect("the tour finished within 20 s");
    assert!(
        dist_to(done, TARGET) < EPSILON + TOLERANCE,
        "finished {:.3} m from the target",
        dist_to(done, TARGET)
    );
    let end = s.world().pose(robot);
    assert!(
        dist_to(end, TARGET) < EPSILON + TOLERANCE,
        "ended {:.3} m from the target",
        dist_to(end, TARGET)
    );
    // It drove towards the target: its heading at the end points roughly along start → target
    // (atan2(1, 3) = 0.32 rad), not back where it started facing.
    let heading_error = easyrobots_core::geometry::wrap_angle(end.theta - 1f64.atan2(3.0));
    assert!(
        heading_error.abs() < 0.5,
        "final heading {:.3} rad",
        end.theta
    );
    assert!(
        worst_sideways < 1e-3,
        "slid sideways at {worst_sideways:.4} m/s"
    );
}
