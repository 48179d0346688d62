//! The driver loop on a scripted plant: a clock that jumps to what it is asked to wait for, and
//! inputs that arrive at scripted instants. What a real or simulated plant does differently is
//! only how it waits.

use std::collections::VecDeque;
use std::time::Duration;

use easyrobots_core::kinematics::{Drive, WheelCommand};
use easyrobots_core::model::*;
use easyrobots_core::{Pose, Twist};
use easyrobots_runtime::driver::{Command, Driver, Ended, Flow, Inbox, Input, Plant};
use easyrobots_runtime::{BehaviourState, EventKind, Runtime, RuntimeError, WheelSink};

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

/// One holonomic robot chasing a ball, both seen by one plain sensor; `chase` ticks every
/// 10 ms.
fn app() -> Application {
    app_ticking(TickMode::Period)
}

fn app_ticking(tick: TickMode) -> Application {
    let mut app = Application::default();
    let vision = app.sensors.insert(Sensor {
        id: "vision".into(),
        confidence: 1.0,
        period: ms(16),
        kind: SensorKind::Plain,
    });
    let robot = app.entities.insert(Entity {
        id: "r1".into(),
        sensor: vision,
        kind: EntityKind::Robot(Robot {
            drive: Drive::Holonomic,
            limits: Limits {
                max_speed: Some(Twist::new(1.0, 1.0, 1.0)),
                max_wheel_rim_m_s: None,
            },
            physical: None,
        }),
    });
    let ball = app.entities.insert(Entity {
        id: "ball".into(),
        sensor: vision,
        kind: EntityKind::Object { general: false },
    });
    app.behaviours.insert(Behaviour {
        id: "chase".into(),
        period: ms(10),
        tick,
        controlled: vec![robot],
        referenced: vec![],
        kind: BehaviourKind::Fields(vec![Field::Circle {
            center: Dot::Entity(ball),
            window: Window {
                min_width: 0.0,
                max_width: 10.0,
                pow_start: -2.0,
                pow_end: -2.0,
            },
        }]),
    });
    app
}

/// A plant whose clock jumps to the deadline, or to the next scripted input if that comes
/// first; it records every deadline it was asked to wait for and every command it was sent.
#[derive(Default)]
struct Scripted {
    now: Duration,
    script: VecDeque<(Duration, Input)>,
    deadlines: Vec<Duration>,
    sent: Vec<(Duration, EntityHandle, Twist)>,
}

impl WheelSink for Scripted {
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, now: Duration) {
        self.sent.push((now, robot, command.body));
    }
}

impl Plant for Scripted {
    fn now(&self) -> Duration {
        self.now
    }
    fn wait(&mut self, deadline: Duration, inputs: &mut Vec<Input>) {
        self.deadlines.push(deadline);
        match self.script.front() {
            Some((at, _)) if *at <= deadline => {
                self.now = self.now.max(*at);
                while self.script.front().is_some_and(|(t, _)| *t <= self.now) {
                    inputs.push(self.script.pop_front().unwrap().1);
                }
            }
            _ => self.now = deadline,
        }
    }
    fn sink(&mut self) -> &mut dyn WheelSink {
        self
    }
}

fn handles(rt: &Runtime) -> (SensorHandle, EntityHandle, EntityHandle) {
    let app = rt.app();
    (
        app.sensors.find("vision").unwrap(),
        app.entities.find("r1").unwrap(),
        app.entities.find("ball").unwrap(),
    )
}

/// Measurements of the robot at the origin and the ball at (2, 0), measured at `at`.
fn seen(rt: &Runtime, at: Duration) -> Input {
    let (vision, r1, ball) = handles(rt);
    let m = |entity, x| Measurement {
        sensor: vision,
        entity,
        pose: Pose::new(x, 0.0, 0.0),
        measured_at: at,
    };
    Input::Measurements {
        generation: rt.generation(),
        measurements: vec![m(r1, 0.0), m(ball, 2.0)],
        arrived: at,
    }
}

fn driver(script: Vec<(Duration, Input)>) -> Driver<Scripted> {
    let runtime = Runtime::new(app());
    Driver::new(
        runtime,
        Scripted {
            script: script.into(),
            ..Scripted::default()
        },
    )
}

