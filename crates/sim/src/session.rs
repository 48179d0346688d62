//! A simulated run: the runtime driven by the built-in simulator, on simulated time.
//!
//! The session is the driver a hardware run will have, with the simulator in place of the
//! network and the motors: it owns the runtime and its ports — the [`World`] behind
//! [`Actuators`], [`Vision`] as the measurement source — and decides time. Each
//! [`Session::step`] jumps to the next instant at which something happens — a behaviour tick,
//! a fusion, a vision capture or delivery — capped at [`MAX_STEP`] so physics stays
//! fine-grained; it moves the world there with the wheel speeds last sent, delivers the
//! measurements that have arrived, and lets the runtime run whatever is due, whose commands
//! reach the simulated actuators at once. Nothing reads the wall clock, so a run goes as fast as
//! the machine allows and the same file and seed give the same run, byte for byte. A caller
//! that wants real time (`--realtime`) paces these steps against the wall clock outside the
//! session.

use std::time::Duration;

use easyrobots_core::model::{Application, Measurement, Simulation};
use easyrobots_runtime::{Generation, Runtime, RuntimeError};

use crate::{Actuators, Vision, World};

/// The longest physics step a session takes, even when nothing is due sooner. Robots change
/// their commands only at behaviour ticks (16 ms by default), so steps are usually that long:
/// the rate of common robot simulators (60 Hz).
pub const MAX_STEP: Duration = Duration::from_millis(20);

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
    /// The application generation `vision`'s handles belong to.
    generation: Generation,
    inbox: Vec<Measurement>,
    now: Duration,
    steps: u64,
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
        let mut s = Session {
            generation: runtime.generation(),
            runtime,
            world,
            vision,
            settings,
            inbox: Vec::new(),
            now: Duration::ZERO,
            steps: 0,
        };
        s.deliver_at(Duration::ZERO);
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

    /// Activates a behaviour ([`Runtime::activate`]); its first tick runs before the world
    /// next moves.
    pub fn activate(&mut self, id: &str) -> Result<(), RuntimeError> {
        self.runtime.activate(id)
    }

    /// Deactivates a behaviour ([`Runtime::deactivate`]); its robots' motors are at zero when
    /// this returns.
    pub fn deactivate(&mut self, id: &str) -> Result<(), RuntimeError> {
        self.runtime.deactivate(id, &mut Actuators(&mut self.world))
    }

    /// Stops everything ([`Runtime::stop_all`]); every motor is at zero when this returns.
    pub fn stop_all(&mut self) {
        self.runtime.stop_all(&mut Actuators(&mut self.world));
    }

    /// Runs what is due at the current instant (the first ticks of behaviours just activated)
    /// without moving the world, so that an observer's view of this instant is the state once
    /// its work is done. The next [`step`](Session::step) finds nothing left to run now, so a
    /// run is the same with or without this call.
    pub fn settle(&mut self) {
        self.runtime
            .advance(self.now, &mut Actuators(&mut self.world));
    }

    /// Delivers the measurements that have arrived by `t` and runs what is due; the world must
    /// already be at `t` if anything can be captured or commanded then.
    fn deliver_at(&mut self, t: Duration) {
        self.inbox.clear();
        self.vision.poll(&self.world, t, &mut self.inbox);
        for m in self.inbox.drain(..) {
            // Refused only if the runtime's application was replaced behind the session's
            // back; then vision's handles address nothing of it, and dropping is right.
            let _ = self.runtime.measure(self.generation, m, t);
        }
        self.runtime.advance(t, &mut Actuators(&mut self.world));
    }

    /// Advances the world to the next instant at which it matters — a behaviour tick or other
    /// runtime work (which may command robots), a vision capture (which needs the true poses),
    /// at most `MAX_STEP` after the last and never past `limit` — and returns the new time.
    /// Measurements that only *arrive* in between are delivered on the way without moving the
    /// world: nothing can be commanded then. A behaviour activated since the last step has
    /// its first tick before the world moves.
    pub fn step(&mut self, limit: Duration) -> Duration {
        self.runtime
            .advance(self.now, &mut Actuators(&mut self.world));
        let horizon = (self.now + MAX_STEP).min(limit);
        let next = loop {
            let runtime_due = self.runtime.next_due().unwrap_or(Duration::MAX);
            let world_due = horizon.min(runtime_due).min(self.vision.next_capture_at());
            let delivery = self.vision.next_due();
            if delivery >= world_due {
                break world_due;
            }
            // Only a delivery before the world needs to move: take it in where we are.
            self.deliver_at(delivery.max(self.runtime.now()));
        };
        // Everything due now has just run, so this only guards against a source that keeps
        // reporting the present as due.
        let next = if next <= self.now {
            self.now + Duration::from_micros(100)
        } else {
            next
        };
        self.world.step(next - self.now);
        self.now = next;
        self.steps += 1;
        self.deliver_at(next);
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
