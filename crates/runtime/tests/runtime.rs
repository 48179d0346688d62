//! The runtime driven by hand: facade rules, scheduling, safety and events, on applications
//! built in code (the loader has its own tests).

use std::time::Duration;

use easyrobots_core::behaviour::{BehaviourError, BehaviourLogic, Commands, Tick};
use easyrobots_core::kinematics::{Drive, WheelCommand};
use easyrobots_core::model::*;
use easyrobots_core::{Pose, Twist, Vec2};
use easyrobots_runtime::{
    BehaviourState, CommandReason, EventKind, FilterCounts, Runtime, RuntimeError, SensorStats,
    WheelSink,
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
        tick: easyrobots_core::model::TickMode::Period,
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

/// A pose of `entity` pushed to the plain sensor at the runtime's current time.
fn see(rt: &mut Runtime, entity: &str, x: f64, y: f64) {
    let now = rt.now();
    rt.push_pose("vision", entity, Pose::new(x, y, 0.0), now)
        .unwrap();
}

const R1: EntityHandle = EntityHandle::from_index(0);
const R2: EntityHandle = EntityHandle::from_index(1);

#[test]
fn a_second_behaviour_on_the_same_robot_is_refused_naming_both() {
    let mut rt = Runtime::new(app());
    rt.activate("chase").unwrap();
    let err = rt.activate("hold").unwrap_err();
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
    rt.activate("solo").unwrap();
    // After deactivating chase, hold still conflicts with solo over r2.
    rt.deactivate("chase", &mut NoSinkRecorder).unwrap();
    assert!(matches!(
        rt.activate("hold"),
        Err(RuntimeError::Conflict { .. })
    ));
}

#[test]
fn unknown_behaviour_suggests_a_close_id() {
    let mut rt = Runtime::new(app());
    let err = rt.activate("chsae").unwrap_err();
    assert_eq!(
        err.to_string(),
        "there is no behaviour \"chsae\" (did you mean `chase`?)"
    );
    let err = rt.deactivate("chsae", &mut NoSinkRecorder).unwrap_err();
    assert!(matches!(
        err,
        RuntimeError::Unknown {
            kind: "behaviour",
            ..
        }
    ));
}

#[test]
fn an_unknown_id_with_nothing_close_lists_the_valid_ones() {
    let mut rt = Runtime::new(app());
    let err = rt.activate("attack").unwrap_err();
    assert_eq!(
        err.to_string(),
        "there is no behaviour \"attack\" (known behaviours: `chase`, `hold`, `solo`)"
    );
    let err = rt
        .push_pose("camera", "r1", Pose::new(0.0, 0.0, 0.0), ms(0))
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "there is no sensor \"camera\" (known sensors: `vision`)"
    );
    let err = rt
        .push_pose("vision", "goalie", Pose::new(0.0, 0.0, 0.0), ms(0))
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "there is no entity \"goalie\" (known entities: `r1`, `r2`, `ball`)"
    );
    // A close one is suggested instead.
    let err = rt
        .push_pose("vision", "bal", Pose::new(0.0, 0.0, 0.0), ms(0))
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "there is no entity \"bal\" (did you mean `ball`?)"
    );
}

#[test]
fn poses_cannot_be_pushed_to_a_sensor_that_computes_its_own() {
    let mut a = app();
    a.sensors.insert(Sensor {
        id: "guess".into(),
        confidence: 1.0,
        period: ms(16),
        kind: SensorKind::Prediction(Prediction {
            managed: R1,
            reference: None,
        }),
    });
    let mut rt = Runtime::new(a);
    let err = rt
        .push_pose("guess", "r1", Pose::new(0.0, 0.0, 0.0), ms(0))
        .unwrap_err();
    assert_eq!(err, RuntimeError::NotPushable("guess".into()));
    assert!(rt.observation(R1).is_none());
}

