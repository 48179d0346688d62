//! A simulated run: the runtime's driver loop with the built-in simulator as its plant.
//!
//! A session is the same [`Driver`] that runs on hardware, with a [`Simulated`] plant in place
//! of the network and the motors: the [`World`] takes the wheel speeds, [`Vision`] delivers the
//! measurements, and the plant's clock is simulated time. When the driver waits for its next
//! due instant, the plant jumps there — capped at [`MAX_STEP`] so physics stays fine-grained,
//! and stopping at every vision capture, which needs the true poses — moves the world with the
//! wheel speeds last sent and hands back the measurements that arrived on the way, each with
//! its arrival time. Measurements that arrive before the world needs to move are handed back
//! without moving it. Nothing reads the wall clock, so a run goes as fast as the machine allows
//! and the same file and seed give the same run, byte for byte. A caller that wants real time
//! (`--realtime`) paces the turns against the wall clock outside the session.
//!
//! Inputs from outside (a Ctrl-C handler's [`Input::Shutdown`], commands) reach the driver on
//! the session's [`Inbox`], exactly as in a real run.

use std::sync::mpsc::Receiver;
use std::time::Duration;

use easyrobots_core::model::{Application, BodyKind, EntityHandle, Measurement, Simulation};
use easyrobots_core::Pose;
use easyrobots_runtime::control::SimControl;
use easyrobots_runtime::driver::{Command, Driver, Ended, Flow, Inbox, Input, Plant};
use easyrobots_runtime::{Generation, Runtime, RuntimeError, WheelSink};

use crate::{Vision, World};

/// The longest physics step a session takes, even when nothing is due sooner. Robots change
/// their commands only at behaviour ticks (16 ms by default), so steps are usually that long:
/// the rate of common robot simulators (60 Hz).
pub const MAX_STEP: Duration = Duration::from_millis(20);

/// The simulator as the driver's plant: the world, its cameras and simulated time.
pub struct Simulated {
    /// The simulated world: ground truth, and the robots' motors.
    pub world: World,
    /// Simulated vision feeding every measuring sensor.
    pub vision: Vision,
    /// The simulation settings in force (the file's, or the defaults).
    pub settings: Simulation,
    /// The application generation `vision`'s handles belong to.
    generation: Generation,
    inbox: Receiver<Input>,
    polled: Vec<Measurement>,
    now: Duration,
    steps: u64,
    /// Whether a [`Command::Load`](easyrobots_runtime::driver::Command::Load) may replace the
    /// application ([`Session::set_loadable`]).
    loadable: bool,
}

impl Simulated {
    /// Physics steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Hands back what vision delivered by `t` as arrived at `t`.
    fn poll(&mut self, t: Duration, inputs: &mut Vec<Input>) {
        self.polled.clear();
        self.vision.poll(&self.world, t, &mut self.polled);
        if !self.polled.is_empty() {
            inputs.push(Input::Measurements {
                generation: self.generation,
                measurements: self.polled.clone(),
                arrived: t,
            });
        }
    }
}

impl Plant for Simulated {
    fn now(&self) -> Duration {
        self.now
    }

    fn wait(&mut self, deadline: Duration, inputs: &mut Vec<Input>) {
        inputs.extend(self.inbox.try_iter());
        if !inputs.is_empty() {
            return;
        }
        let world_due = loop {
            let world_due = (self.now + MAX_STEP)
                .min(deadline)
                .min(self.vision.next_capture_at());
            let delivery = self.vision.next_due();
            if delivery >= world_due {
                break world_due;
            }
            // A delivery before the world needs to move: handed back with its own arrival
            // time, the world where it is (nothing can be commanded in between).
            self.poll(delivery.max(self.now), inputs);
        };
        // Everything due now has just run, so this only guards against a source that keeps
        // reporting the present as due.
        let next = if world_due <= self.now {
            self.now + Duration::from_micros(100)
        } else {
            world_due
        };
        self.world.step(next - self.now);
        self.now = next;
        self.steps += 1;
        self.poll(next, inputs);
    }

    fn sink(&mut self) -> &mut dyn WheelSink {
        &mut self.world
    }

    fn can_load(&self) -> bool {
        self.loadable
    }

    fn sim(&self) -> Option<&dyn SimControl> {
        Some(self)
    }

    fn sim_mut(&mut self) -> Option<&mut dyn SimControl> {
        Some(self)
    }

