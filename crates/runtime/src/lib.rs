//! EasyRobots' runtime: the controller facade, behaviour runners, sensors, safety and events.
//!
//! The runtime is a deterministic discrete-event core. It owns the application and the state of
//! everything in it, and it never reads a clock or touches a socket: whoever drives it — the
//! simulator, a real-time loop on hardware, a test — hands it measurements with
//! [`Runtime::measure`] and moves it through time with [`Runtime::advance`], which runs every
//! behaviour tick that has come due, in time order, and hands the resulting wheel speeds to a
//! [`WheelSink`]. [`Runtime::next_due`] tells the driver when the next tick is, so a simulation
//! can jump straight to it and run far faster than real time, and the same seed gives the same
//! run, byte for byte.
//!
//! The seed's one-thread-per-behaviour (`AppRunner`) becomes one schedule entry per active
//! behaviour, each on its own `period`: the same timing, without locks in the control path.
//! Observers (GUI, logs, traces) follow through [`events`], whose bounded queues never make a
//! tick wait.
#![deny(missing_docs)]

pub mod events;
mod sensing;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use easyrobots_core::behaviour::{self, BehaviourLogic, Commands, Observation, Snapshot, Tick};
use easyrobots_core::kinematics::WheelCommand;
use easyrobots_core::model::{
    Application, BehaviourHandle, EntityHandle, Measurement, SensorHandle, SensorKind,
};
use easyrobots_core::{Pose, Twist};

pub use events::{BehaviourState, CommandReason, Event, EventKind, Events};
use sensing::Sensing;

/// Nothing runs faster than this (SPEC §2): a behaviour period under 1 ms runs at 1 kHz.
pub const MIN_PERIOD: Duration = Duration::from_millis(1);

/// A pose is stale once it is *older* than `staleAfter`: the check runs this much later.
const STALE_EPSILON: Duration = Duration::from_nanos(1);

/// Where wheel speeds go: the simulator's actuators, or a physical controller's link.
pub trait WheelSink {
    /// Sends one robot's command. `command.limited` are the wheel speeds to apply (rad/s, in the
    /// robot's wheel order; empty for a holonomic robot, which takes `command.body`).
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, now: Duration);
}

/// A sink that discards everything (for checks and tests that only watch events).
#[derive(Debug, Default, Clone, Copy)]
pub struct NoSink;

impl WheelSink for NoSink {
    fn send(&mut self, _: EntityHandle, _: &WheelCommand, _: Duration) {}
}

/// Why the facade refused a request.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RuntimeError {
    /// No behaviour has this id.
    #[error("there is no behaviour {id:?}{}", did_you_mean(.suggestion))]
    UnknownBehaviour {
        /// The id asked for.
        id: String,
        /// A close existing id.
        suggestion: Option<String>,
    },
    /// No sensor or entity has this id.
    #[error("there is no {kind} {id:?}")]
    Unknown {
        /// "sensor" or "entity".
        kind: &'static str,
        /// The id asked for.
        id: String,
    },
    /// Another active behaviour already controls one of the robots.
    #[error("cannot activate {wanted:?}: robot {robot:?} is already controlled by active behaviour {holder:?}")]
    Conflict {
        /// The behaviour that was to be activated.
        wanted: String,
        /// The robot both control.
        robot: String,
        /// The behaviour that controls it now.
        holder: String,
    },
    /// The behaviour's kind cannot run in this build.
    #[error("{0}")]
    Unsupported(String),
    /// Poses can only be pushed to plain (and bare global) sensors.
    #[error(
        "sensor {0:?} computes its positions itself; poses can be pushed only to plain sensors"
    )]
    NotPushable(String),
    /// Loading an application failed.
    #[error("{0}")]
    Load(String),
}

fn did_you_mean(s: &Option<String>) -> String {
    s.as_ref()
        .map(|s| format!(" (did you mean {s:?}?)"))
        .unwrap_or_default()
}

/// A behaviour's slot in the runtime.
struct Runner {
    logic: Option<Box<dyn BehaviourLogic>>,
    state: BehaviourState,
    next_tick: Duration,
    needed: Vec<EntityHandle>,
    ticks: u64,
    failures: u64,
}

