//! A three-wheel omnidirectional robot chases the ball with potential fields and never crosses
//! a wall.

use easyrobots_core::geometry::wrap_angle;

use crate::util::*;

/// Field 9 m × 6 m: walls at x = ±4.5, y = ±3.
pub const HALF_LENGTH: f64 = 4.5;
pub const HALF_WIDTH: f64 = 3.0;
/// The simulator's default robot body radius (no `<place radius>`), metres.
pub const ROBOT_RADIUS: f64 = 0.09;
/// Where the attraction stops: the inner field is zero closer than this to the ball's centre.
pub const STOP_RADIUS: f64 = 0.15;

/// A chase application: the seed's three-wheel robot (wheels 120° apart, β = γ, α = π/2,
/// d = 0.08 m, r = 0.03 m) attracted to the ball, pushed back by four wall half-planes.
/// `betas` are the declared axle directions of the three wheels (the correct robot has
/// β = γ = 0, 2π/3, 4π/3).
pub fn chase_xml(start: (f64, f64, f64), ball: (f64, f64), betas: [f64; 3]) -> String {
    let gammas = [0.0, 2.0943951, 4.1887902];
    let wheels: String = gammas
        .iter()
        .zip(betas)
        .map(|(g, b)| {
            format!(
                r#"    <wheel gamma="{g}" beta="{b}" alpha="1.5707963" d="0.08" radius="0.03" />
"#
            )
        })
        .collect();
    let wall = |x1: f64, y1: f64, x2: f64, y2: f64| {
        format!(
            r#"    <field xsi:type="FieldSemiPlane" angle="1.5707963" minWidth="0" maxWidth="0.4" powStart="1.5" powEnd="0">
      <dot><position>{x1}</position><position>{y1}</position></dot>
      <dot><position>{x2}</position><position>{y2}</position></dot>
    </field>
"#
        )
    };
    let (l, w) = (HALF_LENGTH, HALF_WIDTH);
    let walls = [
        wall(-l, -w, l, -w),
        wall(l, -w, l, w),
        wall(l, w, -l, w),
        wall(-l, w, -l, -w),
    ]
    .concat();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<application name="chase" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
             staleAfter="250ms" commandTimeout="500ms">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="OmnidirectionalRobot" id="striker" positionId="vision" maxwheelrotation="2.0">
    <maxspeed>1.5</maxspeed>
    <maxspeed>1.5</maxspeed>
    <maxspeed>3.0</maxspeed>
{wheels}  </entity>
  <strategy xsi:type="PotentialFieldsStrategy" id="chaseBall" period="16ms">
    <controlledRobot>striker</controlledRobot>
    <referencedEntity>ball</referencedEntity>
    <field xsi:type="FieldCircle" minWidth="1.0" maxWidth="20" powStart="-1.2" powEnd="-1.2">
      <dot><id>ball</id></dot>
    </field>
    <field xsi:type="FieldCircle" minWidth="{STOP_RADIUS}" maxWidth="0.999" powStart="-0.1" powEnd="-1.2">
      <dot><id>ball</id></dot>
    </field>
{walls}  </strategy>
  <simulation seed="7" fieldLength="{fl}" fieldWidth="{fw}">
    <place entity="striker" x="{sx}" y="{sy}" theta="{st}" />
    <place entity="ball" x="{bx}" y="{by}" />
    <vision sensor="vision" noise="0.002" angleNoise="0.005" latency="10" dropRate="0.02" />
  </simulation>
</application>
"#,
        fl = 2.0 * l,
        fw = 2.0 * w,
        sx = start.0,
        sy = start.1,
        st = start.2,
        bx = ball.0,
        by = ball.1,
    )
}

/// The correct robot's axles.
pub const CORRECT_BETAS: [f64; 3] = [0.0, 2.0943951, 4.1887902];

/// What one chase run did, from ground truth.
pub struct ChaseRun {
    pub start_distance: f64,
    pub final_distance: f64,
    /// Largest distance of the robot's centre from the straight segment start → ball.
    pub max_deviation: f64,
    /// The worst excursion beyond the wall bounds (negative: always inside).
    pub worst_excursion: f64,
    /// Largest |true speed| seen over the last second.
    pub final_speed: f64,
    /// The true heading at the start and at the end.
    pub start_heading: f64,
    pub final_heading: f64,
    /// Largest |θ − θ₀| on the way (wrapped).
    pub max_turn: f64,
}

/// Distance from point p to segment a–b.
fn segment_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0);
    (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
}