#[test]
fn ticks_follow_the_period_and_command_through_limits() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    see(&mut rt, "r1", 0.0, 0.0);
    see(&mut rt, "ball", 3.0, 4.0);
    rt.activate("chase").unwrap();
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
fn deactivation_reaches_the_actuators_before_the_call_returns() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate("solo").unwrap();
    rt.advance(ms(20), &mut sink);
    assert_eq!(sink.0.last().unwrap().1, Twist::new(0.0, 0.5, 0.0));
    let before = sink.0.len();
    rt.deactivate("solo", &mut sink).unwrap();
    // One zero for r2, sent by the call itself, stamped with the runtime's time.
    assert_eq!(sink.0.len(), before + 1);
    assert_eq!(*sink.0.last().unwrap(), (R2, Twist::ZERO, ms(20)));
    // Nothing is left for the next advance to send.
    rt.advance(ms(20), &mut sink);
    assert_eq!(sink.0.len(), before + 1);
    assert_eq!(rt.behaviours()[2].state, BehaviourState::Inactive);
    assert_eq!(rt.next_due(), None);
    // Deactivating it again sends nothing.
    rt.deactivate("solo", &mut sink).unwrap();
    assert_eq!(sink.0.len(), before + 1);
}

#[test]
fn a_stale_robot_is_held_at_zero_until_fresh_data_returns() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    let events = rt.subscribe(1024);
    see(&mut rt, "r2", 0.0, 0.0);
    rt.activate("solo").unwrap();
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
    rt.activate("solo").unwrap();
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
    rt.activate("solo").unwrap();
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
    rt.activate("solo").unwrap();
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
    rt.activate("solo").unwrap();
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
    rt.activate("solo").unwrap();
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
    rt.deactivate("solo", &mut sink).unwrap();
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
        ms(0),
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
    // The robot is zeroed once (the overflow and the failure both ask for zero at that instant).
    assert_eq!(sink.0, vec![(R2, Twist::ZERO, ms(0))]);
}

#[test]
fn events_report_commands_with_their_reason() {
    let mut rt = Runtime::new(app());
    let events = rt.subscribe(64);
    see(&mut rt, "r2", 1.0, 2.0);
    rt.activate("solo").unwrap();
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
    rt.activate("chase").unwrap();
    rt.activate("solo").unwrap();
    rt.advance(ms(30), &mut sink);
    assert!(sink.0.iter().any(|c| c.1 != Twist::ZERO));
    sink.0.clear();
    rt.stop_all(&mut sink);
    // Each robot got exactly one zero command, during the call; nothing is active or
    // scheduled, and nothing moves later.
    assert_eq!(
        sink.0,
        vec![(R1, Twist::ZERO, ms(30)), (R2, Twist::ZERO, ms(30))]
    );
    sink.0.clear();
    rt.advance(ms(30), &mut sink);
    assert!(sink.0.is_empty());
    assert_eq!(rt.active().count(), 0);
    assert_eq!(rt.next_due(), None);
    sink.0.clear();
    rt.advance(ms(1000), &mut sink);
    assert!(sink.0.is_empty());
    // And the robots are free: "hold" (r1 and r2) can now be activated.
    rt.activate("hold").unwrap();
}

/// Another application: r2 and r1 swapped, so the old handles point at the other robot, and
/// one behaviour, `drive` (r1 along +x).
fn swapped_app() -> Application {
    let a = app();
    let mut b = Application::default();
    let vision = b
        .sensors
        .insert(a.sensors.get(SensorHandle::from_index(0)).clone());
    let mut take = |h: EntityHandle| {
        let mut e = a.entities.get(h).clone();
        e.sensor = vision;
        b.entities.insert(e)
    };
    let r2 = take(R2);
    let r1 = take(R1);
    assert_eq!((r2, r1), (R1, R2));
    b.behaviours.insert(Behaviour {
        id: "drive".into(),
        period: ms(10),
        tick: easyrobots_core::model::TickMode::Period,
        controlled: vec![r1],
        referenced: vec![],
        kind: BehaviourKind::Fields(vec![Field::Uniform {
            value: Vec2::new(0.3, 0.0),
        }]),
    });
    b
}

