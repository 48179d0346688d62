//! User code off the control thread: each behaviour on a worker thread of its own, with a
//! per-tick deadline. The runtime's registry hands every user-code kind to the [`offloader`]
//! the program sets (`Registry::set_offloader`); the runtime itself starts no thread and reads
//! no clock.

use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use easyrobots_core::behaviour::{
    BehaviourError, BehaviourLogic, Commands, Interrupter, Snapshot, Tick,
};
use easyrobots_core::model::{Behaviour, EntityHandle};
use easyrobots_core::text;

/// What the runtime's registry takes as its offloader (`registry::Offloader`, the same type).
pub type Offloader =
    Arc<dyn Fn(&Behaviour, Box<dyn BehaviourLogic>) -> Box<dyn BehaviourLogic> + Send + Sync>;

/// The registry's offloader for `timing`: every user-code behaviour in an [`Offloaded`].
pub fn offloader(timing: Timing) -> Offloader {
    Arc::new(move |spec, logic| Box::new(Offloaded::new(&spec.id, logic, spec.period, timing)))
}

/// How an offloaded behaviour's results are waited for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// Simulated time: each tick waits for its own result, up to the deadline on the wall
    /// clock (simulated time stands still meanwhile), so a run stays deterministic.
    Wait {
        /// How long a tick waits, on the wall clock.
        deadline: Duration,
    },
    /// Real time: a tick never waits. It hands the worker the new snapshot (if the worker is
    /// free) and uses the last completed result; a result later than `deadline` is a miss.
    Latest {
        /// How long a result may take, on the wall clock (the behaviour's period if zero).
        deadline: Duration,
    },
}

impl Timing {
    /// For simulations: a generous 1 s a tick, so only a hung behaviour misses.
    pub const SIMULATED: Timing = Timing::Wait {
        deadline: Duration::from_secs(1),
    };
    /// For real runs: each result within one period of the behaviour.
    pub const REAL_TIME: Timing = Timing::Latest {
        deadline: Duration::ZERO,
    };
}

/// Misses in a row after which an offloaded behaviour is stopped.
pub const MAX_MISSES: u32 = 3;

/// One tick's input, owned, for the worker.
struct Request {
    snapshot: Snapshot,
    period: Duration,
    controlled: Vec<EntityHandle>,
}

/// A tick's commands and the logic's status after it (its `print`, "waiting for …"): the
/// logic lives on the worker, so its status travels with each result.
type Reply = Result<(Commands, Option<String>), BehaviourError>;

/// User code on a worker thread of its own, behind the [`BehaviourLogic`] the runtime ticks.
///
/// The control thread never runs user code: each tick sends the worker an owned copy of the
/// tick's snapshot and, as [`Timing`] says, waits for the result up to the deadline
/// (simulation) or takes the last completed one (real time). A result that misses its
/// deadline is a miss; [`MAX_MISSES`] in a row stop the behaviour with an error, and the
/// runtime zeroes its robots and reports it. A worker whose code panicked or failed ends the
/// behaviour the same way. Dropping it interrupts a hung tick (the logic's
/// [`interrupter`](BehaviourLogic::interrupter), e.g. killing a child JVM) and lets the
/// worker go; the worker is never joined, so a tick stuck in code that cannot be
/// interrupted costs a thread, never the loop.
pub struct Offloaded {
    id: String,
    to_worker: Option<Sender<Request>>,
    from_worker: Receiver<Reply>,
    interrupter: Option<Interrupter>,
    timing: Timing,
    deadline: Duration,
    /// When the request in flight was sent, if one is.
    in_flight: Option<Instant>,
    last: Commands,
    /// The user logic's own status, as of its last completed tick.
    user_status: Option<String>,
    misses: u32,
}

