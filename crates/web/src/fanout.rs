//! The WebSocket fan-out: one thread reads the runtime's events and asks for a state at 30 Hz,
//! and copies each message to every client's own bounded queue without waiting.
//!
//! A client whose queue is full misses the message and has it counted; its writer, when it can
//! write again, sends a `lagged` notice with the count and the newest state in place of what it
//! had queued. So the runtime's queue (read here, never blocked) and the control loop never feel
//! a slow client, and a client that catches up sees the present, not a backlog.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use easyrobots_core::model::Application;
use easyrobots_runtime::driver::{Command, Inbox};
use easyrobots_runtime::events::{EventKind, Events};
use tokio::sync::mpsc::error::TrySendError;
use tokio::sync::mpsc::{self, Receiver, Sender};

use crate::json;

/// A message as it goes out: shared by every client's queue.
pub(crate) type Message = Arc<str>;

struct Client {
    tx: Sender<Message>,
    missed: Arc<AtomicU64>,
}

/// What a client's writer holds: its queue and its miss count.
pub(crate) struct Subscription {
    pub(crate) rx: Receiver<Message>,
    pub(crate) missed: Arc<AtomicU64>,
}

/// The clients, the newest state, and counters for `/api/health`.
pub(crate) struct Hub {
    clients: Mutex<Vec<Client>>,
    latest: Mutex<Option<Message>>,
    /// The newest `application` event: every client's first message, so that a page opened
    /// after the start still learns what runs.
    application: Mutex<Option<Message>>,
    queue: usize,
    closed: AtomicBool,
    /// Lag notices owed, summed over all clients ever (health).
    pub(crate) lagged: AtomicU64,
}

impl std::fmt::Debug for Hub {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Hub({} clients)", self.clients())
    }
}

impl Hub {
    pub(crate) fn new(queue: usize) -> Hub {
        Hub {
            clients: Mutex::new(Vec::new()),
            latest: Mutex::new(None),
            application: Mutex::new(None),
            queue: queue.max(1),
            closed: AtomicBool::new(false),
            lagged: AtomicU64::new(0),
        }
    }

    /// A new client; its first messages are the running application's event and the newest
    /// state, when there are.
    pub(crate) fn subscribe(&self) -> Subscription {
        let (tx, rx) = mpsc::channel(self.queue);
        if let Some(a) = self.application.lock().ok().and_then(|a| a.clone()) {
            let _ = tx.try_send(a);
        }
        if let Some(s) = self.latest() {
            let _ = tx.try_send(s);
        }
        let missed = Arc::new(AtomicU64::new(0));
        if let Ok(mut c) = self.clients.lock() {
            c.push(Client {
                tx,
                missed: missed.clone(),
            });
        }
        Subscription { rx, missed }
    }

    /// The newest state message.
    pub(crate) fn latest(&self) -> Option<Message> {
        self.latest.lock().ok().and_then(|l| l.clone())
    }

    /// Clients connected now.
    pub(crate) fn clients(&self) -> usize {
        self.clients.lock().map_or(0, |c| c.len())
    }

    /// Drops every client's queue (their writers end) and stops the fan-out.
    pub(crate) fn close(&self) {
        self.closed.store(true, Ordering::Relaxed);
        if let Ok(mut c) = self.clients.lock() {
            c.clear();
        }
    }

    fn broadcast(&self, m: &Message) {
        let Ok(mut clients) = self.clients.lock() else {
            return;
        };
        clients.retain(|c| match c.tx.try_send(m.clone()) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) => {
                if c.missed.fetch_add(1, Ordering::Relaxed) == 0 {
                    self.lagged.fetch_add(1, Ordering::Relaxed);
                }
                true
            }
            Err(TrySendError::Closed(_)) => false,
        });
    }
}

/// When the state after the one due at `due` (and taken at `now`) is due: on a fixed grid, not
/// `now + period`, which let the time each question takes slow the rate below 30 Hz (29.4–29.9
/// states a second). After a stall the grid starts again from `now`, with no burst to catch up.
fn next_tick(due: Instant, now: Instant, period: std::time::Duration) -> Instant {
    let next = due + period;
    if next <= now {
        now + period
    } else {
        next
    }
}

/// The fan-out loop: until the hub closes. One event per pass, so a flood of events cannot
/// hold back the next state.
pub(crate) fn run(hub: &Hub, inbox: &Inbox, events: &Events) {
    let mut app: Option<Arc<Application>> = None;
    let mut next_state = Instant::now();
    while !hub.closed.load(Ordering::Relaxed) {
        let now = Instant::now();
        if now >= next_state {
            next_state = next_tick(next_state, now, crate::STATE_PERIOD);
            // No client, no question: the control loop is not asked on nobody's behalf. When
            // the driver has ended, clients keep the last state.
            if hub.clients() > 0 {
                if let Some(status) = crate::ask(inbox, |reply| Command::Status { reply }) {
                    let m: Message = json::state_message(&json::state(&status)).into();
                    if let Ok(mut l) = hub.latest.lock() {
                        *l = Some(m.clone());
                    }
                    hub.broadcast(&m);
                }
            }
        }
        let wait = next_state.saturating_duration_since(Instant::now());
        let Some(e) = events.next_timeout(wait) else {
            // Early means the runtime is gone: wait out the period instead of spinning.
            std::thread::sleep(next_state.saturating_duration_since(Instant::now()));
            continue;
        };
        match &e.kind {
            EventKind::Application(running) => app = Some(running.app.clone()),
            EventKind::Lagged { missed } => {
                // Our own queue overflowed: every client missed those events.
                hub.broadcast(&json::lagged_message(*missed).into());
            }
            _ => {}
        }
        if let Some(v) = app.as_deref().and_then(|a| json::event(a, &e)) {
            let m: Message = v.to_string().into();
            if matches!(e.kind, EventKind::Application(_)) {
                if let Ok(mut a) = hub.application.lock() {
                    *a = Some(m.clone());
                }
            }
            hub.broadcast(&m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn states_are_due_on_a_fixed_grid_whatever_the_question_took() {
        let p = Duration::from_micros(33_333);
        let t0 = Instant::now();
        // Taken 2 ms late: the next is still due one period after the last was due, so 30 in
        // a second, not 30 × 33.3 / 35.3.
        assert_eq!(next_tick(t0, t0 + Duration::from_millis(2), p), t0 + p);
        // Thirty in a row, each taken 2 ms late, end 30 periods on.
        let mut due = t0;
        for _ in 0..30 {
            due = next_tick(due, due + Duration::from_millis(2), p);
        }
        assert_eq!(due, t0 + p * 30);
        // A stall of 1 s: the next is a period from now, not a burst of the 29 missed.
        let late = t0 + Duration::from_secs(1);
        assert_eq!(next_tick(t0, late, p), late + p);
    }
}
