//! Events: everything that changes in the runtime, for any number of observers.
//!
//! Each observer has its own bounded queue. Publishing never blocks: when an observer's queue is
//! full the event is dropped *for that observer only* and counted, and the next thing that
//! observer receives is an [`EventKind::Lagged`] notice with the count. A slow or stuck observer
//! (a GUI that froze, a log on a slow disk) therefore loses events and is told so, and the
//! control loop never waits for it.
//!
//! An observer learns which application it is watching from the events too: its first event is
//! [`EventKind::Application`] with the application running when it subscribed, and another one
//! follows every replacement. Handles in later events belong to that application, so an observer
//! never keeps a copy of its own that could fall out of step (a dashboard in another thread
//! cannot ask the runtime).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::Duration;

use easyrobots_core::kinematics::WheelSpeeds;
use easyrobots_core::model::{
    Application, BehaviourHandle, ControllerHandle, EntityHandle, SensorHandle,
};
use easyrobots_core::{Pose, Twist};

/// Which application a runtime is running: a new generation with every replacement, never
/// reused in a process. Handles are plain indices into their application, so whatever holds
/// handles across a replacement (a vision client's track table, a message in a channel) says
/// which generation they came from, and the runtime refuses the ones of another.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Generation(u64);

impl Generation {
    /// A generation no application of this process has had yet.
    pub(crate) fn fresh() -> Generation {
        static NEXT: AtomicU64 = AtomicU64::new(1);
        Generation(NEXT.fetch_add(1, Ordering::Relaxed))
    }
}

impl std::fmt::Display for Generation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "generation {}", self.0)
    }
}

/// An application as a runtime runs it, shared with observers: the model and its generation.
/// Two are equal when they are the same generation.
#[derive(Debug, Clone)]
pub struct Running {
    /// Its generation.
    pub generation: Generation,
    /// The application.
    pub app: Arc<Application>,
}

impl PartialEq for Running {
    fn eq(&self, o: &Self) -> bool {
        self.generation == o.generation
    }
}

/// Something that happened at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Run time at which it happened.
    pub t: Duration,
    /// What happened.
    pub kind: EventKind,
}

/// Why a robot was given a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandReason {
    /// The tick of the behaviour that controls it.
    Behaviour(BehaviourHandle),
    /// Its own position is stale: held at zero until fresh data returns.
    Stale,
    /// No new command came for longer than the command timeout.
    Timeout,
    /// Its behaviour was deactivated, failed or finished, or everything was stopped.
    Stopped,
}

/// The state of a behaviour, as observers see it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BehaviourState {
    /// Loaded, not running.
    Inactive,
    /// Running.
    Active,
    /// Running, with nothing more to do (a tour whose laps are done): its robots hold still.
    Finished,
    /// Stopped by the runtime because it failed; the message says why.
    Failed(String),
}

impl std::fmt::Display for BehaviourState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BehaviourState::Inactive => f.write_str("inactive"),
            BehaviourState::Active => f.write_str("active"),
            BehaviourState::Finished => f.write_str("finished"),
            BehaviourState::Failed(why) => write!(f, "failed: {why}"),
        }
    }
}

