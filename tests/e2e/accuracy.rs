//! Accuracy of what the runtime believes, against the simulator's ground truth: raw cameras,
//! the average, first-fresh and Kalman fusions, and prediction through a vision outage. The
//! table in docs/accuracy.md is this test's output:
//!
//! ```sh
//! cargo test --release --test e2e accuracy -- --nocapture
//! ```

use std::time::Duration;

use easyrobots_core::model::{EntityHandle, SensorHandle};
use easyrobots_core::Pose;
use easyrobots_runtime::{FilterCounts, Runtime};
use easyrobots_sim::Session;

use crate::util::*;

/// A robot touring a 2 m square at 1 m/s, watched by two 60 Hz cameras that are noisy, late
/// and lose frames: `camA` (σ 1 cm, 40 ms late, 10 % lost) and `camB` (σ 1.5 cm, 70 ms late,
/// 20 % lost). Confidences are 1 and 0.44 (∝ 1/σ²), so that the average weighs them as a
/// filter would. The robot drives on the Kalman fusion; the others are computed beside it.
pub const XML: &str = r#"<application name="accuracy" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="camA" confidence="1" period="16ms" />
  <sensor xsi:type="GlobalPositionSensor" id="camB" confidence="0.44" period="16ms" />
  <sensor xsi:type="AverageSensorFusion" id="average" managedEntityId="rover" period="16ms">
    <fusionedSensorId>camA</fusionedSensorId>
    <fusionedSensorId>camB</fusionedSensorId>
  </sensor>
  <sensor xsi:type="FashionSensorFusion" id="firstFresh" managedEntityId="rover"
          checkThreshold="70ms" period="16ms">
    <fusionedSensorId>camA</fusionedSensorId>
    <fusionedSensorId>camB</fusionedSensorId>
  </sensor>
  <sensor xsi:type="KalmanSensorFusion" id="kalman" managedEntityId="rover" period="16ms">
    <fusionedSensorId noise="0.01" angleNoise="0.01">camA</fusionedSensorId>
    <fusionedSensorId noise="0.015" angleNoise="0.015">camB</fusionedSensorId>
  </sensor>
  <sensor xsi:type="PredictionSensor" id="predictA" managedEntityId="rover"
          referenceSensorId="camA" period="16ms" />
  <entity xsi:type="OmnidirectionalRobot" id="rover" positionId="kalman" maxwheelrotation="2.5">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="WaypointsStrategy" id="square" epsilon="0.05" laps="4" speed="1.0">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>1</position><position>-1</position></waypoint>
    <waypoint><position>1</position><position>1</position></waypoint>
    <waypoint><position>-1</position><position>1</position></waypoint>
    <waypoint><position>-1</position><position>-1</position></waypoint>
  </strategy>
  <simulation seed="7">
    <place entity="rover" x="-1" y="-1" />
    <vision sensor="camA" noise="0.01" angleNoise="0.01" latency="40ms" dropRate="0.1" />
    <vision sensor="camB" noise="0.015" angleNoise="0.015" latency="70ms" dropRate="0.2" />
  </simulation>
</application>
"#;

/// The estimators compared, as (sensor id, row label).
const ROWS: [(&str, &str); 6] = [
    ("camA", "raw vision, camA"),
    ("camB", "raw vision, camB"),
    ("average", "AverageSensorFusion"),
    ("firstFresh", "FashionSensorFusion (first fresh)"),
    ("kalman", "KalmanSensorFusion"),
    ("predictA", "PredictionSensor from camA"),
];

/// Errors are sampled every millisecond of simulated time, from `WARM_UP` to `END`.
const SAMPLE: Duration = Duration::from_millis(1);
const WARM_UP: Duration = Duration::from_secs(1);
const END: Duration = Duration::from_secs(30);

/// The outages of the second run: every 3 s from 3 s, no camera captures anything for 200 ms.
const OUTAGE: Duration = Duration::from_millis(200);

/// The session's runtime: the one place this file reaches into the session for it.
fn runtime(s: &Session) -> &Runtime {
    s.runtime()
}

/// What the runtime holds as `sensor`'s latest pose of `entity`.
fn belief(s: &Session, sensor: SensorHandle, entity: EntityHandle) -> Option<Pose> {
    runtime(s).latest(sensor, entity).map(|m| m.pose)
}

/// Sums of squared position errors, per row.
#[derive(Default, Clone, Copy)]
struct Sum {
    squares: f64,
    samples: u64,
}

impl Sum {
    fn add(&mut self, truth: Pose, belief: Option<Pose>) {
        // Before a sensor's first value there is nothing to be wrong about; after warm-up
        // every one of them has a value, which the test checks.
        if let Some(b) = belief {
            self.squares += (b.x - truth.x).powi(2) + (b.y - truth.y).powi(2);
            self.samples += 1;
        }
    }

