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
use easyrobots_user::offload::{offloader, Timing};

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
    assert_eq!(status(&rt, "user").as_deref(), Some("ticked 0"));
    rt.advance(Duration::ZERO, &mut NoSink);
    assert_eq!(status(&rt, "user").as_deref(), Some("ticked 1"));
    rt.advance(ms(30), &mut NoSink);
    assert_eq!(status(&rt, "user").as_deref(), Some("ticked 4"));
}