#[test]
fn replacing_the_application_stops_the_old_one_and_tells_observers() {
    let mut rt = Runtime::new(app());
    let events = rt.subscribe(1024);
    // An observer's first event is the application it is watching.
    let first = events.try_next().unwrap();
    let EventKind::Application(running) = first.kind else {
        panic!("first event: {first:?}")
    };
    assert!(std::sync::Arc::ptr_eq(&running.app, rt.app()));
    assert_eq!(running.generation, rt.generation());
    let old = rt.generation();

    see(&mut rt, "r1", 0.0, 0.0);
    see(&mut rt, "r2", 0.0, 0.0);
    see(&mut rt, "ball", 1.0, 0.0);
    rt.activate("chase").unwrap();
    rt.activate("solo").unwrap();
    rt.advance(ms(10), &mut NoSinkRecorder);
    events.drain();

    // The old robots are zeroed, once each, through the old sink, before the call returns.
    let mut sink = Recorder::default();
    rt.replace_application(swapped_app(), &mut sink);
    assert_eq!(
        sink.0,
        vec![(R1, Twist::ZERO, ms(10)), (R2, Twist::ZERO, ms(10))]
    );
    // Nothing of the old application is left to send to the new one; time went on.
    sink.0.clear();
    rt.advance(ms(20), &mut sink);
    assert!(sink.0.is_empty());
    assert_eq!(rt.now(), ms(20));
    let ids: Vec<String> = rt.behaviours().into_iter().map(|b| b.id).collect();
    assert_eq!(ids, vec!["drive".to_owned()]);
    assert_eq!(rt.active().count(), 0);
    assert_ne!(rt.generation(), old);

    // The observer heard the stops, then the new application, carried by the event itself.
    let seen = events.drain();
    let replaced = seen
        .iter()
        .position(|e| matches!(&e.kind, EventKind::Application(_)))
        .expect("an application event");
    let EventKind::Application(running) = &seen[replaced].kind else {
        unreachable!()
    };
    assert!(std::sync::Arc::ptr_eq(&running.app, rt.app()));
    assert_eq!(running.generation, rt.generation());
    assert_eq!(running.app.entities.get(R1).id, "r2");
    assert!(seen[..replaced].iter().any(|e| matches!(
        &e.kind,
        EventKind::Command { robot, twist, reason: CommandReason::Stopped, .. } if *robot == R2 && *twist == Twist::ZERO
    )));
    rt.activate("drive").unwrap();
    assert!(events.drain().iter().any(|e| matches!(
        e.kind,
        EventKind::Behaviour {
            state: BehaviourState::Active,
            ..
        }
    )));
}

#[test]
fn a_measurement_made_for_the_old_application_is_refused_by_the_new_one() {
    let mut rt = Runtime::new(app());
    let old = rt.generation();
    let vision = SensorHandle::from_index(0);
    rt.replace_application(swapped_app(), &mut NoSinkRecorder);
    // A vision client set up for the old application still thinks R1 is "r1"; in the new
    // application R1 is "r2". Its measurement must not move "r2".
    let m = Measurement {
        sensor: vision,
        entity: R1,
        pose: Pose::new(3.0, 0.0, 0.0),
        measured_at: ms(0),
    };
    let err = rt.measure(old, m, ms(0)).unwrap_err();
    assert_eq!(
        err,
        RuntimeError::OtherApplication {
            got: old,
            current: rt.generation()
        }
    );
    assert!(rt.observation(R1).is_none());
    assert_eq!(rt.sensor_stats(vision).unwrap().delivered, 0);
    // The same measurement made for the running application is taken.
    rt.measure(rt.generation(), m, ms(0)).unwrap();
    assert_eq!(rt.observation(R1).unwrap().pose, Pose::new(3.0, 0.0, 0.0));
    // Generations are never reused, even by a runtime made afresh.
    let other = Runtime::new(app());
    assert!(other.generation() != old && other.generation() != rt.generation());
}

#[test]
fn a_pose_stamped_in_the_future_goes_stale_after_stale_after_from_its_arrival() {
    let mut rt = Runtime::new(app());
    let events = rt.subscribe(1024);
    let mut sink = Recorder::default();
    let vision = SensorHandle::from_index(0);
    rt.advance(ms(100), &mut sink);
    // A camera whose clock is 10 s ahead: the pose of r2 arrives at 100 ms stamped 10.1 s.
    rt.measure(
        rt.generation(),
        Measurement {
            sensor: vision,
            entity: R2,
            pose: Pose::new(0.0, 0.0, 0.0),
            measured_at: ms(10_100),
        },
        ms(100),
    )
    .unwrap();
    assert_eq!(rt.observation(R2).unwrap().measured_at, ms(100));
    let stats = rt.sensor_stats(vision).unwrap();
    assert_eq!((stats.delivered, stats.future_stamped), (1, 1));
    assert!(events.drain().iter().any(|e| e.kind
        == EventKind::FutureStamp {
            sensor: vision,
            entity: R2,
            ahead: ms(10_000)
        }
        && e.t == ms(100)));
    // Then no more vision. "solo" drives r2 until its pose is older than staleAfter (250 ms)
    // counted from the arrival: stopped just after 350 ms, not after 10.35 s.
    rt.activate("solo").unwrap();
    rt.advance(ms(100), &mut sink);
    assert_eq!(sink.0.last().unwrap().1, Twist::new(0.0, 0.5, 0.0));
    while let Some(due) = rt.next_due().filter(|&t| t <= ms(2_000)) {
        rt.advance(due, &mut sink);
    }
    let last_moving = sink.0.iter().rev().find(|c| c.1 != Twist::ZERO).unwrap().2;
    let first_stop = sink
        .0
        .iter()
        .find(|c| c.1 == Twist::ZERO)
        .expect("the stale rule stopped r2")
        .2;
    assert_eq!(last_moving, ms(350));
    assert!(
        first_stop > ms(350) && first_stop < ms(351),
        "{first_stop:?}"
    );
    assert!(rt.robot(R2).unwrap().stale);
}