/// What the runtime knows of one robot.
#[derive(Debug, Clone, Default)]
pub struct RobotState {
    /// The behaviour that controls it now.
    pub owner: Option<BehaviourHandle>,
    /// The last command sent.
    pub command: Option<WheelCommand>,
    /// The last commanded twist, global frame.
    pub twist: Twist,
    /// When it was last commanded.
    pub commanded_at: Option<Duration>,
    /// Whether it is held at zero because its position is stale.
    pub stale: bool,
}

/// A behaviour's counters, for reports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BehaviourReport {
    /// Its id.
    pub id: String,
    /// Its state.
    pub state: BehaviourState,
    /// Ticks run.
    pub ticks: u64,
    /// Failures (0 or 1: a failing behaviour is stopped).
    pub failures: u64,
    /// Its own status line, if it has one.
    pub status: Option<String>,
}

/// The runtime: one loaded application and the state of everything in it.
pub struct Runtime {
    app: Arc<Application>,
    sensing: Sensing,
    runners: Vec<Runner>,
    robots: Vec<Option<RobotState>>,
    bus: events::Bus,
    now: Duration,
    /// Robots commanded since the last flush; their latest command goes to the sink.
    pending: Vec<EntityHandle>,
    commands: Commands,
    snapshot: Snapshot,
}

impl std::fmt::Debug for Runtime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runtime")
            .field("now", &self.now)
            .field("bus", &self.bus)
            .finish()
    }
}

impl Runtime {
    /// A runtime for a loaded application, at time zero, with every behaviour inactive.
    pub fn new(app: Application) -> Runtime {
        let app = Arc::new(app);
        let runners = app
            .behaviours
            .iter()
            .map(|(_, b)| Runner {
                logic: None,
                state: BehaviourState::Inactive,
                next_tick: Duration::ZERO,
                needed: b.needed_entities(),
                ticks: 0,
                failures: 0,
            })
            .collect();
        let robots = app
            .entities
            .iter()
            .map(|(_, e)| e.robot().map(|_| RobotState::default()))
            .collect();
        Runtime {
            sensing: Sensing::new(&app),
            runners,
            robots,
            bus: events::Bus::default(),
            now: Duration::ZERO,
            pending: Vec::new(),
            commands: Commands::new(),
            snapshot: Snapshot::new(Duration::ZERO, app.entities.len()),
            app,
        }
    }

    /// Loads an application file and replaces the current application with it: everything is
    /// stopped first, and the old robots' zero commands go to `sink` (the old application's
    /// actuators) before the new application takes over. A file that does not load changes
    /// nothing. Returns the loader's warnings.
    pub fn load_application(
        &mut self,
        path: &Path,
        sink: &mut dyn WheelSink,
    ) -> Result<Vec<String>, RuntimeError> {
        let loaded =
            easyrobots_config::load(path).map_err(|e| RuntimeError::Load(e.render(false)))?;
        self.replace_application(loaded.app, sink);
        Ok(loaded.warnings.iter().map(|w| w.message.clone()).collect())
    }

    /// Replaces the application: every behaviour is stopped and every robot commanded to zero
    /// through `sink` first; observers stay subscribed and time goes on.
    pub fn replace_application(&mut self, app: Application, sink: &mut dyn WheelSink) {
        self.stop_all();
        self.flush(sink);
        let bus = std::mem::take(&mut self.bus);
        let now = self.now;
        *self = Runtime::new(app);
        self.bus = bus;
        self.now = now;
        self.sensing.start_at(now);
    }

    /// The application.
    pub fn app(&self) -> &Arc<Application> {
        &self.app
    }

    /// The runtime's current time: that of the last [`advance`](Runtime::advance).
    pub fn now(&self) -> Duration {
        self.now
    }

    /// A new observer of events with a queue of `capacity`.
    pub fn subscribe(&mut self, capacity: usize) -> Events {
        self.bus.subscribe(capacity)
    }

    fn publish(&mut self, kind: EventKind) {
        if self.bus.has_subscribers() {
            self.bus.publish(Event { t: self.now, kind });
        }
    }

