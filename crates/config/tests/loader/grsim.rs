//! `GrSimController` and `<physicalRobot xsi:type="GrSimRobot">`: what loads, the defaults,
//! and each error as a user reads it (message, the text under the label, the help).

use easyrobots_core::model::{ControllerKind, GrSimMode, GrSimProtocol, PhysicalRobot, SimTeam};

use crate::{app, err, ok};

const VISION: &str = "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" period=\"16\" />\n";

/// grSim's default robot (SPEC §8): γ = 60°, 135°, 225°, 300°, β = γ + π, α = π/2.
fn four_wheels() -> String {
    [60.0f64, 135.0, 225.0, 300.0]
        .iter()
        .map(|g| {
            let g = g.to_radians();
            format!(
                "    <wheel alpha=\"1.5707963\" beta=\"{}\" gamma=\"{g}\" d=\"0.09\" radius=\"0.027\" />\n",
                g + std::f64::consts::PI
            )
        })
        .collect()
}

fn robot(id: &str, physical: &str, wheels: &str) -> String {
    format!("  <entity xsi:type=\"AbstractRobot\" id=\"{id}\" positionId=\"vision\">\n    {physical}\n{wheels}  </entity>\n")
}

fn grsim_robot(controller: &str, team: &str, robot_id: &str, mode: &str) -> String {
    format!("<physicalRobot xsi:type=\"GrSimRobot\" physicalControllerId=\"{controller}\" team=\"{team}\" robot=\"{robot_id}\" mode=\"{mode}\" />")
}

const GRSIM: &str = "  <physicalController xsi:type=\"GrSimController\" id=\"gr\" />\n";

#[test]
fn a_grsim_controller_and_its_robots_load_with_the_defaults() {
    let l = ok(&app(&format!(
        "{VISION}{GRSIM}  <physicalController xsi:type=\"GrSimController\" id=\"sim\" address=\"10.0.0.7\" port=\"10401\" protocol=\"SIMULATION\" />\n{}{}",
        robot("a", &grsim_robot("gr", "blue", "0", "wheels"), &four_wheels()),
        robot(
            "b",
            "<physicalRobot xsi:type=\"GrSimRobot\" physicalControllerId=\"sim\" team=\"Yellow\" robot=\"15\" />",
            ""
        ),
    )));
    let c = |id: &str| &l.app.controllers[l.app.controllers.find(id).unwrap()];
    assert_eq!(
        c("gr").kind,
        ControllerKind::GrSim {
            address: "127.0.0.1".into(),
            port: None,
            protocol: GrSimProtocol::GrSim
        }
    );
    assert_eq!(
        c("sim").kind,
        ControllerKind::GrSim {
            address: "10.0.0.7".into(),
            port: Some(10401),
            protocol: GrSimProtocol::Simulation
        }
    );
    let physical = |id: &str| {
        l.app.entities[l.app.entities.find(id).unwrap()]
            .robot()
            .unwrap()
            .physical
            .clone()
    };
    assert_eq!(
        physical("a"),
        Some(PhysicalRobot::GrSim {
            team: SimTeam::Blue,
            robot: 0,
            mode: GrSimMode::Wheels,
            controller: l.app.controllers.find("gr").unwrap()
        })
    );
    // mode defaults to velocity, which needs no wheels.
    assert_eq!(
        physical("b"),
        Some(PhysicalRobot::GrSim {
            team: SimTeam::Yellow,
            robot: 15,
            mode: GrSimMode::Velocity,
            controller: l.app.controllers.find("sim").unwrap()
        })
    );
    assert_eq!(
        physical("b").unwrap().controller(),
        l.app.controllers.find("sim").unwrap()
    );
    assert_eq!(GrSimProtocol::GrSim.default_port(SimTeam::Yellow), 20011);
    assert_eq!(GrSimProtocol::Simulation.default_port(SimTeam::Blue), 10301);
    assert_eq!(
        GrSimProtocol::Simulation.default_port(SimTeam::Yellow),
        10302
    );
}

