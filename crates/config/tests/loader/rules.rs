//! Validation rules, one test each, asserting what a user sees: the line, the id named, the
//! label under the value.

use std::time::Duration;

use easyrobots_config::{parse_str, Origin, Severity};
use easyrobots_core::kinematics::Drive;
use easyrobots_core::model::{BehaviourKind, ControllerKind, SensorKind};

use crate::{app, err, ok};

const VISION: &str = "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" period=\"33\" />\n";

#[test]
fn attribute_and_text_element_names_are_case_insensitive() {
    let l = ok(&app(&format!(
        "{VISION}  <entity xsi:type=\"AbstractRobot\" ID=\"r\" POSITIONID=\"vision\" MaxWheelRotation=\"2\">\n    <MAXSPEED>1</MAXSPEED><maxSpeed>2</maxSpeed><maxspeed>3</maxspeed>\n  </entity>\n"
    )));
    let r = l.app.entities[l.app.entities.find("r").unwrap()]
        .robot()
        .unwrap();
    assert_eq!(r.limits.max_wheel_rim_m_s, Some(2.0));
    assert_eq!(r.limits.max_speed.unwrap().omega, 3.0);
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
}

#[test]
fn durations_take_units_and_root_safety_attributes() {
    let text = "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" staleAfter=\"0.1s\" commandTimeout=\"300000us\">\n  <sensor id=\"a\" period=\"20ms\" />\n  <sensor id=\"b\" period=\"0.05s\" />\n  <strategy id=\"s\" period=\"40\" />\n</application>\n";
    let l = ok(text);
    assert_eq!(l.app.safety.stale_after, Duration::from_millis(100));
    assert_eq!(l.app.safety.command_timeout, Duration::from_millis(300));
    let s = |id: &str| l.app.sensors[l.app.sensors.find(id).unwrap()].period;
    assert_eq!(s("a"), Duration::from_millis(20));
    assert_eq!(s("b"), Duration::from_millis(50));
    let b = &l.app.behaviours[l.app.behaviours.find("s").unwrap()];
    assert_eq!(b.period, Duration::from_millis(40));
    assert!(l.warnings.is_empty());
}

#[test]
fn defaults_apply_when_attributes_are_absent() {
    let l = ok(&app(
        "  <sensor id=\"a\" />\n  <physicalController xsi:type=\"NXTController\" id=\"c\" ipServer=\"comm.local\" portServer=\"9000\" />\n",
    ));
    let a = &l.app.sensors[l.app.sensors.find("a").unwrap()];
    assert_eq!(a.kind, SensorKind::Plain);
    assert_eq!(a.confidence, 1.0);
    assert_eq!(a.period, Duration::from_millis(33));
    assert_eq!(l.app.safety, easyrobots_core::model::Safety::default());
    let ControllerKind::Nxt { host, port, period } =
        &l.app.controllers[l.app.controllers.find("c").unwrap()].kind
    else {
        panic!("c is an NXTController")
    };
    assert_eq!(
        (host.as_str(), *port, *period),
        ("comm.local", 9000, Duration::from_millis(50))
    );
}

#[test]
fn alternating_mecanum_rollers_load() {
    // The robot of tests/golden/mecanum-rank-deficient.xml with the signs alternated so that no
    // roller axis passes through the centre (alpha = -, +, -, + at gamma = 45°, 135°, ...): the
    // Jacobian rows are (1, -1, -k), (1, 1, -k), (1, -1, k), (1, 1, k) up to scale, rank 3.
    let l = ok(&app(&format!(
        "{VISION}  <entity xsi:type=\"OmnidirectionalRobot\" id=\"m\" positionId=\"vision\">\n\
    <wheel alpha=\"-0.7854\" beta=\"1.5708\" gamma=\"0.7854\" d=\"0.1414\" radius=\"0.03\" />\n\
    <wheel alpha=\"0.7854\" beta=\"1.5708\" gamma=\"2.3562\" d=\"0.1414\" radius=\"0.03\" />\n\
    <wheel alpha=\"-0.7854\" beta=\"1.5708\" gamma=\"3.9270\" d=\"0.1414\" radius=\"0.03\" />\n\
    <wheel alpha=\"0.7854\" beta=\"1.5708\" gamma=\"5.4978\" d=\"0.1414\" radius=\"0.03\" />\n\
  </entity>\n"
    )));
    let r = l.app.entities[l.app.entities.find("m").unwrap()]
        .robot()
        .unwrap();
    assert!(matches!(&r.drive, Drive::Omni(o) if o.wheels().len() == 4));
}

