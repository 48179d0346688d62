//! The driver: the one loop that owns a [`Runtime`], for simulated and real time alike.
//!
//! A [`Driver`] holds the runtime and a [`Plant`] — what the runtime controls and where its time
//! comes from. Each [`turn`](Driver::turn) runs what is due now, asks the plant to wait until
//! the next due instant or the first [`Input`], whichever comes first, and takes the inputs in.
//! Inputs are everything from outside: measurements from position sources, facade
//! [`Command`]s (the command line now, the API later) and [`Input::Shutdown`]. They reach the
//! driver on its inbox, a channel ([`Inbox`]); nothing else ever touches the runtime, so the
//! control path has no locks, and a slow observer or a slow link can never hold a tick.
//!
//! The plant is the only thing that differs between a simulated and a real run:
//!
//! - the simulator's plant (`easyrobots_sim::Session`) "waits" by moving its world to the
//!   deadline and returns the measurements its simulated cameras delivered on the way, so a
//!   run takes as long as the computation and the same seed gives the same run;
//! - the real-time plant (`easyrobots_io::RealTime`) sleeps until the deadline on the wall
//!   clock or the first input: a datagram on a vision socket, which it reads and decodes
//!   itself, or an input on the inbox.
//!
//! Either way the loop is this one, and the sink that wheel speeds go to is the plant's.
//! Ending — a [`Input::Shutdown`] (Ctrl-C), or the end of [`run_until`](Driver::run_until) —
//! stops every robot through that sink before the driver lets go.

use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::time::Duration;

use easyrobots_core::model::{ControllerHandle, Measurement, SensorHandle};
use easyrobots_core::Pose;

use crate::control::{self, Clock, FieldSamples, Scene, SimControl, SimError};
use crate::{BehaviourReport, Generation, Runtime, RuntimeError, SensorStats, WheelSink};

/// What arrives at the driver from outside the control loop.
#[derive(Debug)]
pub enum Input {
    /// Measurements a position source made for the application of `generation`, arrived at
    /// `arrived` on the driver's clock (never later than the moment the driver takes them).
    Measurements {
        /// The application the source's handles belong to.
        generation: Generation,
        /// Capture-stamped measurements, on the driver's clock.
        measurements: Vec<Measurement>,
        /// When they arrived.
        arrived: Duration,
    },
    /// A network source's counters: what it received and refused, cumulative.
    Source {
        /// The application the source's handle belongs to.
        generation: Generation,
        /// The sensor it feeds.
        sensor: SensorHandle,
        /// Its counters now.
        counts: SourceCounts,
    },
    /// A physical controller's health, as its I/O thread reports it.
    Controller {
        /// The application the controller's handle belongs to.
        generation: Generation,
        /// The controller.
        controller: ControllerHandle,
        /// Its health now.
        health: ControllerHealth,
    },
    /// The field's size as a network source learnt it (an SSL-Vision geometry packet):
    /// length (X) and width (Y), metres. What the API shows as the field in a real run.
    Field {
        /// The application the source belongs to.
        generation: Generation,
        /// Length and width, metres.
        size: (f64, f64),
    },
    /// A request to the controller facade.
    Command(Command),
    /// Send every robot zero and end the run (Ctrl-C, a closing API, a test).
    Shutdown,
}

/// Where the answer to a [`Command`] goes: the asker keeps the other end. An asker that went
/// away is no error; its answer is dropped.
pub type Reply<T> = Sender<T>;