    /// Paused: blocks on the inbox (a Ctrl-C, a resume, any command) without moving the world.
    fn hold(&mut self, inputs: &mut Vec<Input>) {
        inputs.extend(self.inbox.try_iter());
        if inputs.is_empty() {
            // The session keeps a sender, so this returns only with an input.
            if let Ok(i) = self.inbox.recv() {
                inputs.push(i);
            }
        }
    }

    /// User code is starting: waits up to `patience` for an input, the world held.
    fn hold_for(&mut self, inputs: &mut Vec<Input>, patience: Duration) {
        inputs.extend(self.inbox.try_iter());
        if inputs.is_empty() {
            if let Ok(i) = self.inbox.recv_timeout(patience) {
                inputs.push(i);
            }
        }
    }

    /// A new world and new cameras from the new file's `<simulation>` (or the defaults, with
    /// the seed in force); time goes on.
    fn load(&mut self, app: &Application, generation: Generation) -> Vec<String> {
        let seed = self.settings.seed;
        let mut settings = app.simulation.clone().unwrap_or_default();
        if app.simulation.is_none() {
            settings.seed = seed;
        }
        self.world = World::new(app, &settings);
        self.vision = Vision::new(app, &settings);
        self.vision.start_at(self.now);
        self.settings = settings;
        self.generation = generation;
        Vec::new()
    }
}

impl SimControl for Simulated {
    fn field(&self) -> (f64, f64) {
        self.world.field()
    }

    fn body(&self, entity: EntityHandle) -> (BodyKind, f64) {
        (self.world.kind(entity), self.world.radius(entity))
    }

    fn steps(&self) -> u64 {
        self.steps
    }

    fn pose(&self, entity: EntityHandle) -> Pose {
        self.world.pose(entity)
    }

    fn teleport(&mut self, entity: EntityHandle, pose: Pose) {
        self.world.teleport(entity, pose);
    }
}

/// Ideal vision for an application (`sim --ideal`): every measuring sensor sees the truth, at
/// once, every time — no noise, no latency, no drop-outs — whatever its `<vision>` entry said.
/// Periods are kept: a camera still captures at its rate. Everything else of the file's
/// `<simulation>` (field, places, seed) stays.
pub fn make_ideal(app: &mut Application) {
    let measuring: Vec<_> = app
        .sensors
        .iter()
        .filter(|(_, s)| s.is_measuring())
        .map(|(h, _)| h)
        .collect();
    let settings = app.simulation.get_or_insert_with(Simulation::default);
    settings.vision = measuring
        .into_iter()
        .map(|sensor| easyrobots_core::model::VisionNoise {
            sensor,
            noise_m: 0.0,
            angle_noise_rad: 0.0,
            latency: Duration::ZERO,
            drop_rate: 0.0,
        })
        .collect();
}

/// One application running in the built-in simulator.
pub struct Session {
    driver: Driver<Simulated>,
    inbox: Inbox,
}

impl Session {
    /// A session for an application, with the file's `<simulation>` settings (or the
    /// defaults); `seed`, when given, overrides the file's seed (the command line's `--seed`).
    pub fn new(app: Application, seed: Option<u64>) -> Session {
        let mut settings = app.simulation.clone().unwrap_or_default();
        if let Some(seed) = seed {
            settings.seed = seed;
        }
        let world = World::new(&app, &settings);
        let vision = Vision::new(&app, &settings);
        let runtime = Runtime::new(app);
        let (inbox, rx) = Inbox::new();
        let plant = Simulated {
            generation: runtime.generation(),
            world,
            vision,
            settings,
            inbox: rx,
            polled: Vec::new(),
            now: Duration::ZERO,
            steps: 0,
            loadable: false,
        };
        let mut s = Session {
            driver: Driver::new(runtime, plant),
            inbox,
        };
        // What the cameras see at t = 0 is known before anything runs.
        let mut inputs = Vec::new();
        s.driver.plant_mut().poll(Duration::ZERO, &mut inputs);
        for i in inputs {
            s.driver.handle(i);
        }
        s.driver.settle();
        s
    }

    /// Lets `Command::Load` replace the application (the control API's `POST /api/load`).
    /// Off by default: an owner that keeps per-entity state of the first application (a
    /// plot's tracks) must not have it replaced under it.
    pub fn set_loadable(&mut self, loadable: bool) {
        self.driver.plant_mut().loadable = loadable;
    }

