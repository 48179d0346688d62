//! `KalmanSensorFusion`: its settings, the noise of each fused sensor, and what is refused.

use easyrobots_core::model::{FusionMethod, InputNoise, Kalman, SensorKind};

use crate::{app, err, ok};

/// Two cameras and a ball that follows fusion `k`; `fusion` is the `<sensor>` element.
fn with(fusion: &str) -> String {
    app(&format!(
        "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"camA\" />\n  <sensor xsi:type=\"GlobalPositionSensor\" id=\"camB\" confidence=\"0.5\" />\n  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"k\" />\n{fusion}\n"
    ))
}

const TWO: &str =
    "<fusionedSensorId>camA</fusionedSensorId><fusionedSensorId>camB</fusionedSensorId>";

fn kalman(text: &str) -> (Vec<String>, Kalman) {
    let loaded = ok(text);
    let a = loaded.app;
    let h = a.sensors.find("k").expect("fusion k");
    let SensorKind::Fusion(f) = &a.sensors[h].kind else {
        panic!("k is not a fusion");
    };
    let FusionMethod::Kalman(k) = &f.method else {
        panic!("k is not a Kalman fusion: {:?}", f.method);
    };
    let ids = f.fused.iter().map(|&s| a.sensors[s].id.clone()).collect();
    (ids, k.clone())
}

fn messages(e: &easyrobots_config::LoadError) -> Vec<&str> {
    e.errors().iter().map(|d| d.message.as_str()).collect()
}

#[test]
fn a_kalman_fusion_without_settings_takes_the_documented_defaults() {
    let (ids, k) = kalman(&with(&format!(
        "  <sensor xsi:type=\"KalmanSensorFusion\" id=\"k\" managedEntityId=\"ball\" period=\"10ms\">{TWO}</sensor>"
    )));
    assert_eq!(ids, ["camA", "camB"]);
    assert_eq!(k.acceleration, 2.0);
    assert_eq!(k.angular_acceleration, 20.0);
    assert_eq!(k.gate, 0.99);
    assert_eq!(k.reset_after, 5);
    assert_eq!(k.noise, [InputNoise::default(); 2]);
    assert_eq!(k, Kalman::new(2));
}

#[test]
fn settings_and_each_fused_sensors_noise_are_read_in_declared_order() {
    // Both spellings mixed: declared order counts, and each noise stays with its sensor.
    let (ids, k) = kalman(&with(
        "  <sensor xsi:type=\"KalmanSensorFusion\" id=\"k\" managedEntityId=\"ball\" acceleration=\"1.5\" angularAcceleration=\"8\" gate=\"0.95\" resetAfter=\"3\">\n    <fusedSensorId noise=\"0.02\">camB</fusedSensorId>\n    <fusionedSensorId angleNoise=\"0.05\" NOISE=\"0.004\">camA</fusionedSensorId>\n  </sensor>",
    ));
    assert_eq!(ids, ["camB", "camA"]);
    assert_eq!(
        (
            k.acceleration,
            k.angular_acceleration,
            k.gate,
            k.reset_after
        ),
        (1.5, 8.0, 0.95, 3)
    );
    assert_eq!(
        k.noise,
        [
            InputNoise {
                position_m: Some(0.02),
                angle_rad: None
            },
            InputNoise {
                position_m: Some(0.004),
                angle_rad: Some(0.05)
            },
        ]
    );
}

#[test]
fn a_misspelt_setting_or_noise_is_an_error_with_a_suggestion() {
    let e = err(&with(
        "  <sensor xsi:type=\"KalmanSensorFusion\" id=\"k\" managedEntityId=\"ball\" acceleraton=\"1\">\n    <fusionedSensorId noize=\"0.02\">camA</fusionedSensorId>\n  </sensor>",
    ));
    assert_eq!(
        messages(&e),
        [
            "unknown attribute `acceleraton` on <sensor>",
            "unknown attribute `noize` on <fusionedSensorId>"
        ],
        "{}",
        e.render(false)
    );
    let helps: Vec<_> = e.errors().iter().map(|d| d.help.clone().unwrap()).collect();
    assert_eq!(helps[0], "did you mean `acceleration`?");
    assert_eq!(helps[1], "did you mean `noise`?");
}