    fn behaviour_by_id(&self, id: &str) -> Result<BehaviourHandle, RuntimeError> {
        self.app.behaviours.find(id).ok_or_else(|| {
            let best = self
                .app
                .behaviours
                .iter()
                .map(|(_, b)| {
                    (
                        strsim::normalized_damerau_levenshtein(id, &b.id),
                        b.id.clone(),
                    )
                })
                .filter(|(score, _)| *score >= 0.6)
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, id)| id);
            RuntimeError::UnknownBehaviour {
                id: id.to_owned(),
                suggestion: best,
            }
        })
    }

    /// Starts a behaviour. Refused when another active behaviour controls one of its robots
    /// (the error names both), or when its kind cannot run in this build. Activating an active
    /// behaviour does nothing. Its first tick is at the current time.
    pub fn activate_strategy(&mut self, id: &str) -> Result<(), RuntimeError> {
        let h = self.behaviour_by_id(id)?;
        if self.runners[h.index()].logic.is_some() {
            return Ok(());
        }
        let spec = &self.app.behaviours[h];
        for &robot in &spec.controlled {
            if let Some(holder) = self.robots[robot.index()].as_ref().and_then(|r| r.owner) {
                return Err(RuntimeError::Conflict {
                    wanted: spec.id.clone(),
                    robot: self.app.entities[robot].id.clone(),
                    holder: self.app.behaviours[holder].id.clone(),
                });
            }
        }
        let logic = behaviour::build(spec).map_err(|e| RuntimeError::Unsupported(e.to_string()))?;
        self.install(h, logic);
        Ok(())
    }

    /// Starts a behaviour with logic of the caller's own (a Rust user's behaviour) in the slot
    /// of a declared behaviour, which gives its robots, referenced entities and period.
    pub fn activate_with(
        &mut self,
        id: &str,
        logic: Box<dyn BehaviourLogic>,
    ) -> Result<(), RuntimeError> {
        let h = self.behaviour_by_id(id)?;
        let spec = &self.app.behaviours[h];
        for &robot in &spec.controlled {
            if let Some(holder) = self.robots[robot.index()].as_ref().and_then(|r| r.owner) {
                if holder != h {
                    return Err(RuntimeError::Conflict {
                        wanted: spec.id.clone(),
                        robot: self.app.entities[robot].id.clone(),
                        holder: self.app.behaviours[holder].id.clone(),
                    });
                }
            }
        }
        self.install(h, logic);
        Ok(())
    }

    fn install(&mut self, h: BehaviourHandle, logic: Box<dyn BehaviourLogic>) {
        let app = self.app.clone();
        for &robot in &app.behaviours[h].controlled {
            if let Some(r) = self.robots[robot.index()].as_mut() {
                r.owner = Some(h);
            }
        }
        let runner = &mut self.runners[h.index()];
        runner.logic = Some(logic);
        runner.next_tick = self.now;
        runner.state = BehaviourState::Active;
        self.publish(EventKind::Behaviour {
            behaviour: h,
            state: BehaviourState::Active,
        });
    }

    /// Stops a behaviour and commands its robots to zero. Deactivating an inactive behaviour
    /// does nothing.
    pub fn deactivate_strategy(&mut self, id: &str) -> Result<(), RuntimeError> {
        let h = self.behaviour_by_id(id)?;
        self.stop(h, BehaviourState::Inactive);
        Ok(())
    }

    /// Stops every behaviour and commands every robot to zero.
    pub fn stop_all(&mut self) {
        for h in self.app.clone().behaviours.handles() {
            self.stop(h, BehaviourState::Inactive);
        }
        let app = self.app.clone();
        for (robot, _, _) in app.robots() {
            self.command(robot, Twist::ZERO, CommandReason::Stopped);
        }
    }

    fn stop(&mut self, h: BehaviourHandle, state: BehaviourState) {
        let runner = &mut self.runners[h.index()];
        if runner.logic.take().is_none() && runner.state == BehaviourState::Inactive {
            return;
        }
        runner.state = state.clone();
        let app = self.app.clone();
        for &robot in &app.behaviours[h].controlled {
            // Only the robots it still owns: a failed behaviour released its robots when it
            // failed, and another behaviour may have taken them since.
            let owned = self.robots[robot.index()].as_mut().is_some_and(|r| {
                let owned = r.owner == Some(h);
                if owned {
                    r.owner = None;
                }
                owned
            });
            if owned {
                self.command(robot, Twist::ZERO, CommandReason::Stopped);
            }
        }
        self.publish(EventKind::Behaviour {
            behaviour: h,
            state,
        });
    }

    /// Takes a measurement from a position source.
    pub fn measure(&mut self, m: Measurement) {
        let now = self.now;
        let mut changed = Vec::new();
        self.sensing.measure(&self.app, m, now, &mut changed);
        for (entity, obs) in changed {
            self.publish(EventKind::Pose {
                entity,
                pose: obs.pose,
                measured_at: obs.measured_at,
            });
        }
    }

    /// Pushes a pose to a plain sensor by ids, measured now (the API's and dashboard's way).
    pub fn push_pose(
        &mut self,
        sensor: &str,
        entity: &str,
        pose: Pose,
    ) -> Result<(), RuntimeError> {
        let s = self
            .app
            .sensors
            .find(sensor)
            .ok_or_else(|| RuntimeError::Unknown {
                kind: "sensor",
                id: sensor.to_owned(),
            })?;
        if !matches!(
            self.app.sensors[s].kind,
            SensorKind::Plain | SensorKind::Global(_)
        ) {
            return Err(RuntimeError::NotPushable(sensor.to_owned()));
        }
        let e = self
            .app
            .entities
            .find(entity)
            .ok_or_else(|| RuntimeError::Unknown {
                kind: "entity",
                id: entity.to_owned(),
            })?;
        self.measure(Measurement {
            sensor: s,
            entity: e,
            pose,
            measured_at: self.now,
        });
        Ok(())
    }

    /// What is believed of an entity now.
    pub fn observation(&self, entity: EntityHandle) -> Option<Observation> {
        self.sensing.observation(entity)
    }

    /// What the runtime knows of a robot (`None` for non-robots).
    pub fn robot(&self, robot: EntityHandle) -> Option<&RobotState> {
        self.robots.get(robot.index()).and_then(Option::as_ref)
    }

    /// Every behaviour's state and counters, in declaration order.
    pub fn behaviours(&self) -> Vec<BehaviourReport> {
        self.app
            .behaviours
            .iter()
            .zip(&self.runners)
            .map(|((_, b), r)| BehaviourReport {
                id: b.id.clone(),
                state: r.state.clone(),
                ticks: r.ticks,
                failures: r.failures,
                status: r.logic.as_ref().and_then(|l| l.status()),
            })
            .collect()
    }

    /// The handles of the active (running or finished) behaviours, in declaration order.
    pub fn active(&self) -> impl Iterator<Item = BehaviourHandle> + '_ {
        self.runners
            .iter()
            .enumerate()
            .filter(|(_, r)| r.logic.is_some())
            .map(|(i, _)| BehaviourHandle::from_index(i))
    }

    /// Whether a sensor delivered a measurement within the stale age.
    pub fn sensor_healthy(&self, sensor: SensorHandle) -> bool {
        self.sensing.healthy(sensor)
    }

    /// The earliest time at which [`advance`](Runtime::advance) has work: the next behaviour
    /// tick or sensor computation, or a pending safety check. `None` when nothing is scheduled.
    pub fn next_due(&self) -> Option<Duration> {
        let ticks = self
            .runners
            .iter()
            .filter(|r| r.logic.is_some())
            .map(|r| r.next_tick);
        let safety = self.app.safety;
        let timeouts = self.robots.iter().flatten().filter_map(|r| {
            let at = r.commanded_at?;
            (r.twist != Twist::ZERO).then_some(at + safety.command_timeout)
        });
        // A moving robot must be stopped the moment its own pose goes stale, not at its
        // behaviour's next tick.
        let stale = self.robots.iter().enumerate().filter_map(|(i, r)| {
            let r = r.as_ref()?;
            if r.twist == Twist::ZERO {
                return None;
            }
            let seen = self
                .sensing
                .observation(EntityHandle::from_index(i))?
                .measured_at;
            Some(seen + safety.stale_after + STALE_EPSILON)
        });
        ticks
            .chain(timeouts)
            .chain(stale)
            .chain(self.sensing.next_due())
            .min()
    }

    /// Moves the runtime to `now`: runs, in time order, every sensor computation and behaviour
    /// tick due at or before it, applies the safety rules, and hands every command — including
    /// those made by facade calls since the last advance — to `sink`.
    pub fn advance(&mut self, now: Duration, sink: &mut dyn WheelSink) {
        self.flush(sink);
        if now < self.now {
            return;
        }
        loop {
            let due_runner = self
                .runners
                .iter()
                .enumerate()
                .filter(|(_, r)| r.logic.is_some() && r.next_tick <= now)
                .min_by_key(|(i, r)| (r.next_tick, *i))
                .map(|(i, r)| (BehaviourHandle::from_index(i), r.next_tick));
            let due_sensor = self.sensing.next_due().filter(|&t| t <= now);
            match (due_runner, due_sensor) {
                (Some((_, t)), Some(s)) if s <= t => self.run_sensors(s),
                (None, Some(s)) => self.run_sensors(s),
                (Some((h, t)), _) => {
                    self.now = self.now.max(t);
                    self.tick(h);
                    self.flush(sink);
                }
                (None, None) => break,
            }
        }
        self.now = now;
        self.check_stale();
        self.check_timeouts();
        self.update_health();
        self.flush(sink);
    }

    fn run_sensors(&mut self, t: Duration) {
        self.now = self.now.max(t);
        let mut changed = Vec::new();
        self.sensing.run_due(&self.app, t, &mut changed);
        for (entity, obs) in changed {
            self.publish(EventKind::Pose {
                entity,
                pose: obs.pose,
                measured_at: obs.measured_at,
            });
        }
    }

    /// Hands the commands made by facade calls since the last advance (deactivations, stops)
    /// to `sink` now, without running anything.
    pub fn flush(&mut self, sink: &mut dyn WheelSink) {
        for robot in self.pending.drain(..) {
            if let Some(command) = self.robots[robot.index()]
                .as_ref()
                .and_then(|r| r.command.as_ref())
            {
                sink.send(robot, command, self.now);
            }
        }
    }

    /// One tick of one behaviour at `self.now`.
    fn tick(&mut self, h: BehaviourHandle) {
        let app = self.app.clone();
        let spec = &app.behaviours[h];
        let now = self.now;
        let period = spec.period.max(MIN_PERIOD);
        let runner = &mut self.runners[h.index()];
        // Keep the schedule: the next tick is one period after this one was due, skipping
        // ticks that a late driver missed rather than bunching them up.
        runner.next_tick += period;
        if runner.next_tick <= now {
            runner.next_tick = now + period;
        }
        runner.ticks += 1;
        self.snapshot.reset(now, app.entities.len());
        for &e in &runner.needed {
            self.snapshot.set(e, self.sensing.observation(e));
        }
        let mut logic = runner.logic.take().expect("ticking an active behaviour");
        self.commands.clear();
        let tick = Tick {
            world: &self.snapshot,
            period,
            controlled: &spec.controlled,
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| logic.tick(&tick, &mut self.commands)));
        let failure = match outcome {
            Ok(Ok(())) => self
                .commands
                .iter()
                .find(|(_, t)| !t.is_finite())
                .map(|(r, t)| {
                    format!(
                        "returned a non-finite twist {:?} for robot {:?}",
                        t.to_array(),
                        app.entities[*r].id
                    )
                }),
            Ok(Err(e)) => Some(e.to_string()),
            Err(panic) => Some(format!("panicked: {}", panic_message(&panic))),
        };
        if let Some(why) = failure {
            self.runners[h.index()].failures += 1;
            self.stop(h, BehaviourState::Failed(why));
            return;
        }
        let finished = logic.finished();
        self.runners[h.index()].logic = Some(logic);
        if finished && self.runners[h.index()].state == BehaviourState::Active {
            self.runners[h.index()].state = BehaviourState::Finished;
            self.publish(EventKind::Behaviour {
                behaviour: h,
                state: BehaviourState::Finished,
            });
        }
        let commands = std::mem::take(&mut self.commands);
        let mut overflow = None;
        for &robot in &spec.controlled {
            if self.robots[robot.index()].as_ref().and_then(|r| r.owner) != Some(h) {
                continue;
            }
            let fresh = self
                .sensing
                .observation(robot)
                .is_some_and(|o| now.saturating_sub(o.measured_at) <= app.safety.stale_after);
            self.set_stale(robot, !fresh);
            if !fresh {
                self.command(robot, Twist::ZERO, CommandReason::Stale);
                continue;
            }
            let twist = commands
                .iter()
                .find(|(r, _)| *r == robot)
                .map_or(Twist::ZERO, |c| c.1);
            if !self.command(robot, twist, CommandReason::Behaviour(h)) && overflow.is_none() {
                overflow = Some(robot);
            }
        }
        self.commands = commands;
        if let Some(robot) = overflow {
            self.runners[h.index()].failures += 1;
            let why = format!(
                "its twist for robot {:?} gives wheel speeds that are not finite",
                app.entities[robot].id
            );
            self.stop(h, BehaviourState::Failed(why));
        }
    }

    fn set_stale(&mut self, robot: EntityHandle, stale: bool) {
        let Some(r) = self.robots[robot.index()].as_mut() else {
            return;
        };
        if r.stale != stale {
            r.stale = stale;
            self.publish(EventKind::Stale { robot, stale });
        }
    }

    /// Limits and kinematics for one robot, then queues the command for the sink. Returns
    /// false when the kinematics overflowed and the robot was commanded to zero instead.
    fn command(&mut self, robot: EntityHandle, global: Twist, reason: CommandReason) -> bool {
        let Some(spec) = self.app.entities[robot].robot() else {
            return true;
        };
        let heading = self
            .sensing
            .observation(robot)
            .map_or(0.0, |o| o.pose.theta);
        let mut cmd = spec.drive.command(global.to_body(heading), &spec.limits);
        let finite = cmd.body.is_finite() && cmd.limited.iter().all(|w| w.is_finite());
        if !finite {
            // A finite twist so large that the kinematics overflow: never send it.
            cmd = spec.drive.command(Twist::ZERO, &spec.limits);
        }
        let twist = cmd.body.to_global(heading);
        if self.bus.has_subscribers() {
            let wheels = cmd.limited.clone();
            self.publish(EventKind::Command {
                robot,
                twist,
                wheels,
                reason,
            });
        }
        let now = self.now;
        if let Some(r) = self.robots[robot.index()].as_mut() {
            r.twist = twist;
            r.commanded_at = Some(now);
            r.command = Some(cmd);
        }
        self.sensing.set_commanded(robot, twist);
        self.pending.push(robot);
        finite
    }

    /// Stops every moving robot whose own pose has gone stale since its last command.
    fn check_stale(&mut self) {
        let stale_after = self.app.safety.stale_after;
        for i in 0..self.robots.len() {
            let robot = EntityHandle::from_index(i);
            let moving = self.robots[i]
                .as_ref()
                .is_some_and(|r| r.twist != Twist::ZERO);
            let fresh = self
                .sensing
                .observation(robot)
                .is_some_and(|o| self.now.saturating_sub(o.measured_at) <= stale_after);
            if moving && !fresh {
                self.set_stale(robot, true);
                self.command(robot, Twist::ZERO, CommandReason::Stale);
            }
        }
    }

    fn check_timeouts(&mut self) {
        let timeout = self.app.safety.command_timeout;
        let now = self.now;
        for i in 0..self.robots.len() {
            let late = self.robots[i].as_ref().is_some_and(|r| {
                r.twist != Twist::ZERO
                    && r.commanded_at
                        .is_some_and(|at| now.saturating_sub(at) >= timeout)
            });
            if late {
                self.command(
                    EntityHandle::from_index(i),
                    Twist::ZERO,
                    CommandReason::Timeout,
                );
            }
        }
    }

    fn update_health(&mut self) {
        let changes = self.sensing.update_health(&self.app, self.now);
        for (sensor, healthy) in changes {
            self.publish(EventKind::SensorHealth { sensor, healthy });
        }
    }
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}