#[test]
fn push_pose_stamps_the_time_it_is_called_with() {
    let mut rt = Runtime::new(app());
    let mut sink = Recorder::default();
    rt.advance(ms(100), &mut sink);
    // Pushed at 180 ms on the driver's clock, before the runtime advanced there.
    rt.push_pose("vision", "r2", Pose::new(1.0, 0.0, 0.0), ms(180))
        .unwrap();
    assert_eq!(rt.observation(R2).unwrap().measured_at, ms(180));
    assert_eq!(
        rt.sensor_stats(SensorHandle::from_index(0))
            .unwrap()
            .future_stamped,
        0
    );
    // So r2, driven from 180 ms, is stale only after 430 ms.
    rt.advance(ms(180), &mut sink);
    rt.activate("solo").unwrap();
    rt.advance(ms(430), &mut sink);
    assert_eq!(
        sink.0.last().unwrap(),
        &(R2, Twist::new(0.0, 0.5, 0.0), ms(430))
    );
    assert!(!rt.robot(R2).unwrap().stale);
    // A time earlier than the runtime's is taken as the runtime's: a pose cannot arrive in
    // its past.
    rt.push_pose("vision", "r1", Pose::new(0.0, 0.0, 0.0), ms(5))
        .unwrap();
    assert_eq!(rt.observation(R1).unwrap().measured_at, ms(430));
}

#[test]
fn bad_measurements_are_counted_per_sensor() {
    let mut rt = Runtime::new(app());
    let vision = SensorHandle::from_index(0);
    let g = rt.generation();
    let m = |x: f64, at: u64| Measurement {
        sensor: vision,
        entity: R1,
        pose: Pose::new(x, 0.0, 0.0),
        measured_at: ms(at),
    };
    rt.measure(g, m(1.0, 50), ms(60)).unwrap();
    // Older than what is known: ignored.
    rt.measure(g, m(2.0, 40), ms(70)).unwrap();
    // Not finite: refused.
    rt.measure(g, m(f64::NAN, 65), ms(70)).unwrap();
    assert_eq!(rt.observation(R1).unwrap().pose.x, 1.0);
    assert_eq!(
        rt.sensor_stats(vision).unwrap(),
        SensorStats {
            delivered: 1,
            future_stamped: 0,
            out_of_order: 1,
            non_finite: 1,
            last_delivery: Some(ms(60)),
        }
    );
    assert_eq!(rt.sensor_stats(SensorHandle::from_index(7)), None);
}

#[test]
fn a_behaviour_this_build_cannot_run_is_refused_and_takes_no_robot() {
    let mut a = app();
    a.behaviours.insert(Behaviour {
        id: "mine".into(),
        period: ms(10),
        tick: easyrobots_core::model::TickMode::Period,
        controlled: vec![R1],
        referenced: vec![],
        kind: BehaviourKind::Java {
            file: "Clase.java".into(),
        },
    });
    let mut rt = Runtime::new(a);
    let err = rt.activate("mine").unwrap_err();
    assert_eq!(
        err.to_string(),
        "behaviour \"mine\" is a JavaStrategy, which this program cannot run"
    );
    assert_eq!(rt.active().count(), 0);
    // r1 is still free.
    rt.activate("chase").unwrap();
}

/// `app()` with two more plain sensors, `near` and `far` (confidence 0.5 each), and a sensor
/// `kind` (named `computed`, period 10 ms) that `follower` now follows.
fn computed_app(kind: SensorKind, follower: EntityHandle) -> Application {
    let mut a = app();
    let plain = |id: &str| Sensor {
        id: id.into(),
        confidence: 0.5,
        period: ms(10),
        kind: SensorKind::Plain,
    };
    a.sensors.insert(plain("near"));
    a.sensors.insert(plain("far"));
    let computed = a.sensors.insert(Sensor {
        id: "computed".into(),
        confidence: 1.0,
        period: ms(10),
        kind,
    });
    a.entities.get_mut(follower).sensor = computed;
    a
}

