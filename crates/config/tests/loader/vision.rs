//! `SslVisionClient` and `DoraemonClient`: endpoints, defaults and `<track>`s, and every way a
//! track or an endpoint can be wrong, asserted on what the user reads.

use std::net::{IpAddr, Ipv4Addr};

use easyrobots_core::model::{Endpoint, GlobalSource, SensorKind, SslObject, Team, Track};

use crate::{app, err, ok};

const ENTITIES: &str = "  <entity xsi:type=\"AbstractRobot\" id=\"idRobot1\" positionId=\"ssl\" />\n  <entity xsi:type=\"AbstractRobot\" id=\"idRobot2\" positionId=\"ssl\" />\n  <entity xsi:type=\"Entity\" id=\"idBall\" positionId=\"ssl\" />\n";

/// An SSL client with these attributes and tracks, among the three entities.
fn ssl(attrs: &str, tracks: &str) -> String {
    app(&format!(
        "{ENTITIES}  <sensor xsi:type=\"SslVisionClient\" id=\"ssl\"{attrs}>\n{tracks}  </sensor>\n"
    ))
}

const TRACKS: &str = "    <track entity=\"idRobot1\" team=\"blue\" robot=\"0\" />\n    <track entity=\"idRobot2\" team=\"Yellow\" robot=\"15\" />\n    <track entity=\"idBall\" ball=\"true\" />\n";

fn source(l: &easyrobots_config::Loaded, id: &str) -> GlobalSource {
    match &l.app.sensors[l.app.sensors.find(id).unwrap()].kind {
        SensorKind::Global(g) => g.clone(),
        other => panic!("not a global sensor: {other:?}"),
    }
}