#[test]
fn the_driver_waits_for_the_next_tick_and_wakes_early_for_an_input() {
    let rt = Runtime::new(app());
    let input = seen(&rt, ms(4));
    let mut d = Driver::new(
        rt,
        Scripted {
            script: vec![(ms(4), input)].into(),
            ..Scripted::default()
        },
    );
    d.runtime_mut().activate("chase").unwrap();
    // The first tick runs at once (t = 0); then the wait is for the next, at 10 ms, but the
    // measurement comes at 4 ms and wakes the loop there.
    assert_eq!(d.turn(Duration::MAX), Flow::Continue);
    assert_eq!(d.plant().deadlines, [ms(10)]);
    assert_eq!(d.now(), ms(4));
    let (_, r1, ball) = handles(d.runtime());
    assert_eq!(d.runtime().observation(ball).unwrap().pose.x, 2.0);
    // Nothing is due at 4 ms: the next wait is still for the tick at 10 ms, where the robot is
    // commanded towards the ball (+x, at its 1 m/s limit).
    d.turn(Duration::MAX);
    assert_eq!(d.plant().deadlines, [ms(10), ms(10)]);
    d.settle();
    let last = *d.plant().sent.last().unwrap();
    assert_eq!(last, (ms(10), r1, Twist::new(1.0, 0.0, 0.0)));
}

#[test]
fn a_turn_never_waits_past_its_limit_and_waits_for_ever_when_nothing_is_due() {
    let mut d = driver(vec![]);
    d.turn(ms(50));
    assert_eq!(d.plant().deadlines, [ms(50)]);
    d.turn(Duration::MAX);
    assert_eq!(d.plant().deadlines, [ms(50), Duration::MAX]);
}

#[test]
fn shutdown_sends_every_robot_zero_at_once_and_ends_the_run_keeping_states() {
    let rt = Runtime::new(app());
    let input = seen(&rt, ms(1));
    let mut d = Driver::new(
        rt,
        Scripted {
            script: vec![(ms(1), input), (ms(35), Input::Shutdown)].into(),
            ..Scripted::default()
        },
    );
    d.runtime_mut().activate("chase").unwrap();
    let mut turns = 0;
    let ended = d.run_until(ms(1000), |_| turns += 1);
    assert_eq!(ended, Ended::Shutdown);
    assert_eq!(d.now(), ms(35));
    let (_, r1, _) = handles(d.runtime());
    // Driving at 10, 20 and 30 ms; zero at the shutdown's instant, and nothing after.
    let sent = &d.plant().sent;
    assert!(
        sent.contains(&(ms(30), r1, Twist::new(1.0, 0.0, 0.0))),
        "{sent:?}"
    );
    assert_eq!(*sent.last().unwrap(), (ms(35), r1, Twist::ZERO));
    // The report still shows what was running when it was stopped.
    assert_eq!(d.runtime().behaviours()[0].state, BehaviourState::Active);
    // And the driver runs no more.
    assert_eq!(d.turn(ms(2000)), Flow::Shutdown);
    assert_eq!(d.now(), ms(35));
    assert!(turns >= 4, "{turns} turns");
}

#[test]
fn the_end_of_a_run_sends_every_robot_zero() {
    let rt = Runtime::new(app());
    let input = seen(&rt, ms(1));
    let mut d = Driver::new(
        rt,
        Scripted {
            script: vec![(ms(1), input)].into(),
            ..Scripted::default()
        },
    );
    d.runtime_mut().activate("chase").unwrap();
    assert_eq!(d.run_until(ms(100), |_| {}), Ended::Time);
    assert_eq!(d.now(), ms(100));
    let (_, r1, _) = handles(d.runtime());
    assert_eq!(*d.plant().sent.last().unwrap(), (ms(100), r1, Twist::ZERO));
    assert!(d.is_shut_down());
}

