//! Every seed example loads verbatim, with the values the seed document gives.

// The seed writes pi as 3.14159; the tests compare against what the file says.
#![allow(clippy::approx_constant)]

use std::time::Duration;

use easyrobots_config::{load, Severity};
use easyrobots_core::kinematics::Drive;
use easyrobots_core::model::{
    BehaviourKind, ControllerKind, Dot, EntityKind, Field, FusionMethod, GlobalSource, MacAddress,
    PhysicalRobot, SensorKind, Window,
};
use easyrobots_core::{Twist, Vec2};

use crate::data;

fn seed(name: &str) -> easyrobots_config::Loaded {
    match load(&data("fixtures/seed").join(name)) {
        Ok(l) => l,
        Err(e) => panic!("{name} must load:\n{}", e.render(false)),
    }
}

/// Lines of the warnings that are about a bare period under a millisecond.
fn period_warning_lines(l: &easyrobots_config::Loaded) -> Vec<usize> {
    l.warnings
        .iter()
        .filter(|w| w.severity == Severity::Warning && w.message.starts_with("`period` = 0.03"))
        .map(|w| w.line)
        .collect()
}

#[test]
fn entities_xml_loads_with_the_seed_robot() {
    let l = seed("entities.xml");
    let app = &l.app;
    assert_eq!(app.name.as_deref(), Some("seed-entities"));
    assert_eq!(app.entities.len(), 3);
    assert_eq!(app.sensors.len(), 3);
    assert_eq!(app.controllers.len(), 1);
    assert!(app.origin.is_some());

    let c = &app.controllers[app.controllers.find("physControllerId1").unwrap()];
    assert_eq!(
        c.kind,
        ControllerKind::Nxt {
            host: "127.0.0.1".into(),
            port: 7070,
            period: Duration::from_millis(50),
        }
    );

    let h = app.entities.find("idRobot1").unwrap();
    let robot = app.entities[h].robot().expect("idRobot1 is a robot");
    let Drive::Omni(omni) = &robot.drive else {
        panic!("idRobot1 should be omnidirectional, is {:?}", robot.drive)
    };
    assert_eq!(omni.wheels().len(), 3);
    assert_eq!(omni.wheels()[1].beta, 2.0943951);
    assert_eq!(omni.wheels()[2].gamma, 4.1887902);
    assert_eq!(omni.wheels()[0].d_m, 0.05);
    assert_eq!(omni.wheels()[0].radius_m, 0.032);
    assert_eq!(robot.limits.max_speed, Some(Twist::new(0.5, 0.7, 1.5)));
    assert_eq!(robot.limits.max_wheel_rim_m_s, Some(1.3));
    assert_eq!(
        robot.physical,
        Some(PhysicalRobot::Nxt {
            mac: MacAddress([0x00, 0x16, 0x53, 0x01, 0x4E, 0x3B]),
            controller: app.controllers.find("physControllerId1").unwrap(),
        })
    );
    assert_eq!(app.sensors[app.entities[h].sensor].id, "positionId1");

    let bi = &app.entities[app.entities.find("idRobot").unwrap()];
    let r = bi.robot().unwrap();
    match &r.drive {
        Drive::Differential(d) => {
            assert_eq!(d.track_radius_m, 0.1);
            assert_eq!(d.wheel_radius_m, 0.032);
        }
        d => panic!("idRobot should be differential, is {d:?}"),
    }
    // maxwheelrotation="0.0" means no limit.
    assert_eq!(r.limits.max_wheel_rim_m_s, None);
    assert_eq!(r.limits.max_speed, None);
    assert_eq!(app.sensors[bi.sensor].id, "sensor1");

    let e = &app.entities[app.entities.find("entityId").unwrap()];
    assert!(matches!(e.kind, EntityKind::Object { general: false }));

    let s1 = &app.sensors[app.sensors.find("sensor1").unwrap()];
    assert_eq!(s1.kind, SensorKind::Plain);
    assert_eq!(s1.confidence, 0.4);
    assert_eq!(s1.period, Duration::from_millis(1));
    let g = &app.sensors[app.sensors.find("sensorId").unwrap()];
    assert_eq!(g.kind, SensorKind::Global(GlobalSource::Bare));
    assert_eq!(g.period, Duration::from_micros(30));

    // The two period="0.03" sensors are on lines 55 and 56.
    assert_eq!(period_warning_lines(&l), vec![55, 56]);
    assert_eq!(l.warnings.len(), 2, "{:?}", l.warnings);
}

