//! The runtime driven by hand: facade rules, scheduling, safety and events, on applications
//! built in code (the loader has its own tests).

use std::time::Duration;

use easyrobots_core::behaviour::{BehaviourError, BehaviourLogic, Commands, Tick};
use easyrobots_core::kinematics::{Drive, WheelCommand};
use easyrobots_core::model::*;
use easyrobots_core::{Pose, Twist, Vec2};
use easyrobots_runtime::{
    BehaviourState, CommandReason, EventKind, Runtime, RuntimeError, WheelSink,
};

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

/// Two holonomic robots and a ball seen by one plain sensor; behaviours: `chase` (r1 to the
/// ball), `hold` (r1 and r2), `solo` (r2).
fn app() -> Application {
    let mut app = Application::default();
    let vision = app.sensors.insert(Sensor {
        id: "vision".into(),
        confidence: 1.0,
        period: ms(16),
        kind: SensorKind::Plain,
    });
    let robot = |id: &str| Entity {
        id: id.into(),
        sensor: vision,
        kind: EntityKind::Robot(Robot {
            drive: Drive::Holonomic,
            limits: Limits {
                max_speed: Some(Twist::new(1.0, 1.0, 1.0)),
                max_wheel_rim_m_s: None,
            },
            physical: None,
        }),
    };
    let r1 = app.entities.insert(robot("r1"));
    let r2 = app.entities.insert(robot("r2"));
    let ball = app.entities.insert(Entity {
        id: "ball".into(),
        sensor: vision,
        kind: EntityKind::Object { general: false },
    });
    let window = Window {
        min_width: 0.0,
        max_width: 10.0,
        pow_start: -2.0,
        pow_end: -2.0,
    };
    let behaviour = |id: &str, controlled: Vec<EntityHandle>, kind| Behaviour {
        id: id.into(),
        period: ms(10),
        controlled,
        referenced: vec![],
        kind,
    };
    app.behaviours.insert(behaviour(
        "chase",
        vec![r1],
        BehaviourKind::Fields(vec![Field::Circle {
            center: Dot::Entity(ball),
            window,
        }]),
    ));
    app.behaviours
        .insert(behaviour("hold", vec![r1, r2], BehaviourKind::Hold));
    app.behaviours.insert(behaviour(
        "solo",
        vec![r2],
        BehaviourKind::Fields(vec![Field::Uniform {
            value: Vec2::new(0.0, 0.5),
        }]),
    ));
    app
}

#[derive(Default)]
struct Recorder(Vec<(EntityHandle, Twist, Duration)>);

impl WheelSink for Recorder {
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, now: Duration) {
        self.0.push((robot, command.body, now));
    }
}

fn see(rt: &mut Runtime, entity: &str, x: f64, y: f64) {
    rt.push_pose("vision", entity, Pose::new(x, y, 0.0))
        .unwrap();
}

const R1: EntityHandle = EntityHandle::from_index(0);
const R2: EntityHandle = EntityHandle::from_index(1);

#[test]
fn a_second_behaviour_on_the_same_robot_is_refused_naming_both() {
    let mut rt = Runtime::new(app());
    rt.activate_strategy("chase").unwrap();
    let err = rt.activate_strategy("hold").unwrap_err();
    assert_eq!(
        err,
        RuntimeError::Conflict {
            wanted: "hold".into(),
            robot: "r1".into(),
            holder: "chase".into()
        }
    );
    assert!(err.to_string().contains("\"hold\"") && err.to_string().contains("\"chase\""));
    // A behaviour on other robots is fine.
    rt.activate_strategy("solo").unwrap();
    // After deactivating chase, hold still conflicts with solo over r2.
    rt.deactivate_strategy("chase").unwrap();
    assert!(matches!(
        rt.activate_strategy("hold"),
        Err(RuntimeError::Conflict { .. })
    ));
}

#[test]
fn unknown_behaviour_suggests_a_close_id() {
    let mut rt = Runtime::new(app());
    let err = rt.activate_strategy("chsae").unwrap_err();
    assert_eq!(
        err.to_string(),
        "there is no behaviour \"chsae\" (did you mean \"chase\"?)"
    );
}

