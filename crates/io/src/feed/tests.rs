use super::*;
use crate::ssl::{Ball, Detection, Packet, Robot, Team};

const SENSOR: SensorHandle = SensorHandle::from_index(2);
const R0: EntityHandle = EntityHandle::from_index(0);
const R1: EntityHandle = EntityHandle::from_index(1);
const BALL: EntityHandle = EntityHandle::from_index(2);

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn feed() -> SslFeed {
    let robot = |number, entity| Track {
        object: SslObject::Robot {
            team: ModelTeam::Blue,
            number,
        },
        entity,
    };
    SslFeed::new(
        SENSOR,
        &[
            robot(0, R0),
            robot(1, R1),
            Track {
                object: SslObject::Ball,
                entity: BALL,
            },
        ],
    )
}

fn robot(id: u32, confidence: f64, x_m: f64, orientation: Option<f64>) -> Robot {
    Robot {
        team: Team::Blue,
        id,
        confidence,
        x_m,
        y_m: 0.5,
        orientation_rad: orientation,
    }
}

/// A frame of `camera` captured at sender time `t` s and sent 2 ms later.
fn frame(camera: u32, t: f64, robots: Vec<Robot>, balls: Vec<Ball>) -> Packet {
    Packet {
        detection: Some(Detection {
            camera_id: camera,
            frame_number: 1,
            t_capture_s: t,
            t_sent_s: t + 0.002,
            balls,
            robots,
        }),
        geometry: None,
    }
}

/// The same measurements, times within 1 µs (they went through f64 seconds).
#[track_caller]
fn same(got: &[Measurement], want: &[Measurement]) {
    let strip = |v: &[Measurement]| {
        v.iter()
            .map(|m| (m.sensor, m.entity, m.pose))
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(got), strip(want), "{got:?}");
    for (g, w) in got.iter().zip(want) {
        let d = g.measured_at.abs_diff(w.measured_at);
        assert!(d <= Duration::from_micros(1), "{got:?} vs {want:?}");
    }
}

fn m(entity: EntityHandle, x: f64, y: f64, theta: f64, at: Duration) -> Measurement {
    Measurement {
        sensor: SENSOR,
        entity,
        pose: Pose::new(x, y, theta),
        measured_at: at,
    }
}

/// The sender's clock reads ours + 1000 s; each frame is sent 2 ms after its capture and
/// arrives 1 ms later. With no shorter delay seen, the estimate counts that 1 ms as offset, so
/// a capture at sender time 1000.100 s reads 0.101 s on our clock.
#[test]
fn the_less_confident_camera_first_is_replaced_by_the_more_confident_one() {
    let mut f = feed();
    let got = f.packet(
        frame(0, 1000.100, vec![robot(0, 0.6, 1.0, Some(0.1))], vec![]),
        ms(103),
    );
    // Offset = 0.103 − 1000.102 s; capture = 1000.100 + offset = 0.101 s.
    same(&got, &[m(R0, 1.0, 0.5, 0.1, ms(101))]);
    // Camera 1 saw the same instant 1 ms earlier, more confidently.
    let got = f.packet(
        frame(1, 1000.099, vec![robot(0, 0.9, 1.01, Some(0.2))], vec![]),
        ms(102),
    );
    // Its own capture (0.100 s) is before the first's, so it takes the first's time.
    same(&got, &[m(R0, 1.01, 0.5, 0.2, ms(101))]);
}

#[test]
fn the_more_confident_camera_first_stands() {
    let mut f = feed();
    let got = f.packet(
        frame(1, 1000.100, vec![robot(0, 0.9, 1.01, Some(0.2))], vec![]),
        ms(103),
    );
    same(&got, &[m(R0, 1.01, 0.5, 0.2, ms(101))]);
    // Camera 0's frame of the same instant: robot 0 less confident (not delivered), robot 1
    // only it sees (delivered), the ball only it sees (delivered, heading 0).
    let ball = Ball {
        confidence: 0.8,
        x_m: -0.25,
        y_m: 0.75,
        z_m: None,
    };
    let got = f.packet(
        frame(
            0,
            1000.104,
            vec![
                robot(0, 0.6, 1.0, Some(0.1)),
                robot(1, 0.7, 2.0, Some(-1.0)),
            ],
            vec![ball],
        ),
        ms(107),
    );
    same(
        &got,
        &[
            m(BALL, -0.25, 0.75, 0.0, ms(105)),
            m(R1, 2.0, 0.5, -1.0, ms(105)),
        ],
    );
}

