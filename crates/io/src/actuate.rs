//! Wheel speeds out of the control thread: the port between the driver's sink and each physical
//! controller's own I/O thread.
//!
//! The control thread never talks to a network or a serial line. Its sink (the [`Router`])
//! writes each robot's latest command into its controller's [`Slots`] — a latest-value slot per
//! robot, so a slow link drops old commands instead of queueing them — and, after each batch
//! the runtime makes at one instant, wakes the controllers that got something new. Each
//! controller's thread waits on its slots, sends what is latest its own way (a TCP frame per
//! period, a datagram per team per tick), and reports its [`Health`] through a closure, which
//! `run` puts on the driver's inbox. The slots' mutex is held only to copy a few numbers, by
//! either side, so a controller stuck in a write can neither delay a tick nor another
//! controller.
//!
//! A controller whose send cannot block — a datagram on a non-blocking socket — may also give
//! its slots a [`FastPath`]: the wake-up after a batch then sends the batch from the control
//! thread itself, saving the hop to the controller's thread (a thread wake-up, the largest
//! part of the command latency; docs/PERFORMANCE.md). The controller's thread still owns the
//! link: it opens it, reads what comes back, reports health, and takes the batch whenever the
//! fast path declines (the link is busy, down or not yet open).
//!
//! Closing the slots ([`Slots::close`]) asks the thread to send what is latest one last time —
//! at the end of a run, zeros — and to end.

use std::sync::{Arc, Condvar, Mutex, OnceLock, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use easyrobots_core::kinematics::WheelCommand;
use easyrobots_core::model::EntityHandle;
use easyrobots_runtime::WheelSink;

/// A robot's latest command as its controller sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Latest {
    /// The command: `limited` are the wheel speeds to apply (rad/s, the robot's wheel order;
    /// empty for a holonomic robot), `body` the body twist (forward, left, counter-clockwise).
    pub command: WheelCommand,
    /// When the control thread sent it (driver clock).
    pub at: Duration,
    /// Counts every command put in these slots, so a controller can tell new from seen.
    pub seq: u64,
}

#[derive(Debug, Default)]
struct State {
    latest: Vec<Option<Latest>>,
    /// Commands put so far (the newest `Latest::seq`).
    seq: u64,
    /// The `seq` of the last batch (sent by the fast path or woken): `wake` acts only when
    /// something is new.
    sent: u64,
    /// The `seq` at the last wake-up of the thread.
    woken: u64,
    closed: bool,
}

/// A controller's way to send a batch from the control thread, for links whose send cannot
/// block (see the module's documentation).
pub trait FastPath: Send + Sync {
    /// Sends `latest` (every robot's latest command, in slot order) now if that can be done
    /// without waiting for anything; returns false, having sent nothing, if not (the link is
    /// busy with its thread, down, or not open yet): the thread is woken to send instead.
    fn try_send(&self, latest: &[Option<Latest>]) -> bool;
}

struct Shared {
    state: Mutex<State>,
    wakeup: Condvar,
    fast: OnceLock<Box<dyn FastPath>>,
}

/// One controller's latest-value slots, one per robot it drives, shared by the control
/// thread (which puts) and the controller's thread (which waits and takes copies).
#[derive(Clone)]
pub struct Slots(Arc<Shared>);

impl std::fmt::Debug for Slots {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Slots")
            .field("state", &*self.lock())
            .field("fast_path", &self.0.fast.get().is_some())
            .finish()
    }
}

impl Slots {
    /// Slots for `robots` robots, all empty.
    pub fn new(robots: usize) -> Slots {
        let state = State {
            latest: vec![None; robots],
            ..State::default()
        };
        Slots(Arc::new(Shared {
            state: Mutex::new(state),
            wakeup: Condvar::new(),
            fast: OnceLock::new(),
        }))
    }