/// A request to the controller facade, the seed's `Controller` (SPEC §10).
#[derive(Debug)]
pub enum Command {
    /// [`Runtime::activate`].
    Activate {
        /// The behaviour's id.
        id: String,
        /// Its result.
        reply: Option<Reply<Result<(), RuntimeError>>>,
    },
    /// [`Runtime::deactivate`]: its robots get zero at once.
    Deactivate {
        /// The behaviour's id.
        id: String,
        /// Its result.
        reply: Option<Reply<Result<(), RuntimeError>>>,
    },
    /// [`Runtime::stop_all`]: every behaviour off, every robot at zero.
    StopAll {
        /// Acknowledged once done.
        reply: Option<Reply<()>>,
    },
    /// [`Runtime::push_pose`], measured when the driver takes it in.
    PushPose {
        /// A plain (or bare global) sensor's id.
        sensor: String,
        /// The entity's id.
        entity: String,
        /// The pose.
        pose: Pose,
        /// Its result.
        reply: Option<Reply<Result<(), RuntimeError>>>,
    },
    /// [`Runtime::reload`]: rebuild an active behaviour's logic (its file changed), keeping
    /// its schedule and robots; on an error the old logic runs on. `Ok(false)`: not active.
    /// `logic` is the new logic, built and started off the control thread (compiling Java and
    /// starting a JVM take seconds); without it the reload is refused with
    /// [`RuntimeError::Unsupported`].
    Reload {
        /// The behaviour's id.
        id: String,
        /// The new logic, already built ([`Runtime::replace_logic`]).
        logic: Option<Logic>,
        /// Its result.
        reply: Option<Reply<Result<bool, RuntimeError>>>,
    },
    /// [`Runtime::replace_application`]: the old application's robots get zero through the
    /// plant's sink, then the plant takes the new one ([`Plant::load`]). Refused with
    /// [`RuntimeError::Unsupported`] by a plant that cannot ([`Plant::can_load`]). The
    /// application was loaded off the control thread (the runtime reads no files).
    Load {
        /// The new application.
        app: Box<easyrobots_core::model::Application>,
        /// Its result: what of the new application could not be started ([`Plant::load`]).
        reply: Option<Reply<Result<Vec<String>, RuntimeError>>>,
    },
    /// A snapshot of sensors and behaviours, for status lines and the API.
    Status {
        /// Where the snapshot goes.
        reply: Reply<Status>,
    },
    /// Pauses or resumes a simulation and sets its pace ([`Clock`]); either may be left as it
    /// is. Refused in a real run and, with [`Driver::hold_clock`], by a simulation whose pace
    /// is fixed.
    Clock {
        /// Pause (true) or resume (false).
        paused: Option<bool>,
        /// The pace: `Some(None)` as fast as possible.
        speed: Option<Option<f64>>,
        /// The clock now.
        reply: Option<Reply<Result<Clock, SimError>>>,
    },
    /// Advances a paused simulation by `seconds` (default: one physics step) and pauses it
    /// again; answered with the time once there.
    Step {
        /// How far; at most [`control::MAX_STEP_SECONDS`].
        seconds: Option<f64>,
        /// The time reached.
        reply: Option<Reply<Result<Duration, SimError>>>,
    },
    /// Moves an entity's simulated body to a pose inside the walls, at rest.
    Teleport {
        /// The entity's id.
        entity: String,
        /// Where.
        pose: Pose,
        /// Its result.
        reply: Option<Reply<Result<(), SimError>>>,
    },
    /// Every entity's true pose, and the application's file, to save the scene.
    Scene {
        /// The poses.
        reply: Reply<Result<Scene, SimError>>,
    },
    /// A potential-field behaviour's command sampled on a grid over the field
    /// ([`control::sample_field`]).
    Field {
        /// The behaviour's id.
        id: String,
        /// Grid spacing, metres.
        step: f64,
        /// The samples.
        reply: Reply<Result<FieldSamples, SimError>>,
    },
}

/// A behaviour's running logic on its way to the control thread ([`Command::Reload`]).
pub struct Logic(pub Box<dyn easyrobots_core::behaviour::BehaviourLogic>);

impl std::fmt::Debug for Logic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Logic(..)")
    }
}

/// The counters of a network position source (a vision receiver): what it received, and what
/// it dropped and why. Cumulative since the source started. The one type for them: the
/// receiver counts into it (`easyrobots_io`), and the driver keeps and reports it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SourceCounts {
    /// Datagrams read, whatever became of them.
    pub datagrams: u64,
    /// Datagrams refused as unreadable: truncated, garbage, oversized, a required field
    /// missing.
    pub malformed: u64,
    /// Datagrams that decoded but cannot be true: NaN, huge coordinates or speeds, unknown
    /// robot numbers or camera ids, capture times far from the present.
    pub absurd: u64,
    /// Detections (not datagrams) of objects no `<track>` names.
    pub untracked: u64,
    /// Robot detections without a heading, of a robot whose heading was never seen: not
    /// delivered (SSL-Vision only).
    pub headless: u64,
    /// Times the sender's clock was found to have jumped and its mapping was started afresh
    /// (SSL-Vision only).
    pub clock_resets: u64,
    /// When the last datagram arrived, on the receiver's clock.
    pub last_datagram: Option<Duration>,
}

impl SourceCounts {
    /// Datagrams dropped, for whatever reason.
    pub fn dropped(&self) -> u64 {
        self.malformed + self.absurd
    }
}