impl Offloaded {
    /// Starts `logic` on a worker thread named after the behaviour.
    pub fn new(
        id: &str,
        mut logic: Box<dyn BehaviourLogic>,
        period: Duration,
        timing: Timing,
    ) -> Self {
        let (to_worker, requests) = mpsc::channel::<Request>();
        let (replies, from_worker) = mpsc::channel::<Reply>();
        let interrupter = logic.interrupter();
        let user_status = logic.status();
        let spawned = std::thread::Builder::new()
            .name(format!("behaviour {id}"))
            .spawn(move || {
                let mut out = Commands::new();
                for r in requests {
                    out.clear();
                    let tick = Tick {
                        world: &r.snapshot,
                        period: r.period,
                        controlled: &r.controlled,
                    };
                    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        logic.tick(&tick, &mut out)
                    }));
                    let reply = match result {
                        Ok(Ok(())) => Ok((out.clone(), logic.status())),
                        Ok(Err(e)) => Err(e),
                        Err(p) => Err(BehaviourError::Failed(format!(
                            "panicked: {}",
                            p.downcast_ref::<&str>()
                                .map(|s| s.to_string())
                                .or_else(|| p.downcast_ref::<String>().cloned())
                                .unwrap_or_else(|| "unknown panic".to_owned())
                        ))),
                    };
                    let failed = reply.is_err();
                    if replies.send(reply).is_err() || failed {
                        break;
                    }
                }
            });
        let deadline = match timing {
            Timing::Wait { deadline } => deadline,
            Timing::Latest { deadline } if deadline.is_zero() => period,
            Timing::Latest { deadline } => deadline,
        };
        Offloaded {
            id: id.to_owned(),
            // A thread that could not be made shows at the first tick, as a dead worker.
            to_worker: spawned.ok().map(|_| to_worker),
            from_worker,
            interrupter,
            timing,
            deadline,
            in_flight: None,
            last: Commands::new(),
            user_status,
            misses: 0,
        }
    }

    fn send(&mut self, tick: &Tick<'_>) -> Result<(), BehaviourError> {
        let request = Request {
            snapshot: tick.world.clone(),
            period: tick.period,
            controlled: tick.controlled.to_vec(),
        };
        match self.to_worker.as_ref().map(|w| w.send(request)) {
            Some(Ok(())) => {
                self.in_flight = Some(Instant::now());
                Ok(())
            }
            _ => Err(self.ended()),
        }
    }

    fn ended(&self) -> BehaviourError {
        BehaviourError::Failed(format!("the worker thread of {:?} ended", self.id))
    }

    fn took(&mut self, reply: Reply) -> Result<(), BehaviourError> {
        self.in_flight = None;
        (self.last, self.user_status) = reply?;
        self.misses = 0;
        Ok(())
    }

    fn missed(&mut self) -> Result<(), BehaviourError> {
        self.misses += 1;
        if self.misses >= MAX_MISSES {
            return Err(BehaviourError::Failed(format!(
                "missed its {} deadline {} times in a row",
                text::human_duration(self.deadline),
                self.misses
            )));
        }
        Ok(())
    }
}

impl BehaviourLogic for Offloaded {
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        // A result that came in since the last tick (a late one).
        match self.from_worker.try_recv() {
            Ok(reply) => self.took(reply)?,
            Err(TryRecvError::Disconnected) if self.in_flight.is_some() => return Err(self.ended()),
            Err(_) => {}
        }
        match self.timing {
            Timing::Wait { .. } => {
                if self.in_flight.is_none() {
                    self.send(tick)?;
                    match self.from_worker.recv_timeout(self.deadline) {
                        Ok(reply) => self.took(reply)?,
                        Err(RecvTimeoutError::Timeout) => self.missed()?,
                        Err(RecvTimeoutError::Disconnected) => return Err(self.ended()),
                    }
                } else {
                    // Still busy with a request that missed: this tick misses too.
                    self.missed()?;
                }
            }
            Timing::Latest { .. } => match self.in_flight {
                None => self.send(tick)?,
                Some(sent) if sent.elapsed() > self.deadline => self.missed()?,
                Some(_) => {}
            },
        }
        out.extend(self.last.iter().copied());
        Ok(())
    }

    fn status(&self) -> Option<String> {
        if self.misses == 0 {
            return self.user_status.clone();
        }
        Some(format!(
            "{} deadline {} missed",
            text::human_duration(self.deadline),
            text::plural(self.misses as usize, "time")
        ))
    }
}

impl Drop for Offloaded {
    fn drop(&mut self) {
        // No more requests; a tick that hangs is interrupted so the worker can end.
        self.to_worker = None;
        if self.in_flight.is_some() {
            if let Some(stop) = &self.interrupter {
                stop();
            }
        }
    }
}