#[test]
fn robots_with_one_or_two_wheels_are_rejected() {
    let e = err(&app(&format!(
        "{VISION}  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\">\n    <wheel alpha=\"1.5708\" beta=\"0\" gamma=\"0\" d=\"0.05\" radius=\"0.03\" />\n    <wheel alpha=\"1.5708\" beta=\"3.14\" gamma=\"3.14\" d=\"0.05\" radius=\"0.03\" />\n  </entity>\n"
    )));
    let d = &e.errors()[0];
    assert_eq!(
        d.message,
        "robot `r` has 2 wheels; an omnidirectional robot needs at least 3"
    );
    assert_eq!((d.line, d.column), (4, 6));

    let e = err(&app(&format!(
        "{VISION}  <entity xsi:type=\"OmnidirectionalRobot\" id=\"o\" positionId=\"vision\" />\n"
    )));
    assert!(
        e.errors()[0].message.contains("robot `o` has 0 wheels"),
        "{}",
        e.render(false)
    );
}

#[test]
fn maxspeed_needs_three_values_or_none() {
    let e = err(&app(&format!(
        "{VISION}  <entity xsi:type=\"BiWheeledRobot\" id=\"b\" positionId=\"vision\" robotRadius=\"0.1\" robotWheelRadius=\"0.03\">\n    <maxspeed>1</maxspeed>\n  </entity>\n"
    )));
    assert_eq!(e.errors().len(), 1);
    assert_eq!(e.errors()[0].line, 4);
    assert!(e.errors()[0]
        .message
        .starts_with("1 <maxspeed> values given"));
}

#[test]
fn negative_maxwheelrotation_and_bad_radii_point_at_the_value() {
    let text = app(&format!(
        "{VISION}  <entity xsi:type=\"BiWheeledRobot\" id=\"b\" positionId=\"vision\" robotRadius=\"0\" robotWheelRadius=\"-1\" maxwheelrotation=\"-2\" />\n"
    ));
    let e = err(&text);
    let values: Vec<&str> = e.errors().iter().map(|d| &text[d.span.clone()]).collect();
    assert_eq!(values, vec!["0", "-1", "-2"]);
    assert!(e.errors().iter().all(|d| d.line == 3));
}

#[test]
fn wrong_kind_references_say_what_the_id_is() {
    let e = err(&app(&format!(
        "{VISION}  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"ball\" />\n  <sensor xsi:type=\"PredictionSensor\" id=\"p\" managedEntityId=\"vision\" />\n"
    )));
    let messages: Vec<&str> = e.errors().iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        vec![
            "`ball` is an entity of type `Entity`, not a sensor",
            "`vision` is a sensor of type `GlobalPositionSensor`, not an entity",
        ]
    );
    assert_eq!(e.errors()[0].related[0].1, "`ball` is defined here");
}

#[test]
fn vision_must_name_a_measuring_sensor() {
    let e = err(&app(&format!(
        "{VISION}  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"f\" />\n  <sensor xsi:type=\"AverageSensorFusion\" id=\"f\" managedEntityId=\"ball\"><fusedSensorId>vision</fusedSensorId></sensor>\n  <simulation><vision sensor=\"f\" noise=\"0.01\" /></simulation>\n"
    )));
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    assert_eq!(
        e.errors()[0].message,
        "`f` is a sensor of type `AverageSensorFusion`, not a measuring sensor"
    );
    assert_eq!(e.errors()[0].line, 5);
}