    fn rmse(self) -> f64 {
        (self.squares / self.samples as f64).sqrt()
    }
}

/// Runs the application, sampling every row's error each millisecond for which `count(t)`
/// is true; `outages` cuts both cameras during [t, t + 200 ms) at each listed t.
fn run(outages: &[Duration], count: impl Fn(Duration) -> bool) -> (Vec<Sum>, FilterCounts) {
    let mut s = session(XML);
    let robot = entity(&s, "rover");
    let rows: Vec<SensorHandle> = ROWS.iter().map(|(id, _)| sensor(&s, id)).collect();
    let cams = [sensor(&s, "camA"), sensor(&s, "camB")];
    let rates = [0.1, 0.2];
    s.activate("square").expect("activate");
    let mut sums = vec![Sum::default(); ROWS.len()];
    let mut t = Duration::ZERO;
    // Bounded: END / SAMPLE iterations.
    while t < END {
        t += SAMPLE;
        for &o in outages {
            if t == o {
                cams.iter()
                    .for_each(|&c| s.vision_mut().set_drop_rate(c, 1.0));
            }
            if t == o + OUTAGE {
                for (&c, &r) in cams.iter().zip(&rates) {
                    s.vision_mut().set_drop_rate(c, r);
                }
            }
        }
        s.run_until(t, |_| {});
        if t < WARM_UP || !count(t) {
            continue;
        }
        let truth = s.world().pose(robot);
        for (sum, &h) in sums.iter_mut().zip(&rows) {
            sum.add(truth, belief(&s, h, robot));
        }
    }
    let kalman = sensor(&s, "kalman");
    let counts = runtime(&s).filter_counts(kalman).expect("a Kalman fusion");
    (sums, counts)
}

fn print_table(title: &str, (sums, counts): &(Vec<Sum>, FilterCounts)) {
    println!("\n{title}\n");
    println!("| estimate | position RMSE (mm) | samples |");
    println!("|---|---:|---:|");
    for ((_, label), sum) in ROWS.iter().zip(sums) {
        println!("| {label} | {:.1} | {} |", sum.rmse() * 1000.0, sum.samples);
    }
    println!("\nKalman filter: {counts:?}");
}

/// Issue 7's acceptance: on two noisy, lagging, dropping cameras the Kalman fusion's position
/// error is at most 0.7 × the better camera's, and below the average fusion's. Errors are
/// against the truth at the instant the belief is read, so a camera's latency counts, as it
/// does for a robot driving on it.
#[test]
fn kalman_fusion_beats_the_better_camera_and_the_average_on_a_tour() {
    let result = run(&[], |_| true);
    print_table(
        "Two cameras, robot touring at 1 m/s, 1 s to 30 s, seed 7",
        &result,
    );
    let sums = result.0;
    let expected = ((END - WARM_UP).as_millis()) as u64 + 1;
    for ((id, _), sum) in ROWS.iter().zip(&sums) {
        assert_eq!(sum.samples, expected, "{id} had no value at some sample");
    }
    let rmse = |id: &str| sums[ROWS.iter().position(|r| r.0 == id).unwrap()].rmse();
    let better_camera = rmse("camA").min(rmse("camB"));
    let kalman = rmse("kalman");
    assert!(
        kalman <= 0.7 * better_camera,
        "Kalman {kalman:.4} m vs better camera {better_camera:.4} m"
    );
    assert!(
        kalman < rmse("average"),
        "Kalman {kalman:.4} m vs average {:.4} m",
        rmse("average")
    );
}

/// Prediction through a 200 ms outage: every 3 s from 3 s both cameras go dark for 200 ms;
/// errors are counted only during the outages. The entity is not stale yet (staleAfter is
/// 250 ms by default), so the robot keeps driving on the Kalman fusion's prediction.
#[test]
fn prediction_bridges_a_200_ms_outage() {
    let outages: Vec<Duration> = (1..10).map(|k| Duration::from_secs(3 * k)).collect();
    let during = |t: Duration| outages.iter().any(|&o| t >= o && t < o + OUTAGE);
    let result = run(&outages, during);
    print_table(
        "Both cameras dark for 200 ms every 3 s (errors during the outages only), seed 7",
        &result,
    );
    let sums = result.0;
    let rmse = |id: &str| sums[ROWS.iter().position(|r| r.0 == id).unwrap()].rmse();
    // The held camera pose falls behind by the distance driven; both predictions must do
    // clearly better than holding the better camera's last pose.
    let held = rmse("camA");
    assert!(rmse("kalman") < 0.5 * held, "{} vs {held}", rmse("kalman"));
    assert!(
        rmse("predictA") < 0.5 * held,
        "{} vs {held}",
        rmse("predictA")
    );
}
