//! EasyRobots' runtime: the controller facade, behaviour runners, sensors, safety and events.
//!
//! The runtime is a deterministic discrete-event core. It owns the application and the state of
//! everything in it, and it never reads a clock, a file or a socket: whoever drives it — the
//! simulator's session, a real-time loop on hardware, a test — hands it applications
//! ([`Runtime::new`], [`Runtime::replace_application`]), hands it measurements with the time
//! they arrived ([`Runtime::measure`]) and moves it through time with [`Runtime::advance`],
//! which runs every behaviour tick that has come due, in time order, and hands the resulting
//! wheel speeds to a [`WheelSink`]. [`Runtime::next_due`] tells the driver when the next tick
//! is, so a simulation can jump straight to it and run far faster than real time, and the same
//! seed gives the same run, byte for byte.
//!
//! The ports are the driver's arguments, not the runtime's fields: every call that can command
//! a robot — [`advance`](Runtime::advance), [`deactivate`](Runtime::deactivate),
//! [`stop_all`](Runtime::stop_all), [`replace_application`](Runtime::replace_application) —
//! takes the sink and has handed it every command before it returns. One owner (a control
//! thread, or the simulated session) holds the runtime and its sinks side by side.
//!
//! The seed's one-thread-per-behaviour (`AppRunner`) becomes one schedule entry per active
//! behaviour, each on its own `period`: the same timing, without locks in the control path.
//! Observers (GUI, logs, traces) follow through [`events`], whose bounded queues never make a
//! tick wait.
#![deny(missing_docs)]

pub mod control;
pub mod driver;
pub mod events;
pub mod registry;
mod sensing;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::Duration;

use easyrobots_core::behaviour::{BehaviourLogic, Commands, Observation, Snapshot, Tick};
use easyrobots_core::kinematics::WheelCommand;
use easyrobots_core::model::{
    Application, BehaviourHandle, ControllerHandle, EntityHandle, GlobalSource, Measurement,
    SensorHandle, SensorKind, TickMode,
};
use easyrobots_core::text;
use easyrobots_core::{Pose, Twist};

pub use events::{BehaviourState, CommandReason, Event, EventKind, Events, Generation, Running};
use sensing::Sensing;
pub use sensing::{FilterCounts, SensorStats};

/// Nothing runs faster than this (SPEC §2): a behaviour period under 1 ms runs at 1 kHz.
pub const MIN_PERIOD: Duration = Duration::from_millis(1);

/// A pose is stale once it is *older* than `staleAfter`: the check runs this much later.
const STALE_EPSILON: Duration = Duration::from_nanos(1);

/// Where wheel speeds go: the simulator's actuators, or a physical controller's link.
///
/// Called on the runtime owner's thread, in the middle of the control loop: an implementation
/// must not block. A hardware one hands the command to its controller's own thread (a channel,
/// or a latest-value slot, so a slow link drops old commands instead of queueing them).
pub trait WheelSink {
    /// Sends one robot's command. `command.limited` are the wheel speeds to apply (rad/s, in the
    /// robot's wheel order; empty for a holonomic robot, which takes `command.body`). Handles
    /// belong to the application the runtime was running when it called.
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, now: Duration);

    /// Called once after each batch of [`send`](WheelSink::send)s the runtime makes at one
    /// instant (a tick's robots, a stop-all): a sink that sends one message for several robots
    /// (a grSim datagram per team) sends it now. Also called when the batch was empty.
    fn flush(&mut self, _now: Duration) {}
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
    /// No behaviour, sensor or entity has this id.
    #[error("there is no {kind} {id:?} ({help})")]
    Unknown {
        /// "behaviour", "sensor" or "entity".
        kind: &'static str,
        /// The id asked for.
        id: String,
        /// A close id ("did you mean `chase`?"), or the valid ones when none is close.
        help: String,
    },
    /// The handles came from an application this runtime no longer runs.
    #[error("a measurement for {got} was given to the runtime of {current}; its handles would address other entities")]
    OtherApplication {
        /// The generation the handles came from.
        got: Generation,
        /// The generation running now.
        current: Generation,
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
    /// Poses can only be pushed to plain (and bare global) sensors: the others compute their
    /// positions (fusions, predictions) or receive them from the network (vision clients).
    #[error(
        "sensor {0:?} has a source of its own (it computes its positions or receives them from \
         the network); poses can be pushed only to plain sensors and bare GlobalPositionSensors"
    )]
    NotPushable(String),
}

