//! Simulated vision: period, noise, latency, drop-outs and seeds, as a user configures them.

use std::time::Duration;

use easyrobots_core::kinematics::Drive;
use easyrobots_core::model::{
    Fusion, FusionMethod, Measurement, Sensor, SensorHandle, SensorKind, VisionNoise,
};
use easyrobots_core::{Pose, Twist};
use easyrobots_sim::{Vision, World};

use crate::common::Scene;

const MS: Duration = Duration::from_millis(1);

fn vision(sensor: SensorHandle, noise: f64, angle: f64, latency_ms: u64, drop: f64) -> VisionNoise {
    VisionNoise {
        sensor,
        noise_m: noise,
        angle_noise_rad: angle,
        latency: Duration::from_millis(latency_ms),
        drop_rate: drop,
    }
}

/// Steps world and vision together 1 ms at a time until `end`, returning every measurement with
/// the time it was delivered.
fn drive(world: &mut World, vision: &mut Vision, end: Duration) -> Vec<(Duration, Measurement)> {
    let mut got = Vec::new();
    let mut out = Vec::new();
    vision.poll(world, world.time(), &mut out);
    loop {
        got.extend(out.drain(..).map(|m| (world.time(), m)));
        if world.time() >= end {
            return got;
        }
        world.step(MS);
        vision.poll(world, world.time(), &mut out);
    }
}

/// One robot at rest at (1, 2, 0.5), seen by the scene's camera.
fn still_robot(s: &mut Scene) {
    s.robot("r", Drive::Holonomic, Some(Pose::new(1.0, 2.0, 0.5)));
}