#[test]
fn commands_are_answered_on_their_reply_channels() {
    let (reply, answers) = std::sync::mpsc::channel();
    let (status_reply, statuses) = std::sync::mpsc::channel();
    let (stop_reply, stopped) = std::sync::mpsc::channel();
    let mut d = driver(vec![
        (
            ms(1),
            Input::Command(Command::Activate {
                id: "chace".into(),
                reply: Some(reply.clone()),
            }),
        ),
        (
            ms(2),
            Input::Command(Command::Activate {
                id: "chase".into(),
                reply: Some(reply.clone()),
            }),
        ),
        (
            ms(3),
            Input::Command(Command::PushPose {
                sensor: "vision".into(),
                entity: "ball".into(),
                pose: Pose::new(3.0, 1.0, 0.0),
                reply: Some(reply),
            }),
        ),
        (
            ms(4),
            Input::Command(Command::Status {
                reply: status_reply,
            }),
        ),
        (
            ms(5),
            Input::Command(Command::StopAll {
                reply: Some(stop_reply),
            }),
        ),
    ]);
    for _ in 0..5 {
        d.turn(Duration::MAX);
    }
    let got: Vec<_> = answers.try_iter().collect();
    assert!(
        matches!(&got[0], Err(RuntimeError::Unknown { id, help, .. }) if id == "chace" && help.contains("chase")),
        "{got:?}"
    );
    assert_eq!(got[1..], [Ok(()), Ok(())]);
    let status = statuses.try_recv().unwrap();
    assert_eq!(status.now, ms(4));
    assert_eq!(status.sensors[0].id, "vision");
    assert_eq!(status.sensors[0].stats.delivered, 1);
    // Pushed at 3 ms, looked at at 4 ms.
    assert_eq!(status.sensors[0].age, Some(ms(1)));
    assert_eq!(status.behaviours[0].state, BehaviourState::Active);
    stopped.try_recv().unwrap();
    assert_eq!(d.runtime().behaviours()[0].state, BehaviourState::Inactive);
}

#[test]
fn inputs_for_a_replaced_application_are_ignored() {
    let old = Runtime::new(app());
    let stale = seen(&old, ms(1));
    let mut d = driver(vec![(ms(1), stale)]);
    d.turn(Duration::MAX);
    let (_, _, ball) = handles(d.runtime());
    assert!(d.runtime().observation(ball).is_none());
}

#[test]
fn every_sensor_is_reported_once_a_second_with_its_rate_and_its_source_counters() {
    let rt = Runtime::new(app());
    let (vision, _, _) = handles(&rt);
    // A measurement pair every 20 ms for 2.5 s, and the network counters at 1.5 s.
    let mut script: Vec<(Duration, Input)> = (1..125)
        .map(|i| (ms(20 * i), seen(&rt, ms(20 * i))))
        .collect();
    let counts = easyrobots_runtime::driver::SourceCounts {
        datagrams: 80,
        malformed: 3,
        absurd: 2,
        untracked: 0,
        headless: 0,
        clock_resets: 0,
        last_datagram: None,
    };
    let at = script.iter().position(|(t, _)| *t > ms(1500)).unwrap();
    script.insert(
        at,
        (
            ms(1500),
            Input::Source {
                generation: rt.generation(),
                sensor: vision,
                counts,
            },
        ),
    );
    let mut d = Driver::new(
        rt,
        Scripted {
            script: script.into(),
            ..Scripted::default()
        },
    );
    let events = d
        .runtime_mut()
        .subscribe_filtered(64, |k| matches!(k, EventKind::SensorReport { .. }));
    d.run_until(ms(2500), |_| {});
    // Every observer's first event is the application; the reports follow.
    let reports: Vec<_> = events
        .drain()
        .into_iter()
        .filter(|e| matches!(e.kind, EventKind::SensorReport { .. }))
        .collect();
    assert_eq!(reports.len(), 2, "{reports:?}");
    // At 1 s: 50 measurement pairs, 100 measurements, in 1 s; at 2 s, 100 more in 1 s, and
    // the counters: 3 malformed + 2 absurd dropped.
    let EventKind::SensorReport {
        rate_hz,
        delivered,
        dropped,
        malformed,
        age,
        healthy,
        ..
    } = reports[0].kind
    else {
        unreachable!()
    };
    assert_eq!(reports[0].t, ms(1000));
    assert_eq!((delivered, dropped, malformed), (100, 0, 0));
    assert_eq!(rate_hz, 100.0);
    assert_eq!(age, Some(Duration::ZERO));
    assert!(healthy);
    let EventKind::SensorReport {
        rate_hz,
        delivered,
        dropped,
        malformed,
        ..
    } = reports[1].kind
    else {
        unreachable!()
    };
    assert_eq!(reports[1].t, ms(2000));
    assert_eq!((delivered, dropped, malformed), (200, 5, 3));
    assert_eq!(rate_hz, 100.0);
}