#[test]
fn noise_belongs_to_the_kalman_fusion_only() {
    // The other fusions weigh by confidence; a noise there would be silently unused.
    let e = err(&with(
        "  <sensor xsi:type=\"AverageSensorFusion\" id=\"k\" managedEntityId=\"ball\">\n    <fusionedSensorId noise=\"0.02\">camA</fusionedSensorId>\n  </sensor>",
    ));
    assert_eq!(
        messages(&e),
        ["unknown attribute `noise` on <fusionedSensorId>"]
    );
}

#[test]
fn out_of_range_settings_are_errors_at_the_value() {
    for (attr, value, label) in [
        ("acceleration", "0", "0 is out of range"),
        ("acceleration", "2e4", "too large: at most 10000 m/s²"),
        ("angularAcceleration", "-1", "-1 is out of range"),
        ("gate", "0", "0 is out of range"),
        ("gate", "1.5", "too large: at most 1"),
        ("gate", "NaN", "NaN is not allowed"),
        ("resetAfter", "0", "out of range"),
        ("resetAfter", "1001", "out of range"),
        ("resetAfter", "2.5", "not a non-negative whole number"),
    ] {
        let text = with(&format!(
            "  <sensor xsi:type=\"KalmanSensorFusion\" id=\"k\" managedEntityId=\"ball\" {attr}=\"{value}\">{TWO}</sensor>"
        ));
        let e = err(&text);
        assert_eq!(e.errors().len(), 1, "{attr}={value}: {}", e.render(false));
        let d = &e.errors()[0];
        assert_eq!(d.label, label, "{attr}={value}");
        let at = text.find(&format!("{attr}=\"{value}\"")).unwrap() + attr.len() + 2;
        assert_eq!(d.span, at..at + value.len(), "{attr}={value}");
    }
    // The ends of the ranges load.
    kalman(&with(&format!(
        "  <sensor xsi:type=\"KalmanSensorFusion\" id=\"k\" managedEntityId=\"ball\" gate=\"1\" resetAfter=\"1000\" acceleration=\"10000\">{TWO}</sensor>"
    )));
}

#[test]
fn a_noise_must_be_positive_and_a_fused_sensor_named() {
    let e = err(&with(
        "  <sensor xsi:type=\"KalmanSensorFusion\" id=\"k\" managedEntityId=\"ball\">\n    <fusionedSensorId noise=\"0\">camA</fusionedSensorId>\n    <fusionedSensorId angleNoise=\"-0.1\">camB</fusionedSensorId>\n    <fusionedSensorId noise=\"0.01\" />\n    <fusionedSensorId noise=\"0.01\">camC</fusionedSensorId>\n  </sensor>",
    ));
    let m = messages(&e);
    assert_eq!(
        m,
        [
            "invalid `noise`: `0`",
            "invalid `angleNoise`: `-0.1`",
            "<fusionedSensorId> is empty",
            "<fusionedSensorId> names `camC`, which is not defined",
        ],
        "{}",
        e.render(false)
    );
}

#[test]
fn a_kalman_fusion_listing_a_sensor_twice_or_itself_is_refused() {
    let e = err(&with(
        "  <sensor xsi:type=\"KalmanSensorFusion\" id=\"k\" managedEntityId=\"ball\">\n    <fusionedSensorId noise=\"0.01\">camA</fusionedSensorId>\n    <fusedSensorId>camA</fusedSensorId>\n    <fusedSensorId>k</fusedSensorId>\n  </sensor>",
    ));
    assert_eq!(
        messages(&e),
        [
            "sensor fusion `k` lists `camA` twice",
            "sensor fusion `k` fuses itself"
        ]
    );
}