#[test]
fn the_simulation_element_loads_with_defaults() {
    let l = ok(&app(&format!(
        "{VISION}  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\" />\n  <simulation seed=\"7\" fieldWidth=\"4\">\n    <place entity=\"r\" x=\"1\" y=\"-0.5\" radius=\"0.09\" />\n    <vision sensor=\"vision\" noise=\"0.002\" angleNoise=\"0.005\" latency=\"10\" dropRate=\"0.1\" />\n  </simulation>\n"
    )));
    let s = l.app.simulation.unwrap();
    assert_eq!((s.seed, s.field_length, s.field_width), (7, 9.0, 4.0));
    assert_eq!(s.places[0].pose.unwrap().to_array(), [1.0, -0.5, 0.0]);
    assert_eq!(s.places[0].radius_m, Some(0.09));
    assert_eq!(s.vision[0].latency, Duration::from_millis(10));
    assert_eq!(s.vision[0].drop_rate, 0.1);
}

#[test]
fn simulation_values_are_checked() {
    let text = app(&format!(
        "{VISION}  <simulation fieldLength=\"0\">\n    <vision sensor=\"vision\" noise=\"-1\" dropRate=\"2\" />\n  </simulation>\n  <simulation />\n"
    ));
    let e = err(&text);
    let got: Vec<(usize, &str)> = e
        .errors()
        .iter()
        .map(|d| (d.line, &text[d.span.clone()]))
        .collect();
    assert_eq!(got, vec![(3, "0"), (4, "-1"), (4, "2"), (6, "simulation")]);
}

#[test]
fn unknown_attributes_are_errors_with_a_suggestion() {
    let e = err(&app("  <sensor id=\"a\" confidance=\"0.5\" />\n"));
    assert_eq!(e.errors().len(), 1);
    let d = &e.errors()[0];
    assert_eq!(d.severity, Severity::Error);
    assert_eq!(d.message, "unknown attribute `confidance` on <sensor>");
    assert_eq!((d.line, d.column), (2, 18));
    assert_eq!(d.help.as_deref(), Some("did you mean `confidence`?"));
}

