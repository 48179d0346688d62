//! The driver's plant on the wall clock: a real run.
//!
//! [`RealTime`] waits in one `ppoll` on the driver's inbox and on the network sensors' sockets
//! until the next due instant, so the control thread sleeps while nothing is due and wakes the
//! moment an input arrives. A datagram is read, dated and decoded on the control thread itself
//! (its [`Intake`]), so that the behaviour it makes due runs in the same wake-up: no thread
//! hand-off lies between a camera's frame and the command it causes. Inputs from other threads
//! (commands, controller reports, Ctrl-C) come on the inbox's channel, whose every input rings
//! a doorbell, a socket in the same poll. Its clock is the [`LocalClock`] it is given, the one
//! the intakes stamp arrivals with. Given a [`Loader`], it can also take another
//! application (`POST /api/load`): the loader rebuilds the sink's links and the intakes for the
//! new file.
//!
//! What a wait reads is bounded ([`READS_PER_WAIT`] datagrams a socket), so a flood of
//! datagrams delays the driver's due work by at most that many decodes.

use std::io;
use std::os::fd::AsFd;
use std::os::unix::net::UnixDatagram;
use std::sync::atomic::{fence, AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::time::Duration;

use nix::poll::{PollFd, PollFlags};

use easyrobots_core::model::Application;
use easyrobots_runtime::driver::{Bell, Inbox, Input, Plant};
use easyrobots_runtime::{Generation, WheelSink};

use crate::net::{Delivery, Intake, LocalClock};

/// The longest one sleep lasts; a wait for longer ends early, and the driver waits again.
const LONGEST_SLEEP: Duration = Duration::from_secs(24 * 3600);

/// Datagrams read from one socket in one wait, at most; what is left is read in the next.
pub const READS_PER_WAIT: usize = 64;

/// Rebuilds a run's sink for another application of the given generation, after the old
/// application's robots were sent zero and its intakes closed.
pub type Loader<S> = Box<dyn FnMut(&mut S, &Application, Generation) -> Loaded + Send>;

/// What a [`Loader`] started for the new application.
#[derive(Debug, Default)]
pub struct Loaded {
    /// The new application's network sensors, for the plant to read.
    pub listeners: Vec<Listener>,
    /// What could not be started, in words.
    pub problems: Vec<String>,
}

/// A network sensor's intake as the plant reads it: what it delivers becomes the driver's
/// inputs for the application of `generation`.
#[derive(Debug)]
pub struct Listener {
    intake: Intake,
    generation: Generation,
    /// The field size last told, so it is told once and at every change.
    field: Option<(f64, f64)>,
}

impl Listener {
    /// Inputs from `intake`'s sensor of the application of `generation`. Its socket is made
    /// non-blocking: the plant reads it only when the poll says it is readable, until empty.
    pub fn new(intake: Intake, generation: Generation) -> io::Result<Listener> {
        intake.socket().set_nonblocking(true)?;
        Ok(Listener {
            intake,
            generation,
            field: None,
        })
    }

    /// The intake.
    pub fn intake(&self) -> &Intake {
        &self.intake
    }

    /// The driver's inputs for one delivery: a new field size, the measurements, then the
    /// counters.
    fn inputs(&mut self, d: Delivery, out: &mut Vec<Input>) {
        let generation = self.generation;
        let counts = d.stats;
        let size = d.field.map(|f| (f.field_length_m, f.field_width_m));
        if size.is_some() && size != self.field {
            self.field = size;
            if let Some(size) = size {
                out.push(Input::Field { generation, size });
            }
        }
        if !d.measurements.is_empty() {
            out.push(Input::Measurements {
                generation,
                measurements: d.measurements,
                arrived: d.arrived,
            });
        }
        out.push(Input::Source {
            generation,
            sensor: d.sensor,
            counts,
        });
    }
}

/// The inbox's doorbell: a datagram on a socket pair, sent only while the plant sleeps.
#[derive(Debug)]
struct Doorbell {
    asleep: AtomicBool,
    ring: UnixDatagram,
}

impl Bell for Doorbell {
    fn ring(&self) {
        // The input is in the channel before the flag is read (the plant raises the flag, then
        // looks at the channel once more): either it sees the input, or we see the flag.
        fence(Ordering::SeqCst);
        if self.asleep.swap(false, Ordering::SeqCst) {
            // The pair's buffer holds many; a full one already has a wake-up in it.
            let _ = self.ring.send(&[1]);
        }
    }
}

/// The receiving end of a real-time plant's inbox: the channel and the doorbell's other end.
#[derive(Debug)]
pub struct Mailbox {
    inputs: Receiver<Input>,
    bell: Arc<Doorbell>,
    hear: UnixDatagram,
}

/// An inbox for a [`RealTime`] plant, and its receiving end.
pub fn inbox() -> io::Result<(Inbox, Mailbox)> {
    let (ring, hear) = UnixDatagram::pair()?;
    ring.set_nonblocking(true)?;
    hear.set_nonblocking(true)?;
    let bell = Arc::new(Doorbell {
        asleep: AtomicBool::new(false),
        ring,
    });
    let (inbox, inputs) = Inbox::with_bell(bell.clone());
    Ok((inbox, Mailbox { inputs, bell, hear }))
}

/// The wall-clock plant: the inbox, the network sensors' intakes, a clock, and the sink that
/// wheel speeds go to.
pub struct RealTime<S: WheelSink> {
    clock: LocalClock,
    mailbox: Mailbox,
    /// A sender of our own, so the inbox never reads as closed while we wait on it.
    _keep: Inbox,
    listeners: Vec<Listener>,
    /// Which listeners' sockets the last sleep found readable (kept, so a wait allocates
    /// nothing for it).
    readable: Vec<bool>,
    sink: S,
    loader: Option<Loader<S>>,
}

impl<S: WheelSink> RealTime<S> {
    /// A plant whose clock is `clock`, waiting on `mailbox` (made with [`inbox`] alongside
    /// `sender`), sending wheel speeds to `sink`.
    pub fn new(clock: LocalClock, sender: Inbox, mailbox: Mailbox, sink: S) -> RealTime<S> {
        RealTime {
            clock,
            mailbox,
            _keep: sender,
            listeners: Vec::new(),
            readable: Vec::new(),
            sink,
            loader: None,
        }
    }

    /// The same plant, able to take another application through `loader`.
    pub fn with_loader(mut self, loader: Loader<S>) -> RealTime<S> {
        self.loader = Some(loader);
        self
    }

    /// Reads `listener`'s socket from now on, in every wait.
    pub fn listen(&mut self, listener: Listener) {
        self.listeners.push(listener);
    }

    /// The intakes it reads.
    pub fn listeners(&self) -> &[Listener] {
        &self.listeners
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
        self.mailbox.inputs.try_iter().collect()
    }

    /// Sleeps in one `ppoll` on the doorbell and every socket, at most `timeout`; notes in
    /// `readable` which sockets are worth reading. An input put in the channel before the
    /// doorbell was armed is found by the second look at the channel, and no sleep happens.
    fn sleep(&mut self, timeout: Duration, inputs: &mut Vec<Input>) {
        self.readable.clear();
        let bell = &self.mailbox.bell;
        let armed = !timeout.is_zero();
        if armed {
            bell.asleep.store(true, Ordering::SeqCst);
            fence(Ordering::SeqCst);
            let before = inputs.len();
            inputs.extend(self.mailbox.inputs.try_iter());
            if inputs.len() > before {
                bell.asleep.store(false, Ordering::SeqCst);
                self.readable.resize(self.listeners.len(), true);
                return;
            }
        }
        let mut fds = Vec::with_capacity(1 + self.listeners.len());
        fds.push(PollFd::new(self.mailbox.hear.as_fd(), PollFlags::POLLIN));
        for l in &self.listeners {
            fds.push(PollFd::new(l.intake.socket().as_fd(), PollFlags::POLLIN));
        }
        // Interrupted by a signal (Ctrl-C's handler runs on a thread of its own, but another
        // may land here): the wait ends early, which the contract allows. So does a wait for
        // "never" (`Duration::MAX`, no behaviour due), cut to a day that the system's timeout
        // can hold.
        if let Err(e) = poll(&mut fds, timeout.min(LONGEST_SLEEP)) {
            // No known cause with these descriptors; should one come back at every call, a
            // short sleep keeps the loop from spinning.
            if e != nix::errno::Errno::EINTR {
                std::thread::sleep(timeout.min(Duration::from_millis(1)));
            }
        }
        let ready = |f: &PollFd| f.revents().is_some_and(|r| !r.is_empty());
        let rung = ready(&fds[0]);
        self.readable.extend(fds[1..].iter().map(ready));
        drop(fds);
        if armed {
            bell.asleep.store(false, Ordering::SeqCst);
        }
        if rung {
            let mut buf = [0u8; 64];
            while self.mailbox.hear.recv(&mut buf).is_ok() {}
        }
    }
}

/// `ppoll`, whose timeout is exact to the microsecond where the system has it; `poll`, whose
/// timeout is whole milliseconds (rounded up, so a wait never ends before its deadline),
/// elsewhere.
#[cfg(any(target_os = "linux", target_os = "android", target_os = "freebsd"))]
fn poll(fds: &mut [PollFd], timeout: Duration) -> nix::Result<nix::libc::c_int> {
    nix::poll::ppoll(
        fds,
        Some(nix::sys::time::TimeSpec::from_duration(timeout)),
        None,
    )
}

#[cfg(not(any(target_os = "linux", target_os = "android", target_os = "freebsd")))]
fn poll(fds: &mut [PollFd], timeout: Duration) -> nix::Result<nix::libc::c_int> {
    let ms = timeout.as_micros().div_ceil(1000).min(i32::MAX as u128) as i32;
    nix::poll::poll(
        fds,
        nix::poll::PollTimeout::try_from(ms).unwrap_or(nix::poll::PollTimeout::MAX),
    )
}

impl<S: WheelSink> Plant for RealTime<S> {
    fn now(&self) -> Duration {
        self.clock.now()
    }

    fn wait(&mut self, deadline: Duration, inputs: &mut Vec<Input>) {
        let now = self.now();
        // A source's counters are due too: refused datagrams are told within
        // `COUNTERS_EVERY` even when nothing follows them.
        let until = self
            .listeners
            .iter()
            .filter_map(|l| l.intake.counters_due())
            .fold(deadline, Duration::min);
        self.sleep(until.saturating_sub(now), inputs);
        for (l, &ready) in self.listeners.iter_mut().zip(&self.readable) {
            if ready {
                for _ in 0..READS_PER_WAIT {
                    match l.intake.read(&self.clock) {
                        Ok(Some(d)) => l.inputs(d, inputs),
                        Ok(None) => {}
                        // Nothing more (`WouldBlock`), or an error the socket reports once
                        // (an ICMP "port unreachable"): the next wait polls again.
                        Err(_) => break,
                    }
                }
            }
            if let Some(d) = l.intake.idle(self.clock.now()) {
                l.inputs(d, inputs);
            }
        }
        inputs.extend(self.mailbox.inputs.try_iter());
    }

    fn sink(&mut self) -> &mut dyn WheelSink {
        &mut self.sink
    }

    fn can_load(&self) -> bool {
        self.loader.is_some()
    }

    fn load(&mut self, app: &Application, generation: Generation) -> Vec<String> {
        let Some(load) = self.loader.as_mut() else {
            return Vec::new();
        };
        // The old sockets close first, so that the new file can bind the same ports.
        self.listeners.clear();
        let loaded = load(&mut self.sink, app, generation);
        self.listeners = loaded.listeners;
        loaded.problems
    }
}
