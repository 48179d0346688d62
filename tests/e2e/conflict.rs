//! One robot, one behaviour: a second behaviour on the same robot is refused, naming both;
//! deactivating a behaviour stops its robots at once.

use std::time::Duration;

use easyrobots_core::Twist;
use easyrobots_runtime::RuntimeError;
use easyrobots_sim::MAX_STEP;

use crate::util::*;

/// Two tours that both control `rover`; `sweepLeft` drives to (−3, 0), `sweepRight` to (3, 0),
/// at 1 m/s, every 16 ms.
const XML: &str = r#"<application name="conflict" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="OmnidirectionalRobot" id="rover" positionId="vision" maxwheelrotation="2.5">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="WaypointsStrategy" id="sweepLeft" epsilon="0.05" laps="1" speed="1.0" period="16ms">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>-3</position><position>0</position></waypoint>
  </strategy>
  <strategy xsi:type="WaypointsStrategy" id="sweepRight" epsilon="0.05" laps="1" speed="1.0" period="16ms">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>3</position><position>0</position></waypoint>
  </strategy>
  <simulation seed="2">
    <place entity="rover" x="0" y="0" />
  </simulation>
</application>
"#;

const PERIOD: Duration = Duration::from_millis(16);

#[test]
fn a_second_behaviour_on_the_same_robot_is_refused_naming_both() {
    let mut s = session(XML);
    s.activate("sweepLeft").expect("the first one");
    let err = s
        .activate("sweepRight")
        .expect_err("the second behaviour on rover must be refused");
    assert!(matches!(err, RuntimeError::Conflict { .. }), "{err:?}");
    let message = err.to_string();
    for name in ["sweepLeft", "sweepRight", "rover"] {
        assert!(message.contains(name), "{message:?} does not name {name}");
    }
    // The refusal changed nothing: the first still runs, alone.
    let active: Vec<_> = s.runtime().active().collect();
    assert_eq!(active.len(), 1);
    assert_eq!(s.runtime().app().behaviours[active[0]].id, "sweepLeft");
}

#[test]
fn the_command_line_refuses_two_behaviours_on_one_robot() {
    let file = TempFile::with("conflict.xml", XML);
    let out = easyrobots([
        "sim".as_ref(),
        file.path().as_os_str(),
        "--activate".as_ref(),
        "sweepLeft".as_ref(),
        "--activate".as_ref(),
        "sweepRight".as_ref(),
        "--for".as_ref(),
        "1s".as_ref(),
    ] as [&std::ffi::OsStr; 8]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("sweepLeft") && stderr.contains("sweepRight"),
        "{}",
        describe(&out)
    );
}

/// The robot drives left at 1 m/s; at t = 1 s its behaviour is deactivated. Its commanded
/// twist is zero at once, and the zero command reaches the simulated motors before the world
/// moves again: after one physics step it is at rest and has not coasted (ideal motors). Once
/// released, the robot can be given to the other behaviour.
#[test]
fn deactivating_a_behaviour_stops_its_robot_within_one_tick() {
    let mut s = session(XML);
    let robot = entity(&s, "rover");
    s.activate("sweepLeft").expect("activate");
    s.run_until(secs(1.0), |_| {});
    assert!(
        (speed(s.world().twist(robot)) - 1.0).abs() < 0.02,
        "cruising at {:?}",
        s.world().twist(robot)
    );
    let p_off = s.world().pose(robot);
    let t_off = s.now();

    s.deactivate("sweepLeft").expect("deactivate");
    assert_eq!(
        s.runtime().robot(robot).expect("a robot").twist,
        Twist::ZERO
    );
    // The simulated motor has its zero already, before the world moves again.
    assert_eq!(s.world().command(robot), Twist::ZERO);
    assert_eq!(s.runtime().active().count(), 0);

    s.step(t_off + MAX_STEP);
    let v = s.world().twist(robot);
    assert!(
        speed(v) < 1e-3 && v.omega.abs() < 1e-3,
        "still moving at {v:?} after one step"
    );
    let deadline = t_off + PERIOD + MAX_STEP;
    s.run_until(deadline, |_| {});
    let v = s.world().twist(robot);
    assert!(
        speed(v) < 1e-3 && v.omega.abs() < 1e-3,
        "still moving at {v:?} at {:?}",
        s.now()
    );
    let p_stopped = s.world().pose(robot);
    assert!(
        dist(p_off, p_stopped) < 1e-3,
        "coasted {:.4} m",
        dist(p_off, p_stopped)
    );
    // And it stays stopped.
    s.run_until(deadline + secs(1.0), |_| {});
    assert!(dist(p_stopped, s.world().pose(robot)) < 1e-3);

    s.activate("sweepRight").expect("the robot is free again");
    s.run_until(deadline + secs(2.0), |_| {});
    assert!(
        s.world().pose(robot).x > p_stopped.x + 0.5,
        "the second behaviour drives it right"
    );
}