const BALL: EntityHandle = EntityHandle::from_index(2);
const NEAR: SensorHandle = SensorHandle::from_index(1);
const FAR: SensorHandle = SensorHandle::from_index(2);

/// A measurement of `x` taken at `at`, arriving at `now`.
fn measure(
    rt: &mut Runtime,
    sensor: SensorHandle,
    entity: EntityHandle,
    x: f64,
    at: Duration,
    now: Duration,
) {
    let m = Measurement {
        sensor,
        entity,
        pose: Pose::new(x, 0.0, 0.0),
        measured_at: at,
    };
    rt.measure(rt.generation(), m, now).unwrap();
}

#[test]
fn an_average_with_a_lagging_camera_is_as_old_as_the_weighted_mean_of_its_inputs() {
    // r2 follows the average of `near` (no lag) and `far` (95 ms behind), equal confidence;
    // staleAfter 100 ms. Stamped with its oldest input, the fused pose was 95 ms old when made
    // and stale 5 ms later, before the fusion's next run: the robot stopped every 10 ms.
    let fusion = Fusion {
        managed: R2,
        fused: vec![NEAR, FAR],
        method: FusionMethod::Average,
        bare: false,
    };
    let mut a = computed_app(SensorKind::Fusion(fusion), R2);
    a.safety.stale_after = ms(100);
    let mut rt = Runtime::new(a);
    let events = rt.subscribe(4096);
    let mut sink = Recorder::default();
    rt.activate("solo").unwrap();
    for t in 0..=300 {
        if t % 10 == 0 {
            measure(&mut rt, NEAR, R2, 0.0, ms(t), ms(t));
            if t >= 95 {
                measure(&mut rt, FAR, R2, 1.0, ms(t - 95), ms(t));
            }
        }
        rt.advance(ms(t), &mut sink);
    }
    // Fused at 300 ms from poses of 300 and 205 ms, weights ½ each: x = 0.5, dated 252.5 ms.
    let obs = rt.observation(R2).unwrap();
    assert_eq!(obs.pose.x, 0.5);
    assert_eq!(obs.measured_at, Duration::from_micros(252_500));
    let stale = events
        .drain()
        .into_iter()
        .filter(|e| matches!(e.kind, EventKind::Stale { .. }))
        .count();
    assert_eq!(stale, 0);
    assert_eq!(sink.0.last().unwrap().1, Twist::new(0.0, 0.5, 0.0));
}

#[test]
fn a_predicted_ball_is_believed_to_move_at_its_measured_velocity_after_a_gap() {
    // The ball moves at 0.5 m/s along x from x = 1: x(t) = 1 + 0.5·t. `near` sees it at 5, 15,
    // …, 95 ms, then not until 305 ms; the ball follows a predictor from `near`, run at 0, 10,
    // 20, … ms. Read off the predictor's own poses, the velocity after the gap was
    // (x(310) − x(300)) / (305 − 95 ms) = 0.5 · 10/210 m/s.
    let prediction = Prediction {
        managed: BALL,
        reference: Some(NEAR),
    };
    let mut rt = Runtime::new(computed_app(SensorKind::Prediction(prediction), BALL));
    let x = |t: u64| 1.0 + 0.5 * t as f64 / 1000.0;
    let mut worst: f64 = 0.0;
    for t in 0..=400 {
        if t % 10 == 5 && !(100..300).contains(&t) {
            measure(&mut rt, NEAR, BALL, x(t), ms(t), ms(t));
        }
        rt.advance(ms(t), &mut NoSinkRecorder);
        // From the first prediction after the second measurement on, the believed twist is
        // the true velocity.
        if t >= 20 {
            let obs = rt.observation(BALL).unwrap();
            worst = worst
                .max((obs.twist.vx - 0.5).abs())
                .max(obs.twist.vy.abs());
        }
        if t == 200 {
            // Mid-gap: predicted from x(95) at 0.5 m/s for 105 ms, x(200) = 1.1.
            let obs = rt.observation(BALL).unwrap();
            assert!((obs.pose.x - 1.1).abs() < 1e-9, "{}", obs.pose.x);
            assert_eq!(obs.measured_at, ms(95));
        }
    }
    assert!(worst < 1e-9, "believed speed off by {worst} m/s");
}

