//! The session: the runtime driven by the simulated world, vision and actuators.

use std::time::Duration;

use easyrobots_core::kinematics::Drive;
use easyrobots_core::model::{
    Behaviour, BehaviourKind, EntityHandle, Field, Measurement, VisionNoise,
};
use easyrobots_core::{Pose, Twist, Vec2};
use easyrobots_runtime::RuntimeError;
use easyrobots_sim::Session;

use crate::common::Scene;

/// Two holonomic robots seen by the scene's camera without noise, with this latency, each
/// driven by its own uniform field: `left` (a, 0.4 m/s along −x) and `up` (b, 0.3 m/s along
/// +y).
fn scene(latency: Duration) -> (Scene, EntityHandle, EntityHandle) {
    let mut s = Scene::new();
    s.vision(VisionNoise {
        sensor: s.camera,
        noise_m: 0.0,
        angle_noise_rad: 0.0,
        latency,
        drop_rate: 0.0,
    });
    let a = s.robot("a", Drive::Holonomic, Some(Pose::new(0.0, 0.0, 0.0)));
    let b = s.robot("b", Drive::Holonomic, Some(Pose::new(1.0, 1.0, 0.0)));
    for (id, robot, v) in [
        ("left", a, Vec2::new(-0.4, 0.0)),
        ("up", b, Vec2::new(0.0, 0.3)),
    ] {
        s.app.behaviours.insert(Behaviour {
            id: id.into(),
            period: Duration::from_millis(16),
            tick: easyrobots_core::model::TickMode::Period,
            controlled: vec![robot],
            referenced: vec![],
            kind: BehaviourKind::Fields(vec![Field::Uniform { value: v }]),
        });
    }
    // The session takes its settings from the application, as from a file.
    s.app.simulation = Some(s.sim.clone());
    (s, a, b)
}

fn running() -> (Session, EntityHandle, EntityHandle) {
    let (s, a, b) = scene(Duration::ZERO);
    let mut session = Session::new(s.app, None);
    session.activate("left").unwrap();
    session.activate("up").unwrap();
    session.run_until(Duration::from_millis(200), |_| {});
    // Heading 0: the body twist is the global one.
    assert_eq!(session.world().command(a), Twist::new(-0.4, 0.0, 0.0));
    assert_eq!(session.world().command(b), Twist::new(0.0, 0.3, 0.0));
    (session, a, b)
}

#[test]
fn deactivating_stops_the_simulated_motor_before_the_world_moves_again() {
    let (mut session, a, b) = running();
    session.deactivate("left").unwrap();
    assert_eq!(session.world().command(a), Twist::ZERO);
    assert_eq!(session.world().command(b), Twist::new(0.0, 0.3, 0.0));
    // And it stays where it was stopped while the other drives on: 0.4 m/s for the 200 ms.
    let stopped_at = session.world().pose(a);
    session.run_until(Duration::from_millis(400), |_| {});
    assert!((session.world().pose(a).x - stopped_at.x).abs() < 1e-6);
    assert!((stopped_at.x - -0.08).abs() < 0.01, "{stopped_at:?}");
    assert!(session.world().pose(b).y > 1.1);
    // An unknown id changes nothing and says what exists.
    assert_eq!(
        session.deactivate("down").unwrap_err().to_string(),
        "there is no behaviour \"down\" (known behaviours: `left`, `up`)"
    );
}

#[test]
fn stop_all_stops_every_simulated_motor_at_once() {
    let (mut session, a, b) = running();
    session.stop_all();
    assert_eq!(session.world().command(a), Twist::ZERO);
    assert_eq!(session.world().command(b), Twist::ZERO);
    assert_eq!(session.runtime().active().count(), 0);
}

#[test]
fn vision_reaches_the_runtime_stamped_no_later_than_it_arrived() {
    // With and without latency, every simulated measurement arrives at or after its capture:
    // none is ever taken as stamped in the future.
    for latency_ms in [0, 7, 30] {
        let (s, a, _) = scene(Duration::from_millis(latency_ms));
        let camera = s.camera;
        let mut session = Session::new(s.app, None);
        session.activate("left").unwrap();
        session.run_until(Duration::from_secs(1), |_| {});
        let stats = session.runtime().sensor_stats(camera).unwrap();
        // Period 10 ms: captures at 0, 10, …, 1000 ms of two robots, minus those still in
        // flight at the end.
        let in_flight = if latency_ms == 0 {
            0
        } else {
            latency_ms.div_ceil(10)
        };
        assert_eq!(
            stats.delivered,
            2 * (101 - in_flight),
            "latency {latency_ms} ms"
        );
        assert_eq!(stats.future_stamped, 0, "latency {latency_ms} ms");
        // The belief is as old as the latency at most (plus one period between captures).
        let age = session.now() - session.runtime().observation(a).unwrap().measured_at;
        assert!(age <= Duration::from_millis(latency_ms + 10), "{age:?}");
    }
}

#[test]
fn measurements_of_a_replaced_application_are_refused() {
    let (s, a, _) = scene(Duration::ZERO);
    let camera = s.camera;
    let mut session = Session::new(s.app.clone(), None);
    let old = session.runtime().generation();
    let (again, _, _) = scene(Duration::ZERO);
    session
        .runtime_mut()
        .replace_application(again.app, &mut easyrobots_runtime::NoSink);
    let m = Measurement {
        sensor: camera,
        entity: a,
        pose: Pose::new(0.0, 0.0, 0.0),
        measured_at: Duration::ZERO,
    };
    assert!(matches!(
        session.runtime_mut().measure(old, m, Duration::ZERO),
        Err(RuntimeError::OtherApplication { .. })
    ));
    // The session's own vision was made for the old application too: nothing of it is taken.
    session.run_until(Duration::from_millis(100), |_| {});
    assert!(session.runtime().observation(a).is_none());
}

#[test]
fn in_ideal_mode_a_measurement_is_the_truth_at_its_capture() {
    // The file asks for noise, 30 ms latency and 40 % drop-outs; ideal mode has none of them.
    let (mut s, a, b) = scene(Duration::from_millis(30));
    s.app.simulation.as_mut().unwrap().vision[0] = VisionNoise {
        sensor: s.camera,
        noise_m: 0.05,
        angle_noise_rad: 0.1,
        latency: Duration::from_millis(30),
        drop_rate: 0.4,
    };
    easyrobots_sim::make_ideal(&mut s.app);
    let camera = s.camera;
    let mut session = Session::new(s.app, Some(3));
    session.activate("left").unwrap();
    session.activate("up").unwrap();
    let mut checked = 0;
    session.run_until(Duration::from_secs(1), |s| {
        // Captures every 10 ms and no latency: after a step ending on a capture, the belief
        // is that capture, taken now, and equals the true pose exactly (both f32 in rapier).
        for h in [a, b] {
            let o = s.runtime().observation(h).unwrap();
            if o.measured_at == s.now() {
                assert_eq!(o.pose, s.world().pose(h), "at {:?}", s.now());
                checked += 1;
            }
        }
    });
    // Captures at 10, 20, …, 1000 ms of both robots (t = 0 is before the first step).
    assert_eq!(checked, 2 * 100);
    let stats = session.runtime().sensor_stats(camera).unwrap();
    assert_eq!(
        stats.delivered,
        2 * 101,
        "nothing dropped, nothing in flight"
    );
}