#[test]
fn sensors_xml_loads_every_fusion_kind_in_declared_order() {
    let l = seed("sensors.xml");
    let app = &l.app;
    assert_eq!(app.sensors.len(), 8);
    assert_eq!(app.entities.len(), 2);
    let id = |s: &str| app.sensors.find(s).unwrap();
    let fused = vec![id("sensor1Id"), id("sensor2Id"), id("sensorNId")];
    let entity = app.entities.find("entityId").unwrap();

    let fusion = |s: &str| match &app.sensors[id(s)].kind {
        SensorKind::Fusion(f) => f.clone(),
        k => panic!("{s} should be a fusion, is {k:?}"),
    };
    let bare = fusion("idSensor");
    assert!(bare.bare);
    assert_eq!(bare.method, FusionMethod::Average);
    assert_eq!(bare.fused, fused);
    assert_eq!(bare.managed, entity);
    assert_eq!(app.sensors[id("idSensor")].confidence, 0.9);
    assert_eq!(
        app.sensors[id("idSensor")].period,
        Duration::from_micros(500)
    );

    let avg = fusion("idSensorAverage");
    assert!(!avg.bare);
    assert_eq!(avg.method, FusionMethod::Average);
    assert_eq!(avg.fused, fused);

    let fashion = fusion("idSensorFashion");
    assert_eq!(
        fashion.method,
        FusionMethod::FirstFresh {
            check_threshold: Duration::from_millis(50)
        }
    );
    assert_eq!(fashion.fused, fused);

    match &app.sensors[id("sensorPredictor")].kind {
        SensorKind::Prediction(p) => {
            assert_eq!(p.managed, app.entities.find("idRobot").unwrap());
            assert_eq!(p.reference, Some(id("sensorId")));
        }
        k => panic!("sensorPredictor should be a predictor, is {k:?}"),
    }
    assert_eq!(
        app.sensors[id("sensorPredictor")].period,
        Duration::from_millis(10)
    );
    assert_eq!(app.sensors[id("sensorId")].kind, SensorKind::Plain);

    // period="0.03" on lines 15, 17 and 18; the fusions' 0.5 and 0.6 on 25, 36 and 48.
    assert_eq!(period_warning_lines(&l), vec![15, 17, 18]);
    let sub_ms: Vec<usize> = l.warnings.iter().map(|w| w.line).collect();
    assert_eq!(sub_ms, vec![15, 17, 18, 25, 36, 48]);
}

#[test]
fn strategies_xml_loads_fields_and_waypoints() {
    let l = seed("strategies.xml");
    let app = &l.app;
    assert_eq!(app.behaviours.len(), 4);
    assert_eq!(app.entities.len(), 5);
    let e = |s: &str| app.entities.find(s).unwrap();
    let b = |s: &str| &app.behaviours[app.behaviours.find(s).unwrap()];

    let hold = b("EstrategyId");
    assert_eq!(hold.kind, BehaviourKind::Hold);
    assert_eq!(hold.controlled, vec![e("idRobot1"), e("idRobot2")]);
    assert_eq!(hold.period, Duration::from_millis(16));

    let BehaviourKind::Fields(fields) = &b("strategyId").kind else {
        panic!("strategyId should be potential fields")
    };
    assert_eq!(
        fields,
        &vec![
            Field::Circle {
                center: Dot::Entity(e("idBall")),
                window: Window {
                    min_width: 0.1,
                    max_width: 5.0,
                    pow_start: -3.0,
                    pow_end: -3.0
                },
            },
            Field::SemiPlane {
                p1: Dot::Static(Vec2::new(2.0, 15.0)),
                p2: Dot::Entity(e("idRobot1")),
                angle: 3.14159,
                window: Window {
                    min_width: 0.01,
                    max_width: 0.2,
                    pow_start: 0.4,
                    pow_end: 0.3
                },
            },
        ]
    );
    assert_eq!(b("strategyId").controlled, vec![e("idRobot")]);

    let BehaviourKind::Fields(fields) = &b("fieldsOneOfEach").kind else {
        panic!("fieldsOneOfEach should be potential fields")
    };
    assert_eq!(fields.len(), 3);
    assert_eq!(
        fields[0],
        Field::Circle {
            center: Dot::Entity(e("idBall")),
            window: Window {
                min_width: 0.1,
                max_width: 0.5,
                pow_start: -0.3,
                pow_end: -0.1
            },
        }
    );
    assert_eq!(
        fields[1],
        Field::Uniform {
            value: Vec2::new(0.0, 0.0)
        }
    );
    assert!(matches!(fields[2], Field::SemiPlane { .. }));

    let BehaviourKind::Waypoints(w) = &b("s1").kind else {
        panic!("s1 should be waypoints")
    };
    assert_eq!(w.epsilon, 0.1);
    assert_eq!(w.laps, 1);
    assert!(!w.looping);
    assert_eq!(w.speed, 1.0);
    assert_eq!(
        w.waypoints,
        vec![
            Dot::Static(Vec2::new(5.0, 0.0)),
            Dot::Entity(e("entityId")),
            Dot::Static(Vec2::new(0.0, 0.0)),
        ]
    );
    assert_eq!(period_warning_lines(&l), vec![107]);
}