/// A physical controller's health, as its I/O thread reports it (`easyrobots_io::actuate`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ControllerHealth {
    /// Whether its link is up (a TCP connection; for UDP, the last send succeeded).
    pub connected: bool,
    /// The last error, in words, if there was one since the link last came up.
    pub last_error: Option<String>,
    /// Frames or datagrams sent.
    pub sent: u64,
    /// Robot commands not sent because the link was down (dropped, never queued).
    pub dropped: u64,
    /// Times the link was (re)established.
    pub connects: u64,
    /// When the last frame or datagram went out (driver clock).
    pub last_sent: Option<Duration>,
}

/// One controller's health, as the status line and the API show it.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerStatus {
    /// Its id.
    pub id: String,
    /// What its thread last reported; `None` before its first report.
    pub health: Option<ControllerHealth>,
}

/// One sensor's health, as the status line and the API show it.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorStatus {
    /// Its id.
    pub id: String,
    /// Delivering within the stale age.
    pub healthy: bool,
    /// What the runtime took in (measurements).
    pub stats: SensorStats,
    /// A network source's counters (datagrams), if it is fed by one.
    pub source: Option<SourceCounts>,
    /// A Kalman fusion's counters (outliers refused, restarts, too late), if it is one.
    pub filter: Option<crate::FilterCounts>,
    /// Age of its last measurement at the snapshot's instant.
    pub age: Option<Duration>,
    /// Its own latest measurement of each entity it measured (before any fusion), in entity
    /// order.
    pub detections: Vec<Detection>,
}

/// A sensor's latest measurement of one entity.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// The entity's id.
    pub entity: String,
    /// The pose measured.
    pub pose: Pose,
    /// When it was measured.
    pub at: Duration,
}

/// What the dashboard draws of a behaviour besides its counters.
#[derive(Debug, Clone, PartialEq)]
pub struct BehaviourInfo {
    /// Its `xsi:type`, as in the file.
    pub kind: &'static str,
    /// Whether its field can be sampled now ([`Command::Field`]): an active
    /// `PotentialFieldsStrategy`.
    pub field: bool,
    /// The ids of the robots it controls, as declared.
    pub controlled: Vec<String>,
}

/// A simulation's clock and progress, in [`Status::sim`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimStatus {
    /// The clock.
    pub clock: Clock,
    /// Physics steps taken.
    pub steps: u64,
}

/// One entity as the API shows it: its believed pose and how old it is.
#[derive(Debug, Clone, PartialEq)]
pub struct EntityStatus {
    /// Its id.
    pub id: String,
    /// Whether it is a robot (then [`Status::robots`] has its commands).
    pub robot: bool,
    /// What the runtime believes now; `None` before its first measurement.
    pub observation: Option<easyrobots_core::behaviour::Observation>,
    /// Age of that pose (now − measured_at) at the snapshot's instant.
    pub age: Option<Duration>,
    /// `robot`, `ball`, `obstacle` or `object` ([`control::kind_and_radius`]).
    pub kind: &'static str,
    /// Its body's radius, metres, if known.
    pub radius: Option<f64>,
}

/// One robot's commands as the API shows it ([`crate::RobotState`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotStatus {
    /// Its id.
    pub id: String,
    /// The id of the behaviour that controls it now.
    pub owner: Option<String>,
    /// The last commanded twist, global frame.
    pub twist: easyrobots_core::Twist,
    /// The last wheel command (body twist, wheel speeds before and after the limits, scale).
    pub command: Option<easyrobots_core::kinematics::WheelCommand>,
    /// When it was last commanded.
    pub commanded_at: Option<Duration>,
    /// Whether it is held at zero because its position is stale.
    pub stale: bool,
}

/// A snapshot of the running application, taken on the control thread.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// The driver's time.
    pub now: Duration,
    /// Every sensor, in declaration order.
    pub sensors: Vec<SensorStatus>,
    /// Every behaviour, in declaration order.
    pub behaviours: Vec<BehaviourReport>,
    /// Every physical controller, in declaration order.
    pub controllers: Vec<ControllerStatus>,
    /// Every entity, in declaration order.
    pub entities: Vec<EntityStatus>,
    /// Every robot, in declaration order.
    pub robots: Vec<RobotStatus>,
    /// Every behaviour's kind and robots, in declaration order (beside
    /// [`behaviours`](Status::behaviours)).
    pub behaviour_info: Vec<BehaviourInfo>,
    /// The field's length and width, metres, when known (a simulation's walls).
    pub field: Option<(f64, f64)>,
    /// The simulated clock; `None` in a real run.
    pub sim: Option<SimStatus>,
}

/// The sending side of a driver's inbox: clone it for every source of inputs.
#[derive(Clone)]
pub struct Inbox {
    tx: Sender<Input>,
    bell: Option<Arc<dyn Bell>>,
}

