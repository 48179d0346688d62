//! User code off the control thread: each behaviour built and run on a worker thread of its
//! own, with a start deadline and a per-tick deadline. The runtime's registry hands every
//! user-code kind to the [`offloader`] the program sets (`Registry::set_offloader`); the
//! runtime itself starts no thread and reads no clock.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use easyrobots_core::behaviour::{
    BehaviourError, BehaviourLogic, Commands, Interrupter, Snapshot, Tick,
};
use easyrobots_core::model::{Behaviour, EntityHandle};
use easyrobots_core::text;

/// One activation's build, run on the worker (`registry::Build`, the same type).
pub type Build = Box<dyn FnOnce() -> Result<Box<dyn BehaviourLogic>, String> + Send>;

/// What the runtime's registry takes as its offloader (`registry::Offloader`, the same type).
pub type Offloader = Arc<dyn Fn(&Behaviour, Build) -> Box<dyn BehaviourLogic> + Send + Sync>;

/// The registry's offloader for `timing`: every user-code behaviour in an [`Offloaded`], with
/// [`START_DEADLINE`] to start.
pub fn offloader(timing: Timing) -> Offloader {
    offloader_with(timing, Cancel::default(), START_DEADLINE)
}

/// [`offloader`] whose waits give up at once when `cancel` is set — a program sets it when
/// its run is ending (Ctrl-C), so that no wait for user code holds the end of a run — and
/// whose behaviours fail when not started within `start_deadline`.
pub fn offloader_with(timing: Timing, cancel: Cancel, start_deadline: Duration) -> Offloader {
    Arc::new(move |spec, build| {
        Box::new(
            Offloaded::new(&spec.id, build, spec.period, timing, cancel.clone())
                .with_start_deadline(start_deadline),
        )
    })
}

/// How long user code has to start (a script's top-level code; javac and a JVM's start, which
/// has its own 30 s deadline for the class to load and construct) before its behaviour fails.
pub const START_DEADLINE: Duration = Duration::from_secs(60);

/// How often a wait looks at its [`Cancel`].
const SLICE: Duration = Duration::from_millis(50);