#[test]
fn ticks_follow_the_period_and_command_through_limits() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    see(&mut rt, "r1", 0.0, 0.0);
    see(&mut rt, "ball", 3.0, 4.0);
    rt.activate_strategy("chase").unwrap();
    rt.advance(ms(95), &mut sink);
    // Ticks at 0, 10, …, 90 ms: ten.
    assert_eq!(rt.behaviours()[0].ticks, 10);
    let times: Vec<Duration> = sink.0.iter().map(|c| c.2).collect();
    assert_eq!(times, (0..10).map(|i| ms(i * 10)).collect::<Vec<_>>());
    // The field is 2 m/s towards the ball along (0.6, 0.8); maxspeed 1 on each component scales
    // the whole twist by 1/1.6, keeping its direction.
    let (robot, body, _) = sink.0[0];
    assert_eq!(robot, R1);
    assert!((body.vx - 1.2 / 1.6).abs() < 1e-12 && (body.vy - 1.0).abs() < 1e-12);
    assert_eq!(rt.next_due(), Some(ms(100)));
}

#[test]
fn deactivation_commands_zero_at_once() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate_strategy("solo").unwrap();
    rt.advance(ms(20), &mut sink);
    assert_eq!(sink.0.last().unwrap().1, Twist::new(0.0, 0.5, 0.0));
    rt.deactivate_strategy("solo").unwrap();
    let before = sink.0.len();
    rt.advance(ms(20), &mut sink);
    assert_eq!(sink.0.len(), before + 1);
    assert_eq!(sink.0.last().unwrap().0, R2);
    assert_eq!(sink.0.last().unwrap().1, Twist::ZERO);
    assert_eq!(rt.behaviours()[2].state, BehaviourState::Inactive);
    assert_eq!(rt.next_due(), None);
}

#[test]
fn a_stale_robot_is_held_at_zero_until_fresh_data_returns() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    let events = rt.subscribe(1024);
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate_strategy("solo").unwrap();
    // staleAfter defaults to 250 ms: the tick at 250 ms still moves, the one at 260 ms does not.
    rt.advance(ms(250), &mut sink);
    assert_eq!(sink.0.last().unwrap().1, Twist::new(0.0, 0.5, 0.0));
    rt.advance(ms(260), &mut sink);
    assert_eq!(sink.0.last().unwrap().1, Twist::ZERO);
    assert!(rt.robot(R2).unwrap().stale);
    rt.advance(ms(400), &mut sink);
    assert!(sink
        .0
        .iter()
        .filter(|c| c.2 > ms(250))
        .all(|c| c.1 == Twist::ZERO));
    // Fresh data: the next tick moves again.
    see(&mut rt, "r2", 0.0, 0.0);
    rt.advance(ms(410), &mut sink);
    assert_eq!(sink.0.last().unwrap().1, Twist::new(0.0, 0.5, 0.0));
    let stale_events: Vec<bool> = events
        .drain()
        .into_iter()
        .filter_map(|e| match e.kind {
            EventKind::Stale { robot, stale } if robot == R2 => Some(stale),
            _ => None,
        })
        .collect();
    assert_eq!(stale_events, vec![true, false]);
}

struct Panicky {
    after: u32,
}

impl BehaviourLogic for Panicky {
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        if self.after == 0 {
            panic!("user code blew up");
        }
        self.after -= 1;
        out.extend(
            tick.controlled
                .iter()
                .map(|&r| (r, Twist::new(0.1, 0.0, 0.0))),
        );
        Ok(())
    }
}

struct Erring;

impl BehaviourLogic for Erring {
    fn tick(&mut self, _: &Tick<'_>, _: &mut Commands) -> Result<(), BehaviourError> {
        Err(BehaviourError::Failed("no ball in sight".into()))
    }
}