impl std::fmt::Debug for Inbox {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Inbox")
            .field("bell", &self.bell.is_some())
            .finish()
    }
}

/// What wakes a plant that waits on more than its inbox (the real-time plant also polls the
/// vision sockets): rung after every input put in. A plant that blocks on the channel itself
/// needs none.
pub trait Bell: Send + Sync {
    /// An input was just put in.
    fn ring(&self);
}

impl Inbox {
    /// A new inbox and its receiving end, which the plant keeps.
    pub fn new() -> (Inbox, Receiver<Input>) {
        let (tx, rx) = std::sync::mpsc::channel();
        (Inbox { tx, bell: None }, rx)
    }

    /// A new inbox whose every input also rings `bell`, and its receiving end.
    pub fn with_bell(bell: Arc<dyn Bell>) -> (Inbox, Receiver<Input>) {
        let (tx, rx) = std::sync::mpsc::channel();
        (
            Inbox {
                tx,
                bell: Some(bell),
            },
            rx,
        )
    }

    /// Puts an input in; false once the driver is gone (a source should stop then).
    pub fn send(&self, input: Input) -> bool {
        let sent = self.tx.send(input).is_ok();
        if sent {
            if let Some(bell) = &self.bell {
                bell.ring();
            }
        }
        sent
    }

    /// Sends a command and waits for its answer; `None` if the driver ended first.
    pub fn ask<T>(&self, command: impl FnOnce(Reply<T>) -> Command) -> Option<T> {
        let (tx, rx) = std::sync::mpsc::channel();
        if !self.send(Input::Command(command(tx))) {
            return None;
        }
        rx.recv().ok()
    }
}

/// What the runtime drives, and where its time comes from.
pub trait Plant {
    /// The plant's clock.
    fn now(&self) -> Duration;

    /// Waits until `deadline` or the first input, whichever comes first, moving the plant's
    /// clock, and appends the inputs that arrived meanwhile to `inputs`, in arrival order for
    /// each source. A
    /// plant may return earlier than `deadline` with no input (a simulated world moves in
    /// bounded steps) but never later.
    fn wait(&mut self, deadline: Duration, inputs: &mut Vec<Input>);

    /// Where wheel speeds go.
    fn sink(&mut self) -> &mut dyn WheelSink;

    /// Whether this plant can take another application ([`Command::Load`]). A plant whose
    /// sources and actuators were built for one application (a real run's sockets) cannot.
    fn can_load(&self) -> bool {
        false
    }

    /// Takes the application the runtime now runs, of `generation`: what it simulates or
    /// drives from now on. Called only when [`can_load`](Plant::can_load) said yes, after every
    /// robot of the old one was sent zero. Returns what of the new application could not be
    /// started (a sensor whose port is taken, a controller that cannot start), in words: the
    /// application runs without those parts, and the load's answer lists them.
    fn load(
        &mut self,
        _app: &easyrobots_core::model::Application,
        _generation: Generation,
    ) -> Vec<String> {
        Vec::new()
    }

    /// The simulated world, if this plant is a simulator's.
    fn sim(&self) -> Option<&dyn SimControl> {
        None
    }

    /// The simulated world, mutably.
    fn sim_mut(&mut self) -> Option<&mut dyn SimControl> {
        None
    }

    /// Waits for the first input without moving the clock (a paused simulation), appending
    /// what arrived to `inputs`. The default waits as [`wait`](Plant::wait) does until now.
    fn hold(&mut self, inputs: &mut Vec<Input>) {
        let now = self.now();
        self.wait(now, inputs);
    }

    /// Waits up to `patience` of wall clock for the first input without moving the clock (a
    /// simulation whose user code is starting), appending what arrived to `inputs`. The
    /// default waits as [`wait`](Plant::wait) does until now.
    fn hold_for(&mut self, inputs: &mut Vec<Input>, patience: Duration) {
        let _ = patience;
        let now = self.now();
        self.wait(now, inputs);
    }
}

/// How long a simulation that holds its clock for starting user code waits for an input before
/// it looks again.
const START_LOOK: Duration = Duration::from_millis(10);

/// Whether the run goes on after a turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// A [`Input::Shutdown`] was taken: every robot is stopped.
    Shutdown,
}

/// How a [`run_until`](Driver::run_until) ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// The end time was reached.
    Time,
    /// A [`Input::Shutdown`] arrived first.
    Shutdown,
}

/// How often the driver publishes every sensor's report on the event stream.
pub const REPORT_PERIOD: Duration = Duration::from_secs(1);