#[test]
fn an_unknown_protocol_suggests_the_closest() {
    let text =
        app("  <physicalController xsi:type=\"GrSimController\" id=\"gr\" protocol=\"grsym\" />\n");
    let e = err(&text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    assert_eq!(d.message, "unknown `protocol`: `grsym`");
    assert_eq!(&text[d.span.clone()], "grsym");
    assert_eq!(d.line, 2);
    assert_eq!(d.help.as_deref(), Some("did you mean `grsim`?"));
    let e = err(&app(
        "  <physicalController xsi:type=\"GrSimController\" id=\"gr\" protocol=\"udp\" />\n",
    ));
    assert_eq!(
        e.errors()[0].help.as_deref(),
        Some("`protocol` is one of `grsim`, `simulation`")
    );
}

#[test]
fn bad_addresses_and_ports_are_refused() {
    let text = app("  <physicalController xsi:type=\"GrSimController\" id=\"gr\" address=\"not a host\" port=\"70000\" />\n");
    let e = err(&text);
    let got: Vec<(&str, &str)> = e
        .errors()
        .iter()
        .map(|d| (d.message.as_str(), &text[d.span.clone()]))
        .collect();
    assert_eq!(
        got,
        [
            ("invalid `address`: `not a host`", "not a host"),
            ("invalid `port`: `70000`", "70000")
        ]
    );
    let e = err(&app(
        "  <physicalController xsi:type=\"GrSimController\" id=\"gr\" port=\"0\" />\n",
    ));
    assert_eq!(e.errors()[0].message, "invalid `port`: `0`");
}

#[test]
fn robot_ids_outside_0_to_15_and_unknown_teams_and_modes() {
    for bad in ["16", "-1", "1.5", "x"] {
        let text = app(&format!(
            "{VISION}{GRSIM}{}",
            robot("a", &grsim_robot("gr", "blue", bad, "velocity"), "")
        ));
        let e = err(&text);
        assert_eq!(e.errors().len(), 1, "{}", e.render(false));
        let d = &e.errors()[0];
        assert_eq!(d.message, format!("invalid `robot`: `{bad}`"));
        assert_eq!(d.label, "not a robot id from 0 to 15");
        assert_eq!(&text[d.span.clone()], bad);
    }
    let e = err(&app(&format!(
        "{VISION}{GRSIM}{}",
        robot(
            "a",
            &grsim_robot("gr", "bleu", "1", "wheel"),
            &four_wheels()
        )
    )));
    let got: Vec<(&str, Option<&str>)> = e
        .errors()
        .iter()
        .map(|d| (d.message.as_str(), d.help.as_deref()))
        .collect();
    assert_eq!(
        got,
        [
            ("unknown `team`: `bleu`", Some("did you mean `blue`?")),
            ("unknown `mode`: `wheel`", Some("did you mean `wheels`?"))
        ]
    );
    // team and robot are required.
    let e = err(&app(&format!(
        "{VISION}{GRSIM}{}",
        robot(
            "a",
            "<physicalRobot xsi:type=\"GrSimRobot\" physicalControllerId=\"gr\" />",
            ""
        )
    )));
    let messages: Vec<&str> = e.errors().iter().map(|d| d.message.as_str()).collect();
    assert_eq!(messages.len(), 2, "{messages:?}");
    assert!(messages[0].contains("`team`"), "{messages:?}");
    assert!(messages[1].contains("`robot`"), "{messages:?}");
}

#[test]
fn the_same_team_and_robot_twice_on_one_controller_is_an_error() {
    let text = app(&format!(
        "{VISION}{GRSIM}  <physicalController xsi:type=\"GrSimController\" id=\"other\" port=\"20012\" />\n{}{}{}{}",
        robot("a", &grsim_robot("gr", "blue", "3", "velocity"), ""),
        // The other team, and another controller: both fine.
        robot("b", &grsim_robot("gr", "yellow", "3", "velocity"), ""),
        robot("c", &grsim_robot("other", "blue", "3", "velocity"), ""),
        robot("d", &grsim_robot("gr", "BLUE", "3", "velocity"), ""),
    ));
    let e = err(&text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    assert_eq!(
        d.message,
        "robots `a` and `d` are both blue robot 3 of `gr`"
    );
    // Points at d's <physicalRobot> (line 15: root, 3 declarations, then 3 lines per robot),
    // with a's (line 6) as related.
    assert_eq!(d.line, 15);
    assert_eq!(d.related.len(), 1);
    assert_eq!(text[..d.related[0].0.start].matches('\n').count() + 1, 6);
}

#[test]
fn wheels_mode_needs_four_wheels() {
    let three: String = four_wheels()
        .lines()
        .take(3)
        .map(|l| format!("{l}\n"))
        .collect();
    let e = err(&app(&format!(
        "{VISION}{GRSIM}{}",
        robot("a", &grsim_robot("gr", "blue", "0", "wheels"), &three)
    )));
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    assert_eq!(
        d.message,
        "robot `a` has 3 wheels, but mode=\"wheels\" sends grSim's four"
    );
    assert!(d.help.as_deref().unwrap().contains("mode=\"velocity\""));
    // A holonomic robot (no wheels) too; a BiWheeledRobot too.
    let e = err(&app(&format!(
        "{VISION}{GRSIM}{}",
        robot("a", &grsim_robot("gr", "blue", "0", "wheels"), "")
    )));
    assert_eq!(
        e.errors()[0].message,
        "robot `a` has 0 wheels, but mode=\"wheels\" sends grSim's four"
    );
    let e = err(&app(&format!(
        "{VISION}{GRSIM}  <entity xsi:type=\"BiWheeledRobot\" id=\"d\" positionId=\"vision\" robotRadius=\"0.1\" robotWheelRadius=\"0.03\">\n    {}\n  </entity>\n",
        grsim_robot("gr", "blue", "0", "wheels")
    )));
    assert_eq!(
        e.errors()[0].message,
        "robot `d` has 2 wheels, but mode=\"wheels\" sends grSim's four"
    );
}

#[test]
fn a_physical_robot_must_name_a_controller_of_its_own_kind() {
    let text = app(&format!(
        "{VISION}  <physicalController xsi:type=\"NXTController\" id=\"nxt\" ipServer=\"127.0.0.1\" portServer=\"7070\" />\n{GRSIM}{}{}",
        robot("a", &grsim_robot("nxt", "blue", "0", "velocity"), ""),
        robot(
            "b",
            "<physicalRobot xsi:type=\"NXTRobot\" physicalAddress=\"00:16:53:01:4E:3B\" physicalControllerId=\"gr\" />",
            &four_wheels()
        ),
    ));
    let e = err(&text);
    let got: Vec<&str> = e.errors().iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        got,
        [
            "`nxt` is a NXTController, not a GrSimController",
            "`gr` is a GrSimController, not a NXTController"
        ]
    );
    assert_eq!(&text[e.errors()[0].span.clone()], "nxt");
}

#[test]
fn one_simulation_port_for_both_teams_is_an_error() {
    let sim = "  <physicalController xsi:type=\"GrSimController\" id=\"sim\" protocol=\"simulation\" port=\"10301\" />\n";
    let e = err(&app(&format!(
        "{VISION}{sim}{}{}",
        robot("a", &grsim_robot("sim", "blue", "0", "velocity"), ""),
        robot("b", &grsim_robot("sim", "yellow", "0", "velocity"), ""),
    )));
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    assert_eq!(
        e.errors()[0].message,
        "`sim` speaks the simulation protocol on one `port`, but drives blue robot `a` and yellow robot `b`"
    );
    // Without a port each team has its own: fine.
    let sim = "  <physicalController xsi:type=\"GrSimController\" id=\"sim\" protocol=\"simulation\" />\n";
    ok(&app(&format!(
        "{VISION}{sim}{}{}",
        robot("a", &grsim_robot("sim", "blue", "0", "velocity"), ""),
        robot("b", &grsim_robot("sim", "yellow", "0", "velocity"), ""),
    )));
}