/// A `KalmanSensorFusion` of `near` and `far` for `managed`, with the defaults.
fn kalman_fusion(managed: EntityHandle) -> SensorKind {
    SensorKind::Fusion(Fusion {
        managed,
        fused: vec![NEAR, FAR],
        method: FusionMethod::Kalman(Kalman::new(2)),
        bare: false,
    })
}

/// The ball's true x at `t` ms: 0.5 m/s from x = 0.
fn ball_x(t: u64) -> f64 {
    0.5 * t as f64 / 1000.0
}

/// Feeds `near` with the true ball, captured every 10 ms from 0 to `until` ms and arriving
/// 30 ms later, advancing the runtime every millisecond to `until + 30`.
fn feed_late_ball(rt: &mut Runtime, until: u64) {
    for t in 0..=until + 30 {
        if t >= 30 && (t - 30) % 10 == 0 && t - 30 <= until {
            measure(rt, NEAR, BALL, ball_x(t - 30), ms(t - 30), ms(t));
        }
        rt.advance(ms(t), &mut NoSinkRecorder);
    }
}

#[test]
fn a_kalman_fusion_predicts_a_late_camera_to_now_and_gives_the_ball_its_velocity() {
    // The ball at 0.5 m/s, seen 30 ms late. At 1030 ms the fusion (every 10 ms) has the pose
    // captured at 1000 ms: a raw camera would say x = 0.5, the truth is x(1030) = 0.515.
    let mut rt = Runtime::new(computed_app(kalman_fusion(BALL), BALL));
    feed_late_ball(&mut rt, 1000);
    let obs = rt.observation(BALL).unwrap();
    assert!((obs.pose.x - ball_x(1030)).abs() < 1e-6, "{obs:?}");
    assert!(obs.pose.y.abs() < 1e-9);
    // The filter's velocity is the entity's twist, not one read off its outputs.
    assert!((obs.twist.vx - 0.5).abs() < 1e-6, "{obs:?}");
    // Dated by its newest measurement: a prediction does not make vision look younger.
    assert_eq!(obs.measured_at, ms(1000));
    let counts = rt.filter_counts(SensorHandle::from_index(3)).unwrap();
    assert_eq!(
        counts,
        FilterCounts {
            rejected: 0,
            restarts: 1,
            too_late: 0
        }
    );
    assert_eq!(rt.filter_counts(NEAR), None);
    // The raw camera's latest is the pose of 1000 ms, where the ball was then.
    let raw = rt.latest(NEAR, BALL).unwrap();
    assert_eq!((raw.pose.x, raw.measured_at), (ball_x(1000), ms(1000)));
    // Handles that fit nothing give nothing.
    assert_eq!(rt.latest(SensorHandle::from_index(99), BALL), None);
    assert_eq!(rt.latest(NEAR, EntityHandle::from_index(99)), None);
    assert_eq!(rt.filter_counts(SensorHandle::from_index(99)), None);
}

#[test]
fn a_kalman_fusion_without_noise_weighs_its_sensors_by_confidence() {
    // Confidences 0.5 (`near`) and 0.25 (`far`): variances σ₀²/0.5 and σ₀²/0.25, weights 2:1,
    // as the average would weigh them. Seen at one instant at x = 0 and x = 0.003: x = 0.001.
    let mut a = computed_app(kalman_fusion(BALL), BALL);
    a.sensors.get_mut(FAR).confidence = 0.25;
    let mut rt = Runtime::new(a.clone());
    measure(&mut rt, NEAR, BALL, 0.0, ms(0), ms(0));
    measure(&mut rt, FAR, BALL, 0.003, ms(0), ms(0));
    rt.advance(ms(0), &mut NoSinkRecorder);
    let x = rt.observation(BALL).unwrap().pose.x;
    assert!((x - 0.001).abs() < 1e-12, "{x}");
    // Confidence 0: not weighed at all, as in the average.
    a.sensors.get_mut(FAR).confidence = 0.0;
    let mut rt = Runtime::new(a);
    measure(&mut rt, NEAR, BALL, 0.0, ms(0), ms(0));
    measure(&mut rt, FAR, BALL, 0.003, ms(0), ms(0));
    rt.advance(ms(0), &mut NoSinkRecorder);
    assert_eq!(rt.observation(BALL).unwrap().pose.x, 0.0);
}