/// The control loop: the runtime's owner.
pub struct Driver<P: Plant> {
    runtime: Runtime,
    plant: P,
    inputs: Vec<Input>,
    sources: Vec<Option<SourceCounts>>,
    controllers: Vec<Option<ControllerHealth>>,
    next_report: Duration,
    shut_down: bool,
    clock: Clock,
    /// The field's size a source reported ([`Input::Field`]).
    field_seen: Option<(f64, f64)>,
    /// Why the pace may not change ([`Driver::hold_clock`]).
    clock_held: Option<String>,
    stepping: Option<Stepping>,
}

/// A step of a paused simulation under way ([`Command::Step`]).
struct Stepping {
    /// Where it ends; `None`: after one move of the clock.
    until: Option<Duration>,
    reply: Option<Reply<Result<Duration, SimError>>>,
}

impl<P: Plant> std::fmt::Debug for Driver<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Driver")
            .field("runtime", &self.runtime)
            .field("now", &self.plant.now())
            .finish()
    }
}

impl<P: Plant> Driver<P> {
    /// A driver of `runtime` on `plant`.
    pub fn new(runtime: Runtime, plant: P) -> Driver<P> {
        let sensors = runtime.app().sensors.len();
        let controllers = runtime.app().controllers.len();
        Driver {
            runtime,
            plant,
            inputs: Vec::new(),
            sources: vec![None; sensors],
            controllers: vec![None; controllers],
            next_report: REPORT_PERIOD,
            shut_down: false,
            clock: Clock {
                paused: false,
                speed: None,
                epoch: 0,
            },
            clock_held: None,
            field_seen: None,
            stepping: None,
        }
    }

    /// The simulated clock: paused or not, and the pace a pacer should keep.
    pub fn clock(&self) -> Clock {
        self.clock
    }

    /// Sets the pace the run starts with (the command line's `--realtime`: 1); a new epoch.
    pub fn set_speed(&mut self, speed: Option<f64>) {
        self.clock.speed = speed;
        self.clock.epoch += 1;
    }

    /// Refuses every later [`Command::Clock`] that would pause or change the pace, saying
    /// `why` (`--vision-out`, whose receivers expect real time).
    pub fn hold_clock(&mut self, why: impl Into<String>) {
        self.clock_held = Some(why.into());
    }

    /// The runtime, to read between turns.
    pub fn runtime(&self) -> &Runtime {
        &self.runtime
    }

