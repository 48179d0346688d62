//! Vision that stops: a robot whose own position goes stale is commanded to zero, and it moves
//! again when vision returns.

use std::time::Duration;

use easyrobots_core::Twist;
use easyrobots_sim::MAX_STEP;

use crate::util::*;

/// A robot touring from (−3, 0) to (3, 0) at 1 m/s: it is cruising through the whole test.
/// Vision every 16 ms with 10 ms latency and no drop-outs; behaviour every 16 ms; a robot's
/// position is stale after 250 ms; the command timeout (2 s) is out of the way.
const XML: &str = r#"<application name="blind" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
             staleAfter="250ms" commandTimeout="2s">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="OmnidirectionalRobot" id="rover" positionId="vision" maxwheelrotation="2.5">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="WaypointsStrategy" id="cross" epsilon="0.05" laps="1" speed="1.0" period="16ms">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>3</position><position>0</position></waypoint>
  </strategy>
  <simulation seed="4">
    <place entity="rover" x="-3" y="0" />
    <vision sensor="vision" noise="0.002" angleNoise="0.005" latency="10" dropRate="0" />
  </simulation>
</application>
"#;

const STALE_AFTER: Duration = Duration::from_millis(250);
const PERIOD: Duration = Duration::from_millis(16);
const VISION_PERIOD: Duration = Duration::from_millis(16);
const LATENCY: Duration = Duration::from_millis(10);

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn is_zero(t: Twist) -> bool {
    t == Twist::ZERO
}

/// Vision is cut (drop rate 1) at T = 1 s and restored at T2 = 2 s.
///
/// By hand: frames are captured every 16 ms from 0, so the last one before T is at 992 ms
/// (62 × 16), and a measurement's age counts from its capture, not its delivery. The position is
/// stale once older than 250 ms, i.e. after 1242 ms; behaviour ticks fall every 16 ms from 0,
/// so the first stale tick is 1248 ms (78 × 16), and it commands zero. The bound asked of the
/// runtime is T + staleAfter + one behaviour period = 1266 ms: no vision-period slack is needed
/// because the last frame was captured no later than T. The zero command reaches the simulated
/// motors for the next physics step, so the true velocity is zero by 1266 + 10 ms.
///
/// Restored at T2 = 2000 ms (the 2000 ms frame, 125 × 16, was already dropped): the next frame
/// is captured at 2016 ms, delivered at 2026 ms, the tick at 2032 ms finds it fresh and drives
/// again; the robot moves at the next step. Bound checked: T2 + vision period + latency +
/// behaviour period (2042 ms) for the command, + one step (2052 ms) for the motion.
#[test]
fn a_robot_without_vision_is_stopped_in_time_and_resumes_when_vision_returns() {
    let mut s = session(XML);
    let robot = entity(&s, "rover");
    let vision = sensor(&s, "vision");
    s.activate("cross").expect("activate");

    let t_cut = secs(1.0);
    s.run_until(t_cut, |_| {});
    assert!(
        (speed(s.world().twist(robot)) - 1.0).abs() < 0.02,
        "cruising at 1 m/s before the cut, got {:?}",
        s.world().twist(robot)
    );
    assert!(!is_zero(s.runtime().robot(robot).unwrap().twist));
    s.vision_mut().set_drop_rate(vision, 1.0);

    // The first instant the robot is commanded zero.
    let deadline = t_cut + STALE_AFTER + PERIOD;
    let mut stopped_at = None;
    let mut resting_by = None;
    s.run_until(deadline + MAX_STEP, |s| {
        if stopped_at.is_none() && is_zero(s.runtime().robot(robot).unwrap().twist) {
            stopped_at = Some(s.now());
        }
        if resting_by.is_none() && speed(s.world().twist(robot)) < 1e-3 {
            resting_by = Some(s.now());
        }
    });
    let stopped_at = stopped_at.expect("commanded to zero by T + staleAfter + period");
    assert!(
        stopped_at <= deadline,
        "stopped at {stopped_at:?}, after {deadline:?}"
    );
    // The last frame before the cut was captured at 992 ms; its pose is older than staleAfter
    // just after 992 + 250 = 1242 ms, and the robot is stopped then, not at the next tick.
    assert!(
        stopped_at > ms(1242) && stopped_at < ms(1242) + Duration::from_micros(1),
        "stopped at {stopped_at:?}, expected just after 1242 ms"
    );
    let resting_by = resting_by.expect("at rest by T + staleAfter + period + one step");
    assert!(resting_by <= deadline + MAX_STEP);
    assert!(s.runtime().robot(robot).unwrap().stale);

    // Blind: it stays stopped.
    let p_blind = s.world().pose(robot);
    let t_back = secs(2.0);
    let mut moved = 0.0_f64;
    s.run_until(t_back, |s| {
        assert!(is_zero(s.runtime().robot(robot).unwrap().twist));
        moved = moved.max(dist(p_blind, s.world().pose(robot)));
    });
    assert!(moved < 1e-3, "moved {moved} m while blind");

    // Vision returns.
    s.vision_mut().set_drop_rate(vision, 0.0);
    let command_by = t_back + VISION_PERIOD + LATENCY + PERIOD;
    let mut commanded_at = None;
    let mut moving_at = None;
    s.run_until(command_by + MAX_STEP, |s| {
        if commanded_at.is_none() && !is_zero(s.runtime().robot(robot).unwrap().twist) {
            commanded_at = Some(s.now());
        }
        if moving_at.is_none() && speed(s.world().twist(robot)) > 0.9 {
            moving_at = Some(s.now());
        }
    });
    let commanded_at = commanded_at.expect("commanded again once vision returns");
    assert!(
        commanded_at <= command_by,
        "commanded again at {commanded_at:?}"
    );
    assert_eq!(commanded_at, ms(2032));
    let moving_at = moving_at.expect("moving again");
    assert!(moving_at <= command_by + MAX_STEP);
    assert!(!s.runtime().robot(robot).unwrap().stale);
}
