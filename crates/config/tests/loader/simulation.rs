//! `<simulation>`: body kinds, start velocities, and bodies that must fit on the field.

use easyrobots_core::model::BodyKind;
use easyrobots_core::Twist;

use crate::{app, err, ok};

const HEAD: &str = "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" />\n  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\" />\n  <entity xsi:type=\"Entity\" id=\"puck\" positionId=\"vision\" />\n  <entity xsi:type=\"Entity\" id=\"idBall\" positionId=\"vision\" />\n";

fn with_simulation(sim: &str) -> String {
    app(&format!("{HEAD}{sim}"))
}

#[test]
fn places_declare_body_kinds_and_start_velocities() {
    let l = ok(&with_simulation(
        "  <simulation>\n    <place entity=\"puck\" x=\"0\" y=\"1\" body=\"Ball\" vx=\"2\" vy=\"-1\" />\n    <place entity=\"idBall\" body=\"obstacle\" radius=\"0.2\" />\n  </simulation>\n",
    ));
    let app = &l.app;
    let sim = app.simulation.as_ref().unwrap();
    let e = |id: &str| app.entities.find(id).unwrap();
    let puck = sim.place(e("puck")).unwrap();
    assert_eq!(puck.body, Some(BodyKind::Ball));
    assert_eq!(puck.twist, Twist::new(2.0, -1.0, 0.0));
    assert_eq!(puck.pose.unwrap().to_array(), [0.0, 1.0, 0.0]);
    // Without x and y, a place declares the body only; it starts at a default spot.
    let ball = sim.place(e("idBall")).unwrap();
    assert_eq!(ball.pose, None);
    assert_eq!(sim.body_kind(app, e("idBall")), BodyKind::Obstacle);
    assert_eq!(sim.radius_m(app, e("idBall")), 0.2);
    // Undeclared: a robot is a robot, an id with "ball" in it would be a ball.
    assert_eq!(sim.body_kind(app, e("r")), BodyKind::Robot);
    assert_eq!(sim.body_kind(app, e("puck")), BodyKind::Ball);
}

#[test]
fn bodies_and_velocities_that_cannot_be_are_errors() {
    let text = with_simulation(
        "  <simulation>\n    <place entity=\"r\" x=\"0\" y=\"0\" body=\"ball\" vx=\"1\" />\n    <place entity=\"puck\" x=\"1\" y=\"0\" body=\"robot\" />\n    <place entity=\"idBall\" x=\"2\" y=\"0\" omega=\"3\" />\n  </simulation>\n",
    );
    let e = err(&text);
    let got: Vec<(&str, &str)> = e
        .errors()
        .iter()
        .map(|d| (d.message.as_str(), &text[d.span.clone()]))
        .collect();
    assert_eq!(
        got,
        vec![
            ("`r` is a robot, so its body cannot be a ball", "ball"),
            ("robot `r` cannot start moving", "1"),
            (
                "`puck` is not a robot, so its body cannot be a robot",
                "robot"
            ),
            ("ball `idBall` cannot spin", "3"),
        ]
    );
}

#[test]
fn a_start_pose_is_x_and_y_together() {
    let text = with_simulation(
        "  <simulation>\n    <place entity=\"r\" x=\"1\" />\n    <place entity=\"puck\" theta=\"1\" />\n  </simulation>\n",
    );
    let e = err(&text);
    let got: Vec<(usize, &str, &str)> = e
        .errors()
        .iter()
        .map(|d| (d.line, d.message.as_str(), &text[d.span.clone()]))
        .collect();
    assert_eq!(
        got,
        vec![
            (7, "`x` without `y`", "1"),
            (8, "`theta` without `x` and `y`", "1"),
        ]
    );
}

#[test]
fn a_body_outside_the_walls_is_located_at_its_coordinate() {
    // 6 × 4 m: walls at x = ±3, y = ±2. A robot (radius 0.09) at y = 1.95 crosses y = 2.
    let text = with_simulation(
        "  <simulation fieldLength=\"6\" fieldWidth=\"4\">\n    <place entity=\"r\" x=\"0\" y=\"1.95\" />\n    <place entity=\"puck\" x=\"-2.9\" y=\"0\" radius=\"0.1\" />\n    <place entity=\"idBall\" x=\"2.97\" y=\"-1.97\" />\n  </simulation>\n",
    );
    let e = err(&text);
    let got: Vec<(&str, &str)> = e
        .errors()
        .iter()
        .map(|d| (d.message.as_str(), &text[d.span.clone()]))
        .collect();
    // -2.9 - 0.1 = -3.0 exactly at the wall fits; 2.97 + 0.0215 = 2.9915 fits, and so does
    // -1.97 - 0.0215 = -1.9915.
    assert_eq!(got, vec![("`r` at (0, 1.95) is outside the walls", "1.95")]);
    assert_eq!(e.errors()[0].related[0].1, "the field is 6 × 4 m");
    assert_eq!(&text[e.errors()[0].related[0].0.clone()], "6");
}

#[test]
fn a_body_too_big_for_the_field_is_an_error_wherever_it_starts() {
    let text = with_simulation(
        "  <simulation fieldLength=\"3\" fieldWidth=\"2\">\n    <place entity=\"puck\" radius=\"1.01\" />\n  </simulation>\n",
    );
    let e = err(&text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    assert_eq!(
        e.errors()[0].message,
        "`puck` (radius 1.01 m) does not fit on the 3 × 2 m field"
    );
    assert_eq!(&text[e.errors()[0].span.clone()], "1.01");
}

/// `n` robots on one sensor, and a `<simulation>` if given.
fn robots(n: usize, simulation: &str) -> String {
    let mut body = String::from("  <sensor id=\"vision\" />\n");
    for i in 0..n {
        body.push_str(&format!(
            "  <entity xsi:type=\"AbstractRobot\" id=\"r{i}\" positionId=\"vision\" />\n"
        ));
    }
    body.push_str(simulation);
    app(&body)
}

#[test]
fn a_field_too_small_for_its_bodies_is_an_error_at_the_field_size() {
    // 100 robots of radius 0.09 m cover 100·π·0.09² = 2.545 m² of discs: more than a
    // 1.5 × 1.5 = 2.25 m² field, less than a 2 × 2 one.
    let text = robots(
        100,
        "  <simulation fieldLength=\"1.5\" fieldWidth=\"1.5\" />\n",
    );
    let e = err(&text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    assert_eq!(
        d.message,
        "the 1.5 × 1.5 m field is too small for its 100 bodies"
    );
    assert_eq!(d.label, "2.25 m² of field for 2.545 m² of bodies");
    assert_eq!(&text[d.span.clone()], "1.5");
    ok(&robots(
        100,
        "  <simulation fieldLength=\"2\" fieldWidth=\"2\" />\n",
    ));
}

#[test]
fn without_a_simulation_a_crowded_default_field_is_a_warning() {
    // 2200 robots cover 2200·π·0.09² = 55.98 m² > the default 9 × 6 = 54 m².
    let l = ok(&robots(2200, ""));
    assert_eq!(l.warnings.len(), 1);
    assert_eq!(
        l.warnings[0].message,
        "in simulation, the default 9 × 6 m field is too small for 2200 bodies"
    );
    assert_eq!(l.warnings[0].line, 1);
    assert!(ok(&robots(2000, "")).warnings.is_empty());
}

#[test]
fn a_field_of_a_few_hundred_metres_for_ten_thousand_robots_loads() {
    let l = ok(&robots(
        10_000,
        "  <simulation fieldLength=\"300\" fieldWidth=\"200\" />\n",
    ));
    assert_eq!(l.app.entities.len(), 10_000);
}