    /// The driver loop this session runs.
    pub fn driver(&self) -> &Driver<Simulated> {
        &self.driver
    }

    /// The driver loop, mutably.
    pub fn driver_mut(&mut self) -> &mut Driver<Simulated> {
        &mut self.driver
    }

    /// The runtime, to read.
    pub fn runtime(&self) -> &Runtime {
        self.driver.runtime()
    }

    /// The runtime, for set-up and scripted calls between steps (a test's measurements).
    pub fn runtime_mut(&mut self) -> &mut Runtime {
        self.driver.runtime_mut()
    }

    /// The simulated world: ground truth.
    pub fn world(&self) -> &World {
        &self.driver.plant().world
    }

    /// The simulated world, mutably (a test's pushes and kicks).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.driver.plant_mut().world
    }

    /// Simulated vision.
    pub fn vision(&self) -> &Vision {
        &self.driver.plant().vision
    }

    /// Simulated vision, mutably (a test's outages).
    pub fn vision_mut(&mut self) -> &mut Vision {
        &mut self.driver.plant_mut().vision
    }

    /// The simulation settings in force.
    pub fn settings(&self) -> &Simulation {
        &self.driver.plant().settings
    }

    /// The inbox of this session's driver: a Ctrl-C handler's shutdown, commands.
    pub fn inbox(&self) -> Inbox {
        self.inbox.clone()
    }

    /// Simulated time.
    pub fn now(&self) -> Duration {
        self.driver.now()
    }

    /// Physics steps taken so far.
    pub fn steps(&self) -> u64 {
        self.driver.plant().steps
    }

    /// Activates a behaviour ([`Runtime::activate`]); its first tick runs before the world
    /// next moves.
    pub fn activate(&mut self, id: &str) -> Result<(), RuntimeError> {
        self.driver.runtime_mut().activate(id)
    }

    /// Deactivates a behaviour ([`Runtime::deactivate`]); its robots' motors are at zero when
    /// this returns.
    pub fn deactivate(&mut self, id: &str) -> Result<(), RuntimeError> {
        let (reply, answer) = std::sync::mpsc::channel();
        self.driver.handle(Input::Command(Command::Deactivate {
            id: id.to_owned(),
            reply: Some(reply),
        }));
        answer.try_recv().expect("the driver answers at once")
    }

    /// Ends the run ([`Driver::halt`]): every motor is at zero when this returns, behaviours
    /// keep their states for the report, and the session runs no more.
    pub fn halt(&mut self) {
        self.driver.halt();
    }

    /// Stops everything ([`Runtime::stop_all`]); every motor is at zero when this returns.
    pub fn stop_all(&mut self) {
        self.driver.stop();
    }

    /// Runs what is due at the current instant (the first ticks of behaviours just activated)
    /// without moving the world, so that an observer's view of this instant is the state once
    /// its work is done. The next [`step`](Session::step) finds nothing left to run now, so a
    /// run is the same with or without this call.
    pub fn settle(&mut self) {
        self.driver.settle();
    }

    /// One turn of the driver: runs what is due, then moves the world to the next instant at
    /// which it matters — a behaviour tick or other runtime work, a vision capture, at most
    /// [`MAX_STEP`] later and never past `limit` — or takes in a delivery that comes before
    /// that without moving it. Returns the new time.
    pub fn step(&mut self, limit: Duration) -> Duration {
        self.driver.turn(limit);
        self.driver.settle();
        self.now()
    }

    /// Runs until `end` or a shutdown on the inbox, calling `on_step` after every physics step
    /// once that instant's work is done. The turns are [`Driver::run_until`]'s; unlike it, this
    /// leaves the robots running at `end`, so that a run can go on in pieces; a shutdown has
    /// sent every robot zero. End a run with [`halt`](Session::halt).
    pub fn run_until(&mut self, end: Duration, mut on_step: impl FnMut(&Session)) -> Ended {
        loop {
            if self.now() >= end {
                self.driver.settle();
                break Ended::Time;
            }
            let before = self.now();
            let flow = self.driver.turn(end);
            if self.now() > before {
                self.driver.settle();
                on_step(self);
            }
            if flow == Flow::Shutdown {
                break Ended::Shutdown;
            }
        }
    }
}