/// The single error of a text: (message, label, the text it points at).
fn one_error(text: &str) -> (String, String, String) {
    let e = err(text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    (
        d.message.clone(),
        d.label.clone(),
        text[d.span.clone()].to_owned(),
    )
}

#[test]
fn an_ssl_client_loads_with_the_standard_multicast_group_and_its_tracks() {
    let l = ok(&ssl("", TRACKS));
    let e = |id: &str| l.app.entities.find(id).unwrap();
    let GlobalSource::SslVision { endpoint, tracks } = source(&l, "ssl") else {
        panic!("not SSL-Vision")
    };
    assert_eq!(
        endpoint,
        Endpoint {
            address: IpAddr::V4(Ipv4Addr::new(224, 5, 23, 2)),
            port: 10006,
            interface: None
        }
    );
    assert!(endpoint.is_multicast());
    let robot = |team, number| SslObject::Robot { team, number };
    assert_eq!(
        tracks,
        vec![
            Track {
                object: robot(Team::Blue, 0),
                entity: e("idRobot1")
            },
            Track {
                object: robot(Team::Yellow, 15),
                entity: e("idRobot2")
            },
            Track {
                object: SslObject::Ball,
                entity: e("idBall")
            },
        ]
    );
    assert!(l.warnings.is_empty());
}

#[test]
fn address_port_and_interface_are_read_and_unicast_is_recorded_as_such() {
    let l = ok(&ssl(
        " address=\"239.1.2.3\" port=\"10020\" interface=\"192.168.1.20\"",
        TRACKS,
    ));
    let e = source(&l, "ssl").endpoint().copied().unwrap();
    assert_eq!(e.address, IpAddr::V4(Ipv4Addr::new(239, 1, 2, 3)));
    assert_eq!(
        (e.port, e.interface),
        (10020, Some(Ipv4Addr::new(192, 168, 1, 20)))
    );
    let l = ok(&ssl(" address=\"127.0.0.1\" port=\"10020\"", TRACKS));
    let e = source(&l, "ssl").endpoint().copied().unwrap();
    assert!(!e.is_multicast());
    assert_eq!(e.to_string(), "127.0.0.1:10020");
    let l = ok(&ssl(" address=\"ff02::1\"", TRACKS));
    assert!(source(&l, "ssl").endpoint().unwrap().is_multicast());
}

#[test]
fn a_doraemon_client_loads_with_its_documented_default_and_named_objects() {
    let text = app(
        "  <entity xsi:type=\"AbstractRobot\" id=\"r1\" positionId=\"dor\" />\n  <entity xsi:type=\"Entity\" id=\"idBall\" positionId=\"dor\" />\n  <sensor xsi:type=\"DoraemonClient\" id=\"dor\">\n    <track entity=\"r1\" object=\"robot1\" />\n    <track entity=\"idBall\" object=\" ball \" />\n  </sensor>\n",
    );
    let l = ok(&text);
    let GlobalSource::Doraemon { endpoint, tracks } = source(&l, "dor") else {
        panic!("not Doraemon")
    };
    assert_eq!(endpoint.to_string(), "0.0.0.0:10100");
    assert!(!endpoint.is_multicast());
    let names: Vec<&str> = tracks.iter().map(|t| t.object.as_str()).collect();
    assert_eq!(names, ["robot1", "ball"]);
    assert_eq!(tracks[1].entity, l.app.entities.find("idBall").unwrap());
    // An SSL attribute on a Doraemon track is unknown, with the one it takes suggested.
    let e = err(&text.replace("object=\"robot1\"", "objet=\"robot1\""));
    let found: Vec<(&str, Option<&str>)> = e
        .errors()
        .iter()
        .map(|d| (d.message.as_str(), d.help.as_deref()))
        .collect();
    assert_eq!(
        found,
        [
            ("<track> is missing the required attribute `object`", None),
            (
                "unknown attribute `objet` on <track>",
                Some("did you mean `object`?")
            )
        ]
    );
    let (m, _, at) =
        one_error(&text.replace("object=\"robot1\"", "team=\"blue\" object=\"robot1\""));
    assert_eq!(
        (m.as_str(), at.as_str()),
        ("unknown attribute `team` on <track>", "team")
    );
    let (_, l, at) = one_error(&text.replace("object=\"robot1\"", "object=\"robotÅ\""));
    assert_eq!((l.as_str(), at.as_str()), ("not printable ASCII", "robotÅ"));
    let (m, l, at) = one_error(&text.replace("object=\"robot1\"", "object=\"robot 1\""));
    assert_eq!(
        (m.as_str(), l.as_str(), at.as_str()),
        (
            "invalid `object`: `robot 1`",
            "contains whitespace",
            "robot 1"
        )
    );
}

#[test]
fn a_track_of_an_unknown_entity_is_an_error_with_a_suggestion() {
    let text = ssl("", &TRACKS.replace("\"idRobot2\"", "\"idRobto2\""));
    let e = err(&text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    assert_eq!(d.message, "`entity` names `idRobto2`, which is not defined");
    assert_eq!(&text[d.span.clone()], "idRobto2");
    assert_eq!(d.help.as_deref(), Some("did you mean `idRobot2`?"));
}

#[test]
fn a_track_names_exactly_one_object() {
    let both = TRACKS.replace("ball=\"true\"", "team=\"blue\" robot=\"3\" ball=\"true\"");
    let (m, l, at) = one_error(&ssl("", &both));
    assert_eq!(
        (m.as_str(), l.as_str(), at.as_str()),
        (
            "<track> names both a robot and the ball",
            "the ball",
            "true"
        )
    );
    let neither = TRACKS.replace(" ball=\"true\"", "");
    let (m, l, at) = one_error(&ssl("", &neither));
    assert_eq!(
        (m.as_str(), l.as_str(), at.as_str()),
        (
            "<track> names no object",
            "needs `team` and `robot`, or `ball`",
            "track"
        )
    );
    // `ball="false"` is no object either.
    let (m, ..) = one_error(&ssl("", &TRACKS.replace("\"true\"", "\"false\"")));
    assert_eq!(m, "<track> names no object");
    let (m, l, at) = one_error(&ssl("", &TRACKS.replace(" robot=\"0\"", "")));
    assert_eq!(
        (m.as_str(), l.as_str(), at.as_str()),
        ("`team` without `robot`", "needs `robot` too", "blue")
    );
    let (m, _, at) = one_error(&ssl("", &TRACKS.replace(" team=\"blue\"", "")));
    assert_eq!((m.as_str(), at.as_str()), ("`robot` without `team`", "0"));
    let (m, l, _) = one_error(&ssl("", &TRACKS.replace("\"true\"", "\"yes\"")));
    assert_eq!(
        (m.as_str(), l.as_str()),
        ("invalid `ball`: `yes`", "not a boolean")
    );
}

#[test]
fn team_and_robot_number_are_checked() {
    let text = ssl("", &TRACKS.replace("\"blue\"", "\"bleu\""));
    let e = err(&text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    assert_eq!(d.message, "unknown team `bleu`");
    assert_eq!(&text[d.span.clone()], "bleu");
    assert!(
        d.help.as_deref().unwrap().contains("`blue`"),
        "{:?}",
        d.help
    );
    for bad in ["16", "-1", "99999999999999999999"] {
        let (m, l, at) = one_error(&ssl("", &TRACKS.replace("\"15\"", &format!("\"{bad}\""))));
        assert_eq!(m, format!("invalid `robot`: `{bad}`"));
        assert_eq!(at, bad);
        let want = if bad == "99999999999999999999" {
            "not a whole number"
        } else {
            "out of range"
        };
        assert_eq!(l, want);
    }
    let (_, l, _) = one_error(&ssl("", &TRACKS.replace("\"15\"", "\"two\"")));
    assert_eq!(l, "not a whole number");
}

#[test]
fn the_same_object_or_entity_tracked_twice_is_an_error_at_the_second_track() {
    let text = ssl(
        "",
        &TRACKS.replace("team=\"Yellow\" robot=\"15\"", "team=\"BLUE\" robot=\"0\""),
    );
    let e = err(&text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    assert_eq!(d.message, "sensor `ssl` tracks blue robot 0 twice");
    let second = text.rfind("robot=\"0\"").unwrap() + "robot=\"".len();
    let first = text.find("robot=\"0\"").unwrap() + "robot=\"".len();
    assert_eq!(d.span, second..second + 1);
    assert_eq!(
        d.related,
        vec![(first..first + 1, "tracked first here".to_owned())]
    );
    // The same number in the other team is another robot.
    ok(&ssl(
        "",
        &TRACKS.replace(
            "team=\"Yellow\" robot=\"15\"",
            "team=\"yellow\" robot=\"0\"",
        ),
    ));
    let (m, ..) = one_error(&ssl(
        "",
        &format!("{TRACKS}    <track entity=\"idRobot2\" ball=\"1\" />\n").replace(
            "    <track entity=\"idBall\" ball=\"true\" />\n",
            "    <track entity=\"idBall\" ball=\"true\" />\n",
        ),
    ));
    assert_eq!(m, "sensor `ssl` tracks the ball twice");
    let text = ssl(
        "",
        &format!("{TRACKS}    <track entity=\"idRobot1\" team=\"yellow\" robot=\"1\" />\n"),
    );
    let e = err(&text);
    assert_eq!(e.errors().len(), 1, "{}", e.render(false));
    let d = &e.errors()[0];
    assert_eq!(d.message, "sensor `ssl` tracks entity `idRobot1` twice");
    assert_eq!(d.span.start, text.rfind("idRobot1").unwrap());
    assert_eq!(
        d.related[0].0.start,
        text.find("entity=\"idRobot1\" team").unwrap() + "entity=\"".len()
    );
    // Doraemon names, likewise.
    let dor = app("  <entity xsi:type=\"Entity\" id=\"a\" positionId=\"d\" />\n  <entity xsi:type=\"Entity\" id=\"b\" positionId=\"d\" />\n  <sensor xsi:type=\"DoraemonClient\" id=\"d\">\n    <track entity=\"a\" object=\"robot1\" />\n    <track entity=\"b\" object=\"robot1\" />\n  </sensor>\n");
    let (m, l, _) = one_error(&dor);
    assert_eq!(
        (m.as_str(), l.as_str()),
        (
            "sensor `d` tracks object `robot1` twice",
            "tracked again here"
        )
    );
}

#[test]
fn bad_endpoints_point_at_the_value() {
    let cases = [
        (
            " address=\"vision.local\"",
            "invalid `address`: `vision.local`",
            "not an IP address",
            "vision.local",
        ),
        (
            " address=\"224.5.23.256\"",
            "invalid `address`: `224.5.23.256`",
            "not an IP address",
            "224.5.23.256",
        ),
        (
            " port=\"0\"",
            "invalid `port`: `0`",
            "port 0 cannot be listened on",
            "0",
        ),
        (
            " port=\"65536\"",
            "invalid `port`: `65536`",
            "not a port number",
            "65536",
        ),
        (
            " port=\"-1\"",
            "invalid `port`: `-1`",
            "not a port number",
            "-1",
        ),
        (
            " interface=\"eth0\"",
            "invalid `interface`: `eth0`",
            "not an IP address",
            "eth0",
        ),
        (
            " interface=\"224.0.0.1\"",
            "invalid `interface`: `224.0.0.1`",
            "a multicast group, not a card's address",
            "224.0.0.1",
        ),
        (
            " interface=\"::1\"",
            "invalid `interface`: `::1`",
            "an IPv6 address; an IPv6 group is joined on the default interface",
            "::1",
        ),
        (
            " address=\"10.0.0.5\" interface=\"10.0.0.5\"",
            "`interface` is given, but `address` 10.0.0.5 is not an IPv4 multicast group",
            "only used to join a multicast group",
            "10.0.0.5",
        ),
    ];
    for (attrs, message, label, at) in cases {
        let text = ssl(attrs, TRACKS);
        let (m, l, a) = one_error(&text);
        assert_eq!(
            (m.as_str(), l.as_str(), a.as_str()),
            (message, label, at),
            "{attrs}"
        );
    }
    // The same rules hold for Doraemon.
    let (m, ..) = one_error(&app(
        "  <sensor xsi:type=\"DoraemonClient\" id=\"d\" port=\"0\" />\n",
    ));
    assert_eq!(m, "invalid `port`: `0`");
}

#[test]
fn a_vision_client_is_a_measuring_sensor_and_takes_nothing_unknown() {
    // `<vision>` and `fusionedSensorId` accept it like any global sensor.
    let l = ok(&app(
        "  <sensor xsi:type=\"SslVisionClient\" id=\"ssl\" period=\"16\" confidence=\"0.8\">\n    <track entity=\"r\" team=\"blue\" robot=\"1\" />\n  </sensor>\n  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"f\" />\n  <sensor xsi:type=\"AverageSensorFusion\" id=\"f\" managedEntityId=\"r\"><fusionedSensorId>ssl</fusionedSensorId></sensor>\n  <simulation><vision sensor=\"ssl\" noise=\"0.01\" /></simulation>\n",
    ));
    let s = &l.app.sensors[l.app.sensors.find("ssl").unwrap()];
    assert!(s.is_measuring());
    assert_eq!((s.confidence, s.period.as_millis()), (0.8, 16));
    let (m, _, at) = one_error(&ssl(" adress=\"224.5.23.2\"", TRACKS));
    assert_eq!(
        (m.as_str(), at.as_str()),
        ("unknown attribute `adress` on <sensor>", "adress")
    );
    let e = err(&ssl(
        "",
        &TRACKS.replace("<track entity=\"idBall\"", "<trak entity=\"idBall\""),
    ));
    assert_eq!(
        e.errors()[0].message,
        "unexpected element <trak> inside <sensor>"
    );
    assert_eq!(e.errors()[0].help.as_deref(), Some("did you mean `track`?"));
}

#[test]
fn an_entity_a_client_must_measure_but_does_not_track_draws_a_warning() {
    // `idBall` takes its position from the client, `crate` is fused from it: neither is tracked.
    let text = app(&format!(
        "{ENTITIES}  <entity xsi:type=\"Entity\" id=\"crate\" positionId=\"f\" />\n  <sensor xsi:type=\"AverageSensorFusion\" id=\"f\" managedEntityId=\"crate\"><fusionedSensorId>ssl</fusionedSensorId></sensor>\n  <sensor xsi:type=\"SslVisionClient\" id=\"ssl\">\n    <track entity=\"idRobot1\" team=\"blue\" robot=\"0\" />\n    <track entity=\"idRobot2\" team=\"blue\" robot=\"1\" />\n  </sensor>\n"
    ));
    let l = ok(&text);
    let w: Vec<(&str, &str)> = l
        .warnings
        .iter()
        .map(|d| (d.message.as_str(), &text[d.span.clone()]))
        .collect();
    assert_eq!(
        w,
        [
            ("`ssl` tracks no object as `idBall`", "ssl"),
            ("`ssl` tracks no object as `crate`", "ssl")
        ]
    );
    assert_eq!(l.warnings[0].label, "no <track entity=\"idBall\">");
    // A bare GlobalPositionSensor has no tracks to miss.
    let bare = ok(&text.replace("SslVisionClient", "GlobalPositionSensor").replace(
        "    <track entity=\"idRobot1\" team=\"blue\" robot=\"0\" />\n    <track entity=\"idRobot2\" team=\"blue\" robot=\"1\" />\n",
        "",
    ));
    assert!(bare.warnings.is_empty(), "{:?}", bare.warnings);
}
