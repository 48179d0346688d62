//! The driver's plant on the wall clock: a real run.
//!
//! [`RealTime`] waits by blocking on the driver's inbox until the next due instant, so the
//! control thread sleeps while nothing is due and wakes the moment an input arrives: a
//! receiver thread's measurements, a command, a shutdown. Its clock is the time since it was
//! made, the same [`Instant`] the receivers stamp arrivals with. Given a [`Loader`], it can
//! also take another application (`POST /api/load`): the loader rebuilds the sink's links —
//! receivers, controllers — for the new file.

use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use easyrobots_core::model::Application;
use easyrobots_runtime::driver::{Inbox, Input, Plant};
use easyrobots_runtime::{Generation, WheelSink};

/// Rebuilds a run's sink for another application of the given generation, after the old
/// application's robots were sent zero; returns, in words, what could not be started.
pub type Loader<S> = Box<dyn FnMut(&mut S, &Application, Generation) -> Vec<String> + Send>;

/// The wall-clock plant: the inbox, a clock, and the sink that wheel speeds go to.
pub struct RealTime<S: WheelSink> {
    start: Instant,
    inbox: Receiver<Input>,
    /// A sender of our own, so the inbox never reads as closed while we wait on it.
    _keep: Inbox,
    sink: S,
    loader: Option<Loader<S>>,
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
            loader: None,
        }
    }

    /// The same plant, able to take another application through `loader`.
    pub fn with_loader(mut self, loader: Loader<S>) -> RealTime<S> {
        self.loader = Some(loader);
        self
    }

    /// The sink.
    pub fn sink_ref(&self) -> &S {
        &self.sink
    }

    /// The sink, mutably.
    pub fn sink_mut(&mut self) -> &mut S {
        &mut self.sink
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

    fn can_load(&self) -> bool {
        self.loader.is_some()
    }

    fn load(&mut self, app: &Application, generation: Generation) -> Vec<String> {
        match self.loader.as_mut() {
            Some(load) => load(&mut self.sink, app, generation),
            None => Vec::new(),
        }
    }
}