#[test]
fn an_inbox_carries_inputs_from_other_threads_and_ask_waits_for_the_answer() {
    let (inbox, rx) = Inbox::new();
    let asker = {
        let inbox = inbox.clone();
        std::thread::spawn(move || inbox.ask(|reply| Command::Status { reply }))
    };
    // The driver's side, by hand: take the request, answer it.
    match rx.recv().unwrap() {
        Input::Command(Command::Status { reply }) => {
            let d = driver(vec![]);
            reply.send(d.status()).unwrap();
        }
        other => panic!("{other:?}"),
    }
    let status = asker.join().unwrap().expect("an answer");
    assert_eq!(status.behaviours[0].id, "chase");
    // Once the driver's end is gone, asking says so instead of waiting for ever.
    drop(rx);
    assert!(inbox.ask(|reply| Command::Status { reply }).is_none());
    assert!(!inbox.send(Input::Shutdown));
}

#[test]
fn an_on_data_behaviour_ticks_when_its_poses_arrive_and_on_its_period_when_none_do() {
    let rt = Runtime::new(app_ticking(TickMode::OnData));
    // Poses at 4 ms and 7 ms (both taken in one turn at 7 ms make one tick), then nothing.
    let (first, second) = (seen(&rt, ms(4)), seen(&rt, ms(7)));
    let mut d = Driver::new(
        rt,
        Scripted {
            script: vec![(ms(4), first), (ms(7), second)].into(),
            ..Scripted::default()
        },
    );
    d.runtime_mut().activate("chase").unwrap();
    d.run_until(ms(30), |_| {});
    let (_, r1, _) = handles(d.runtime());
    let times: Vec<Duration> = d
        .plant()
        .sent
        .iter()
        .filter(|s| s.1 == r1)
        .map(|s| s.0)
        .collect();
    // 0: the first tick (no pose yet: zero). 4: the first pose. 7: the second. Then one period
    // (10 ms) after the last tick, 17 and 27; 30: the end of the run sends zero.
    assert_eq!(times, [ms(0), ms(4), ms(7), ms(17), ms(27), ms(30)]);
    assert_eq!(d.plant().sent[1].2, Twist::new(1.0, 0.0, 0.0));
}

#[test]
fn the_status_has_every_entity_with_its_age_and_every_robot_with_its_owner() {
    let (status_reply, statuses) = std::sync::mpsc::channel();
    let mut d = driver(vec![(
        ms(4),
        Input::Command(Command::Status {
            reply: status_reply,
        }),
    )]);
    let seen = seen(d.runtime(), ms(0));
    d.handle(seen);
    d.runtime_mut().activate("chase").unwrap();
    for _ in 0..3 {
        d.turn(Duration::MAX);
    }
    let status = statuses.try_recv().unwrap();
    let ids: Vec<&str> = status.entities.iter().map(|e| e.id.as_str()).collect();
    let mut want: Vec<&str> = d
        .runtime()
        .app()
        .entities
        .iter()
        .map(|(_, e)| e.id.as_str())
        .collect();
    assert_eq!(ids, want);
    let ball = status.entities.iter().find(|e| e.id == "ball").unwrap();
    assert!(!ball.robot);
    assert_eq!(ball.observation.unwrap().pose, Pose::new(2.0, 0.0, 0.0));
    // Measured at 0 ms, looked at at 4 ms.
    assert_eq!(ball.observation.unwrap().measured_at, ms(0));
    assert_eq!(ball.age, Some(ms(4)));
    want.retain(|id| *id == "r1");
    let robots: Vec<&str> = status.robots.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(robots, want);
    assert_eq!(status.robots[0].owner.as_deref(), Some("chase"));
    assert!(status.robots[0].command.is_some());
}

#[test]
fn a_plant_that_cannot_take_another_application_refuses_a_load() {
    let (reply, answers) = std::sync::mpsc::channel();
    let mut d = driver(vec![(
        ms(1),
        Input::Command(Command::Load {
            app: Box::new(Application::default()),
            reply: Some(reply),
        }),
    )]);
    let before = d.runtime().generation();
    d.turn(Duration::MAX);
    let got = answers.try_recv().unwrap();
    assert!(
        matches!(&got, Err(RuntimeError::Unsupported(why)) if why.contains("cannot take another application")),
        "{got:?}"
    );
    assert_eq!(d.runtime().generation(), before);
    assert_eq!(d.runtime().app().entities.len(), 2);
}
