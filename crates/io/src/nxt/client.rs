//! The `NXTController`'s thread: every period, one speeds frame to the communication server
//! with the latest wheel speeds of each of its robots; reconnects with backoff.
//!
//! Freshness: a robot's command goes out only if it was put after the connection came up
//! (its `Latest::seq` is newer than the newest at that moment), so a reconnect never replays
//! what was decided while the link was down. Those commands, and every command new since the
//! last period while disconnected, count in `Health::dropped`.

use super::proto::{self, Decoder, Event, Frame, RobotSpeeds};
use super::words;
use crate::actuate::{ControllerThread, Health, Latest, Slots};
use crate::LocalClock;
use easyrobots_core::model::{Controller, ControllerKind, MacAddress};
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

/// The first wait before reconnecting; it doubles on each failure up to [`BACKOFF_MAX`] and
/// starts again once a frame has gone out on a connection.
pub const BACKOFF_FIRST: Duration = Duration::from_millis(50);
/// The longest wait between two attempts: half a second, so a restarted bridge is found within
/// a second of coming back, at two failed connects a second against a dead one.
pub const BACKOFF_MAX: Duration = Duration::from_millis(500);
/// How long a TCP connect may take.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(1);
/// How long the bridge's hello may take, and a frame's write.
pub const IO_TIMEOUT: Duration = Duration::from_millis(500);
/// Health is reported at least this often while something changes.
const REPORT_EVERY: Duration = Duration::from_millis(100);

/// Starts the thread of an `NXTController` that drives `robots` (slot order). Fails only if
/// `controller` is not an NXT one or no thread can be made; an unreachable server is the
/// thread's business (it reports it in its health and retries).
pub fn spawn(
    controller: &Controller,
    robots: Vec<MacAddress>,
    slots: Slots,
    clock: LocalClock,
    report: Box<dyn FnMut(Health) -> bool + Send>,
) -> io::Result<ControllerThread> {
    // More kinds of controller are coming (GrSimController): refuse them, do not break.
    #[allow(unreachable_patterns)]
    let (host, port, period) = match &controller.kind {
        ControllerKind::Nxt { host, port, period } => (host, port, period),
        _ => {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("controller {:?} is not an NXTController", controller.id),
            ))
        }
    };
    let client = Client {
        host: host.clone(),
        port: *port,
        period: (*period).max(Duration::from_millis(1)),
        robots,
        slots: slots.clone(),
        clock,
        report,
        health: Health::default(),
        reported: None,
        reported_at: None,
    };
    let thread = std::thread::Builder::new()
        .name(format!("nxt-{}", controller.id))
        .spawn(move || client.run())?;
    Ok(ControllerThread::new(slots, thread))
}

struct Connection {
    stream: TcpStream,
    decoder: Decoder,
    /// Commands with a `seq` up to this were put before the connection came up.
    fresh_after: u64,
    seq: u32,
}

struct Client {
    host: String,
    port: u16,
    period: Duration,
    robots: Vec<MacAddress>,
    slots: Slots,
    clock: LocalClock,
    report: Box<dyn FnMut(Health) -> bool + Send>,
    health: Health,
    reported: Option<Health>,
    reported_at: Option<Instant>,
}

impl Client {
    fn server(&self) -> String {
        format!("{}:{}", self.host, self.port)
    }

