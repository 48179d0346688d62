//! Events: everything that changes in the runtime, for any number of observers.
//!
//! Each observer has its own bounded queue. Publishing never blocks: when an observer's queue is
//! full the event is dropped *for that observer only* and counted, and the next thing that
//! observer receives is an [`EventKind::Lagged`] notice with the count. A slow or stuck observer
//! (a GUI that froze, a log on a slow disk) therefore loses events and is told so, and the
//! control loop never waits for it.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::Duration;

use easyrobots_core::kinematics::WheelSpeeds;
use easyrobots_core::model::{BehaviourHandle, EntityHandle, SensorHandle};
use easyrobots_core::{Pose, Twist};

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
    /// This observer's queue overflowed and it missed this many events.
    Lagged {
        /// Number of events missed.
        missed: u64,
    },
}

struct Subscriber {
    tx: SyncSender<Event>,
    missed: Arc<AtomicU64>,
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
    /// A new observer with a queue of `capacity` events (at least 1).
    pub fn subscribe(&mut self, capacity: usize) -> Events {
        let (tx, rx) = mpsc::sync_channel(capacity.max(1));
        let missed = Arc::new(AtomicU64::new(0));
        self.subscribers.push(Subscriber {
            tx,
            missed: missed.clone(),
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
        self.subscribers
            .retain(|s| match s.tx.try_send(event.clone()) {
                Ok(()) => true,
                Err(TrySendError::Full(_)) => {
                    s.missed.fetch_add(1, Ordering::Relaxed);
                    true
                }
                Err(TrySendError::Disconnected(_)) => false,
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
        let slow = bus.subscribe(2);
        let fast = bus.subscribe(100);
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
        let e = bus.subscribe(1);
        drop(e);
        bus.publish(ev(0));
        assert!(!bus.has_subscribers());
    }
}