    /// The runtime, for the owner's own set-up between turns (subscribing observers). Requests
    /// that command robots go through [`handle`](Driver::handle), which has the sink.
    pub fn runtime_mut(&mut self) -> &mut Runtime {
        &mut self.runtime
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The plant, mutably (a simulation's scripted pushes).
    pub fn plant_mut(&mut self) -> &mut P {
        &mut self.plant
    }

    /// The driver's time: the plant's clock.
    pub fn now(&self) -> Duration {
        self.plant.now()
    }

    /// Whether a [`Input::Shutdown`] has been taken.
    pub fn is_shut_down(&self) -> bool {
        self.shut_down
    }

    /// Runs what is due at the current instant without waiting.
    pub fn settle(&mut self) {
        let now = self.plant.now();
        self.runtime.advance(now, self.plant.sink());
        self.report(now);
    }

    /// One turn of the loop: runs what is due now, waits for the next due instant (at most
    /// until `limit`) or the first input, and takes the inputs in. The work they make due is
    /// done at the next turn's start, or by [`settle`](Driver::settle).
    pub fn turn(&mut self, limit: Duration) -> Flow {
        if self.shut_down {
            return Flow::Shutdown;
        }
        self.settle();
        let mut inputs = std::mem::take(&mut self.inputs);
        if self.plant.sim().is_some() && self.runtime.starting() {
            // User code is being built off the loop: simulated time waits for it, so that its
            // first tick comes at the same simulated instant whatever the machine; the loop
            // does not, and takes inputs (the API, Ctrl-C) meanwhile.
            self.plant.hold_for(&mut inputs, START_LOOK);
            return self.take(inputs);
        }
        let mut deadline = self.runtime.next_due().unwrap_or(Duration::MAX).min(limit);
        let before = self.plant.now();
        if self.clock.paused && self.plant.sim().is_some() {
            match &self.stepping {
                Some(Stepping { until: Some(t), .. }) => deadline = deadline.min(*t),
                Some(Stepping { until: None, .. }) => {}
                None => {
                    // Paused: nothing moves until an input comes (a resume, a step, Ctrl-C).
                    self.plant.hold(&mut inputs);
                    return self.take(inputs);
                }
            }
        }
        self.plant.wait(deadline, &mut inputs);
        let now = self.plant.now();
        let done = match &self.stepping {
            Some(Stepping { until: Some(t), .. }) => now >= *t,
            Some(Stepping { until: None, .. }) => now > before,
            None => false,
        };
        if done {
            // The instant's work is done before the answer, so the state it shows is settled.
            self.settle();
            if let Some(Stepping { reply: Some(r), .. }) = self.stepping.take() {
                let _ = r.send(Ok(now));
            }
        }
        self.take(inputs)
    }

    /// Takes in what a wait gathered.
    fn take(&mut self, mut inputs: Vec<Input>) -> Flow {
        let mut flow = Flow::Continue;
        for input in inputs.drain(..) {
            if self.handle(input) == Flow::Shutdown {
                flow = Flow::Shutdown;
            }
        }
        self.inputs = inputs;
        flow
    }

    /// Runs until the plant's clock reaches `end` or a shutdown arrives, calling `on_turn`
    /// after every turn in which the clock moved, once that instant's work is done; then stops
    /// every robot.
    pub fn run_until(&mut self, end: Duration, mut on_turn: impl FnMut(&Self)) -> Ended {
        let ended = loop {
            if self.plant.now() >= end {
                self.settle();
                break Ended::Time;
            }
            let before = self.plant.now();
            let flow = self.turn(end);
            if self.plant.now() > before {
                self.settle();
                on_turn(self);
            }
            if flow == Flow::Shutdown {
                break Ended::Shutdown;
            }
        };
        self.halt();
        ended
    }

    /// Stops every robot and deactivates every behaviour ([`Runtime::stop_all`]); every motor
    /// has been sent zero when this returns.
    pub fn stop(&mut self) {
        self.runtime.stop_all(self.plant.sink());
    }

    /// Ends the run: every robot is sent zero ([`Runtime::halt`]), behaviours keep their
    /// states for the report, and nothing runs any more (every later turn is a shutdown).
    pub fn halt(&mut self) {
        self.shut_down = true;
        self.runtime.halt(self.plant.sink());
        // A step cut short by the end is answered where the run ended.
        if let Some(Stepping { reply: Some(r), .. }) = self.stepping.take() {
            let _ = r.send(Ok(self.plant.now()));
        }
    }

    /// Takes one input in, now. A [`Input::Shutdown`] stops every robot.
    pub fn handle(&mut self, input: Input) -> Flow {
        let now = self.plant.now();
        match input {
            Input::Measurements {
                generation,
                measurements,
                arrived,
            } => {
                let arrived = arrived.min(now);
                for m in measurements {
                    // Refused only when made for a replaced application: then its handles
                    // address nothing of the running one, and dropping is right.
                    let _ = self.runtime.measure(generation, m, arrived);
                }
            }
            Input::Source {
                generation,
                sensor,
                counts,
            } => {
                if generation == self.runtime.generation() {
                    if let Some(slot) = self.sources.get_mut(sensor.index()) {
                        *slot = Some(counts);
                    }
                }
            }
            Input::Controller {
                generation,
                controller,
                health,
            } => {
                if generation == self.runtime.generation() {
                    if let Some(slot) = self.controllers.get_mut(controller.index()) {
                        if slot.as_ref() != Some(&health) {
                            self.runtime.publish_controller(controller, &health, now);
                        }
                        *slot = Some(health);
                    }
                }
            }
            Input::Field { generation, size } => {
                let usable =
                    size.0.is_finite() && size.1.is_finite() && size.0 > 0.0 && size.1 > 0.0;
                if generation == self.runtime.generation() && usable {
                    self.field_seen = Some(size);
                }
            }
            Input::Command(command) => self.command(command, now),
            Input::Shutdown => {
                self.halt();
                return Flow::Shutdown;
            }
        }
        Flow::Continue
    }

    fn command(&mut self, command: Command, now: Duration) {
        fn answer<T>(reply: Option<Reply<T>>, value: T) {
            if let Some(r) = reply {
                let _ = r.send(value);
            }
        }
        match command {
            Command::Activate { id, reply } => {
                let r = self.runtime.activate(&id);
                answer(reply, r);
            }
            Command::Deactivate { id, reply } => {
                let r = self.runtime.deactivate(&id, self.plant.sink());
                answer(reply, r);
            }
            Command::StopAll { reply } => {
                self.stop();
                answer(reply, ());
            }
            Command::PushPose {
                sensor,
                entity,
                pose,
                reply,
            } => {
                let r = self.runtime.push_pose(&sensor, &entity, pose, now);
                answer(reply, r);
            }
            Command::Reload { id, logic, reply } => {
                let r = match logic {
                    Some(Logic(logic)) => self.runtime.replace_logic(&id, logic),
                    // Building here would wait for user code to start on the loop.
                    None => Err(RuntimeError::Unsupported(
                        "a reload through the driver takes logic built off the control loop \
                         (Registry::build, then wait_started elsewhere)"
                            .into(),
                    )),
                };
                answer(reply, r);
            }
            Command::Load { app, reply } => {
                if !self.plant.can_load() {
                    let why = "this run cannot take another application: its sources and \
                               actuators were made for the file it started with";
                    answer(reply, Err(RuntimeError::Unsupported(why.into())));
                    return;
                }
                self.runtime.replace_application(*app, self.plant.sink());
                let (app, generation) = (self.runtime.app().clone(), self.runtime.generation());
                let problems = self.plant.load(&app, generation);
                self.sources = vec![None; app.sensors.len()];
                self.controllers = vec![None; app.controllers.len()];
                self.field_seen = None;
                answer(reply, Ok(problems));
            }
            Command::Status { reply } => {
                let _ = reply.send(self.status());
            }
            Command::Clock {
                paused,
                speed,
                reply,
            } => {
                let r = self.set_clock(paused, speed);
                answer(reply, r);
            }
            Command::Step { seconds, reply } => {
                if let Err(e) = self.start_step(seconds, now) {
                    answer(reply, Err(e));
                    return;
                }
                self.stepping = Some(Stepping {
                    until: seconds.map(|s| now + Duration::from_secs_f64(s)),
                    reply,
                });
            }
            Command::Teleport {
                entity,
                pose,
                reply,
            } => {
                let r = self.teleport(&entity, pose);
                answer(reply, r);
            }
            Command::Scene { reply } => {
                let app = self.runtime.app();
                let r = match self.plant.sim() {
                    None => Err(SimError::NotSimulated(control::NO_WORLD)),
                    Some(sim) => Ok(Scene {
                        file: app.origin.clone(),
                        poses: app
                            .entities
                            .iter()
                            .map(|(h, e)| (e.id.clone(), sim.pose(h)))
                            .collect(),
                    }),
                };
                let _ = reply.send(r);
            }
            Command::Field { id, step, reply } => {
                let _ = reply.send(self.sample_field(&id, step));
            }
        }
    }

    fn set_clock(
        &mut self,
        paused: Option<bool>,
        speed: Option<Option<f64>>,
    ) -> Result<Clock, SimError> {
        if self.plant.sim().is_none() {
            return Err(SimError::NotSimulated(control::NO_CLOCK));
        }
        if let Some(s) = speed {
            control::check_speed(s)?;
        }
        let pausing = paused == Some(true) && !self.clock.paused;
        let changing = speed.is_some_and(|s| s != self.clock.speed);
        if let (Some(why), true) = (&self.clock_held, pausing || changing) {
            return Err(SimError::Conflict(why.clone()));
        }
        if let Some(s) = speed {
            if s != self.clock.speed {
                self.clock.speed = s;
                self.clock.epoch += 1;
            }
        }
        if let Some(p) = paused {
            if self.clock.paused && !p {
                self.clock.epoch += 1;
                // A step under way ends where it is.
                if let Some(Stepping { reply: Some(r), .. }) = self.stepping.take() {
                    let _ = r.send(Ok(self.plant.now()));
                }
            }
            self.clock.paused = p;
        }
        Ok(self.clock)
    }

    fn start_step(&self, seconds: Option<f64>, _now: Duration) -> Result<(), SimError> {
        if self.plant.sim().is_none() {
            return Err(SimError::NotSimulated(control::NO_CLOCK));
        }
        if let Some(s) = seconds {
            control::check_step(s)?;
        }
        if !self.clock.paused {
            return Err(SimError::Conflict(
                "the simulation is running: pause it first (POST /api/sim/clock {\"paused\": true})"
                    .into(),
            ));
        }
        if self.stepping.is_some() {
            return Err(SimError::Conflict("a step is already under way".into()));
        }
        Ok(())
    }

    fn teleport(&mut self, id: &str, pose: Pose) -> Result<(), SimError> {
        let app = self.runtime.app().clone();
        let Some(sim) = self.plant.sim_mut() else {
            return Err(SimError::NotSimulated(control::NO_WORLD));
        };
        let Some(h) = app.entities.find(id) else {
            let known: Vec<&str> = app.entities.iter().map(|(_, e)| e.id.as_str()).collect();
            return Err(RuntimeError::Unknown {
                kind: "entity",
                id: id.to_owned(),
                help: easyrobots_core::text::did_you_mean(id, known.iter().copied(), "entity"),
            }
            .into());
        };
        control::check_inside(pose, sim.body(h).1, sim.field())?;
        sim.teleport(h, pose);
        Ok(())
    }

    fn sample_field(&self, id: &str, step: f64) -> Result<FieldSamples, SimError> {
        let active: Vec<bool> = self
            .runtime
            .behaviours()
            .iter()
            .map(|b| b.state == crate::BehaviourState::Active)
            .collect();
        let field = self.field().ok_or_else(|| {
            SimError::Conflict("the field's size is not known: there is no grid to sample".into())
        })?;
        control::sample_field(
            self.runtime.app(),
            id,
            |i| active.get(i).copied().unwrap_or(false),
            |e| self.runtime.observation(e).map(|o| o.pose.position()),
            field,
            step,
        )
    }

    /// The field's length and width when known: a simulation's walls, or what a source
    /// reported.
    fn field(&self) -> Option<(f64, f64)> {
        self.plant.sim().map(|s| s.field()).or(self.field_seen)
    }

    /// A snapshot of every sensor and behaviour now.
    pub fn status(&self) -> Status {
        let now = self.plant.now().max(self.runtime.now());
        let app = self.runtime.app();
        let sensors = app
            .sensors
            .iter()
            .map(|(h, s)| {
                let stats = self.runtime.sensor_stats(h).unwrap_or_default();
                SensorStatus {
                    id: s.id.clone(),
                    healthy: self.runtime.sensor_healthy(h),
                    stats,
                    source: self.sources.get(h.index()).copied().flatten(),
                    filter: self.runtime.filter_counts(h),
                    age: stats.last_delivery.map(|t| now.saturating_sub(t)),
                    detections: app
                        .entities
                        .handles()
                        .filter_map(|e| {
                            let m = self.runtime.latest(h, e)?;
                            Some(Detection {
                                entity: app.entities[e].id.clone(),
                                pose: m.pose,
                                at: m.measured_at,
                            })
                        })
                        .collect(),
                }
            })
            .collect();
        let controllers = app
            .controllers
            .iter()
            .map(|(h, c)| ControllerStatus {
                id: c.id.clone(),
                health: self.controllers.get(h.index()).cloned().flatten(),
            })
            .collect();
        let mut entities = Vec::with_capacity(app.entities.len());
        let mut robots = Vec::new();
        for (h, e) in app.entities.iter() {
            let observation = self.runtime.observation(h);
            let robot = self.runtime.robot(h);
            let (kind, radius) = control::kind_and_radius(app, h, self.plant.sim());
            entities.push(EntityStatus {
                id: e.id.clone(),
                robot: robot.is_some(),
                kind,
                radius,
                age: observation.map(|o| now.saturating_sub(o.measured_at)),
                observation,
            });
            if let Some(r) = robot {
                robots.push(RobotStatus {
                    id: e.id.clone(),
                    owner: r.owner.map(|b| app.behaviours[b].id.clone()),
                    twist: r.twist,
                    command: r.command.clone(),
                    commanded_at: r.commanded_at,
                    stale: r.stale,
                });
            }
        }
        let behaviours = self.runtime.behaviours();
        let behaviour_info = app
            .behaviours
            .iter()
            .zip(&behaviours)
            .map(|((_, b), r)| BehaviourInfo {
                kind: control::xsi_type(&b.kind),
                field: matches!(b.kind, easyrobots_core::model::BehaviourKind::Fields(_))
                    && r.state == crate::BehaviourState::Active
                    && !b.controlled.is_empty()
                    && self.field().is_some(),
                controlled: b
                    .controlled
                    .iter()
                    .map(|&r| app.entities[r].id.clone())
                    .collect(),
            })
            .collect();
        Status {
            now,
            sensors,
            behaviours,
            controllers,
            entities,
            robots,
            behaviour_info,
            field: self.field(),
            sim: self.plant.sim().map(|s| SimStatus {
                clock: self.clock,
                steps: s.steps(),
            }),
        }
    }

    /// Publishes every sensor's report once per [`REPORT_PERIOD`] of driver time, riding on
    /// whatever turn comes first after the boundary, so reports never add a wake-up.
    fn report(&mut self, now: Duration) {
        if now < self.next_report {
            return;
        }
        while self.next_report <= now {
            self.next_report += REPORT_PERIOD;
        }
        let app = self.runtime.app().clone();
        for (h, _) in app.sensors.iter() {
            let source = self.sources.get(h.index()).copied().flatten();
            self.runtime.publish_sensor_report(h, source, now);
        }
    }
}