#[test]
fn a_kalman_fusion_stops_publishing_once_its_information_is_stale() {
    // Last capture at 500 ms; staleAfter is 250 ms. The fusion predicts on at 10 ms runs while
    // its newest measurement is at most 250 ms old: the last run is at 750 ms, x(750) = 0.375,
    // and the ball keeps that pose, dated 500 ms, from then on.
    let mut rt = Runtime::new(computed_app(kalman_fusion(BALL), BALL));
    feed_late_ball(&mut rt, 500);
    for t in 531..=1200 {
        rt.advance(ms(t), &mut NoSinkRecorder);
    }
    let obs = rt.observation(BALL).unwrap();
    assert!((obs.pose.x - 0.375).abs() < 1e-6, "{obs:?}");
    assert_eq!(obs.measured_at, ms(500));
}

#[test]
fn a_late_camera_in_a_kalman_fusion_is_filed_in_its_place_in_time() {
    // `near` sees the ball at once, `far` 95 ms late: every `far` pose is older than the
    // newest `near` one, and the filter re-runs from it. Both see the truth, so re-run in
    // time order the estimate stays the truth; dropping the late poses, or filtering them as
    // if they were new (95 ms behind), would not.
    let mut rt = Runtime::new(computed_app(kalman_fusion(BALL), BALL));
    for t in 0..=1000 {
        if t % 10 == 0 {
            measure(&mut rt, NEAR, BALL, ball_x(t), ms(t), ms(t));
        }
        if t % 10 == 5 && t >= 100 {
            measure(&mut rt, FAR, BALL, ball_x(t - 95), ms(t - 95), ms(t));
        }
        rt.advance(ms(t), &mut NoSinkRecorder);
    }
    let obs = rt.observation(BALL).unwrap();
    assert!((obs.pose.x - ball_x(1000)).abs() < 1e-6, "{obs:?}");
    assert!((obs.twist.vx - 0.5).abs() < 1e-6, "{obs:?}");
    let counts = rt.filter_counts(SensorHandle::from_index(3)).unwrap();
    assert_eq!((counts.rejected, counts.too_late), (0, 0));
}

/// Adds `ahead`, a predictor of the ball from `reference` every 10 ms, as the ball's sensor.
fn ball_predicted_from(a: &mut Application, reference: SensorHandle) -> SensorHandle {
    let predictor = a.sensors.insert(Sensor {
        id: "ahead".into(),
        confidence: 1.0,
        period: ms(10),
        kind: SensorKind::Prediction(Prediction {
            managed: BALL,
            reference: Some(reference),
        }),
    });
    a.entities.get_mut(BALL).sensor = predictor;
    predictor
}

#[test]
fn a_predictor_from_a_kalman_fusion_extrapolates_from_the_estimates_instant() {
    // The predictor reads the fusion's estimate, which is already the ball at the fusion's
    // run; extrapolating it from the 30 ms older capture time would put the ball 15 mm ahead.
    let mut a = computed_app(kalman_fusion(BALL), R2);
    ball_predicted_from(&mut a, SensorHandle::from_index(3));
    let mut rt = Runtime::new(a);
    feed_late_ball(&mut rt, 1000);
    let obs = rt.observation(BALL).unwrap();
    assert!((obs.pose.x - ball_x(1030)).abs() < 1e-6, "{obs:?}");
    assert_eq!(obs.measured_at, ms(1000));
}

#[test]
fn a_predictor_whose_source_went_quiet_goes_unhealthy_when_its_base_goes_stale() {
    // `ahead` predicts the ball from `near` every 10 ms; staleAfter 100 ms. `near` captures the
    // ball every 10 ms up to 1000 ms (arriving 30 ms later) and then nothing until one capture
    // at 1990 ms. The predictor runs on, but what it extrapolates from was captured at
    // 1000 ms: unhealthy just after 1100 ms, healthy again when `near` speaks at 2000 ms.
    let mut a = computed_app(SensorKind::Plain, R2);
    a.safety.stale_after = ms(100);
    let predictor = ball_predicted_from(&mut a, NEAR);
    let mut rt = Runtime::new(a);
    let events = rt.subscribe(4096);
    feed_late_ball(&mut rt, 1000);
    for t in 1031..=2000 {
        if t == 2000 {
            measure(&mut rt, NEAR, BALL, ball_x(1990), ms(1990), ms(2000));
        }
        rt.advance(ms(t), &mut NoSinkRecorder);
        if t == 1999 {
            assert!(!rt.sensor_healthy(predictor));
            // Still extrapolating, and as old as its base.
            assert_eq!(rt.observation(BALL).unwrap().measured_at, ms(1000));
        }
    }
    assert!(rt.sensor_healthy(predictor));
    let health: Vec<(bool, Duration)> = events
        .drain()
        .into_iter()
        .filter_map(|e| match e.kind {
            EventKind::SensorHealth { sensor, healthy } if sensor == predictor => {
                Some((healthy, e.t))
            }
            _ => None,
        })
        .collect();
    let just_after = |t: u64| ms(t) + Duration::from_nanos(1);
    assert!(health[0].0 && health[0].1 <= ms(40), "{health:?}");
    assert_eq!(
        health[1..],
        [(false, just_after(1100)), (true, ms(2000))],
        "{health:?}"
    );
}