/// Runs a chase for `seconds` of simulated time. `world_xml`, when given, is the robot as it
/// really is (the simulator's kinematics), while `xml` is what the runtime believes.
pub fn run_chase(xml: &str, world_xml: Option<&str>, seconds: f64) -> ChaseRun {
    let mut s = session(xml);
    if let Some(truth) = world_xml {
        // The simulator moves the robot by the forward kinematics of the drive its World was
        // built with; build it from the true robot while the runtime keeps the declaration.
        let truth = app(truth);
        *s.world_mut() = easyrobots_sim::World::new(&truth, s.settings());
    }
    let robot = entity(&s, "striker");
    let ball = entity(&s, "ball");
    let start = s.world().pose(robot);
    let ball0 = s.world().pose(ball);
    let a = (start.x, start.y);
    let b = (ball0.x, ball0.y);
    s.activate("chaseBall").expect("activate");
    let mut max_deviation: f64 = 0.0;
    let mut worst: f64 = f64::NEG_INFINITY;
    let mut final_speed: f64 = 0.0;
    let mut max_turn: f64 = 0.0;
    let end = secs(seconds);
    let last_second = secs(seconds - 1.0);
    s.run_until(end, |s| {
        let p = s.world().pose(robot);
        max_deviation = max_deviation.max(segment_distance((p.x, p.y), a, b));
        max_turn = max_turn.max(wrap_angle(p.theta - start.theta).abs());
        let ex = p.x.abs() - (HALF_LENGTH - ROBOT_RADIUS);
        let ey = p.y.abs() - (HALF_WIDTH - ROBOT_RADIUS);
        worst = worst.max(ex).max(ey);
        if s.now() >= last_second {
            final_speed = final_speed.max(speed(s.world().twist(robot)));
        }
    });
    ChaseRun {
        start_distance: dist(start, ball0),
        final_distance: dist(s.world().pose(robot), s.world().pose(ball)),
        max_deviation,
        worst_excursion: worst,
        final_speed,
        start_heading: start.theta,
        final_heading: s.world().pose(robot).theta,
        max_turn,
    }
}

/// In open field the robot drives straight at the ball and stops just short of it.
///
/// Start (−3, −2), ball (2, 1.5): √(5² + 3.5²) = 6.10 m apart. The inner field is zero closer than 0.15 m
/// to the ball's centre and the robot touches the ball at 0.09 + 0.0215 = 0.1115 m, so it
/// ends between those: within 0.2 m. The field points at the ball from everywhere on the way
/// (the walls' 0.4 m bands are never entered: the nearest approach to a wall on the segment is
/// the start, 1 m from y = −3), so the path is the straight segment, give or take noise.
#[test]
fn the_robot_reaches_the_ball_in_open_field() {
    let xml = chase_xml((-3.0, -2.0, 0.5), (2.0, 1.5), CORRECT_BETAS);
    let run = run_chase(&xml, None, 15.0);
    assert!(
        (run.start_distance - 37.25f64.sqrt()).abs() < 1e-6,
        "start distance {}",
        run.start_distance
    );
    assert!(
        run.final_distance < 0.2,
        "ended {:.3} m from the ball's centre",
        run.final_distance
    );
    assert!(
        run.final_distance > 0.1115 - 0.005,
        "robot and ball overlap: {:.3} m apart",
        run.final_distance
    );
    assert!(run.final_distance < run.start_distance);
    assert!(
        run.max_deviation < 0.05,
        "left the straight line by {:.3} m",
        run.max_deviation
    );
    assert!(
        run.final_speed < 0.15,
        "still moving at {:.3} m/s in the last second",
        run.final_speed
    );
    assert!(run.worst_excursion <= 0.005);
    // Commanded ω is zero throughout (the fields give (vx, vy) only): the robot never turns.
    assert!(run.max_turn < 0.01, "turned by {:.3} rad", run.max_turn);
}

/// With the ball 0.2 m from the +X wall, the attraction pulls the robot towards the wall and
/// the wall half-plane pushes it back; the robot ends beside the ball without crossing.
///
/// By hand: ball at (4.3, 1). Between 0.15 m and 0.999 m from the ball the attraction is
/// m_a(r) = 0.1 + 1.1·(r − 0.15)/0.849 towards it; within 0.4 m of the wall x = 4.5 the push is
/// m_w(w) = 1.5·(1 − w/0.4) along −X. At rest they cancel, which (one radial, one along −X)
/// puts the robot level with the ball at distance r, so w = r + 0.2: m_a(r) = m_w(r + 0.2) at
/// r ≈ 0.167 m (bisection below). The robot ends ~0.167 m left of the ball, 0.367 m from the
/// wall.
#[test]
fn the_robot_reaches_a_ball_by_the_wall_and_never_crosses_it() {
    // Solve m_a(r) = m_w(r) by bisection on [0.15, 0.4]: m_a − m_w grows with r.
    let m_a = |r: f64| 0.1 + 1.1 * (r - 0.15) / (0.999 - 0.15);
    let m_w = |r: f64| 1.5 * (1.0 - (r + 0.2) / 0.4).max(0.0);
    let (mut lo, mut hi) = (0.15, 0.4);
    for _ in 0..60 {
        let mid = (lo + hi) / 2.0;
        if m_a(mid) > m_w(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let r_eq = lo;
    assert!((r_eq - 0.1673).abs() < 1e-3, "equilibrium at {r_eq}");

    let xml = chase_xml((-3.0, -2.0, 0.5), (4.3, 1.0), CORRECT_BETAS);
    let run = run_chase(&xml, None, 20.0);
    assert!(run.final_distance < run.start_distance);
    assert!(
        (run.final_distance - r_eq).abs() < 0.03,
        "ended {:.3} m from the ball, equilibrium is {r_eq:.3} m",
        run.final_distance
    );
    assert!(
        run.worst_excursion <= 0.005,
        "the robot's centre went {:.3} m past |x| ≤ 4.41 or |y| ≤ 2.91",
        run.worst_excursion
    );
}