    fn run(mut self) {
        let mut conn: Option<Connection> = None;
        let mut backoff = BACKOFF_FIRST;
        let mut next_attempt = Instant::now();
        let mut next_tick = Instant::now();
        let mut seen = vec![0u64; self.robots.len()];
        loop {
            let wake = if conn.is_some() {
                next_tick
            } else {
                next_tick.min(next_attempt)
            };
            let closed = self.wait_until(wake);
            let now = Instant::now();
            let mut changed = false;
            if conn.is_none() && now >= next_attempt && !closed {
                match self.connect() {
                    Ok(c) => {
                        self.health.connected = true;
                        self.health.connects += 1;
                        self.health.last_error = None;
                        conn = Some(c);
                    }
                    Err(e) => {
                        self.health.last_error = Some(e);
                        next_attempt = Instant::now() + backoff;
                        backoff = (backoff * 2).min(BACKOFF_MAX);
                    }
                }
                changed = true;
            }
            let latest = self.slots.latest();
            if now >= next_tick || closed {
                let mut unsent = 0;
                if let Some(c) = conn.as_mut() {
                    match self.send(c, &latest, &seen) {
                        Ok(dropped) => {
                            unsent = dropped;
                            // Reset only once a frame went out: a bridge that accepts and
                            // then refuses (full, another version) is retried ever slower.
                            backoff = BACKOFF_FIRST;
                        }
                        Err(e) => {
                            self.health.last_error = Some(e);
                            self.health.connected = false;
                            conn = None;
                            next_attempt = Instant::now() + backoff;
                            backoff = (backoff * 2).min(BACKOFF_MAX);
                            changed = true;
                        }
                    }
                }
                if conn.is_none() {
                    unsent = latest
                        .iter()
                        .zip(&seen)
                        .filter(|(l, s)| l.as_ref().is_some_and(|l| l.seq > **s))
                        .count() as u64;
                }
                self.health.dropped += unsent;
                for (s, l) in seen.iter_mut().zip(&latest) {
                    if let Some(l) = l {
                        *s = l.seq;
                    }
                }
                next_tick += self.period;
                if next_tick < now {
                    // Late (a slow connect): no burst to catch up.
                    next_tick = now + self.period;
                }
            }
            if !self.report(changed) || closed {
                return;
            }
        }
    }

    /// Waits until `deadline` or until the slots are closed; true when closed.
    fn wait_until(&self, deadline: Instant) -> bool {
        loop {
            let now = Instant::now();
            if now >= deadline {
                return self.slots.is_closed();
            }
            // A `seen` no seq reaches: only a close or the timeout ends the wait.
            let (_, _, closed) = self.slots.wait_newer(u64::MAX, deadline - now);
            if closed {
                return true;
            }
        }
    }

    /// Reports health when it changed in kind (`changed`), or at most every 100 ms when only
    /// counters moved. False: the driver is gone.
    fn report(&mut self, changed: bool) -> bool {
        let now = Instant::now();
        let due = self
            .reported_at
            .is_none_or(|t| now.duration_since(t) >= REPORT_EVERY);
        if self.reported.as_ref() == Some(&self.health) || !(changed || due) {
            return true;
        }
        self.reported = Some(self.health.clone());
        self.reported_at = Some(now);
        (self.report)(self.health.clone())
    }

