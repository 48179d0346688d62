//! Waypoint tours: the waypoints are visited in order, `laps` times, and the robot stops on
//! the last; a looping tour goes on.

use easyrobots_runtime::BehaviourState;

use crate::util::*;

/// Corners of a 2 m square, in tour order.
const CORNERS: [(f64, f64); 4] = [(1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)];
const EPSILON: f64 = 0.05;
/// Slack on top of `epsilon` for "the true position came within epsilon": the tour decides on
/// the believed position, which differs from the truth by vision noise (σ = 1 mm) and by how far
/// the robot moves during the 5 ms latency plus up to one 16 ms frame at 1 m/s (21 mm).
const TOLERANCE: f64 = 0.025;

/// A tour of the square's corners, starting at (0, −1.5): off every waypoint and off every
/// edge, so each visit is a genuine arrival.
fn tour_xml(laps: u32, looping: bool) -> String {
    let waypoints: String = CORNERS
        .iter()
        .map(|(x, y)| {
            format!("    <waypoint><position>{x}</position><position>{y}</position></waypoint>\n")
        })
        .collect();
    format!(
        r#"<application name="tour" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="OmnidirectionalRobot" id="rover" positionId="vision" maxwheelrotation="2.5">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="WaypointsStrategy" id="square" epsilon="{EPSILON}" laps="{laps}" loop="{looping}" speed="1.0">
    <controlledRobot>rover</controlledRobot>
{waypoints}  </strategy>
  <simulation seed="1">
    <place entity="rover" x="0" y="-1.5" />
    <vision sensor="vision" noise="0.001" angleNoise="0.003" latency="5" />
  </simulation>
</application>
"#
    )
}

/// Which corner the true position is within `EPSILON + TOLERANCE` of, if any.
fn at_corner(p: easyrobots_core::Pose) -> Option<usize> {
    CORNERS
        .iter()
        .position(|&c| dist_to(p, c) < EPSILON + TOLERANCE)
}

/// Visits in order of arrival: an entry into a corner's circle counts once until the robot
/// leaves it.
struct Visits {
    inside: Option<usize>,
    order: Vec<usize>,
}

impl Visits {
    fn new() -> Visits {
        Visits {
            inside: None,
            order: Vec::new(),
        }
    }

    fn record(&mut self, p: easyrobots_core::Pose) {
        let now = at_corner(p);
        if let Some(c) = now {
            if self.inside != Some(c) {
                self.order.push(c);
            }
        }
        self.inside = now;
    }
}

fn state(s: &easyrobots_sim::Session) -> BehaviourState {
    s.runtime().behaviours()[0].state.clone()
}

/// Two laps of four corners: the true position visits 0, 1, 2, 3, 0, 1, 2, 3 — exactly that
/// sequence — then the tour is Finished and the robot stays on the last corner (−1, −1).
///
/// Timing by hand: at no more than 1 m/s, from outside the first corner's circle (1.118 m from
/// the start, less ε + tolerance) and then 7 times from one corner's circle to the next's
/// (2 m less 2·(ε + tolerance)), the tour cannot finish before 1.043 + 7 × 1.85 = 13.99 s; it
/// needs about 15 s, so 30 s is ample, and the robot then holds for 5 s more.
#[test]
fn a_two_lap_tour_visits_every_corner_in_order_twice_and_stops_on_the_last() {
    let mut s = session(&tour_xml(2, false));
    let robot = entity(&s, "rover");
    assert_eq!(
        at_corner(s.world().pose(robot)),
        None,
        "starts off the tour"
    );
    s.activate("square").expect("activate");
    let mut visits = Visits::new();
    let mut finished_at = None;
    s.run_until(secs(30.0), |s| {
        visits.record(s.world().pose(robot));
        if finished_at.is_none() && state(s) == BehaviourState::Finished {
            finished_at = Some((s.now(), s.world().pose(robot)));
        }
    });
    assert_eq!(visits.order, [0, 1, 2, 3, 0, 1, 2, 3]);
    let (t_done, p_done) = finished_at.expect("the tour finished within 30 s");
    assert!(t_done > secs(13.99), "finished too early, at {t_done:?}");
    assert!(
        dist_to(p_done, CORNERS[3]) < EPSILON + TOLERANCE,
        "finished {:.3} m from the last corner",
        dist_to(p_done, CORNERS[3])
    );

    // It stays put: no new visit, no drift.
    let mut drift: f64 = 0.0;
    let end = s.now() + secs(5.0);
    s.run_until(end, |s| {
        visits.record(s.world().pose(robot));
        drift = drift.max(dist(s.world().pose(robot), p_done));
    });
    assert!(drift < 0.03, "drifted {drift:.3} m after finishing");
    assert_eq!(visits.order.len(), 8);
    assert_eq!(state(&s), BehaviourState::Finished);
    let commanded = s.runtime().robot(robot).expect("a robot").twist;
    assert!(
        speed(commanded) < 1e-9 && commanded.omega.abs() < 1e-9,
        "commanded {commanded:?} after finishing"
    );
}

/// `loop="true"` ignores `laps`: over 40 s (about 4.5 laps of ~8.4 s) the robot keeps
/// visiting the corners in cyclic order, far more than one lap's four, and the tour is never
/// Finished.
#[test]
fn a_looping_tour_keeps_going() {
    let mut s = session(&tour_xml(1, true));
    let robot = entity(&s, "rover");
    s.activate("square").expect("activate");
    let mut visits = Visits::new();
    let mut ever_finished = false;
    s.run_until(secs(40.0), |s| {
        visits.record(s.world().pose(robot));
        ever_finished |= state(s) != BehaviourState::Active;
    });
    assert!(!ever_finished, "a looping tour left the Active state");
    assert!(
        visits.order.len() >= 16,
        "only {} visits in 40 s: {:?}",
        visits.order.len(),
        visits.order
    );
    for (i, &c) in visits.order.iter().enumerate() {
        assert_eq!(c, i % 4, "visit {i} out of order: {:?}", visits.order);
    }
    assert!(speed(s.world().twist(robot)) > 0.1, "not moving at the end");
}