#[test]
fn java_strategy_xml_resolves_its_source_file() {
    let l = seed("java-strategy.xml");
    let app = &l.app;
    let s = &app.behaviours[app.behaviours.find("javaTestStrategyId").unwrap()];
    let BehaviourKind::Java { file } = &s.kind else {
        panic!("should be a JavaStrategy")
    };
    assert!(file.ends_with("Clase.java"), "{}", file.display());
    assert!(file.is_file());
    assert_eq!(
        std::fs::canonicalize(file).unwrap(),
        std::fs::canonicalize(data("fixtures/seed/Clase.java")).unwrap()
    );
    assert_eq!(s.controlled, vec![app.entities.find("idRobot1").unwrap()]);
    assert_eq!(s.referenced, vec![app.entities.find("idBall").unwrap()]);
    // An AbstractRobot without wheels is holonomic.
    let r = app.entities[app.entities.find("idRobot1").unwrap()]
        .robot()
        .unwrap();
    assert_eq!(r.drive, Drive::Holonomic);
    assert_eq!(period_warning_lines(&l), vec![15]);
}

/// The seed fixtures as the specification ships them (`shared/fixtures/seed`): name, length and
/// FNV-1a 64 hash of the bytes, pinned so that the comparison runs in every clone.
const SHARED_FIXTURES: [(&str, usize, u64); 5] = [
    ("entities.xml", 1729, 0xe09bfa94439b4c85),
    ("sensors.xml", 2076, 0x9e9f951abc101a77),
    ("strategies.xml", 2751, 0xa20f8afa4f3d7025),
    ("java-strategy.xml", 732, 0x2faed9567d9c31be),
    ("Clase.java", 1053, 0xcaa8c7276d1e3195),
];

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100000001b3)
    })
}

#[test]
fn the_fixtures_are_the_shared_ones_byte_for_byte() {
    // Guards against an editor "fixing" a fixture (line endings, a trailing newline, a typo):
    // the seed examples must load verbatim, so the copies here must be the spec's bytes.
    for (name, len, hash) in SHARED_FIXTURES {
        let ours = std::fs::read(data("fixtures/seed").join(name)).unwrap();
        assert_eq!(
            (ours.len(), fnv1a(&ours)),
            (len, hash),
            "tests/fixtures/seed/{name} differs from the specification's copy"
        );
    }
    // Where the specification sits beside the clone (CI), compare with it directly, so that a
    // change there is noticed too; a user's clone has no copy, and the pinned hashes suffice.
    let shared =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/fixtures/seed");
    if !shared.is_dir() {
        eprintln!(
            "note: {} not found; compared against the pinned hashes only",
            shared.display()
        );
        return;
    }
    for (name, ..) in SHARED_FIXTURES {
        let ours = std::fs::read(data("fixtures/seed").join(name)).unwrap();
        let theirs = std::fs::read(shared.join(name)).unwrap();
        assert!(
            ours == theirs,
            "tests/fixtures/seed/{name} differs from {}",
            shared.join(name).display()
        );
    }
}