/// Resolves an id in a set, or says what exists instead.
fn lookup<T: easyrobots_core::model::Named>(
    set: &easyrobots_core::model::Set<T>,
    kind: &'static str,
    id: &str,
) -> Result<easyrobots_core::model::Handle<T>, RuntimeError> {
    set.find(id).ok_or_else(|| {
        let known: Vec<&str> = set.iter().map(|(_, t)| t.id()).collect();
        RuntimeError::Unknown {
            kind,
            id: id.to_owned(),
            help: text::did_you_mean(id, known.iter().copied(), kind),
        }
    })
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
    generation: Generation,
    sensing: Sensing,
    runners: Vec<Runner>,
    robots: Vec<Option<RobotState>>,
    bus: events::Bus,
    now: Duration,
    /// Robots commanded since the last flush, each once; their latest command goes to the sink.
    pending: Vec<EntityHandle>,
    /// Per entity: whether it is in `pending`.
    queued: Vec<bool>,
    commands: Commands,
    /// Per entity: the first twist a tick's commands give it, filled and emptied by each tick
    /// so that matching commands to robots is linear, not a search per robot.
    by_robot: Vec<Option<Twist>>,
    snapshot: Snapshot,
    /// Per sensor: delivered count and time of its last [`EventKind::SensorReport`].
    reported: Vec<Option<(u64, Duration)>>,
    /// Per entity: the `tick="onData"` behaviours that read it.
    on_data: Vec<Vec<BehaviourHandle>>,
    registry: Arc<registry::Registry>,
}

