//! The driver's plant on the wall clock: a real run.
//!
//! [`RealTime`] waits by blocking on the driver's inbox until the next due instant, so the
//! control thread sleeps while nothing is due and wakes the moment an input arrives: a
//! receiver thread's measurements, a command, a shutdown. Its clock is the time since it was
//! made, the same [`Instant`] the receivers stamp arrivals with.

use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use easyrobots_runtime::driver::{Inbox, Input, Plant};
use easyrobots_runtime::WheelSink;

/// The wall-clock plant: the inbox, a clock, and the sink that wheel speeds go to.
pub struct RealTime<S: WheelSink> {
    start: Instant,
    inbox: Receiver<Input>,
    /// A sender of our own, so the inbox never reads as closed while we wait on it.
    _keep: Inbox,
    sink: S,
}

impl<S: WheelSink> RealTime<S> {
    /// A plant whose clock starts at `start`, waiting on `inbox` (made with [`Inbox::new`]
    /// alongside `sender`), sending wheel speeds to `sink`.
    pub fn new(start: Instant, sender: Inbox, inbox: Receiver<Input>, sink: S) -> RealTime<S> {
        RealTime {
            start,
            inbox,
            _keep: sender,
            sink,
        }
    }

    /// The sink.
    pub fn sink_ref(&self) -> &S {
        &self.sink
    }

    /// What is waiting on the inbox, taken without waiting (the reports that come in after a
    /// run ended, for its summary).
    pub fn pending(&mut self) -> Vec<Input> {
        self.inbox.try_iter().collect()
    }
}

impl<S: WheelSink> Plant for RealTime<S> {
    fn now(&self) -> Duration {
        self.start.elapsed()
    }

    fn wait(&mut self, deadline: Duration, inputs: &mut Vec<Input>) {
        let now = self.now();
        if deadline > now {
            // `recv_timeout` treats a timeout too large for the clock as no timeout.
            match self.inbox.recv_timeout(deadline - now) {
                Ok(input) => inputs.push(input),
                Err(RecvTimeoutError::Timeout) => {}
                // Cannot happen while we hold a sender; a plain sleep keeps the contract.
                Err(RecvTimeoutError::Disconnected) => {
                    std::thread::sleep(deadline.saturating_sub(self.now()))
                }
            }
        }
        inputs.extend(self.inbox.try_iter());
    }

    fn sink(&mut self) -> &mut dyn WheelSink {
        &mut self.sink
    }
}