/// What happened.
#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    /// The application observers are watching from now on: the first event of every observer,
    /// and the event that follows every replacement. Handles in later events are its handles.
    Application(Running),
    /// An entity's believed pose changed.
    Pose {
        /// The entity.
        entity: EntityHandle,
        /// Its new pose.
        pose: Pose,
        /// When that pose was measured.
        measured_at: Duration,
    },
    /// A robot was commanded.
    Command {
        /// The robot.
        robot: EntityHandle,
        /// The commanded twist, global frame, after limits.
        twist: Twist,
        /// The wheel speeds sent, rad/s (empty for holonomic robots).
        wheels: WheelSpeeds,
        /// Why.
        reason: CommandReason,
    },
    /// A behaviour changed state.
    Behaviour {
        /// The behaviour.
        behaviour: BehaviourHandle,
        /// Its new state.
        state: BehaviourState,
    },
    /// A robot's own position became stale (`true`) or fresh again (`false`).
    Stale {
        /// The robot.
        robot: EntityHandle,
        /// Whether it is stale now.
        stale: bool,
    },
    /// A sensor started (`true`) or stopped (`false`) delivering measurements.
    SensorHealth {
        /// The sensor.
        sensor: SensorHandle,
        /// Whether it is delivering.
        healthy: bool,
    },
    /// A measurement was stamped later than the time it arrived (a source whose clock runs
    /// ahead of ours, or a bad timestamp): it was taken as measured at its arrival, and counted
    /// in the sensor's [`SensorStats`](crate::SensorStats).
    FutureStamp {
        /// The sensor it came from.
        sensor: SensorHandle,
        /// The entity measured.
        entity: EntityHandle,
        /// How far ahead of its arrival it was stamped.
        ahead: Duration,
    },
    /// A sensor's health in numbers, published by the driver for every sensor once per
    /// [`REPORT_PERIOD`](crate::driver::REPORT_PERIOD).
    SensorReport {
        /// The sensor.
        sensor: SensorHandle,
        /// Delivering within the stale age.
        healthy: bool,
        /// Measurements per second since the previous report.
        rate_hz: f64,
        /// Age of its last measurement, if it ever delivered one.
        age: Option<Duration>,
        /// Measurements taken in, cumulative.
        delivered: u64,
        /// Measurements and datagrams dropped, cumulative: out of order, not finite, a
        /// network source's refused datagrams, a Kalman fusion's refused outliers and
        /// measurements too late to use.
        dropped: u64,
        /// Of a network source's datagrams, those that were not its protocol, cumulative.
        malformed: u64,
    },
    /// A physical controller's link came up, went down, or reported a new error (published
    /// when its health changes, at most as often as its thread reports).
    Controller {
        /// The controller.
        controller: ControllerHandle,
        /// Whether its link is up.
        connected: bool,
        /// Its last error, if any since the link came up.
        last_error: Option<String>,
        /// Frames or datagrams sent, cumulative.
        sent: u64,
        /// Robot commands dropped while the link was down, cumulative.
        dropped: u64,
    },
    /// This observer's queue overflowed and it missed this many events.
    Lagged {
        /// Number of events missed.
        missed: u64,
    },
}

/// Which events an observer wants (see [`Bus::subscribe_filtered`]).
pub type Filter = fn(&EventKind) -> bool;

struct Subscriber {
    tx: SyncSender<Event>,
    missed: Arc<AtomicU64>,
    filter: Option<Filter>,
}

/// The publishing side: owned by the runtime.
#[derive(Default)]
pub struct Bus {
    subscribers: Vec<Subscriber>,
}

impl std::fmt::Debug for Bus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Bus({} subscribers)", self.subscribers.len())
    }
}

impl Bus {
    /// A new observer with a queue of `capacity` events (at least 1), and `first` already in
    /// it.
    pub fn subscribe(&mut self, capacity: usize, first: Event) -> Events {
        self.add(capacity, None, first)
    }

    /// A new observer of only the events `filter` accepts (a trace that needs only
    /// [`EventKind::Application`] does not pay for every pose), with `first` already queued.
    pub fn subscribe_filtered(&mut self, capacity: usize, filter: Filter, first: Event) -> Events {
        self.add(capacity, Some(filter), first)
    }

    fn add(&mut self, capacity: usize, filter: Option<Filter>, first: Event) -> Events {
        let (tx, rx) = mpsc::sync_channel(capacity.max(1));
        // The queue is new and holds at least one event: this cannot fail.
        let _ = tx.try_send(first);
        let missed = Arc::new(AtomicU64::new(0));
        self.subscribers.push(Subscriber {
            tx,
            missed: missed.clone(),
            filter,
        });
        Events { rx, missed }
    }

    /// True when someone is listening (lets the runtime skip building events nobody reads).
    pub fn has_subscribers(&self) -> bool {
        !self.subscribers.is_empty()
    }