#[test]
fn issue_6_minwidht_on_a_field_is_an_error_not_a_different_chase() {
    // A misspelt optional attribute used to load with a warning and a minWidth of 0.
    let text = app(&format!(
        "{VISION}  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\" />\n  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"vision\" />\n  <strategy xsi:type=\"PotentialFieldsStrategy\" id=\"chase\">\n    <controlledRobot>r</controlledRobot>\n    <field xsi:type=\"FieldCircle\" minWidht=\"0.5\" maxWidth=\"5\" powStart=\"-1\" powEnd=\"-1\"><dot><id>ball</id></dot></field>\n  </strategy>\n"
    ));
    let e = err(&text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    assert_eq!(d.message, "unknown attribute `minWidht` on <field>");
    assert_eq!(&text[d.span.clone()], "minWidht");
    assert_eq!(d.line, 7);
    assert_eq!(d.help.as_deref(), Some("did you mean `minWidth`?"));
}

#[test]
fn text_elements_take_no_attributes_or_children_and_other_elements_no_text() {
    let text = app(&format!(
        "{VISION}  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\">oops</entity>\n  <strategy id=\"s\"><controlledRobot team=\"blue\">r<x/></controlledRobot></strategy>\n"
    ));
    let e = err(&text);
    let got: Vec<(&str, &str)> = e
        .errors()
        .iter()
        .map(|d| (d.message.as_str(), &text[d.span.clone()]))
        .collect();
    assert_eq!(
        got,
        vec![
            ("unexpected text `oops` inside <entity>", "oops"),
            ("unknown attribute `team` on <controlledRobot>", "team"),
            ("unexpected element <x> inside <controlledRobot>", "x"),
        ]
    );
}

#[test]
fn unknown_child_elements_are_errors() {
    let e = err(&app(&format!(
        "{VISION}  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\">\n    <wheell alpha=\"1\" />\n  </entity>\n"
    )));
    let d = &e.errors()[0];
    assert_eq!(d.message, "unexpected element <wheell> inside <entity>");
    assert_eq!(d.help.as_deref(), Some("did you mean `wheel`?"));
    assert_eq!(d.line, 4);
}

#[test]
fn a_missing_java_file_is_an_error_when_the_directory_is_known() {
    let text = app(&format!(
        "{VISION}  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\" />\n  <strategy xsi:type=\"JavaStrategy\" id=\"j\" filePath=\"Missing.java\"><controlledRobot>r</controlledRobot></strategy>\n"
    ));
    // Without a directory the path is kept as written.
    let l = ok(&text);
    let b = &l.app.behaviours[l.app.behaviours.find("j").unwrap()];
    assert_eq!(
        b.kind,
        BehaviourKind::Java {
            file: "Missing.java".into()
        }
    );
    let origin = Origin {
        name: "x.xml".into(),
        base_dir: Some(crate::data("fixtures/seed")),
    };
    let e = parse_str(&text, &origin).unwrap_err();
    assert_eq!(e.errors()[0].label, "file not found");
    assert_eq!(e.errors()[0].line, 4);
}

#[test]
fn missing_required_attributes_name_the_attribute() {
    let e = err(&app("  <entity xsi:type=\"Entity\" />\n"));
    let messages: Vec<&str> = e.errors().iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        vec![
            "<entity> is missing the required attribute `id`",
            "<entity> is missing the required attribute `positionId`",
        ]
    );
}

#[test]
fn the_root_must_be_application() {
    let e = err("<app/>");
    assert_eq!(
        e.errors()[0].message,
        "the root element must be <application>, not <app>"
    );
}

#[test]
fn a_bad_host_is_rejected() {
    let e = err(&app(
        "  <physicalController xsi:type=\"NXTController\" id=\"c\" ipServer=\"my_host\" portServer=\"1\" />\n",
    ));
    assert_eq!(e.errors()[0].label, "not an IP address or host name");
}

#[test]
fn every_error_of_a_file_is_reported_in_source_order() {
    let e = err(&app(
        "  <sensor id=\"a\" confidence=\"2\" />\n  <sensor id=\"b\" period=\"x\" />\n  <sensor id=\"a\" />\n",
    ));
    let lines: Vec<usize> = e.errors().iter().map(|d| d.line).collect();
    assert_eq!(lines, vec![2, 3, 4]);
    assert!(e.render(false).ends_with("3 errors\n"));
}