    /// Gives these slots a fast path (at most one; a second is refused and returned).
    pub fn set_fast_path(&self, fast: Box<dyn FastPath>) -> Result<(), Box<dyn FastPath>> {
        self.0.fast.set(fast)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.0.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Control thread: replaces robot `index`'s command. Wakes nobody; [`wake`](Slots::wake)
    /// does, once per batch. An index beyond the robots is ignored.
    pub fn put(&self, index: usize, command: &WheelCommand, at: Duration) {
        let mut s = self.lock();
        s.seq += 1;
        let seq = s.seq;
        if let Some(slot) = s.latest.get_mut(index) {
            *slot = Some(Latest {
                command: command.clone(),
                at,
                seq,
            });
        }
    }

    /// Control thread: if anything was put since the last batch, sends it through the fast
    /// path if there is one and it takes it, and otherwise wakes the controller's thread.
    pub fn wake(&self) {
        let mut s = self.lock();
        if s.seq == s.sent {
            return;
        }
        s.sent = s.seq;
        if let Some(fast) = self.0.fast.get() {
            if fast.try_send(&s.latest) {
                return;
            }
        }
        s.woken = s.seq;
        self.0.wakeup.notify_all();
    }

    /// Asks the controller's thread to send what is latest once more and end.
    pub fn close(&self) {
        self.lock().closed = true;
        self.0.wakeup.notify_all();
    }

    /// Controller thread: waits until something newer than `seen` (a `seq`) was put and woken,
    /// the slots are closed, or `timeout` passes; then returns the newest `seq`, a copy of
    /// every robot's latest command, and whether the slots are closed.
    pub fn wait_newer(&self, seen: u64, timeout: Duration) -> (u64, Vec<Option<Latest>>, bool) {
        let guard = self.lock();
        let (s, _) = self
            .0
            .wakeup
            .wait_timeout_while(guard, timeout, |s| !s.closed && s.woken <= seen)
            .unwrap_or_else(PoisonError::into_inner);
        (s.woken, s.latest.clone(), s.closed)
    }

    /// A copy of every robot's latest command, without waiting.
    pub fn latest(&self) -> Vec<Option<Latest>> {
        self.lock().latest.clone()
    }

    /// Whether [`close`](Slots::close) was called.
    pub fn is_closed(&self) -> bool {
        self.lock().closed
    }
}

/// A controller's health, as its thread reports it: the driver's type, so a report goes on
/// the inbox as it is.
pub use easyrobots_runtime::driver::ControllerHealth as Health;

/// A controller's running I/O thread. Dropping it closes the slots (the thread sends what is
/// latest once more) and joins the thread.
pub struct ControllerThread {
    slots: Slots,
    thread: Option<JoinHandle<()>>,
}

impl ControllerThread {
    /// Owns `thread`, which waits on `slots`.
    pub fn new(slots: Slots, thread: JoinHandle<()>) -> Self {
        ControllerThread {
            slots,
            thread: Some(thread),
        }
    }
}

impl ControllerThread {
    /// Whether the thread has ended (the driver went away, or the slots were closed).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }
}

impl Drop for ControllerThread {
    fn drop(&mut self) {
        self.slots.close();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Where the router sends a robot's commands: its controller and its index there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Route {
    /// Index into the router's controllers.
    pub controller: usize,
    /// The robot's index in that controller's slots.
    pub index: usize,
}

/// The driver's sink in a real run: each robot's commands into its controller's slots.
/// Robots without a route (no `physicalRobot`, or a controller not running) are counted.
#[derive(Debug, Default)]
pub struct Router {
    routes: Vec<Option<Route>>,
    controllers: Vec<Slots>,
    unrouted: u64,
}

impl Router {
    /// A router over `controllers`; `routes[entity index]` says where each robot goes.
    pub fn new(controllers: Vec<Slots>, routes: Vec<Option<Route>>) -> Router {
        Router {
            routes,
            controllers,
            unrouted: 0,
        }
    }

    /// Commands that went to no controller.
    pub fn unrouted(&self) -> u64 {
        self.unrouted
    }

    /// Closes every controller's slots (the end of a run: each sends its latest, zeros, once
    /// more and ends).
    pub fn close(&self) {
        for c in &self.controllers {
            c.close();
        }
    }
}

impl WheelSink for Router {
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, now: Duration) {
        match self.routes.get(robot.index()).copied().flatten() {
            Some(r) => self.controllers[r.controller].put(r.index, command, now),
            None => self.unrouted += 1,
        }
    }

