//! The example runs: the Rust behaviour, named by the file, brings the robot onto a 0.5 m
//! circle round the ball and keeps it going round.

use std::time::Duration;

use easyrobots::config::load;

#[test]
fn the_robot_ends_up_circling_the_ball_at_half_a_metre() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("orbit.xml");
    let app = load(&file)
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app;
    let robot = app.entities.find("robot").unwrap();
    let ball = app.entities.find("ball").unwrap();
    let mut s = easyrobots_example_orbit::start(app).unwrap();
    let at = |s: &easyrobots::sim::Session| {
        let (b, r) = (s.world().pose(ball), s.world().pose(robot));
        ((r.x - b.x).hypot(r.y - b.y), (r.y - b.y).atan2(r.x - b.x))
    };
    s.run_until(Duration::from_secs(10), |_| {});
    let (d, a0) = at(&s);
    assert!((d - 0.5).abs() < 0.05, "{d} m from the ball after 10 s");
    // 0.6 m/s round a 0.5 m circle is 1.2 rad/s: 0.6 rad more in the next 0.5 s.
    s.run_until(Duration::from_millis(10_500), |_| {});
    let (d, a1) = at(&s);
    assert!((d - 0.5).abs() < 0.05, "{d} m from the ball after 10.5 s");
    let turned = (a1 - a0).rem_euclid(std::f64::consts::TAU);
    assert!((turned - 0.6).abs() < 0.06, "turned {turned} rad in 0.5 s");
    // It ran on its worker thread, every tick, with no failure.
    let reports = s.runtime().behaviours();
    assert_eq!(reports[0].failures, 0, "{reports:?}");
    assert!(reports[0].ticks >= 650, "{reports:?}");
}

#[test]
fn a_file_naming_a_rust_behaviour_nobody_registered_is_refused_at_activation() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("orbit.xml");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("name=\"orbit\"", "name=\"orbt\"");
    let app = easyrobots::config::parse_str(&text, &easyrobots::config::Origin::named("t.xml"))
        .unwrap()
        .app;
    let Err(e) = easyrobots_example_orbit::simulate(app, Duration::from_secs(1)) else {
        panic!("activated");
    };
    assert!(e.contains("did you mean `orbit`"), "{e}");
}