#[test]
fn a_file_that_is_not_utf8_is_located_like_any_error() {
    // "café" written in Latin-1: 0xE9 on line 2, column 18, after 85 valid bytes.
    let dir = std::env::temp_dir().join(format!("easyrobots-latin1-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("latin1.xml");
    let mut bytes = b"<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <entity id=\"caf".to_vec();
    assert_eq!(bytes.len(), 85);
    bytes.extend_from_slice(b"\xe9\" />\n</application>\n");
    std::fs::write(&path, &bytes).unwrap();
    let err = easyrobots_config::load(&path).unwrap_err();
    std::fs::remove_dir_all(&dir).ok();
    let easyrobots_config::LoadError::Invalid { errors, .. } = &err else {
        panic!("{err}")
    };
    assert_eq!(errors.len(), 1);
    assert_eq!((errors[0].line, errors[0].column), (2, 18));
    assert!(errors[0].message.contains("0xE9"), "{}", errors[0].message);
    assert!(err.render(false).contains("latin1.xml:2:18"));
}

#[test]
fn absurd_sizes_and_speeds_are_refused_where_they_are_written() {
    // Each attribute set to 1e300 is an error at its value, saying the limit.
    let cases = [
        ("fieldLength", "<simulation fieldLength=\"V\" />", "at most 500 m"),
        ("radius", "<simulation><place entity=\"r\" x=\"0\" y=\"0\" radius=\"V\" /></simulation>", "at most 10000 m"),
        ("x", "<simulation><place entity=\"r\" x=\"V\" y=\"0\" /></simulation>", "at most 10000 m"),
        ("vx", "<simulation><place entity=\"r\" vx=\"V\" /></simulation>", "at most 100 m/s"),
        ("maxwheelrotation", "<entity xsi:type=\"AbstractRobot\" id=\"q\" positionId=\"vision\" maxwheelrotation=\"V\" />", "at most 100 m/s"),
        ("robotRadius", "<entity xsi:type=\"BiWheeledRobot\" id=\"q\" positionId=\"vision\" robotRadius=\"V\" robotWheelRadius=\"0.03\" />", "at most 10 m"),
        ("speed", "<strategy xsi:type=\"WaypointsStrategy\" id=\"w\" epsilon=\"0.1\" speed=\"V\"><waypoint><position>0</position><position>0</position></waypoint></strategy>", "at most 100 m/s"),
        ("powStart", "<strategy xsi:type=\"PotentialFieldsStrategy\" id=\"f\"><field xsi:type=\"FieldCircle\" maxWidth=\"1\" powStart=\"-V\" powEnd=\"0\"><dot><id>r</id></dot></field></strategy>", "at most 100 m/s"),
        ("noise", "<simulation><vision sensor=\"vision\" noise=\"V\" /></simulation>", "at most 10000 m"),
    ];
    for (name, element, limit) in cases {
        let text = app(&format!(
            "{VISION}  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\" />\n  {}\n",
            element.replace('V', "1e300")
        ));
        let e = err(&text);
        assert_eq!(e.errors().len(), 1, "{name}: {}", e.render(false));
        let d = &e.errors()[0];
        assert_eq!(
            d.message,
            format!("invalid `{name}`: `{}`", &text[d.span.clone()]),
            "{name}"
        );
        assert!(text[d.span.clone()].ends_with("1e300"), "{name}");
        assert_eq!(d.label, format!("too large: {limit}"), "{name}");
        assert_eq!(d.line, 4, "{name}");
        let _ = e.render(true);
    }
}

#[test]
fn durations_longer_than_a_day_are_refused() {
    let e = err(&app(
        "  <sensor id=\"a\" period=\"25h\" />\n  <sensor id=\"b\" period=\"1e300s\" />\n",
    ));
    let labels: Vec<&str> = e.errors().iter().map(|d| d.label.as_str()).collect();
    assert_eq!(labels, vec!["too long: at most 24 h", "duration too large"]);
    ok(&app("  <sensor id=\"a\" period=\"24h\" />\n"));
}

/// `examples/chase.xml` with one edit, as a user would make it.
fn chase_with(from: &str, to: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/chase.xml");
    let text = std::fs::read_to_string(path).unwrap();
    assert_eq!(text.matches(from).count(), 1, "`{from}` must occur once");
    text.replacen(from, to, 1)
}

/// The messages of every error, for asserting that there is exactly the one expected.
fn messages(e: &easyrobots_config::LoadError) -> Vec<&str> {
    e.errors().iter().map(|d| d.message.as_str()).collect()
}

#[test]
fn a_misspelt_xsi_attribute_is_one_error_that_names_it() {
    let text = chase_with(
        "<sensor xsi:type=\"GlobalPositionSensor\"",
        "<sensor xsi:typo=\"GlobalPositionSensor\"",
    );
    // It used to load, the camera silently a plain sensor.
    let e = err(&text);
    assert_eq!(
        messages(&e),
        ["unknown attribute `xsi:typo` on <sensor>"],
        "{}",
        e.render(false)
    );
    let d = &e.errors()[0];
    assert_eq!(&text[d.span.clone()], "xsi:typo");
    assert_eq!(d.help.as_deref(), Some("did you mean `xsi:type`?"));

    // It used to draw only follow-on errors about the strategy's attributes and fields.
    let text = chase_with(
        "<strategy xsi:type=\"PotentialFieldsStrategy\"",
        "<strategy xsi:typ=\"PotentialFieldsStrategy\"",
    );
    let e = err(&text);
    assert_eq!(
        messages(&e),
        ["unknown attribute `xsi:typ` on <strategy>"],
        "{}",
        e.render(false)
    );
    assert_eq!(
        e.errors()[0].help.as_deref(),
        Some("did you mean `xsi:type`?")
    );

    // On an entity, which has no untyped kind: no "needs an `xsi:type`" on top.
    let text = chase_with("<entity xsi:type=\"Entity\"", "<entity xsi:tipe=\"Entity\"");
    assert_eq!(
        messages(&err(&text)),
        ["unknown attribute `xsi:tipe` on <entity>"]
    );
}

#[test]
fn the_schema_hints_are_accepted_and_nil_is_refused() {
    let l = ok(
        "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" xsi:noNamespaceSchemaLocation=\"app.xsd\" xsi:schemaLocation=\"urn:x app.xsd\">\n  <sensor xsi:TYPE=\"GlobalPositionSensor\" id=\"vision\" />\n</application>\n",
    );
    // Attribute names are case-insensitive, XSI's too.
    let s = &l.app.sensors[l.app.sensors.find("vision").unwrap()];
    assert!(matches!(s.kind, SensorKind::Global(_)), "{:?}", s.kind);
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);

    let e = err(&app(
        "  <sensor xsi:nil=\"true\" xsi:type=\"GlobalPositionSensor\" id=\"vision\" />\n",
    ));
    assert_eq!(messages(&e), ["unknown attribute `xsi:nil` on <sensor>"]);
    assert!(
        e.errors()[0]
            .help
            .as_deref()
            .unwrap()
            .contains("can be nil"),
        "{:?}",
        e.errors()[0].help
    );

    // Nothing close: the accepted ones are listed.
    let e = err(&app("  <sensor xsi:zzz=\"1\" id=\"vision\" />\n"));
    assert_eq!(messages(&e), ["unknown attribute `xsi:zzz` on <sensor>"]);
    let help = e.errors()[0].help.as_deref().unwrap();
    assert!(help.contains("`xsi:type`"), "{help}");
    assert!(help.contains("`xsi:schemaLocation`"), "{help}");

    // The type given twice, in two cases.
    let text = app(
        "  <sensor xsi:type=\"GlobalPositionSensor\" xsi:Type=\"AbstractSensor\" id=\"v\" />\n",
    );
    let e = err(&text);
    assert_eq!(
        messages(&e),
        ["attribute `xsi:Type` is given twice on <sensor>"]
    );
    assert_eq!(&text[e.errors()[0].related[0].0.clone()], "xsi:type");
}

#[test]
fn a_type_outside_the_xsi_namespace_says_which_namespace_it_is_in() {
    // One letter missing from the namespace: every `xsi:type` is in the wrong namespace.
    let wrong = "http://www.w3.org/2001/XMLSchema-instanc\"";
    let text = chase_with("http://www.w3.org/2001/XMLSchema-instance\"", wrong);
    let e = err(&text);
    let typed = text.matches(" xsi:type=").count();
    assert_eq!(e.errors().len(), typed, "{}", e.render(false));
    for d in e.errors() {
        assert_eq!(&text[d.span.clone()], "xsi:type");
        assert!(
            d.message
                .ends_with("`xsi` is not bound to the XSI namespace"),
            "{}",
            d.message
        );
        let help = d.help.as_deref().unwrap();
        assert!(
            help.contains("\"http://www.w3.org/2001/XMLSchema-instanc\";"),
            "{help}"
        );
        assert!(
            help.contains("xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\""),
            "{help}"
        );
    }
    assert_eq!(
        e.errors()[0].message,
        "unknown attribute `xsi:type` on <sensor>: `xsi` is not bound to the XSI namespace"
    );

    // No prefix at all.
    let e = err(&app(
        "  <sensor type=\"GlobalPositionSensor\" id=\"vision\" />\n",
    ));
    assert_eq!(messages(&e), ["unknown attribute `type` on <sensor>"]);
    assert!(e.errors()[0]
        .help
        .as_deref()
        .unwrap()
        .contains("`xsi:type`"));
}

#[test]
fn an_unknown_nested_type_is_one_error_and_other_errors_remain() {
    // `FieldCircel` used to draw five more errors: its attributes and its <dot>.
    let text = chase_with(
        "<field xsi:type=\"FieldCircle\" minWidth=\"1.0\"",
        "<field xsi:type=\"FieldCircel\" minWidth=\"1.0\"",
    );
    let e = err(&text);
    assert_eq!(
        messages(&e),
        ["unknown type `FieldCircel` for <field>"],
        "{}",
        e.render(false)
    );
    assert!(e.errors()[0]
        .help
        .as_deref()
        .unwrap()
        .starts_with("did you mean `FieldCircle`?"));

    // A broken type attribute on a field, and an unrelated typo elsewhere that must remain.
    let text = chase_with(
        "<field xsi:type=\"FieldCircle\" minWidth=\"0.15\"",
        "<field xsi:typr=\"FieldCircle\" minWidth=\"0.15\"",
    )
    .replacen(
        "positionId=\"vision\" maxwheelrotation",
        "positionId=\"visoin\" maxwheelrotation",
        1,
    );
    let e = err(&text);
    assert_eq!(
        messages(&e),
        [
            "`positionId` names `visoin`, which is not defined",
            "unknown attribute `xsi:typr` on <field>",
        ],
        "{}",
        e.render(false)
    );

    // A physical robot of an unknown type.
    let e = err(&app(&format!(
        "{VISION}  <physicalController xsi:type=\"NXTController\" id=\"c\" ipServer=\"h\" portServer=\"9000\" />\n  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\">\n    <physicalRobot xsi:type=\"NXTRobbot\" physicalAddress=\"00:16:53:01:4E:3B\" physicalControllerId=\"c\"><extra/></physicalRobot>\n  </entity>\n"
    )));
    assert_eq!(
        messages(&e),
        ["unknown type `NXTRobbot` for <physicalRobot>"]
    );
}

#[test]
fn a_fused_sensor_listed_twice_is_an_error_at_the_second_entry() {
    // Both spellings, mixed: the duplicate is the same sensor whatever the element is called.
    let text = app(&format!(
        "{VISION}  <sensor id=\"odometry\" />\n  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"f\" />\n  <sensor xsi:type=\"AverageSensorFusion\" id=\"f\" managedEntityId=\"ball\">\n    <fusionedSensorId>vision</fusionedSensorId>\n    <fusedSensorId>odometry</fusedSensorId>\n    <fusedSensorId>vision</fusedSensorId>\n  </sensor>\n"
    ));
    let e = err(&text);
    assert_eq!(
        messages(&e),
        ["sensor fusion `f` lists `vision` twice"],
        "{}",
        e.render(false)
    );
    let d = &e.errors()[0];
    let second = text.rfind(">vision<").unwrap() + 1;
    let first = text.find(">vision</fusionedSensorId>").unwrap() + 1;
    assert_eq!(d.span, second..second + "vision".len());
    assert_eq!(d.label, "listed again here");
    assert_eq!(d.related.len(), 1);
    assert_eq!(d.related[0].0, first..first + "vision".len());
    assert_eq!(d.related[0].1, "listed first here");
    // Each sensor once loads.
    ok(&text.replacen("    <fusedSensorId>vision</fusedSensorId>\n", "", 1));
}