#[test]
fn sensor_health_is_stamped_at_the_instant_it_changed_not_at_the_next_step() {
    // staleAfter 100 ms; the driver steps every 16 ms. `vision` measures at 37 ms (between two
    // steps) and again at 250 ms: healthy from 37 ms, unhealthy once its last measurement is
    // older than 100 ms — just after 137 ms, not at the 144 ms step — healthy again at 250 ms.
    let mut a = app();
    a.safety.stale_after = ms(100);
    let mut rt = Runtime::new(a);
    let events = rt.subscribe(1024);
    let vision = SensorHandle::from_index(0);
    for step in 0..=20 {
        let t = ms(16 * step);
        for at in [ms(37), ms(250)] {
            if at > rt.now() && at <= t {
                measure(&mut rt, vision, R1, 0.0, at, at);
            }
        }
        rt.advance(t, &mut NoSinkRecorder);
        if t == ms(128) {
            assert!(rt.sensor_healthy(vision));
        }
        if t == ms(144) {
            assert!(!rt.sensor_healthy(vision));
        }
    }
    let health: Vec<(bool, Duration)> = events
        .drain()
        .into_iter()
        .filter_map(|e| match e.kind {
            EventKind::SensorHealth { sensor, healthy } if sensor == vision => Some((healthy, e.t)),
            _ => None,
        })
        .collect();
    let just_after = |t: u64| ms(t) + Duration::from_nanos(1);
    assert_eq!(
        health,
        vec![(true, ms(37)), (false, just_after(137)), (true, ms(250))]
    );
}

#[test]
fn a_tick_s_commands_reach_their_robots_in_any_order_the_first_of_two_counting() {
    // "hold" controls r1 and r2; this logic answers r2 first, then r1 twice, then a robot it
    // does not control, then nothing more: each robot gets its first twist, in the robots'
    // order, and the uncontrolled one is ignored.
    struct Shuffled;
    impl BehaviourLogic for Shuffled {
        fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
            let (r1, r2) = (tick.controlled[0], tick.controlled[1]);
            out.push((r2, Twist::new(0.0, 0.2, 0.0)));
            out.push((r1, Twist::new(0.3, 0.0, 0.0)));
            out.push((r1, Twist::new(-0.9, 0.0, 0.0)));
            out.push((EntityHandle::from_index(2), Twist::new(0.5, 0.5, 0.0)));
            Ok(())
        }
    }
    let mut rt = Runtime::new(app());
    see(&mut rt, "r1", 0.0, 0.0);
    see(&mut rt, "r2", 1.0, 0.0);
    rt.activate_with("hold", Box::new(Shuffled)).unwrap();
    let mut sink = Recorder::default();
    rt.advance(ms(0), &mut sink);
    assert_eq!(
        sink.0,
        vec![
            (R1, Twist::new(0.3, 0.0, 0.0), ms(0)),
            (R2, Twist::new(0.0, 0.2, 0.0), ms(0))
        ]
    );
    // The next tick starts clean: a logic that answers nothing stops both.
    struct Silent;
    impl BehaviourLogic for Silent {
        fn tick(&mut self, _: &Tick<'_>, _: &mut Commands) -> Result<(), BehaviourError> {
            Ok(())
        }
    }
    rt.replace_logic("hold", Box::new(Silent)).unwrap();
    see(&mut rt, "r1", 0.0, 0.0);
    see(&mut rt, "r2", 1.0, 0.0);
    sink.0.clear();
    rt.advance(ms(10), &mut sink);
    assert_eq!(
        sink.0,
        vec![(R1, Twist::ZERO, ms(10)), (R2, Twist::ZERO, ms(10))]
    );
}