#[test]
fn a_failing_behaviour_is_stopped_and_reported_while_the_rest_runs_on() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    let events = rt.subscribe(1024);
    see(&mut rt, "r1", 0.0, 0.0);
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate_with("chase", Box::new(Panicky { after: 2 }))
        .unwrap();
    rt.activate_strategy("solo").unwrap();
    rt.advance(ms(100), &mut sink);
    let reports = rt.behaviours();
    assert_eq!(
        reports[0].state,
        BehaviourState::Failed("panicked: user code blew up".into())
    );
    assert_eq!(reports[0].ticks, 3);
    assert_eq!(reports[0].failures, 1);
    assert_eq!(reports[2].state, BehaviourState::Active);
    assert_eq!(reports[2].ticks, 11);
    // r1's last command is zero (stopped at the failing tick, 20 ms); r2 kept moving.
    let last_r1 = sink.0.iter().rev().find(|c| c.0 == R1).unwrap();
    assert_eq!((last_r1.1, last_r1.2), (Twist::ZERO, ms(20)));
    assert_eq!(
        sink.0.iter().rev().find(|c| c.0 == R2).unwrap().1,
        Twist::new(0.0, 0.5, 0.0)
    );
    assert!(events.drain().iter().any(|e| matches!(
        &e.kind,
        EventKind::Behaviour {
            state: BehaviourState::Failed(_),
            ..
        }
    )));
    // r1 is free again: another behaviour may take it.
    rt.activate_with("chase", Box::new(Erring)).unwrap();
    rt.advance(ms(110), &mut sink);
    assert_eq!(
        rt.behaviours()[0].state,
        BehaviourState::Failed("no ball in sight".into())
    );
}

#[test]
fn a_non_finite_twist_is_a_failure() {
    struct NaNs;
    impl BehaviourLogic for NaNs {
        fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
            out.push((tick.controlled[0], Twist::new(f64::NAN, 0.0, 0.0)));
            Ok(())
        }
    }
    let mut rt = Runtime::new(app());
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate_with("solo", Box::new(NaNs)).unwrap();
    let mut sink = Recorder::default();
    rt.advance(ms(0), &mut sink);
    let state = &rt.behaviours()[2].state;
    assert!(
        matches!(state, BehaviourState::Failed(m) if m.contains("non-finite") && m.contains("r2"))
    );
    assert_eq!(sink.0, vec![(R2, Twist::ZERO, ms(0))]);
}

#[test]
fn a_stuck_observer_loses_events_and_never_delays_a_tick() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    let stuck = rt.subscribe(4); // never read during the run
    let live = rt.subscribe(100_000);
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate_strategy("solo").unwrap();
    for step in 1..=100 {
        see(&mut rt, "r2", 0.0, 0.0);
        rt.advance(ms(step * 10), &mut sink);
    }
    // Every tick ran and commanded, whatever the stuck observer did.
    assert_eq!(rt.behaviours()[2].ticks, 101);
    assert_eq!(sink.0.len(), 101);
    let live_events = live.drain();
    assert!(live_events
        .iter()
        .all(|e| !matches!(e.kind, EventKind::Lagged { .. })));
    let commands = live_events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Command { .. }))
        .count();
    assert_eq!(commands, 101);
    // The stuck one is told how much it missed: everything the live one saw, minus its 4.
    let got = stuck.drain();
    assert_eq!(
        got[0].kind,
        EventKind::Lagged {
            missed: live_events.len() as u64 - 4
        }
    );
    assert_eq!(got.len(), 5);
}

#[test]
fn command_timeout_stops_a_robot_whose_commands_stopped() {
    // A behaviour with a period longer than the timeout: between its ticks the robot is stopped.
    let mut a = app();
    a.behaviours.get_mut(BehaviourHandle::from_index(2)).period = ms(2000);
    // Poses stay fresh here: this is about the timeout, not the stale rule.
    a.safety.stale_after = ms(10_000);
    let mut rt = Runtime::new(a);
    let mut sink = Recorder::default();
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate_strategy("solo").unwrap();
    rt.advance(ms(0), &mut sink);
    assert_eq!(rt.next_due(), Some(ms(500)));
    see(&mut rt, "r2", 0.0, 0.0);
    rt.advance(ms(500), &mut sink);
    let last = sink.0.last().unwrap();
    assert_eq!((last.1, last.2), (Twist::ZERO, ms(500)));
}