/// A frame of the next instant (16 ms on) is not merged with the previous one: the less
/// confident camera's robot is delivered.
#[test]
fn frames_of_different_instants_are_not_merged() {
    let mut f = feed();
    f.packet(
        frame(1, 1000.100, vec![robot(0, 0.9, 1.0, Some(0.0))], vec![]),
        ms(103),
    );
    let got = f.packet(
        frame(0, 1000.116, vec![robot(0, 0.5, 1.1, Some(0.0))], vec![]),
        ms(119),
    );
    same(&got, &[m(R0, 1.1, 0.5, 0.0, ms(117))]);
}

#[test]
fn a_robot_without_orientation_keeps_its_last_heading_or_waits_for_one() {
    let mut f = feed();
    let got = f.packet(
        frame(0, 1000.0, vec![robot(0, 0.9, 1.0, None)], vec![]),
        ms(3),
    );
    assert_eq!(got, vec![]);
    assert_eq!(f.stats().headless, 1);
    f.packet(
        frame(0, 1000.1, vec![robot(0, 0.9, 1.0, Some(0.7))], vec![]),
        ms(103),
    );
    let got = f.packet(
        frame(0, 1000.2, vec![robot(0, 0.9, 1.2, None)], vec![]),
        ms(203),
    );
    same(&got, &[m(R0, 1.2, 0.5, 0.7, ms(201))]);
    assert_eq!(f.stats().headless, 1);
}

#[test]
fn untracked_detections_are_counted_one_by_one() {
    let mut f = SslFeed::new(
        SENSOR,
        &[Track {
            object: SslObject::Robot {
                team: ModelTeam::Yellow,
                number: 3,
            },
            entity: R0,
        }],
    );
    let ball = Ball {
        confidence: 0.5,
        x_m: 0.0,
        y_m: 0.0,
        z_m: None,
    };
    let mut yellow3 = robot(3, 0.9, 1.0, Some(0.0));
    yellow3.team = Team::Yellow;
    // Blue 3 and blue 4 (not tracked: the track is yellow 3), two ball candidates (no ball
    // track): four untracked detections; yellow 3 is delivered.
    let got = f.packet(
        frame(
            0,
            5.0,
            vec![
                yellow3,
                robot(3, 0.9, 0.0, Some(0.0)),
                robot(4, 0.9, 0.0, None),
            ],
            vec![ball, ball],
        ),
        ms(3),
    );
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].entity, R0);
    assert_eq!(f.stats().untracked, 4);
    assert_eq!(f.stats().headless, 0);
}

#[test]
fn a_camera_id_above_the_largest_is_absurd() {
    let mut f = feed();
    let got = f.packet(
        frame(
            MAX_CAMERA_ID + 1,
            1.0,
            vec![robot(0, 0.9, 1.0, Some(0.0))],
            vec![],
        ),
        ms(3),
    );
    assert_eq!(got, vec![]);
    assert_eq!(f.stats().absurd, 1);
    let got = f.packet(
        frame(
            MAX_CAMERA_ID,
            1.0,
            vec![robot(0, 0.9, 1.0, Some(0.0))],
            vec![],
        ),
        ms(3),
    );
    assert_eq!(got.len(), 1);
}

/// Camera 0's sender clock reads ours + 10 s; camera 1's ours + 7 h + 10 s.
#[test]
fn impossible_times_are_absurd_and_each_camera_keeps_its_own_clock() {
    let mut f = feed();
    let r = |confidence| vec![robot(0, confidence, 1.0, Some(0.0))];
    let timed = |t_capture_s, t_sent_s| Packet {
        detection: Some(Detection {
            camera_id: 0,
            frame_number: 1,
            t_capture_s,
            t_sent_s,
            balls: vec![],
            robots: r(0.9),
        }),
        geometry: None,
    };
    // Sent at local 13 ms, captured 3 s before: stale.
    assert_eq!(f.packet(timed(7.0, 10.013), ms(13)), vec![]);
    // Sent at local 18 ms, captured 2 s after it was sent.
    assert_eq!(f.packet(timed(12.0, 10.018), ms(18)), vec![]);
    assert_eq!(f.stats().absurd, 2);
    // Offset −10 s (no delay seen): captured at local 100 ms.
    same(
        &f.packet(frame(0, 10.1, r(0.9), vec![]), ms(103)),
        &[m(R0, 1.0, 0.5, 0.0, ms(100))],
    );
    // Camera 1, more confident, same instant: its own offset (−25 209.998 s), no reset.
    let got = f.packet(frame(1, 25_210.1, r(0.95), vec![]), ms(104));
    same(&got, &[m(R0, 1.0, 0.5, 0.0, ms(102))]);
    assert_eq!(f.stats().clock_resets, 0);
}