impl std::fmt::Debug for Runtime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runtime")
            .field("generation", &self.generation)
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
        let mut on_data = vec![Vec::new(); app.entities.len()];
        for (h, b) in app.behaviours.iter() {
            if b.tick == TickMode::OnData {
                for e in b.needed_entities() {
                    if let Some(list) = on_data.get_mut(e.index()) {
                        list.push(h);
                    }
                }
            }
        }
        Runtime {
            on_data,
            registry: Arc::new(registry::Registry::builtin()),
            sensing: Sensing::new(&app),
            runners,
            robots,
            bus: events::Bus::default(),
            now: Duration::ZERO,
            pending: Vec::new(),
            queued: vec![false; app.entities.len()],
            commands: Commands::new(),
            by_robot: vec![None; app.entities.len()],
            snapshot: Snapshot::new(Duration::ZERO, app.entities.len()),
            reported: vec![None; app.sensors.len()],
            generation: Generation::fresh(),
            app,
        }
    }

    /// Replaces the application with another one (loaded by the driver: the runtime reads no
    /// files). Every behaviour is stopped and every robot of the old application is commanded
    /// to zero through `sink` — the old application's actuators — before the new one takes
    /// over, so no robot is left running on a command nobody owns. Observers stay subscribed
    /// and are sent [`EventKind::Application`] with the new application; time goes on. The new
    /// application has a new [`generation`](Runtime::generation): measurements made for the
    /// old one are refused.
    pub fn replace_application(&mut self, app: Application, sink: &mut dyn WheelSink) {
        self.stop_all(sink);
        let bus = std::mem::take(&mut self.bus);
        let now = self.now;
        let registry = self.registry.clone();
        *self = Runtime::new(app);
        self.registry = registry;
        self.bus = bus;
        self.now = now;
        self.sensing.start_at(now);
        let running = self.running();
        self.publish(EventKind::Application(running));
    }

    /// The application.
    pub fn app(&self) -> &Arc<Application> {
        &self.app
    }

    /// The generation of the application running now.
    pub fn generation(&self) -> Generation {
        self.generation
    }

    /// The application running now, with its generation, as observers are sent it.
    pub fn running(&self) -> Running {
        Running {
            generation: self.generation,
            app: self.app.clone(),
        }
    }

    /// The runtime's current time: that of the last [`advance`](Runtime::advance).
    pub fn now(&self) -> Duration {
        self.now
    }

    /// A new observer of every event, with a queue of `capacity`. Its first event is
    /// [`EventKind::Application`] with the application running now.
    pub fn subscribe(&mut self, capacity: usize) -> Events {
        let first = self.application_event();
        self.bus.subscribe(capacity, first)
    }

    /// A new observer of the events `filter` accepts, with a queue of `capacity`. Its first
    /// event is [`EventKind::Application`] with the application running now, whatever the
    /// filter.
    pub fn subscribe_filtered(&mut self, capacity: usize, filter: events::Filter) -> Events {
        let first = self.application_event();
        self.bus.subscribe_filtered(capacity, filter, first)
    }

    fn application_event(&self) -> Event {
        Event {
            t: self.now,
            kind: EventKind::Application(self.running()),
        }
    }

    fn publish(&mut self, kind: EventKind) {
        self.publish_at(self.now, kind);
    }

    fn publish_at(&mut self, t: Duration, kind: EventKind) {
        if self.bus.has_subscribers() {
            self.bus.publish(Event { t, kind });
        }
    }

    fn behaviour_by_id(&self, id: &str) -> Result<BehaviourHandle, RuntimeError> {
        lookup(&self.app.behaviours, "behaviour", id)
    }

    /// Starts a behaviour (a `strategy` of the file). Refused when another active behaviour
    /// controls one of its robots (the error names both), or when its kind cannot run in this
    /// build. Activating an active behaviour does nothing. Its first tick is at the current
    /// time, run by the next [`advance`](Runtime::advance): activating commands nothing itself.
    pub fn activate(&mut self, id: &str) -> Result<(), RuntimeError> {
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
        let logic = self
            .registry
            .build(spec, &self.app)
            .map_err(RuntimeError::Unsupported)?;
        self.install(h, logic);
        Ok(())
    }

    /// Rebuilds an active behaviour's logic through the registry (its file was edited) and
    /// swaps it in, keeping its schedule and its robots. When the new logic cannot be built
    /// (a compile error), the running one goes on and the error is returned. An inactive
    /// behaviour is left alone (it will be built afresh when activated). This waits for user
    /// code to start (up to its offloader's start deadline), so it is for tests and programs
    /// without a loop to keep: a running loop's hot reload builds elsewhere and swaps the
    /// result in with [`replace_logic`](Runtime::replace_logic).
    pub fn reload(&mut self, id: &str) -> Result<bool, RuntimeError> {
        let h = self.behaviour_by_id(id)?;
        if self.runners[h.index()].logic.is_none() {
            return Ok(false);
        }
        let spec = &self.app.behaviours[h];
        let mut logic = self
            .registry
            .build(spec, &self.app)
            .map_err(RuntimeError::Unsupported)?;
        // Bounded by the logic's own start deadline.
        match logic.wait_started(Duration::MAX) {
            Ok(true) => {}
            Ok(false) => {
                return Err(RuntimeError::Unsupported(
                    "the new version was still starting when the wait was cancelled".into(),
                ))
            }
            Err(e) => return Err(RuntimeError::Unsupported(e.to_string())),
        }
        self.runners[h.index()].logic = Some(logic);
        Ok(true)
    }

    /// Whether an active behaviour's logic is still starting off the control thread (looked at,
    /// never waited for). One that could not start is stopped as failed on the way.
    pub fn starting(&mut self) -> bool {
        let mut any = false;
        for i in 0..self.runners.len() {
            let Some(logic) = self.runners[i].logic.as_mut() else {
                continue;
            };
            match logic.wait_started(Duration::ZERO) {
                Ok(true) => {}
                Ok(false) => any = true,
                Err(e) => {
                    self.runners[i].failures += 1;
                    self.stop(
                        BehaviourHandle::from_index(i),
                        BehaviourState::Failed(e.to_string()),
                    );
                }
            }
        }
        any
    }

    /// Waits for the active behaviours whose logic is still starting off the control thread
    /// (user code, [`registry::Registry::build`]), each up to `within`: for the start of a run,
    /// before its loop turns, so that a script's syntax error or a Java compile error ends the
    /// command at once as it always did. Returns the ids of those still starting. The first
    /// that could not start is stopped as failed (its robots, which it never moved, are sent
    /// zero at the next flush) and its id and reason returned as the error.
    pub fn wait_started(&mut self, within: Duration) -> Result<Vec<String>, (String, String)> {
        let mut starting = Vec::new();
        for h in self.app.clone().behaviours.handles() {
            let Some(logic) = self.runners[h.index()].logic.as_mut() else {
                continue;
            };
            match logic.wait_started(within) {
                Ok(true) => {}
                Ok(false) => starting.push(self.app.behaviours[h].id.clone()),
                Err(e) => {
                    let why = e.to_string();
                    self.runners[h.index()].failures += 1;
                    self.stop(h, BehaviourState::Failed(why.clone()));
                    return Err((self.app.behaviours[h].id.clone(), why));
                }
            }
        }
        Ok(starting)
    }

    /// Swaps `logic` in for an active behaviour's, keeping its schedule and robots (hot reload
    /// with logic built elsewhere: [`registry::Registry::build`] off the control thread).
    /// `Ok(false)` when the behaviour is not active: nothing is swapped.
    pub fn replace_logic(
        &mut self,
        id: &str,
        logic: Box<dyn BehaviourLogic>,
    ) -> Result<bool, RuntimeError> {
        let h = self.behaviour_by_id(id)?;
        let runner = &mut self.runners[h.index()];
        if runner.logic.is_none() {
            return Ok(false);
        }
        runner.logic = Some(logic);
        Ok(true)
    }

    /// The kinds this runtime builds behaviours with, and how user code runs (the registry's
    /// offloader): the built-in kinds only unless the driver says otherwise.
    pub fn set_registry(&mut self, registry: Arc<registry::Registry>) {
        self.registry = registry;
    }

    /// The kinds this runtime can build.
    pub fn registry(&self) -> &Arc<registry::Registry> {
        &self.registry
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

    /// Stops a behaviour and commands its robots to zero through `sink` before returning.
    /// Deactivating an inactive behaviour does nothing.
    pub fn deactivate(&mut self, id: &str, sink: &mut dyn WheelSink) -> Result<(), RuntimeError> {
        let h = self.behaviour_by_id(id)?;
        self.stop(h, BehaviourState::Inactive);
        self.flush(sink);
        Ok(())
    }

    /// Stops every behaviour and commands every robot to zero, each exactly once, through
    /// `sink` before returning.
    pub fn stop_all(&mut self, sink: &mut dyn WheelSink) {
        for h in self.app.clone().behaviours.handles() {
            self.release(h, BehaviourState::Inactive);
        }
        let app = self.app.clone();
        for (robot, _, _) in app.robots() {
            self.command(robot, Twist::ZERO, CommandReason::Stopped);
        }
        self.flush(sink);
    }

    /// Commands every robot to zero through `sink` before returning, leaving behaviours as they
    /// are: the end of a run (the end of `--for`, Ctrl-C), after which the driver advances the
    /// runtime no more, and reports still show what was running and what had failed. To stop
    /// behaviours too, [`stop_all`](Runtime::stop_all).
    pub fn halt(&mut self, sink: &mut dyn WheelSink) {
        let app = self.app.clone();
        for (robot, _, _) in app.robots() {
            self.command(robot, Twist::ZERO, CommandReason::Stopped);
        }
        self.flush(sink);
    }

    /// Stops a behaviour and commands the robots it still owned to zero (queued for the sink).
    fn stop(&mut self, h: BehaviourHandle, state: BehaviourState) {
        for robot in self.release(h, state) {
            self.command(robot, Twist::ZERO, CommandReason::Stopped);
        }
    }

    /// Takes a behaviour out of the schedule and publishes its new state; returns the robots it
    /// still owned, now free (none when it was inactive already).
    fn release(&mut self, h: BehaviourHandle, state: BehaviourState) -> Vec<EntityHandle> {
        let runner = &mut self.runners[h.index()];
        if runner.logic.take().is_none() && runner.state == BehaviourState::Inactive {
            return Vec::new();
        }
        runner.state = state.clone();
        let app = self.app.clone();
        // Only the robots it still owns: a failed behaviour released its robots when it
        // failed, and another behaviour may have taken them since.
        let released = app.behaviours[h]
            .controlled
            .iter()
            .copied()
            .filter(|robot| {
                self.robots[robot.index()].as_mut().is_some_and(|r| {
                    let owned = r.owner == Some(h);
                    if owned {
                        r.owner = None;
                    }
                    owned
                })
            })
            .collect();
        self.publish(EventKind::Behaviour {
            behaviour: h,
            state,
        });
        released
    }

    /// Takes a measurement from a position source, which made it for the application of
    /// `generation` and which arrived at `now` (the driver's time when it came in; never
    /// earlier than [`now`](Runtime::now)). Measuring runs nothing: the next
    /// [`advance`](Runtime::advance) acts on it.
    ///
    /// A measurement stamped later than its arrival is taken as measured at its arrival,
    /// counted in the sensor's [`SensorStats::future_stamped`] and reported with
    /// [`EventKind::FutureStamp`]: a clock that runs ahead must not make a pose look fresh after
    /// its source went quiet. One made for another application is refused, so handles of a
    /// replaced application never address the entities of the new one.
    pub fn measure(
        &mut self,
        generation: Generation,
        m: Measurement,
        now: Duration,
    ) -> Result<(), RuntimeError> {
        if generation != self.generation {
            return Err(RuntimeError::OtherApplication {
                got: generation,
                current: self.generation,
            });
        }
        let arrived = now.max(self.now);
        // Sensors that went quiet before this arrival are reported so first, at their instant.
        self.expire_sensors(arrived);
        let mut changed = Vec::new();
        let taken = self
            .sensing
            .measure(&self.app, m, arrived, None, &mut changed);
        self.publish_health();
        if let Some(ahead) = taken.ahead {
            self.publish_at(
                arrived,
                EventKind::FutureStamp {
                    sensor: m.sensor,
                    entity: m.entity,
                    ahead,
                },
            );
        }
        for (entity, obs) in changed {
            self.wake_on_data(entity, arrived);
            self.publish_at(
                arrived,
                EventKind::Pose {
                    entity,
                    pose: obs.pose,
                    measured_at: obs.measured_at,
                },
            );
        }
        Ok(())
    }

    /// Pushes a pose to a plain sensor by ids, measured at `now` — the time of the call on the
    /// driver's clock, not the last [`advance`](Runtime::advance)'s (the API's and dashboard's
    /// way; ids cannot outlive their application as handles can).
    pub fn push_pose(
        &mut self,
        sensor: &str,
        entity: &str,
        pose: Pose,
        now: Duration,
    ) -> Result<(), RuntimeError> {
        let s = lookup(&self.app.sensors, "sensor", sensor)?;
        if !matches!(
            self.app.sensors[s].kind,
            SensorKind::Plain | SensorKind::Global(GlobalSource::Bare)
        ) {
            return Err(RuntimeError::NotPushable(sensor.to_owned()));
        }
        let e = lookup(&self.app.entities, "entity", entity)?;
        let measured_at = now.max(self.now);
        self.measure(
            self.generation,
            Measurement {
                sensor: s,
                entity: e,
                pose,
                measured_at,
            },
            measured_at,
        )
    }

    /// What is believed of an entity now. Readers take handles of the running application
    /// ([`app`](Runtime::app), or the latest [`EventKind::Application`] an observer received).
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

    /// Whether a sensor delivered a measurement within the stale age, as of the last
    /// [`advance`](Runtime::advance) or [`measure`](Runtime::measure).
    pub fn sensor_healthy(&self, sensor: SensorHandle) -> bool {
        self.sensing.healthy(sensor)
    }

    /// What a sensor has delivered, and what was wrong with it (`None` for a handle that fits
    /// no sensor).
    pub fn sensor_stats(&self, sensor: SensorHandle) -> Option<SensorStats> {
        self.sensing.stats(sensor)
    }

    /// The latest measurement a sensor gave of an entity (a fusion's or predictor's latest
    /// result included), as the runtime holds it: for comparing sensors with each other.
    pub fn latest(&self, sensor: SensorHandle, entity: EntityHandle) -> Option<Measurement> {
        self.sensing
            .latest(sensor, entity)
            .map(|(pose, measured_at)| Measurement {
                sensor,
                entity,
                pose,
                measured_at,
            })
    }

    /// What a `KalmanSensorFusion`'s filter did with its measurements (`None` for other
    /// sensors).
    pub fn filter_counts(&self, sensor: SensorHandle) -> Option<FilterCounts> {
        self.sensing.filter_counts(sensor)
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
    /// tick due at or before it, applies the safety rules, and hands every command to `sink` as
    /// it is made. A `now` earlier than [`now`](Runtime::now) does nothing.
    pub fn advance(&mut self, now: Duration, sink: &mut dyn WheelSink) {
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
            let due_expiry = self
                .sensing
                .next_expiry(self.app.safety.stale_after, STALE_EPSILON)
                .filter(|&t| t <= now);
            if let Some(e) = due_expiry {
                let first = due_runner.map(|r| r.1).into_iter().chain(due_sensor);
                if first.min().is_none_or(|t| e <= t) {
                    self.expire_sensors(e);
                    continue;
                }
            }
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
        self.flush(sink);
    }

    fn run_sensors(&mut self, t: Duration) {
        self.now = self.now.max(t);
        let mut changed = Vec::new();
        self.sensing.run_due(&self.app, t, &mut changed);
        self.publish_health();
        for (entity, obs) in changed {
            self.wake_on_data(entity, t);
            self.publish(EventKind::Pose {
                entity,
                pose: obs.pose,
                measured_at: obs.measured_at,
            });
        }
    }

    /// A new believed pose of `entity` at `t`: every active `tick="onData"` behaviour that
    /// reads it is due at `t`, unless it is due sooner anyway. Several poses taken in at once
    /// make one tick.
    fn wake_on_data(&mut self, entity: EntityHandle, t: Duration) {
        let Some(list) = self.on_data.get(entity.index()) else {
            return;
        };
        for h in list {
            let r = &mut self.runners[h.index()];
            if r.logic.is_some() && r.next_tick > t {
                r.next_tick = t;
            }
        }
    }

    /// Hands every queued command to `sink`: the latest of each robot, once.
    fn flush(&mut self, sink: &mut dyn WheelSink) {
        for robot in self.pending.drain(..) {
            self.queued[robot.index()] = false;
            if let Some(command) = self.robots[robot.index()]
                .as_ref()
                .and_then(|r| r.command.as_ref())
            {
                sink.send(robot, command, self.now);
            }
        }
        sink.flush(self.now);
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
        // The first command for a robot counts, as a search in order would find it.
        for &(r, t) in commands.iter().rev() {
            if let Some(slot) = self.by_robot.get_mut(r.index()) {
                *slot = Some(t);
            }
        }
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
            let twist = self.by_robot[robot.index()].unwrap_or(Twist::ZERO);
            if !self.command(robot, twist, CommandReason::Behaviour(h)) && overflow.is_none() {
                overflow = Some(robot);
            }
        }
        for &(r, _) in &commands {
            if let Some(slot) = self.by_robot.get_mut(r.index()) {
                *slot = None;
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
        if !std::mem::replace(&mut self.queued[robot.index()], true) {
            self.pending.push(robot);
        }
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

    /// Marks unhealthy every sensor quiet for longer than `staleAfter` at `until`, and
    /// publishes each change at the instant it happened (not at the call's time).
    fn expire_sensors(&mut self, until: Duration) {
        let stale_after = self.app.safety.stale_after;
        self.sensing.expire(until, stale_after, STALE_EPSILON);
        self.publish_health();
    }

    /// Publishes a sensor's [`EventKind::SensorReport`] at `now`, with the counters of the
    /// network source that feeds it, if one does (the driver's once-a-second report).
    pub fn publish_sensor_report(
        &mut self,
        sensor: SensorHandle,
        source: Option<driver::SourceCounts>,
        now: Duration,
    ) {
        let Some(stats) = self.sensing.stats(sensor) else {
            return;
        };
        let slot = &mut self.reported[sensor.index()];
        let (before, since) = slot.unwrap_or((0, Duration::ZERO));
        *slot = Some((stats.delivered, now));
        let span = now.saturating_sub(since).as_secs_f64();
        let rate_hz = if span > 0.0 {
            stats.delivered.saturating_sub(before) as f64 / span
        } else {
            0.0
        };
        let source = source.unwrap_or_default();
        let filter = self.sensing.filter_counts(sensor).unwrap_or_default();
        let kind = EventKind::SensorReport {
            sensor,
            healthy: self.sensing.healthy(sensor),
            rate_hz,
            age: stats.last_delivery.map(|t| now.saturating_sub(t)),
            delivered: stats.delivered,
            dropped: stats.out_of_order
                + stats.non_finite
                + source.dropped()
                + filter.rejected
                + filter.too_late,
            malformed: source.malformed,
        };
        self.publish_at(now, kind);
    }

    /// Publishes a controller's health ([`EventKind::Controller`]) at `now` (the driver, when
    /// the controller's thread reports a change).
    pub fn publish_controller(
        &mut self,
        controller: ControllerHandle,
        health: &driver::ControllerHealth,
        now: Duration,
    ) {
        self.publish_at(
            now.max(self.now),
            EventKind::Controller {
                controller,
                connected: health.connected,
                last_error: health.last_error.clone(),
                sent: health.sent,
                dropped: health.dropped,
            },
        );
    }

    fn publish_health(&mut self) {
        for (sensor, healthy, at) in self.sensing.take_health_changes() {
            self.publish_at(at, EventKind::SensorHealth { sensor, healthy });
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