fn std_dev(xs: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = xs.clone().count() as f64;
    let mean = xs.clone().sum::<f64>() / n;
    let var = xs.map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn captures_at_the_configured_period() {
    let mut s = Scene::new();
    still_robot(&mut s);
    let fast = s.sensor("fast", Duration::from_micros(30)); // the seed's period="0.03"
    let seen = s.robot(
        "seen-fast",
        Drive::Holonomic,
        Some(Pose::new(0.0, 0.0, 0.0)),
    );
    s.app.entities.get_mut(seen).sensor = fast;
    s.sensor_period(s.camera, Duration::from_millis(20));
    let mut w = s.world();
    let mut v = s.seeded_vision(1);
    assert_eq!(v.period(fast), Some(MS));
    let got = drive(&mut w, &mut v, Duration::from_secs(1));
    let camera: Vec<Duration> = got
        .iter()
        .filter(|(_, m)| m.sensor == s.camera)
        .map(|(_, m)| m.measured_at)
        .collect();
    // 0, 20, …, 1000 ms.
    assert_eq!(camera.len(), 51);
    assert!(camera
        .iter()
        .enumerate()
        .all(|(i, t)| *t == 20 * MS * i as u32));
    // Clamped to 1 kHz: 0, 1, …, 1000 ms.
    assert_eq!(got.iter().filter(|(_, m)| m.sensor == fast).count(), 1001);
}

#[test]
fn noise_has_the_configured_standard_deviation() {
    let mut s = Scene::new();
    still_robot(&mut s);
    s.sensor_period(s.camera, MS);
    s.vision(vision(s.camera, 0.01, 0.02, 0, 0.0));
    let mut w = s.world();
    let mut v = s.seeded_vision(42);
    let got = drive(&mut w, &mut v, 1999 * MS);
    assert_eq!(got.len(), 2000);
    let poses = got.iter().map(|(_, m)| m.pose);
    // The std dev of a 2000-sample std dev is σ/√4000 ≈ 1.6 % of σ: ±15 % is ~9 of those.
    for (values, truth, sigma) in [
        (poses.clone().map(|p| p.x).collect::<Vec<_>>(), 1.0, 0.01),
        (poses.clone().map(|p| p.y).collect(), 2.0, 0.01),
        (poses.clone().map(|p| p.theta).collect(), 0.5, 0.02),
    ] {
        let (mean, sd) = std_dev(values.iter().copied());
        assert!((sd / sigma - 1.0).abs() < 0.15, "σ {sd} for {sigma}");
        // The mean's std dev is σ/√2000; 6 of them.
        assert!(
            (mean - truth).abs() < 6.0 * sigma / 2000f64.sqrt(),
            "mean {mean}"
        );
    }
}

#[test]
fn default_noise_without_a_vision_entry() {
    let mut s = Scene::new();
    still_robot(&mut s);
    s.sensor_period(s.camera, MS);
    let mut w = s.world();
    let mut v = s.seeded_vision(3);
    let got = drive(&mut w, &mut v, 1999 * MS);
    let (_, sd) = std_dev(got.iter().map(|(_, m)| m.pose.x));
    assert!((sd / 0.002 - 1.0).abs() < 0.15, "{sd}");
    let (_, sd) = std_dev(got.iter().map(|(_, m)| m.pose.theta));
    assert!((sd / 0.005 - 1.0).abs() < 0.15, "{sd}");
}

#[test]
fn latency_delays_delivery_exactly() {
    let mut s = Scene::new();
    still_robot(&mut s);
    s.vision(vision(s.camera, 0.0, 0.0, 30, 0.0));
    let mut w = s.world();
    let mut v = s.seeded_vision(1);
    // Captures every 10 ms; the first is delivered at 30 ms.
    assert_eq!(v.next_due(), Duration::ZERO);
    let got = drive(&mut w, &mut v, 100 * MS);
    let arrivals: Vec<_> = got.iter().map(|(at, m)| (*at, m.measured_at)).collect();
    let expected: Vec<_> = (0..=7).map(|k| ((30 + 10 * k) * MS, 10 * k * MS)).collect();
    assert_eq!(arrivals, expected);
    // Without noise the measurement is the truth (through f32).
    assert_eq!(got[0].1.pose, w.pose(got[0].1.entity));
}

#[test]
fn next_due_names_captures_and_deliveries() {
    let mut s = Scene::new();
    still_robot(&mut s);
    s.vision(vision(s.camera, 0.0, 0.0, 4, 0.0));
    let w = s.world();
    let mut v = s.seeded_vision(1);
    let mut out = Vec::new();
    v.poll(&w, Duration::ZERO, &mut out);
    assert!(out.is_empty());
    assert_eq!(v.next_due(), 4 * MS); // the delivery of the 0 ms capture
    v.poll(&w, 4 * MS, &mut out);
    assert_eq!(out.len(), 1);
    assert_eq!(v.next_due(), 10 * MS); // the next capture
}

#[test]
fn drop_rate_one_delivers_nothing_and_half_drops_about_half() {
    let mut s = Scene::new();
    still_robot(&mut s);
    let half = s.sensor("half", MS);
    let h = s.robot("h", Drive::Holonomic, Some(Pose::new(-1.0, 0.0, 0.0)));
    s.app.entities.get_mut(h).sensor = half;
    s.vision(vision(s.camera, 0.002, 0.005, 0, 1.0));
    s.vision(vision(half, 0.002, 0.005, 0, 0.5));
    let mut w = s.world();
    let mut v = s.seeded_vision(9);
    let got = drive(&mut w, &mut v, 1999 * MS);
    assert!(got.iter().all(|(_, m)| m.sensor == half));
    assert_eq!(v.delivered(s.camera), 0);
    assert_eq!(v.dropped(s.camera), 200);
    // 2000 captures at p = 0.5: the count's std dev is 22; ±150 is ~7 of them.
    let kept = v.delivered(half);
    assert_eq!(kept + v.dropped(half), 2000);
    assert!((850..=1150).contains(&kept), "{kept}");
}

#[test]
fn vision_stops_when_the_drop_rate_is_raised() {
    let mut s = Scene::new();
    still_robot(&mut s);
    let mut w = s.world();
    let mut v = s.seeded_vision(1);
    let before = drive(&mut w, &mut v, 95 * MS);
    v.set_drop_rate(s.camera, 1.0);
    let after = drive(&mut w, &mut v, 300 * MS);
    assert_eq!(before.len(), 10);
    assert!(after.is_empty());
    assert_eq!(v.dropped(s.camera), 21); // captures at 100, 110, …, 300 ms
}

#[test]
fn same_seed_same_measurements_other_seed_different() {
    let run = |seed| {
        let mut s = Scene::new();
        let r = s.robot("r", Drive::Holonomic, Some(Pose::new(0.0, 0.0, 0.0)));
        s.object("ball", Some(Pose::new(1.0, 1.0, 0.0)));
        s.vision(vision(s.camera, 0.01, 0.01, 20, 0.2));
        let mut w = s.world();
        w.command_twist(r, Twist::new(0.5, 0.1, 0.3));
        let mut v = s.seeded_vision(seed);
        drive(&mut w, &mut v, Duration::from_secs(2))
    };
    let (a, b, c) = (run(7), run(7), run(8));
    assert!(a.len() > 300);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn a_fused_sensor_measures_the_fusions_entity() {
    // An entity whose position comes from a fusion of two cameras is seen by both.
    let mut s = Scene::new();
    let left = s.sensor("left", Duration::from_millis(10));
    let right = s.sensor("right", Duration::from_millis(10));
    let r = s.robot("r", Drive::Holonomic, Some(Pose::new(0.0, 0.0, 0.0)));
    let fusion = s.app.sensors.insert(Sensor {
        id: "fused".into(),
        confidence: 1.0,
        period: Duration::from_millis(10),
        kind: SensorKind::Fusion(Fusion {
            managed: r,
            fused: vec![left, right],
            method: FusionMethod::Average,
            bare: false,
        }),
    });
    s.app.entities.get_mut(r).sensor = fusion;
    let w = s.world();
    let mut v = s.seeded_vision(1);
    assert_eq!(v.entities(left), &[r]);
    assert_eq!(v.entities(fusion), &[]);
    assert!(v.entities(s.camera).is_empty());
    let mut out = Vec::new();
    v.poll(&w, Duration::ZERO, &mut out);
    let sensors: Vec<_> = out.iter().map(|m| m.sensor).collect();
    assert_eq!(sensors, [left, right]);
}

#[test]
fn a_camera_over_a_swarm_keeps_few_captures_and_the_latest_whole() {
    let mut s = Scene::new();
    for i in 0..10_000 {
        // Apart, so that the world moves them in free flight, not through rapier.
        let (x, y) = ((i % 200) as f64 * 0.5 - 50.0, (i / 200) as f64 * 0.5 - 25.0);
        s.robot(
            &format!("r{i}"),
            Drive::Holonomic,
            Some(Pose::new(x, y, 0.0)),
        );
    }
    s.sim.field_length = 110.0;
    s.sim.field_width = 60.0;
    let mut world = s.world();
    let mut v = s.seeded_vision(1);
    // The scene's camera captures every 10 ms: 20 captures of 10,000 robots in 0.2 s.
    drive(&mut world, &mut v, Duration::from_millis(190));
    assert_eq!(v.captures_taken(), 20);
    let kept: Vec<_> = v.captures_since(0).collect();
    // 65,536 measurements hold six captures of 10,000 (not 256: 2.5 M measurements).
    assert_eq!(kept.len(), 6);
    assert_eq!(kept.last().unwrap().seq, 19);
    assert!(kept.iter().all(|c| c.seen.len() == 10_000));
}

#[test]
fn two_cameras_of_different_latencies_over_a_swarm_deliver_in_time_order() {
    // 1,000 robots seen by two cameras: "slow" (25 ms late, every 10 ms) and the scene's own
    // camera (on time). Every measurement arrives at its capture time plus its latency, in
    // delivery order.
    let mut s = Scene::new();
    let slow = s.sensor("slow", Duration::from_millis(10));
    for i in 0..1000 {
        let (x, y) = ((i % 50) as f64 * 0.4 - 10.0, (i / 50) as f64 * 0.4 - 4.0);
        let h = s.robot(
            &format!("r{i}"),
            Drive::Holonomic,
            Some(Pose::new(x, y, 0.0)),
        );
        s.app.entities.get_mut(h).sensor = if i % 2 == 0 { s.camera } else { slow };
    }
    s.sim.field_length = 22.0;
    s.sim.field_width = 10.0;
    s.vision(vision(slow, 0.0, 0.0, 25, 0.0));
    let mut world = s.world();
    let mut v = s.seeded_vision(2);
    let got = drive(&mut world, &mut v, Duration::from_millis(100));
    let latency = |m: &Measurement| {
        if m.sensor == slow {
            25 * MS
        } else {
            Duration::ZERO
        }
    };
    for (arrived, m) in &got {
        assert_eq!(*arrived, m.measured_at + latency(m), "{m:?}");
    }
    assert!(got.windows(2).all(|w| w[0].0 <= w[1].0));
    // On time: captures at 0, 10, …, 100 ms; late: those at 0 … 70 ms have arrived.
    let count = |sensor| got.iter().filter(|(_, m)| m.sensor == sensor).count();
    assert_eq!((count(s.camera), count(slow)), (11 * 500, 8 * 500));
}