    fn connect(&mut self) -> Result<Connection, String> {
        let server = self.server();
        let addrs: Vec<SocketAddr> = (self.host.as_str(), self.port)
            .to_socket_addrs()
            .map_err(|e| format!("resolving {}: {}", self.host, words(&e)))?
            .collect();
        let mut last = format!("resolving {}: no address", self.host);
        let mut stream = None;
        for a in addrs {
            match TcpStream::connect_timeout(&a, CONNECT_TIMEOUT) {
                Ok(s) => {
                    stream = Some(s);
                    break;
                }
                Err(e) => last = format!("connecting to {server}: {}", words(&e)),
            }
        }
        let mut stream = stream.ok_or(last)?;
        let fail = |what: &str, e: io::Error| format!("{what} {server}: {}", words(&e));
        let _ = stream.set_nodelay(true);
        stream
            .set_write_timeout(Some(IO_TIMEOUT))
            .and_then(|()| stream.set_read_timeout(Some(IO_TIMEOUT)))
            .map_err(|e| fail("setting up", e))?;
        stream
            .write_all(&proto::hello())
            .map_err(|e| fail("sending the hello to", e))?;
        let mut decoder = Decoder::new();
        let deadline = Instant::now() + IO_TIMEOUT;
        let mut buf = [0u8; 256];
        // Bounded: each read waits at most IO_TIMEOUT, and the loop ends at the deadline.
        let version = loop {
            match decoder.next_event() {
                Ok(Some(Event::Hello(v))) => break v,
                // The decoder yields the hello before any frame.
                Ok(Some(Event::Frame(_))) => return Err(format!("{server} sent no hello")),
                Ok(None) => {}
                Err(e) => return Err(format!("{server}: {e}")),
            }
            if Instant::now() >= deadline {
                return Err(format!("{server} sent no hello within 500 ms"));
            }
            match stream.read(&mut buf) {
                Ok(0) => return Err(format!("{server} closed the connection during the hello")),
                Ok(n) => decoder.push(&buf[..n]),
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    return Err(format!("{server} sent no hello within 500 ms"))
                }
                Err(e) => return Err(fail("waiting for the hello of", e)),
            }
        };
        if version != proto::VERSION {
            // Its error frame, if it sent one, says the same from its side.
            return Err(format!(
                "{server} speaks NXT bridge protocol version {version}; this program speaks {}",
                proto::VERSION
            ));
        }
        let fresh_after = self
            .slots
            .latest()
            .iter()
            .flatten()
            .map(|l| l.seq)
            .max()
            .unwrap_or(0);
        Ok(Connection {
            stream,
            decoder,
            fresh_after,
            seq: 0,
        })
    }

    /// Sends one frame of the fresh commands; returns how many new commands were too old to
    /// send. An error, in words, means the connection is gone.
    fn send(
        &mut self,
        c: &mut Connection,
        latest: &[Option<Latest>],
        seen: &[u64],
    ) -> Result<u64, String> {
        let server = self.server();
        self.poll(c)?;
        let mut robots = Vec::with_capacity(latest.len());
        let mut stale = 0;
        for ((mac, l), &seen) in self.robots.iter().zip(latest).zip(seen) {
            match l {
                Some(l) if l.seq > c.fresh_after => robots.push(RobotSpeeds {
                    mac: *mac,
                    wheels: l.command.limited.iter().map(|&w| w as f32).collect(),
                }),
                // Put before the connection: never sent; counted once, when new.
                Some(l) if l.seq > seen => stale += 1,
                _ => {}
            }
        }
        let now = self.clock.now();
        let mut out = Vec::with_capacity(64);
        Frame::Speeds {
            seq: c.seq,
            time_us: now.as_micros() as u64,
            robots,
        }
        .encode(&mut out);
        c.stream
            .write_all(&out)
            .map_err(|e| format!("sending to {server}: {}", words(&e)))?;
        c.seq = c.seq.wrapping_add(1);
        self.health.sent += 1;
        self.health.last_sent = Some(now);
        Ok(stale)
    }

    /// Reads what the bridge sent without waiting: an error frame or the end of the stream
    /// ends the connection.
    fn poll(&mut self, c: &mut Connection) -> Result<(), String> {
        let server = self.server();
        c.stream
            .set_nonblocking(true)
            .map_err(|e| format!("{server}: {}", words(&e)))?;
        let mut buf = [0u8; 1024];
        let mut result = Ok(());
        // Bounded: the bridge sends nothing but an error frame before closing.
        for _ in 0..16 {
            match c.stream.read(&mut buf) {
                Ok(0) => {
                    result = Err(format!("{server} closed the connection"));
                    break;
                }
                Ok(n) => c.decoder.push(&buf[..n]),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    result = Err(format!("reading from {server}: {}", words(&e)));
                    break;
                }
            }
        }
        loop {
            match c.decoder.next_event() {
                Ok(None) => break,
                Ok(Some(Event::Frame(Frame::Error(m)))) => {
                    result = Err(format!("{server}: the bridge says: {m}"));
                    break;
                }
                Ok(Some(_)) => {}
                Err(e) => {
                    result = Err(format!("{server}: {e}"));
                    break;
                }
            }
        }
        let _ = c.stream.set_nonblocking(false);
        result
    }
}