#[test]
fn the_latest_geometry_is_kept() {
    let mut f = feed();
    assert_eq!(f.field(), None);
    let size = |l| ssl::FieldSize {
        field_length_m: l,
        field_width_m: 6.0,
        goal_width_m: 1.0,
        goal_depth_m: 0.18,
        boundary_width_m: 0.3,
    };
    for l in [9.0, 12.0] {
        let got = f.packet(
            Packet {
                detection: None,
                geometry: Some(size(l)),
            },
            ms(1),
        );
        assert_eq!(got, vec![]);
    }
    assert_eq!(f.field(), Some(size(12.0)));
}

fn doraemon_feed() -> DoraemonFeed {
    DoraemonFeed::new(
        SENSOR,
        &[
            Track {
                object: "robot1".to_owned(),
                entity: R0,
            },
            Track {
                object: "ball".to_owned(),
                entity: BALL,
            },
        ],
    )
}

#[test]
fn doraemon_measurements_are_dated_by_arrival() {
    let mut f = doraemon_feed();
    let text = "4 7\n0 0 3000\nrobot1 1 1500 -250 0 0.5\nball 0\nother 1 0 0 0 0\nlost2 no\n";
    let got = f.datagram(text.as_bytes(), ms(42));
    same(&got, &[m(R0, 1.5, -0.25, 0.5, ms(42))]);
    // `other` is found and untracked; `ball` and `lost2` are lost: nothing.
    let want = SourceCounts {
        datagrams: 1,
        untracked: 1,
        last_datagram: Some(ms(42)),
        ..SourceCounts::default()
    };
    assert_eq!(f.stats(), want);
}

#[test]
fn doraemon_refusals_are_counted_by_kind() {
    let mut f = doraemon_feed();
    assert_eq!(
        f.datagram(b"1 1\n0 0 0\nrobot1 1 NaN 0 0 0\n", ms(1)),
        vec![]
    );
    assert_eq!(
        f.datagram(b"1 1\n0 0 0\nrobot1 1 200001 0 0 0\n", ms(2)),
        vec![]
    );
    assert_eq!(f.datagram(b"2 1\n0 0 0\nrobot1 1 0 0 0 0\n", ms(3)), vec![]);
    assert_eq!(f.datagram(b"\xff\x00garbage", ms(4)), vec![]);
    let s = f.stats();
    assert_eq!((s.datagrams, s.absurd, s.malformed), (4, 2, 2));
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        /// Whatever the bytes, a feed never panics, every datagram is counted once, and
        /// nothing it delivers is dated after its arrival or more than 1 s before it.
        #[test]
        fn any_datagrams_are_counted_once_and_dated_within_a_second(
            datagrams in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..120), 1..20),
            step_ms in 0u64..50,
        ) {
            let mut ssl = feed();
            let mut dor = doraemon_feed();
            for (i, bytes) in datagrams.iter().enumerate() {
                let arrived = ms(1000 + step_ms * i as u64);
                for m in ssl.datagram(bytes, arrived).into_iter().chain(dor.datagram(bytes, arrived)) {
                    prop_assert!(m.measured_at <= arrived);
                    prop_assert!(arrived - m.measured_at <= Duration::from_secs(1));
                }
            }
            for s in [ssl.stats(), dor.stats()] {
                prop_assert_eq!(s.datagrams, datagrams.len() as u64);
                prop_assert!(s.malformed + s.absurd <= s.datagrams);
            }
        }

        /// Any pair of sender times (finite, not negative, as the decoder lets through) maps to
        /// an instant within 1 s before the arrival, or is refused.
        #[test]
        fn any_sender_times_map_within_a_second_or_are_refused(
            times in proptest::collection::vec((0.0f64..1e10, 0.0f64..2.0, 0u64..100), 1..50),
        ) {
            let mut c = ClockMap::new();
            let mut arrived = ms(10);
            for (t_sent, back, step) in times {
                arrived += ms(step);
                if let Ok(at) = c.map(t_sent - back, t_sent, arrived) {
                    prop_assert!(at <= arrived && arrived - at <= Duration::from_secs(1));
                }
            }
        }
    }
}