#[test]
fn a_moving_robot_is_stopped_the_moment_its_pose_goes_stale() {
    // Ticks every 400 ms, staleAfter 50 ms: the stop must not wait for the next tick.
    let mut a = app();
    a.behaviours.get_mut(BehaviourHandle::from_index(2)).period = ms(400);
    a.safety.stale_after = ms(50);
    let mut rt = Runtime::new(a);
    let mut sink = Recorder::default();
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate_strategy("solo").unwrap();
    rt.advance(ms(0), &mut sink);
    assert_eq!(sink.0.last().unwrap().1, Twist::new(0.0, 0.5, 0.0));
    // The pose measured at 0 is stale just after 50 ms: that is when the runtime wants to run.
    let due = rt.next_due().unwrap();
    assert!(due > ms(50) && due < ms(51), "{due:?}");
    rt.advance(due, &mut sink);
    let (robot, twist, at) = *sink.0.last().unwrap();
    assert_eq!((robot, twist, at), (R2, Twist::ZERO, due));
    assert!(rt.robot(R2).unwrap().stale);
}

#[test]
fn a_behaviour_period_under_a_millisecond_runs_at_1_khz() {
    let mut a = app();
    a.behaviours.get_mut(BehaviourHandle::from_index(2)).period = Duration::from_micros(30);
    let mut rt = Runtime::new(a);
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate_strategy("solo").unwrap();
    rt.advance(ms(10), &mut NoSinkRecorder);
    // Ticks at 0, 1, …, 10 ms.
    assert_eq!(rt.behaviours()[2].ticks, 11);
}

#[test]
fn deactivating_a_failed_behaviour_leaves_the_robot_of_its_successor_alone() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    see(&mut rt, "r1", 0.0, 0.0);
    see(&mut rt, "r2", 0.0, 0.0);
    // "solo" fails on r2 and releases it; "hold" (r1 and r2) takes r2 over, moving it.
    rt.activate_with("solo", Box::new(Erring)).unwrap();
    rt.advance(ms(0), &mut sink);
    assert!(matches!(
        rt.behaviours()[2].state,
        BehaviourState::Failed(_)
    ));
    rt.activate_with("hold", Box::new(Panicky { after: 100 }))
        .unwrap();
    rt.advance(ms(10), &mut sink);
    assert_eq!(sink.0.last().unwrap().1, Twist::new(0.1, 0.0, 0.0));
    sink.0.clear();
    // Deactivating the failed "solo" must not stop r2, which is "hold"'s now.
    rt.deactivate_strategy("solo").unwrap();
    rt.advance(ms(10), &mut sink);
    assert!(sink.0.is_empty(), "{:?}", sink.0);
    assert_eq!(rt.behaviours()[2].state, BehaviourState::Inactive);
    assert_eq!(rt.robot(R2).unwrap().twist, Twist::new(0.1, 0.0, 0.0));
}

#[test]
fn a_finite_twist_that_overflows_the_kinematics_fails_the_behaviour() {
    struct Huge;
    impl BehaviourLogic for Huge {
        fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
            out.push((tick.controlled[0], Twist::new(1.5e308, 1.5e308, 0.0)));
            Ok(())
        }
    }
    let mut rt = Runtime::new(app());
    // Heading π/4: the body-frame vx is (1.5e308 + 1.5e308)·cos(π/4) ≈ 2.1e308, past f64::MAX.
    rt.push_pose(
        "vision",
        "r2",
        Pose::new(0.0, 0.0, std::f64::consts::FRAC_PI_4),
    )
    .unwrap();
    rt.activate_with("solo", Box::new(Huge)).unwrap();
    let mut sink = Recorder::default();
    rt.advance(ms(0), &mut sink);
    let state = &rt.behaviours()[2].state;
    assert!(
        matches!(state, BehaviourState::Failed(m) if m.contains("not finite") && m.contains("r2")),
        "{state:?}"
    );
    assert!(!sink.0.is_empty());
    assert!(
        sink.0.iter().all(|c| c.0 == R2 && c.1 == Twist::ZERO),
        "{:?}",
        sink.0
    );
}

#[test]
fn events_report_commands_with_their_reason() {
    let mut rt = Runtime::new(app());
    let events = rt.subscribe(64);
    see(&mut rt, "r2", 1.0, 2.0);
    rt.activate_strategy("solo").unwrap();
    rt.advance(ms(0), &mut NoSinkRecorder);
    let kinds: Vec<EventKind> = events.drain().into_iter().map(|e| e.kind).collect();
    assert!(kinds.contains(&EventKind::Pose {
        entity: R2,
        pose: Pose::new(1.0, 2.0, 0.0),
        measured_at: ms(0)
    }));
    assert!(kinds.iter().any(|k| matches!(
        k,
        EventKind::Command { robot, reason: CommandReason::Behaviour(_), .. } if *robot == R2
    )));
    assert!(kinds.contains(&EventKind::SensorHealth {
        sensor: SensorHandle::from_index(0),
        healthy: true
    }));
}

