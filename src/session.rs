//! A simulated run: the runtime driven by the built-in simulator and its clock.
//!
//! The session owns the three parts and decides time. Each [`Session::step`] jumps to the next
//! instant at which something happens — a behaviour tick, a fusion, a vision capture or
//! delivery — capped at [`MAX_STEP`] so physics stays fine-grained; it moves the world there
//! with the wheel speeds last sent, delivers the measurements that have arrived, and lets the
//! runtime run whatever is due, whose commands reach the simulated actuators at once. Nothing
//! reads the wall clock, so a run goes as fast as the machine allows and the same file and seed
//! give the same run, byte for byte. `--realtime` paces these steps against the wall clock
//! outside the session.

use std::time::Duration;

use easyrobots_core::kinematics::WheelCommand;
use easyrobots_core::model::{Application, EntityHandle, Measurement, Simulation};
use easyrobots_runtime::{Runtime, WheelSink};
use easyrobots_sim::{Vision, World};

/// The longest physics step a session takes, even when nothing is due sooner.
pub const MAX_STEP: Duration = Duration::from_millis(10);

/// The simulated actuators: every physical controller replaced by the simulated world.
struct Actuators<'a>(&'a mut World);

impl WheelSink for Actuators<'_> {
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, _now: Duration) {
        if command.limited.is_empty() {
            self.0.command_twist(robot, command.body);
        } else {
            self.0.command_wheels(robot, &command.limited);
        }
    }
}

/// One application running in the built-in simulator.
pub struct Session {
    /// The runtime, as in a real run.
    pub runtime: Runtime,
    /// The simulated world: ground truth.
    pub world: World,
    /// Simulated vision feeding every measuring sensor.
    pub vision: Vision,
    /// The simulation settings in force (the file's, or the defaults).
    pub settings: Simulation,
    inbox: Vec<Measurement>,
    now: Duration,
    steps: u64,
}

impl Session {
    /// A session for an application; `seed` overrides the file's.
    pub fn new(app: Application, seed: Option<u64>) -> Session {
        let mut settings = app.simulation.clone().unwrap_or_default();
        if let Some(seed) = seed {
            settings.seed = seed;
        }
        let world = World::new(&app, &settings);
        let vision = Vision::new(&app, &settings, settings.seed);
        let mut s = Session {
            runtime: Runtime::new(app),
            world,
            vision,
            settings,
            inbox: Vec::new(),
            now: Duration::ZERO,
            steps: 0,
        };
        s.deliver();
        s
    }

    /// Simulated time.
    pub fn now(&self) -> Duration {
        self.now
    }

    /// Physics steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Delivers the measurements that have arrived by now and runs what is due.
    fn deliver(&mut self) {
        self.inbox.clear();
        self.vision.poll(&self.world, self.now, &mut self.inbox);
        for m in self.inbox.drain(..) {
            self.runtime.measure(m);
        }
        self.runtime
            .advance(self.now, &mut Actuators(&mut self.world));
    }

    /// Advances to the next instant at which something happens, at most `MAX_STEP` and never
    /// past `limit`; returns the new time. Commands made through the facade since the last step
    /// (a deactivation, a stop) reach the simulated motors before the world moves.
    pub fn step(&mut self, limit: Duration) -> Duration {
        self.runtime
            .advance(self.now, &mut Actuators(&mut self.world));
        let mut next = (self.now + MAX_STEP).min(self.vision.next_due()).min(limit);
        if let Some(due) = self.runtime.next_due() {
            next = next.min(due);
        }
        // Everything due now has just run, so this only guards against a source that keeps
        // reporting the present as due.
        if next <= self.now {
            next = self.now + Duration::from_micros(100);
        }
        self.world.step(next - self.now);
        self.now = next;
        self.steps += 1;
        self.deliver();
        self.now
    }

    /// Runs until `end`, calling `on_step` after every step.
    pub fn run_until(&mut self, end: Duration, mut on_step: impl FnMut(&Session)) {
        while self.now < end {
            self.step(end);
            on_step(self);
        }
    }
}
