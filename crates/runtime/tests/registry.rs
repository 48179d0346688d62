//! The registry and user code off the control thread: deadlines, failures, interrupts, reload.

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::time::Duration;

use easyrobots_core::behaviour::{BehaviourError, BehaviourLogic, Commands, Interrupter, Tick};
use easyrobots_core::kinematics::Drive;
use easyrobots_core::model::*;
use easyrobots_core::Twist;
use easyrobots_runtime::registry::Registry;
use easyrobots_runtime::{BehaviourState, NoSink, Runtime, RuntimeError};
use easyrobots_user::offload::{offloader, offloader_with, Cancel, Timing};

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

/// Robots r1 and r2; `user` (RustStrategy `name`) controls r1, `hold` holds r2; 10 ms periods.
fn app(name: &str) -> Application {
    let mut app = Application::default();
    let cam = app.sensors.insert(Sensor {
        id: "cam".into(),
        confidence: 1.0,
        period: ms(16),
        kind: SensorKind::Plain,
    });
    let robot = |id: &str| Entity {
        id: id.into(),
        sensor: cam,
        kind: EntityKind::Robot(Robot {
            drive: Drive::Holonomic,
            limits: Limits {
                max_speed: None,
                max_wheel_rim_m_s: None,
            },
            physical: None,
        }),
    };
    let r1 = app.entities.insert(robot("r1"));
    let r2 = app.entities.insert(robot("r2"));
    let behaviour = |id: &str, robot, kind| Behaviour {
        id: id.into(),
        period: ms(10),
        tick: TickMode::Period,
        controlled: vec![robot],
        referenced: vec![],
        kind,
    };
    app.behaviours.insert(behaviour(
        "user",
        r1,
        BehaviourKind::Native { name: name.into() },
    ));
    app.behaviours
        .insert(behaviour("hold", r2, BehaviourKind::Hold));
    app
}

/// Commands every robot at `vx` after sleeping `sleep`; counts its ticks.
struct Drive1 {
    vx: f64,
    sleep: Duration,
    ticks: Arc<AtomicU32>,
    interrupted: Arc<AtomicBool>,
}