struct NoSinkRecorder;
impl WheelSink for NoSinkRecorder {
    fn send(&mut self, _: EntityHandle, _: &WheelCommand, _: Duration) {}
}

#[test]
fn stop_all_deactivates_everything_and_stops_every_robot() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    see(&mut rt, "r1", 0.0, 0.0);
    see(&mut rt, "r2", 0.0, 0.0);
    see(&mut rt, "ball", 1.0, 0.0);
    rt.activate_strategy("chase").unwrap();
    rt.activate_strategy("solo").unwrap();
    rt.advance(ms(30), &mut sink);
    assert!(sink.0.iter().any(|c| c.1 != Twist::ZERO));
    rt.stop_all();
    sink.0.clear();
    rt.advance(ms(30), &mut sink);
    // Both robots got a zero command, nothing is active or scheduled, and nothing moves later.
    let mut stopped: Vec<EntityHandle> = sink.0.iter().map(|c| c.0).collect();
    stopped.sort();
    stopped.dedup();
    assert_eq!(stopped, vec![R1, R2]);
    assert!(sink.0.iter().all(|c| c.1 == Twist::ZERO));
    assert_eq!(rt.active().count(), 0);
    assert_eq!(rt.next_due(), None);
    sink.0.clear();
    rt.advance(ms(1000), &mut sink);
    assert!(sink.0.is_empty());
    // And the robots are free: "hold" (r1 and r2) can now be activated.
    rt.activate_strategy("hold").unwrap();
}

#[test]
fn load_application_replaces_the_app_and_keeps_observers() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut rt = Runtime::new(app());
    let events = rt.subscribe(1024);
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate_strategy("solo").unwrap();
    rt.advance(ms(10), &mut NoSinkRecorder);

    // A broken file is refused with the loader's located message; the running app stays.
    let dir = std::env::temp_dir().join(format!("easyrobots-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.xml");
    std::fs::write(
        &broken,
        "<application>\n  <entity id=\"x\" positionId=\"nowhere\"/>\n",
    )
    .unwrap();
    let mut sink = Recorder::default();
    let err = rt.load_application(&broken, &mut sink).unwrap_err();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        matches!(&err, RuntimeError::Load(text) if text.contains("broken.xml:")),
        "{err}"
    );
    assert_eq!(rt.behaviours()[2].state, BehaviourState::Active);

    assert!(sink.0.is_empty());

    // A good one replaces it: the old behaviour is stopped and its robots commanded to zero
    // through the old sink, the new file's behaviours are there, inactive, and the observer
    // hears about it all.
    rt.load_application(&root.join("examples/chase.xml"), &mut sink)
        .unwrap();
    let zeroed: Vec<(EntityHandle, Twist)> = sink.0.iter().map(|c| (c.0, c.1)).collect();
    assert!(
        zeroed.contains(&(R1, Twist::ZERO)) && zeroed.contains(&(R2, Twist::ZERO)),
        "{zeroed:?}"
    );
    assert!(zeroed.iter().all(|c| c.1 == Twist::ZERO));
    // Nothing of the old application is left to send to the new one.
    sink.0.clear();
    rt.advance(ms(20), &mut sink);
    assert!(sink.0.is_empty());
    let ids: Vec<String> = rt.behaviours().into_iter().map(|b| b.id).collect();
    assert_eq!(ids, vec!["chaseBall".to_owned()]);
    assert_eq!(rt.active().count(), 0);
    let seen = events.drain();
    assert!(seen.iter().any(|e| matches!(
        &e.kind,
        EventKind::Command { robot, twist, reason: CommandReason::Stopped, .. } if *robot == R2 && *twist == Twist::ZERO
    )));
    rt.activate_strategy("chaseBall").unwrap();
    assert!(events.drain().iter().any(|e| matches!(
        e.kind,
        EventKind::Behaviour {
            state: BehaviourState::Active,
            ..
        }
    )));
}
