//! An application whose vision is an `SslVisionClient` runs in the simulator like one with a
//! bare `GlobalPositionSensor`: the simulator measures what the client tracks, plus whatever
//! takes its position from it.

use easyrobots_core::model::{GlobalSource, SensorKind};
use serde_json::Value;

use crate::util::*;

/// `rover` (blue 0) takes its position from the client; the ball is tracked and reaches its
/// entity through a fusion; `crate` is tracked (blue 1) but its position comes from `odo`.
const XML: &str = r#"<application name="ssl" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="SslVisionClient" id="ssl" period="16ms" address="224.5.23.2" port="10006">
    <track entity="rover" team="blue" robot="0" />
    <track entity="ball" ball="true" />
    <track entity="crate" team="blue" robot="1" />
  </sensor>
  <sensor id="odo" period="16ms" />
  <sensor xsi:type="AverageSensorFusion" id="ballFusion" managedEntityId="ball" period="16ms">
    <fusionedSensorId>ssl</fusionedSensorId>
  </sensor>
  <entity xsi:type="AbstractRobot" id="rover" positionId="ssl" />
  <entity xsi:type="Entity" id="ball" positionId="ballFusion" />
  <entity xsi:type="Entity" id="crate" positionId="odo" />
  <strategy xsi:type="WaypointsStrategy" id="go" epsilon="0.05" laps="1" speed="1.0" period="16ms">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>1</position><position>0</position></waypoint>
  </strategy>
  <simulation seed="3">
    <place entity="rover" x="-1" y="0" />
    <place entity="ball" x="0" y="1" />
    <place entity="crate" x="0" y="-1" />
    <vision sensor="ssl" noise="0.001" angleNoise="0.002" />
  </simulation>
</application>
"#;

#[test]
fn the_simulator_measures_what_an_ssl_client_tracks_and_the_robot_is_driven_by_it() {
    let mut s = session(XML);
    let (rover, ball, crate_) = (entity(&s, "rover"), entity(&s, "ball"), entity(&s, "crate"));
    let ssl = sensor(&s, "ssl");
    let SensorKind::Global(GlobalSource::SslVision { tracks, .. }) =
        &s.runtime().app().sensors[ssl].kind
    else {
        panic!("ssl is not an SslVisionClient")
    };
    assert_eq!(tracks.len(), 3);
    // Tracked ∪ positionId ∪ fused-for, in entity order.
    assert_eq!(s.vision().entities(ssl), [rover, ball, crate_]);
    assert_eq!(s.vision().entities(sensor(&s, "odo")), [crate_]);
    s.activate("go").expect("activate");
    s.run_until(secs(4.0), |_| {});
    // 4 s at 16 ms from t = 0: 251 frames of 3 measurements each, nothing dropped.
    assert_eq!(s.vision().delivered(ssl), 251 * 3);
    // The rover, seen only through the client, reached (1, 0).
    assert!(
        dist_to(s.world().pose(rover), (1.0, 0.0)) < 0.06,
        "{:?}",
        s.world().pose(rover)
    );
    let ball_seen = s.runtime().observation(ball).expect("the ball is believed");
    assert!(dist(ball_seen.pose, s.world().pose(ball)) < 0.01);
}

#[test]
fn easyrobots_sim_runs_an_ssl_client_and_check_names_its_source() {
    let file = TempFile::with("ssl-client.xml", XML);
    let trace = TempFile::new("ssl-client.jsonl");
    let out = easyrobots([
        "sim".as_ref(),
        file.path().as_os_str(),
        "--activate".as_ref(),
        "go".as_ref(),
        "--for".as_ref(),
        "1s".as_ref(),
        "--trace".as_ref(),
        trace.path().as_os_str(),
    ] as [&std::ffi::OsStr; 8]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let text = std::fs::read_to_string(trace.path()).expect("the trace was written");
    let last: Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    for id in ["rover", "ball", "crate"] {
        let (b, t) = (&last["believed"][id], &last["truth"][id]);
        let d = ((b[0].as_f64().unwrap() - t[0].as_f64().unwrap()).powi(2)
            + (b[1].as_f64().unwrap() - t[1].as_f64().unwrap()).powi(2))
        .sqrt();
        assert!(d < 0.05, "{id}: believed {b} vs true {t}");
    }
    let out = easyrobots(["check".as_ref(), file.path().as_os_str()]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("SslVisionClient, every 16 ms, confidence 1; SSL-Vision client on 224.5.23.2:10006 (multicast), 3 tracks; feeds rover"),
        "{stdout}"
    );
    let out = easyrobots(["check".as_ref(), file.path().as_os_str(), "--json".as_ref()]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let sensors = v["summary"]["sensors"].as_array().unwrap();
    assert_eq!(
        sensors[0]["source"],
        serde_json::json!({
            "address": "224.5.23.2",
            "port": 10006,
            "interface": null,
            "multicast": true,
            "tracks": ["rover", "ball", "crate"],
        })
    );
    assert_eq!(
        sensors[1]["source"],
        Value::Null,
        "a plain sensor has no source"
    );
}