impl BehaviourLogic for Drive1 {
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        self.ticks.fetch_add(1, Ordering::SeqCst);
        let until = std::time::Instant::now() + self.sleep;
        while std::time::Instant::now() < until {
            if self.interrupted.load(Ordering::SeqCst) {
                return Err(BehaviourError::Failed("interrupted".into()));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        if self.vx.is_nan() {
            panic!("the user's code panicked");
        }
        out.extend(
            tick.controlled
                .iter()
                .map(|&r| (r, Twist::new(self.vx, 0.0, 0.0))),
        );
        Ok(())
    }

    fn status(&self) -> Option<String> {
        Some(format!("ticked {}", self.ticks.load(Ordering::SeqCst)))
    }

    fn interrupter(&self) -> Option<Interrupter> {
        let flag = self.interrupted.clone();
        Some(Arc::new(move || flag.store(true, Ordering::SeqCst)))
    }
}

struct Probe {
    ticks: Arc<AtomicU32>,
    interrupted: Arc<AtomicBool>,
}

fn registry(vx: Arc<AtomicU32>, sleep: Duration) -> (Registry, Probe) {
    let probe = Probe {
        ticks: Arc::default(),
        interrupted: Arc::default(),
    };
    let (ticks, interrupted) = (probe.ticks.clone(), probe.interrupted.clone());
    let mut r = Registry::builtin();
    r.register_native("drive", move |_, _| {
        let v = vx.load(Ordering::SeqCst);
        if v == 99 {
            return Err("drive.rs:3: the new version does not compile".into());
        }
        Ok(Box::new(Drive1 {
            vx: if v == 77 { f64::NAN } else { f64::from(v) },
            sleep,
            ticks: ticks.clone(),
            interrupted: interrupted.clone(),
        }))
    });
    (r, probe)
}

/// A runtime with `registry`, both robots seen at the origin at t = 0 (fresh for 250 ms).
fn runtime(name: &str, registry: Registry, timing: Timing) -> Runtime {
    let mut rt = Runtime::new(app(name));
    let mut registry = registry;
    registry.set_offloader(offloader(timing));
    rt.set_registry(Arc::new(registry));
    for r in ["r1", "r2"] {
        rt.push_pose(
            "cam",
            r,
            easyrobots_core::Pose::new(0.0, 0.0, 0.0),
            Duration::ZERO,
        )
        .unwrap();
    }
    rt
}

fn twist(rt: &Runtime, id: &str) -> Twist {
    let h = rt.app().entities.find(id).unwrap();
    rt.robot(h).unwrap().twist
}

fn state(rt: &Runtime, id: &str) -> BehaviourState {
    rt.behaviours()
        .into_iter()
        .find(|b| b.id == id)
        .unwrap()
        .state
}

#[test]
fn in_simulation_each_tick_waits_for_its_own_result_so_a_run_is_deterministic() {
    let (reg, probe) = registry(Arc::new(AtomicU32::new(2)), Duration::ZERO);
    let mut rt = runtime("drive", reg, Timing::SIMULATED);
    rt.activate("user").unwrap();
    rt.activate("hold").unwrap();
    // Built off the loop: a program that drives the runtime itself waits for the start (a
    // simulation's driver holds simulated time instead), so the first tick is a real one.
    assert_eq!(rt.wait_started(Duration::from_secs(10)), Ok(vec![]));
    rt.advance(Duration::ZERO, &mut NoSink);
    // The very first tick's result, not a tick later.
    assert_eq!(twist(&rt, "r1"), Twist::new(2.0, 0.0, 0.0));
    rt.advance(ms(30), &mut NoSink);
    assert_eq!(probe.ticks.load(Ordering::SeqCst), 4);
}

#[test]
fn in_real_time_a_tick_never_waits_and_uses_the_last_completed_result() {
    let (reg, probe) = registry(Arc::new(AtomicU32::new(3)), Duration::ZERO);
    let mut rt = runtime("drive", reg, Timing::REAL_TIME);
    rt.activate("user").unwrap();
    rt.advance(Duration::ZERO, &mut NoSink);
    // No result yet: the robot is commanded zero at the first tick.
    assert_eq!(twist(&rt, "r1"), Twist::ZERO);
    // Once the worker has answered, the next tick uses its result (it never waits for it).
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    let mut t = ms(0);
    while twist(&rt, "r1") == Twist::ZERO {
        assert!(std::time::Instant::now() < deadline, "no result ever used");
        std::thread::sleep(Duration::from_millis(2));
        t += ms(1);
        rt.advance(t, &mut NoSink);
    }
    assert_eq!(twist(&rt, "r1"), Twist::new(3.0, 0.0, 0.0));
    assert!(probe.ticks.load(Ordering::SeqCst) >= 1);
}

#[test]
fn a_behaviour_that_misses_its_deadline_three_times_is_stopped_and_interrupted_and_the_rest_runs_on(
) {
    // Each tick takes 10 s; the deadline in simulation is 20 ms of wall clock.
    let (reg, probe) = registry(Arc::new(AtomicU32::new(1)), Duration::from_secs(10));
    let mut rt = runtime(
        "drive",
        reg,
        Timing::Wait {
            deadline: Duration::from_millis(20),
        },
    );
    rt.activate("user").unwrap();
    rt.activate("hold").unwrap();
    assert_eq!(rt.wait_started(Duration::from_secs(10)), Ok(vec![]));
    rt.advance(ms(30), &mut NoSink);
    let BehaviourState::Failed(why) = state(&rt, "user") else {
        panic!("still {:?}", state(&rt, "user"));
    };
    assert_eq!(why, "missed its 20 ms deadline 3 times in a row");
    assert_eq!(twist(&rt, "r1"), Twist::ZERO);
    assert_eq!(state(&rt, "hold"), BehaviourState::Active);
    // Stopping it interrupted the tick that hung, so its worker is free to end.
    assert!(probe.interrupted.load(Ordering::SeqCst));
}

#[test]
fn a_panic_in_user_code_stops_that_behaviour_with_its_message() {
    let (reg, _) = registry(Arc::new(AtomicU32::new(77)), Duration::ZERO);
    let mut rt = runtime("drive", reg, Timing::SIMULATED);
    rt.activate("user").unwrap();
    assert_eq!(rt.wait_started(Duration::from_secs(10)), Ok(vec![]));
    rt.advance(ms(0), &mut NoSink);
    assert_eq!(
        state(&rt, "user"),
        BehaviourState::Failed("panicked: the user's code panicked".into())
    );
}

#[test]
fn an_unregistered_rust_behaviour_is_refused_with_the_names_that_are() {
    let (reg, _) = registry(Arc::new(AtomicU32::new(1)), Duration::ZERO);
    let mut rt = runtime("driev", reg, Timing::SIMULATED);
    let Err(RuntimeError::Unsupported(why)) = rt.activate("user") else {
        panic!("activated");
    };
    assert!(why.contains("\"driev\", which is not registered"), "{why}");
    assert!(why.contains("did you mean `drive`"), "{why}");
    let mut plain = Runtime::new(app("drive"));
    let Err(RuntimeError::Unsupported(why)) = plain.activate("user") else {
        panic!("activated");
    };
    assert!(
        why.contains("this program registers no Rust behaviours"),
        "{why}"
    );
}

#[test]
fn reload_swaps_the_logic_keeping_schedule_and_robots_and_a_broken_version_keeps_the_old() {
    let version = Arc::new(AtomicU32::new(1));
    let (reg, probe) = registry(version.clone(), Duration::ZERO);
    let mut rt = runtime("drive", reg, Timing::SIMULATED);
    rt.activate("user").unwrap();
    assert_eq!(rt.wait_started(Duration::from_secs(10)), Ok(vec![]));
    rt.advance(ms(5), &mut NoSink);
    assert_eq!(twist(&rt, "r1"), Twist::new(1.0, 0.0, 0.0));
    // A broken edit: refused, the old version runs on.
    version.store(99, Ordering::SeqCst);
    let Err(RuntimeError::Unsupported(why)) = rt.reload("user") else {
        panic!("reloaded a broken version");
    };
    assert_eq!(why, "drive.rs:3: the new version does not compile");
    rt.advance(ms(10), &mut NoSink);
    assert_eq!(twist(&rt, "r1"), Twist::new(1.0, 0.0, 0.0));
    // Fixed: swapped in, on the same schedule (ticks at 0, 10, 20 ms) and with the same robot.
    version.store(2, Ordering::SeqCst);
    assert_eq!(rt.reload("user"), Ok(true));
    rt.advance(ms(20), &mut NoSink);
    assert_eq!(twist(&rt, "r1"), Twist::new(2.0, 0.0, 0.0));
    assert_eq!(probe.ticks.load(Ordering::SeqCst), 3);
    let r1 = rt.app().entities.find("r1").unwrap();
    let user = rt.app().behaviours.find("user").unwrap();
    assert_eq!(rt.robot(r1).unwrap().owner, Some(user));
    // Reloading a behaviour that is not active does nothing.
    assert_eq!(rt.reload("hold"), Ok(false));
}

fn status(rt: &Runtime, id: &str) -> Option<String> {
    rt.behaviours()
        .into_iter()
        .find(|b| b.id == id)
        .unwrap()
        .status
}

/// The logic runs on its worker, but its status (a script's `print`, "waiting for the pose
/// of ball") is what the runtime reports for it, as of its last completed tick.
#[test]
fn an_offloaded_behaviour_reports_its_logic_s_own_status() {
    let (reg, _probe) = registry(Arc::new(AtomicU32::new(2)), Duration::ZERO);
    let mut rt = runtime("drive", reg, Timing::SIMULATED);
    rt.activate("user").unwrap();
    // Built on its worker: until then it says so.
    assert_eq!(status(&rt, "user").as_deref(), Some("starting"));
    assert_eq!(rt.wait_started(Duration::from_secs(10)), Ok(vec![]));
    assert_eq!(status(&rt, "user").as_deref(), Some("ticked 0"));
    rt.advance(Duration::ZERO, &mut NoSink);
    assert_eq!(status(&rt, "user").as_deref(), Some("ticked 1"));
    rt.advance(ms(30), &mut NoSink);
    assert_eq!(status(&rt, "user").as_deref(), Some("ticked 4"));
}

/// r1 seen at the origin at `t`.
fn see_r1(rt: &mut Runtime, t: Duration) {
    rt.push_pose("cam", "r1", easyrobots_core::Pose::new(0.0, 0.0, 0.0), t)
        .unwrap();
}

/// A Rust behaviour whose build waits for the test's word (or 20 s), noting the thread it ran
/// on and whether it was released; it then drives at 4 m/s, or fails to build when told to.
struct Gate {
    release: std::sync::Mutex<std::sync::mpsc::Receiver<bool>>,
    built_on: std::sync::Mutex<Option<std::thread::ThreadId>>,
}

fn gated(
    timing: Timing,
    cancel: Cancel,
    start: Duration,
) -> (Runtime, std::sync::mpsc::Sender<bool>, Arc<Gate>) {
    let (tx, rx) = std::sync::mpsc::channel();
    let gate = Arc::new(Gate {
        release: std::sync::Mutex::new(rx),
        built_on: std::sync::Mutex::new(None),
    });
    let g = gate.clone();
    let mut registry = Registry::builtin();
    registry.register_native("gated", move |_, _| {
        *g.built_on.lock().unwrap() = Some(std::thread::current().id());
        let word = g
            .release
            .lock()
            .unwrap()
            .recv_timeout(Duration::from_secs(20));
        match word {
            Ok(true) => Ok(Box::new(Drive1 {
                vx: 4.0,
                sleep: Duration::ZERO,
                ticks: Arc::default(),
                interrupted: Arc::default(),
            }) as Box<dyn BehaviourLogic>),
            Ok(false) => Err("gated.rs:9: it does not compile".into()),
            Err(_) => Err("never released".into()),
        }
    });
    registry.set_offloader(offloader_with(timing, cancel, start));
    let mut rt = Runtime::new(app("gated"));
    rt.set_registry(Arc::new(registry));
    see_r1(&mut rt, Duration::ZERO);
    (rt, tx, gate)
}

/// Issue 17, item 1: a behaviour's start (a script's top-level code, a JVM's) ran on the
/// control thread inside `activate`, so one that hung froze the loop. Now `activate` returns
/// before the build is done, the loop ticks on with the robot held at zero, and the behaviour
/// drives once built.
#[test]
fn a_start_runs_off_the_control_thread_and_the_loop_ticks_on_meanwhile() {
    let (mut rt, release, gate) = gated(
        Timing::REAL_TIME,
        Cancel::default(),
        Duration::from_secs(60),
    );
    rt.activate("user").unwrap();
    // Had `activate` run the build, it would have waited for the word that is only sent now
    // (and then failed, "never released").
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while gate.built_on.lock().unwrap().is_none() {
        assert!(std::time::Instant::now() < deadline, "the build never ran");
        std::thread::sleep(Duration::from_millis(1));
    }
    assert_ne!(
        *gate.built_on.lock().unwrap(),
        Some(std::thread::current().id())
    );
    for t in 0..5 {
        rt.advance(ms(t * 10), &mut NoSink);
        assert_eq!(twist(&rt, "r1"), Twist::ZERO);
        assert_eq!(state(&rt, "user"), BehaviourState::Active);
        assert_eq!(status(&rt, "user").as_deref(), Some("starting"));
    }
    release.send(true).unwrap();
    let mut t = 50;
    while twist(&rt, "r1") == Twist::ZERO {
        assert!(std::time::Instant::now() < deadline, "never drove");
        std::thread::sleep(Duration::from_millis(2));
        t += 1;
        see_r1(&mut rt, ms(t));
        rt.advance(ms(t), &mut NoSink);
    }
    assert_eq!(twist(&rt, "r1"), Twist::new(4.0, 0.0, 0.0));
}

#[test]
fn a_build_that_fails_off_the_control_thread_fails_the_behaviour_with_its_reason() {
    let (mut rt, release, _) = gated(
        Timing::REAL_TIME,
        Cancel::default(),
        Duration::from_secs(60),
    );
    rt.activate("user").unwrap();
    release.send(false).unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    let mut t = 0;
    while state(&rt, "user") == BehaviourState::Active {
        assert!(std::time::Instant::now() < deadline, "never failed");
        std::thread::sleep(Duration::from_millis(2));
        t += 1;
        rt.advance(ms(t), &mut NoSink);
    }
    assert_eq!(
        state(&rt, "user"),
        BehaviourState::Failed("gated.rs:9: it does not compile".into())
    );
    assert_eq!(twist(&rt, "r1"), Twist::ZERO);
    // And the start-up wait gives the same reason (a run's start fails the command with it).
    let (mut rt, release, _) = gated(
        Timing::REAL_TIME,
        Cancel::default(),
        Duration::from_secs(60),
    );
    rt.activate("user").unwrap();
    release.send(false).unwrap();
    assert_eq!(
        rt.wait_started(Duration::from_secs(10)),
        Err(("user".into(), "gated.rs:9: it does not compile".into()))
    );
    assert_eq!(
        state(&rt, "user"),
        BehaviourState::Failed("gated.rs:9: it does not compile".into())
    );
}

#[test]
fn a_start_that_never_ends_fails_at_its_deadline_while_the_loop_runs() {
    let (mut rt, release, _) = gated(
        Timing::REAL_TIME,
        Cancel::default(),
        Duration::from_millis(200),
    );
    rt.activate("user").unwrap();
    rt.activate("hold").unwrap();
    let started = std::time::Instant::now();
    let mut t = 0;
    while state(&rt, "user") == BehaviourState::Active {
        assert!(started.elapsed() < Duration::from_secs(10), "never failed");
        std::thread::sleep(Duration::from_millis(5));
        t += 1;
        rt.advance(ms(t), &mut NoSink);
    }
    assert!(started.elapsed() >= Duration::from_millis(200));
    assert_eq!(
        state(&rt, "user"),
        BehaviourState::Failed("it did not start within 200 ms (its build or start hung)".into())
    );
    assert_eq!(state(&rt, "hold"), BehaviourState::Active);
    // The worker is released and ends.
    let _ = release.send(true);
}

/// A simulated tick waits for its result (a run replays), but not once the run is cancelled
/// (Ctrl-C), and what it cut short is no miss.
#[test]
fn a_simulated_tick_s_wait_ends_when_the_run_is_cancelled_and_counts_no_miss() {
    // Each tick takes 10 s; the deadline is 20 s of wall clock.
    let (reg, probe) = registry(Arc::new(AtomicU32::new(1)), Duration::from_secs(10));
    let cancel = Cancel::default();
    let mut rt = Runtime::new(app("drive"));
    let mut reg = reg;
    reg.set_offloader(offloader_with(
        Timing::Wait {
            deadline: Duration::from_secs(20),
        },
        cancel.clone(),
        Duration::from_secs(60),
    ));
    rt.set_registry(Arc::new(reg));
    see_r1(&mut rt, Duration::ZERO);
    rt.activate("user").unwrap();
    assert_eq!(rt.wait_started(Duration::from_secs(10)), Ok(vec![]));
    let c = cancel.clone();
    let stopper = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(100));
        c.cancel();
    });
    // Returns once cancelled (else after its 10 s tick, with the robot driven).
    rt.advance(ms(0), &mut NoSink);
    stopper.join().unwrap();
    assert_eq!(twist(&rt, "r1"), Twist::ZERO);
    // The ticks after it do not wait, and count no miss for the request still out.
    for t in 1..=5 {
        rt.advance(ms(10 * t), &mut NoSink);
    }
    assert_eq!(state(&rt, "user"), BehaviourState::Active);
    assert_eq!(probe.ticks.load(Ordering::SeqCst), 1);
}