    fn flush(&mut self, _now: Duration) {
        for c in &self.controllers {
            c.wake();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use easyrobots_core::Twist;

    fn command(v: f64) -> WheelCommand {
        WheelCommand {
            body: Twist::new(v, 0.0, 0.0),
            wheels: [v, -v, 0.0].into_iter().collect(),
            limited: [v, -v, 0.0].into_iter().collect(),
            scale: 1.0,
        }
    }

    #[test]
    fn a_controller_sees_only_the_latest_command_of_each_robot_once_woken() {
        let slots = Slots::new(2);
        slots.put(0, &command(1.0), Duration::from_millis(1));
        slots.put(0, &command(2.0), Duration::from_millis(2));
        // Not woken yet: a wait times out and sees nothing new.
        let (seq, _, closed) = slots.wait_newer(0, Duration::from_millis(1));
        assert_eq!((seq, closed), (0, false));
        slots.wake();
        let (seq, latest, _) = slots.wait_newer(0, Duration::from_secs(5));
        assert_eq!(seq, 2);
        let l = latest[0].as_ref().unwrap();
        assert_eq!(
            (l.command.body.vx, l.at, l.seq),
            (2.0, Duration::from_millis(2), 2)
        );
        assert!(latest[1].is_none());
        // Nothing new since: waking again wakes nobody.
        slots.wake();
        let (seq, _, _) = slots.wait_newer(2, Duration::from_millis(1));
        assert_eq!(seq, 2);
    }

    #[test]
    fn a_waiting_controller_wakes_on_a_batch_from_another_thread_and_on_close() {
        let slots = Slots::new(1);
        let waiter = {
            let slots = slots.clone();
            std::thread::spawn(move || {
                let (seq, latest, closed) = slots.wait_newer(0, Duration::from_secs(60));
                let (_, _, closed_after) = slots.wait_newer(seq, Duration::from_secs(60));
                (
                    seq,
                    latest[0].clone().map(|l| l.command.body.vx),
                    closed,
                    closed_after,
                )
            })
        };
        std::thread::sleep(Duration::from_millis(20));
        slots.put(0, &command(0.5), Duration::ZERO);
        slots.wake();
        std::thread::sleep(Duration::from_millis(20));
        slots.close();
        let (seq, vx, closed, closed_after) = waiter.join().unwrap();
        assert_eq!((seq, vx, closed, closed_after), (1, Some(0.5), false, true));
    }

    /// A fast path that takes batches while `open`, recording the first robot's speed.
    struct Recorder {
        open: std::sync::atomic::AtomicBool,
        got: Mutex<Vec<f64>>,
    }

    impl FastPath for Arc<Recorder> {
        fn try_send(&self, latest: &[Option<Latest>]) -> bool {
            if !self.open.load(std::sync::atomic::Ordering::SeqCst) {
                return false;
            }
            let vx = latest[0].as_ref().map_or(f64::NAN, |l| l.command.body.vx);
            self.got.lock().unwrap().push(vx);
            true
        }
    }

    #[test]
    fn a_fast_path_that_takes_a_batch_wakes_nobody_and_one_that_declines_wakes_the_thread() {
        let slots = Slots::new(1);
        let fast = Arc::new(Recorder {
            open: true.into(),
            got: Mutex::new(Vec::new()),
        });
        assert!(slots.set_fast_path(Box::new(Arc::clone(&fast))).is_ok());
        assert!(slots.set_fast_path(Box::new(Arc::clone(&fast))).is_err());
        slots.put(0, &command(1.0), Duration::ZERO);
        slots.wake();
        slots.wake(); // nothing new: not sent again
        assert_eq!(*fast.got.lock().unwrap(), [1.0]);
        let (seq, _, _) = slots.wait_newer(0, Duration::from_millis(1));
        assert_eq!(seq, 0, "the thread was not woken");
        // Declined: the thread is woken for the batch, with the latest command.
        fast.open.store(false, std::sync::atomic::Ordering::SeqCst);
        slots.put(0, &command(2.0), Duration::ZERO);
        slots.wake();
        let (seq, latest, _) = slots.wait_newer(0, Duration::from_secs(5));
        assert_eq!(seq, 2);
        assert_eq!(latest[0].as_ref().unwrap().command.body.vx, 2.0);
        assert_eq!(*fast.got.lock().unwrap(), [1.0]);
    }

    #[test]
    fn the_router_routes_by_entity_and_counts_what_has_nowhere_to_go() {
        let (a, b) = (Slots::new(1), Slots::new(2));
        let mut router = Router::new(
            vec![a.clone(), b.clone()],
            vec![
                Some(Route {
                    controller: 1,
                    index: 1,
                }),
                None,
                Some(Route {
                    controller: 0,
                    index: 0,
                }),
            ],
        );
        router.send(EntityHandle::from_index(0), &command(1.0), Duration::ZERO);
        router.send(EntityHandle::from_index(1), &command(9.0), Duration::ZERO);
        router.send(EntityHandle::from_index(2), &command(3.0), Duration::ZERO);
        router.send(EntityHandle::from_index(7), &command(9.0), Duration::ZERO);
        router.flush(Duration::ZERO);
        assert_eq!(router.unrouted(), 2);
        assert_eq!(b.latest()[1].as_ref().unwrap().command.body.vx, 1.0);
        assert!(b.latest()[0].is_none());
        assert_eq!(a.latest()[0].as_ref().unwrap().command.body.vx, 3.0);
        router.close();
        assert!(a.is_closed() && b.is_closed());
    }
}