    /// Sends an event to every observer without waiting; full queues count a miss, observers
    /// that went away are forgotten.
    pub fn publish(&mut self, event: Event) {
        self.subscribers.retain(|s| {
            if s.filter.is_some_and(|wants| !wants(&event.kind)) {
                return true;
            }
            match s.tx.try_send(event.clone()) {
                Ok(()) => true,
                Err(TrySendError::Full(_)) => {
                    s.missed.fetch_add(1, Ordering::Relaxed);
                    true
                }
                Err(TrySendError::Disconnected(_)) => false,
            }
        });
    }
}

/// The receiving side of one observer. Dropping it unsubscribes.
#[derive(Debug)]
pub struct Events {
    rx: Receiver<Event>,
    missed: Arc<AtomicU64>,
}

impl Events {
    fn lagged(&self) -> Option<Event> {
        let missed = self.missed.swap(0, Ordering::Relaxed);
        (missed > 0).then_some(Event {
            t: Duration::ZERO,
            kind: EventKind::Lagged { missed },
        })
    }

    /// The next event if one is queued. A [`EventKind::Lagged`] notice comes first when events
    /// were missed since the last call.
    pub fn try_next(&self) -> Option<Event> {
        self.lagged().or_else(|| self.rx.try_recv().ok())
    }

    /// Waits up to `timeout` for the next event; `None` on time-out or when the runtime is gone.
    pub fn next_timeout(&self, timeout: Duration) -> Option<Event> {
        if let Some(l) = self.lagged() {
            return Some(l);
        }
        self.rx.recv_timeout(timeout).ok()
    }

    /// Every event queued now.
    pub fn drain(&self) -> Vec<Event> {
        std::iter::from_fn(|| self.try_next()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(i: u64) -> Event {
        Event {
            t: Duration::from_millis(i),
            kind: EventKind::Lagged { missed: 0 },
        }
    }

    #[test]
    fn a_full_queue_loses_events_and_says_how_many() {
        let mut bus = Bus::default();
        let slow = bus.subscribe(2, ev(0));
        let fast = bus.subscribe(100, ev(0));
        // Each starts with its first event.
        assert_eq!(slow.try_next(), Some(ev(0)));
        assert_eq!(fast.try_next(), Some(ev(0)));
        for i in 0..10 {
            bus.publish(ev(i));
        }
        // The fast observer saw all ten in order.
        let got: Vec<Duration> = fast.drain().into_iter().map(|e| e.t).collect();
        assert_eq!(got, (0..10).map(Duration::from_millis).collect::<Vec<_>>());
        // The slow one: told it missed 8, then the two that fitted.
        let got = slow.drain();
        assert_eq!(got[0].kind, EventKind::Lagged { missed: 8 });
        assert_eq!(got[1].t, Duration::from_millis(0));
        assert_eq!(got[2].t, Duration::from_millis(1));
        assert_eq!(got.len(), 3);
    }

    #[test]
    fn dropped_observers_are_forgotten() {
        let mut bus = Bus::default();
        let e = bus.subscribe(1, ev(0));
        drop(e);
        bus.publish(ev(0));
        assert!(!bus.has_subscribers());
    }

    #[test]
    fn a_filtered_observer_gets_only_what_it_asked_for() {
        let mut bus = Bus::default();
        let lagged_only: Filter = |k| matches!(k, EventKind::Lagged { missed } if *missed > 0);
        let picky = bus.subscribe_filtered(1, lagged_only, ev(0));
        assert_eq!(picky.try_next(), Some(ev(0)));
        // A thousand unwanted events neither reach it nor fill its queue of one.
        for i in 0..1000 {
            bus.publish(ev(i));
        }
        let wanted = Event {
            t: Duration::from_millis(5),
            kind: EventKind::Lagged { missed: 1 },
        };
        bus.publish(wanted.clone());
        assert_eq!(picky.drain(), vec![wanted]);
    }
}