thread_local! {
    /// The stop flag of the build running on this thread, if an offloader runs one.
    static BUILD_STOP: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// For code that builds user code (a factory): the flag that is set once the build is no
/// longer wanted — its behaviour was dropped, or its start deadline passed — when the build
/// runs on an [`Offloaded`] worker; `None` elsewhere. A build that can stop part-way looks at
/// it: a script's top-level code is stopped by it as by an interrupt, a JVM's start kills the
/// JVM. A build that cannot (javac) ends in its own time and its result is dropped.
pub fn build_stop() -> Option<Arc<AtomicBool>> {
    BUILD_STOP.with(|b| b.borrow().clone())
}

/// `Instant::now() + d`, or a year from now for a `d` too long to add.
fn after(d: Duration) -> Instant {
    let now = Instant::now();
    now.checked_add(d)
        .unwrap_or_else(|| now + Duration::from_secs(365 * 24 * 3600))
}

/// Set once a run is ending: every wait for user code gives up at once (see [`offloader_with`]).
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// Sets it: from now on no wait for user code waits.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether it is set.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// How an offloaded behaviour's results are waited for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// Simulated time: each tick waits for its own result, up to the deadline on the wall
    /// clock (simulated time stands still meanwhile), so a run stays deterministic. Until the
    /// behaviour has started its ticks command nothing; a simulation's driver holds simulated
    /// time while any behaviour starts (`Driver::turn`), and a program that drives a runtime
    /// itself waits with `Runtime::wait_started`, so a start, too, replays.
    Wait {
        /// How long a tick waits, on the wall clock.
        deadline: Duration,
    },
    /// Real time: a tick never waits. It hands the worker the new snapshot (if the worker is
    /// free) and uses the last completed result; a result later than `deadline` is a miss.
    /// Until the behaviour has started, its ticks command nothing (its robots get zero).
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

/// What the worker sends back: first how the build went (with the logic's first status and
/// its interrupter), then each tick's commands and the logic's status after it (its `print`,
/// "waiting for …"): the logic lives on the worker, so its status travels with each result.
enum Reply {
    Started(Result<(Option<String>, Option<Interrupter>), String>),
    Tick(Result<(Commands, Option<String>), BehaviourError>),
}

/// Where the build is.
enum Start {
    /// Building on the worker since then.
    Pending(Instant),
    Ready,
    /// Could not start: why.
    Failed(String),
}

/// How a wait for the worker ended without a reply.
enum Waited {
    Timeout,
    Cancelled,
    Disconnected,
}

/// User code built and run on a worker thread of its own, behind the [`BehaviourLogic`] the
/// runtime ticks.
///
/// The control thread never runs user code, not even its start: the worker first runs the
/// [`Build`] (a script's top-level code, javac and the JVM's start), then serves ticks. Until
/// the build is done, ticks command nothing (real time) or the first tick waits for it
/// (simulation); a build that fails, or is not done within [`START_DEADLINE`], fails the
/// behaviour with the reason. Each tick sends the worker an owned copy of the tick's snapshot
/// and, as [`Timing`] says, waits for the result up to the deadline (simulation) or takes the
/// last completed one (real time). A result that misses its deadline is a miss;
/// [`MAX_MISSES`] in a row stop the behaviour with an error, and the runtime zeroes its robots
/// and reports it. A worker whose code panicked or failed ends the behaviour the same way.
/// Dropping it interrupts a hung tick (the logic's [`interrupter`](BehaviourLogic::interrupter),
/// e.g. killing a child JVM) and lets the worker go; the worker is never joined, so a tick
/// stuck in code that cannot be interrupted costs a thread, never the loop.
pub struct Offloaded {
    id: String,
    to_worker: Option<Sender<Request>>,
    from_worker: Receiver<Reply>,
    interrupter: Option<Interrupter>,
    timing: Timing,
    deadline: Duration,
    cancel: Cancel,
    start: Start,
    start_deadline: Duration,
    /// Set when the build is no longer wanted ([`build_stop`]).
    build_stop: Arc<AtomicBool>,
    /// When the request in flight was sent, if one is.
    in_flight: Option<Instant>,
    last: Commands,
    /// The user logic's own status, as of its last completed tick.
    user_status: Option<String>,
    misses: u32,
}

impl Offloaded {
    /// Starts a worker thread named after the behaviour that runs `build`, then its ticks.
    pub fn new(id: &str, build: Build, period: Duration, timing: Timing, cancel: Cancel) -> Self {
        let (to_worker, requests) = mpsc::channel::<Request>();
        let (replies, from_worker) = mpsc::channel::<Reply>();
        let build_stop = Arc::new(AtomicBool::new(false));
        let stop = build_stop.clone();
        let spawned = std::thread::Builder::new()
            .name(format!("behaviour {id}"))
            .spawn(move || {
                BUILD_STOP.with(|b| *b.borrow_mut() = Some(stop));
                let built = std::panic::catch_unwind(std::panic::AssertUnwindSafe(build))
                    .unwrap_or_else(|p| Err(format!("panicked while starting: {}", message(&*p))));
                BUILD_STOP.with(|b| *b.borrow_mut() = None);
                let mut logic = match built {
                    Ok(logic) => logic,
                    Err(why) => {
                        let _ = replies.send(Reply::Started(Err(why)));
                        return;
                    }
                };
                let started = Ok((logic.status(), logic.interrupter()));
                if replies.send(Reply::Started(started)).is_err() {
                    return;
                }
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
                            message(&*p)
                        ))),
                    };
                    let failed = reply.is_err();
                    if replies.send(Reply::Tick(reply)).is_err() || failed {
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
            // A thread that could not be made shows at the first look, as a dead worker.
            to_worker: spawned.ok().map(|_| to_worker),
            from_worker,
            interrupter: None,
            timing,
            deadline,
            cancel,
            start: Start::Pending(Instant::now()),
            start_deadline: START_DEADLINE,
            build_stop,
            in_flight: None,
            last: Commands::new(),
            user_status: None,
            misses: 0,
        }
    }

    /// The same, failing when not started within `deadline` ([`START_DEADLINE`] by default).
    pub fn with_start_deadline(mut self, deadline: Duration) -> Self {
        self.start_deadline = deadline;
        self
    }

    /// The next reply, waiting until `until` at most, in slices that look at the cancel flag.
    fn recv_until(&self, until: Instant) -> Result<Reply, Waited> {
        loop {
            if self.cancel.is_cancelled() {
                return Err(Waited::Cancelled);
            }
            let now = Instant::now();
            let slice = until.saturating_duration_since(now).min(SLICE);
            match self.from_worker.recv_timeout(slice) {
                Ok(reply) => return Ok(reply),
                Err(RecvTimeoutError::Disconnected) => return Err(Waited::Disconnected),
                Err(RecvTimeoutError::Timeout) if Instant::now() >= until => {
                    return Err(Waited::Timeout)
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
        }
    }

    /// Takes the worker's word on the build.
    fn started(
        &mut self,
        result: Result<(Option<String>, Option<Interrupter>), String>,
    ) -> Result<bool, BehaviourError> {
        match result {
            Ok((status, interrupter)) => {
                self.start = Start::Ready;
                self.user_status = status;
                self.interrupter = interrupter;
                Ok(true)
            }
            Err(why) => Err(self.start_failed(why)),
        }
    }

    fn start_failed(&mut self, why: String) -> BehaviourError {
        self.build_stop.store(true, Ordering::SeqCst);
        self.start = Start::Failed(why.clone());
        BehaviourError::Failed(why)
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
        let Reply::Tick(reply) = reply else {
            // The worker says how its start went once, before any tick is sent.
            return Ok(());
        };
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
        if !self.wait_started(Duration::ZERO)? {
            // Still starting: its robots get zero meanwhile (in simulation the driver holds
            // simulated time until it has started).
            return Ok(());
        }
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
                    match self.recv_until(after(self.deadline)) {
                        Ok(reply) => self.took(reply)?,
                        Err(Waited::Timeout) => self.missed()?,
                        // The run is ending: no more waits, and no miss either.
                        Err(Waited::Cancelled) => return Ok(()),
                        Err(Waited::Disconnected) => return Err(self.ended()),
                    }
                } else if !self.cancel.is_cancelled() {
                    // Still busy with a request that missed: this tick misses too (unless the
                    // run is ending and the wait was cut short, which is no miss).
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
        match &self.start {
            Start::Pending(_) => return Some("starting".into()),
            Start::Failed(why) => return Some(format!("could not start: {why}")),
            Start::Ready => {}
        }
        if self.misses == 0 {
            return self.user_status.clone();
        }
        Some(format!(
            "{} deadline {} missed",
            text::human_duration(self.deadline),
            text::plural(self.misses as usize, "time")
        ))
    }

    fn wait_started(&mut self, within: Duration) -> Result<bool, BehaviourError> {
        let since = match &self.start {
            Start::Ready => return Ok(true),
            Start::Failed(why) => return Err(BehaviourError::Failed(why.clone())),
            Start::Pending(since) => *since,
        };
        let limit = since
            .checked_add(self.start_deadline)
            .unwrap_or_else(|| after(self.start_deadline));
        let until = Instant::now()
            .checked_add(within)
            .unwrap_or(limit)
            .min(limit);
        match self.recv_until(until) {
            Ok(Reply::Started(result)) => self.started(result),
            // Ticks are sent only once it has started.
            Ok(Reply::Tick(_)) => Ok(false),
            Err(Waited::Disconnected) => {
                let why = format!("the worker thread of {:?} ended while starting", self.id);
                Err(self.start_failed(why))
            }
            Err(Waited::Timeout) if Instant::now() >= limit => {
                let why = format!(
                    "it did not start within {} (its build or start hung)",
                    text::human_duration(self.start_deadline)
                );
                Err(self.start_failed(why))
            }
            Err(Waited::Timeout | Waited::Cancelled) => Ok(false),
        }
    }
}

impl Drop for Offloaded {
    fn drop(&mut self) {
        // No more requests. A build still running is told it is not wanted; a started logic is
        // interrupted, hung or not, so that what it holds (a JVM and its process group) is
        // released now, by the thread that drops it, and not whenever its worker gets to it:
        // at the end of a run the process may exit first.
        self.to_worker = None;
        self.build_stop.store(true, Ordering::SeqCst);
        if let Some(stop) = &self.interrupter {
            stop();
        }
    }
}

/// A panic's message.
fn message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}
