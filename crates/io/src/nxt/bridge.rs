//! The communication server (`easyrobots nxt-bridge`): NXTController clients in over TCP,
//! SETOUTPUTSTATE telegrams out over each brick's serial device.
//!
//! Threads: one accepts clients; one per client reads its frames and puts each robot's speeds
//! in that robot's latest-value cell; one per robot owns its device, writes what is latest,
//! stops the robot when its frames stop, and reopens the device when it fails. So a client
//! that stalls, or a brick whose Bluetooth link hangs, holds up nobody else. Several clients
//! may drive the same robot: the latest frame wins; a client that leaves stops only the robots
//! whose latest command was its own.
//!
//! Slots: at most [`MAX_CLIENTS`] at once, and a slot is held only by a client that keeps
//! talking. One that sends no hello within [`HELLO_TIMEOUT`], or no frame for
//! [`BridgeConfig::idle`] (a real controller sends one every period, even with nothing fresh),
//! is closed; and a new connection from the host of a *stale* connection (silent for longer than
//! the robots' timeout, so its robots are stopped already) replaces it at once. The protocol
//! names no controller, so "the same controller" is "the same host": a peer cannot kick a
//! controller of another host, nor a live one of its own (docs/protocols.md says why).

use super::motor::{stop_packets, BridgeRobot};
use super::proto::{self, Decoder, Event, Frame, ProtoError};
use super::{serial, words};
use easyrobots_core::model::MacAddress;
use std::collections::HashSet;
use std::fs::File;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The default time without frames after which a robot is stopped.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_millis(300);
/// Most clients at once; one more is sent an error frame and closed.
pub const MAX_CLIENTS: usize = 16;
/// How long a client has to send its hello.
pub const HELLO_TIMEOUT: Duration = Duration::from_secs(2);
/// The default time a client may go without sending a frame (after its hello, or between two
/// frames) before it is closed: far longer than any controller's period (20 Hz by default).
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(2);
/// How often blocked threads look at the stop flag: the bound on how long a shutdown takes,
/// beyond a device write ([`serial::WRITE_TIMEOUT`]).
const POLL: Duration = Duration::from_millis(50);
/// Reopening a failed device: first after this, doubling up to [`REOPEN_MAX`].
const REOPEN_FIRST: Duration = Duration::from_millis(50);
const REOPEN_MAX: Duration = Duration::from_secs(1);

/// What the bridge serves.
#[derive(Debug, Clone)]
pub struct BridgeConfig {
    /// The bricks, each with its device and motor model.
    pub robots: Vec<BridgeRobot>,
    /// A robot whose frames stop for this long is stopped. A connection silent for longer is
    /// stale: a new connection from its host replaces it.
    pub timeout: Duration,
    /// A client that sends no frame for this long is closed ([`IDLE_TIMEOUT`] by default), so
    /// that connections which only hold a slot do not lock the controllers out.
    pub idle: Duration,
}

/// Where the bridge says what happens (a connection, a stop, a device error): one line each.
pub type Log = Arc<dyn Fn(String) + Send + Sync>;

#[derive(Debug)]
struct Command {
    wheels: Vec<f32>,
    client: u64,
    at: Instant,
}

#[derive(Debug, Default)]
struct CellState {
    /// The latest command; `None` once its client has left.
    latest: Option<Command>,
    /// Counts changes of `latest`.
    generation: u64,
    shutdown: bool,
}

/// One robot's latest command, between the client threads and the robot's device thread.
#[derive(Debug, Default)]
struct Cell {
    state: Mutex<CellState>,
    changed: Condvar,
}

impl Cell {
    fn lock(&self) -> std::sync::MutexGuard<'_, CellState> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn put(&self, client: u64, wheels: Vec<f32>) {
        let mut s = self.lock();
        s.latest = Some(Command {
            wheels,
            client,
            at: Instant::now(),
        });
        s.generation += 1;
        self.changed.notify_all();
    }

    /// Forgets the latest command if it is `client`'s: the robot stops.
    fn release(&self, client: u64) {
        let mut s = self.lock();
        if s.latest.as_ref().is_some_and(|c| c.client == client) {
            s.latest = None;
            s.generation += 1;
            self.changed.notify_all();
        }
    }
}

/// What the acceptor knows of a client's connection, shared with its thread.
struct Peer {
    addr: SocketAddr,
    /// When it last sent something: accepted, its hello, or a frame.
    heard: Mutex<Instant>,
    /// Set by the acceptor: a new connection from the same host replaces this one.
    replaced: AtomicBool,
}

impl Peer {
    fn heard(&self) -> Instant {
        *self.heard.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn hear(&self) {
        *self.heard.lock().unwrap_or_else(PoisonError::into_inner) = Instant::now();
    }
}

struct Shared {
    robots: Vec<BridgeRobot>,
    cells: Vec<Cell>,
    timeout: Duration,
    idle: Duration,
    stop: AtomicBool,
    clients: AtomicU64,
    log: Log,
}

impl Shared {
    fn robot(&self, mac: MacAddress) -> Option<usize> {
        self.robots.iter().position(|r| r.mac == mac)
    }
}

/// A running bridge. Dropping it (or [`Bridge::shutdown`]) stops every robot and joins the
/// threads.
pub struct Bridge {
    shared: Arc<Shared>,
    addr: SocketAddr,
    acceptor: Option<JoinHandle<()>>,
    devices: Vec<JoinHandle<()>>,
}

impl Bridge {
    /// Serves `config` on `listener`. Each robot's device is opened by its own thread (and
    /// reopened when it fails), so a missing device is logged, not an error here.
    pub fn start(listener: TcpListener, config: BridgeConfig, log: Log) -> io::Result<Bridge> {
        let addr = listener.local_addr()?;
        listener.set_nonblocking(true)?;
        let cells = config.robots.iter().map(|_| Cell::default()).collect();
        let shared = Arc::new(Shared {
            robots: config.robots,
            cells,
            timeout: config.timeout,
            idle: config.idle,
            stop: AtomicBool::new(false),
            clients: AtomicU64::new(0),
            log,
        });
        let mut devices = Vec::new();
        for i in 0..shared.robots.len() {
            let s = shared.clone();
            devices.push(
                std::thread::Builder::new()
                    .name(format!("nxt-device-{i}"))
                    .spawn(move || device(&s, i))?,
            );
        }
        let s = shared.clone();
        let acceptor = std::thread::Builder::new()
            .name("nxt-accept".into())
            .spawn(move || accept(&s, listener))?;
        Ok(Bridge {
            shared,
            addr,
            acceptor: Some(acceptor),
            devices,
        })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Clients connected now.
    pub fn clients(&self) -> u64 {
        self.shared.clients.load(Ordering::SeqCst)
    }

    /// Closes every client, stops every robot (power 0 on each output) and returns when done.
    pub fn shutdown(mut self) {
        self.stop_all();
    }

    fn stop_all(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(a) = self.acceptor.take() {
            let _ = a.join();
        }
        for c in &self.shared.cells {
            c.lock().shutdown = true;
            c.changed.notify_all();
        }
        for d in self.devices.drain(..) {
            let _ = d.join();
        }
    }
}

impl Drop for Bridge {
    fn drop(&mut self) {
        self.stop_all();
    }
}

fn accept(shared: &Arc<Shared>, listener: TcpListener) {
    let mut clients: Vec<(Arc<Peer>, JoinHandle<()>)> = Vec::new();
    let mut next_id = 0u64;
    while !shared.stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, addr)) => {
                clients.retain(|(_, c)| !c.is_finished());
                next_id += 1;
                let _ = stream.set_nonblocking(false);
                replace_stale(shared, &clients, addr);
                let live = clients
                    .iter()
                    .filter(|(p, _)| !p.replaced.load(Ordering::SeqCst))
                    .count();
                if live >= MAX_CLIENTS {
                    let mut stream = stream;
                    refuse(
                        &mut stream,
                        &format!("the bridge already serves {MAX_CLIENTS} clients"),
                    );
                    (shared.log)(format!("client {addr}: refused, {MAX_CLIENTS} already"));
                    continue;
                }
                let peer = Arc::new(Peer {
                    addr,
                    heard: Mutex::new(Instant::now()),
                    replaced: AtomicBool::new(false),
                });
                let (s, p) = (shared.clone(), peer.clone());
                let id = next_id;
                match std::thread::Builder::new()
                    .name(format!("nxt-client-{id}"))
                    .spawn(move || client(&s, stream, &p, id))
                {
                    Ok(h) => clients.push((peer, h)),
                    Err(e) => (shared.log)(format!("client {addr}: no thread for it: {e}")),
                }
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => std::thread::sleep(POLL / 2),
            Err(e) => {
                (shared.log)(format!("accepting a client: {e}"));
                std::thread::sleep(POLL);
            }
        }
    }
    for (_, c) in clients {
        let _ = c.join();
    }
}

/// A new connection from `addr` replaces the stalest connection from the same host, if one
/// has been silent for longer than the robots' timeout: most likely the same controller's
/// previous connection, left half-open by a network that dropped (no FIN ever came). Its thread
/// closes it within [`POLL`]; it no longer counts against [`MAX_CLIENTS`].
fn replace_stale(shared: &Shared, clients: &[(Arc<Peer>, JoinHandle<()>)], addr: SocketAddr) {
    let now = Instant::now();
    let stale = clients
        .iter()
        .map(|(p, _)| p)
        .filter(|p| p.addr.ip() == addr.ip() && !p.replaced.load(Ordering::SeqCst))
        .map(|p| (p, now.saturating_duration_since(p.heard())))
        .filter(|(_, silent)| *silent > shared.timeout)
        .max_by_key(|(_, silent)| *silent);
    if let Some((p, silent)) = stale {
        p.replaced.store(true, Ordering::SeqCst);
        (shared.log)(format!(
            "client {}: replaced by {addr}, a new connection from its host (it had sent nothing for {})",
            p.addr,
            easyrobots_core::text::human_duration(silent)
        ));
    }
}

/// Our hello, an error frame with `message`, and the end of the connection.
fn refuse(stream: &mut TcpStream, message: &str) {
    let mut out = proto::hello().to_vec();
    Frame::Error(message.to_owned()).encode(&mut out);
    let _ = stream.set_write_timeout(Some(POLL));
    let _ = stream.write_all(&out);
    let _ = stream.shutdown(std::net::Shutdown::Both);
}

fn client(shared: &Shared, mut stream: TcpStream, peer: &Peer, id: u64) {
    shared.clients.fetch_add(1, Ordering::SeqCst);
    let log = &shared.log;
    let addr = peer.addr;
    log(format!("client {addr}: connected"));
    let why = serve(shared, &mut stream, peer, id);
    for c in &shared.cells {
        c.release(id);
    }
    match why {
        Ok(reason) => log(format!("client {addr}: {reason}")),
        Err(message) => {
            let mut out = Vec::new();
            Frame::Error(message.clone()).encode(&mut out);
            let _ = stream.write_all(&out);
            log(format!("client {addr}: closed: {message}"));
        }
    }
    let _ = stream.shutdown(std::net::Shutdown::Both);
    shared.clients.fetch_sub(1, Ordering::SeqCst);
}

/// Reads a client until it leaves (`Ok`, why) or breaks the protocol (`Err`, the message it
/// is sent before the connection closes).
fn serve(shared: &Shared, stream: &mut TcpStream, peer: &Peer, id: u64) -> Result<String, String> {
    let addr = peer.addr;
    let _ = stream.set_nodelay(true);
    let _ = stream.set_write_timeout(Some(Duration::from_millis(500)));
    stream
        .write_all(&proto::hello())
        .map_err(|e| format!("sending the hello: {e}"))?;
    stream
        .set_read_timeout(Some(POLL))
        .map_err(|e| e.to_string())?;
    let started = Instant::now();
    // The hello, then each frame, restarts the idle clock.
    let mut last_frame = started;
    let mut decoder = Decoder::new();
    let mut hello = false;
    let mut unknown: HashSet<MacAddress> = HashSet::new();
    let mut buf = [0u8; 4096];
    loop {
        if shared.stop.load(Ordering::SeqCst) {
            return Err("the bridge is shutting down".into());
        }
        if peer.replaced.load(Ordering::SeqCst) {
            return Err("replaced by a new connection from the same host".into());
        }
        if !hello && started.elapsed() > HELLO_TIMEOUT {
            return Err(format!("no hello within {} s", HELLO_TIMEOUT.as_secs_f64()));
        }
        if hello && last_frame.elapsed() > shared.idle {
            return Err(format!(
                "no frame within {}",
                easyrobots_core::text::human_duration(shared.idle)
            ));
        }
        let n = match stream.read(&mut buf) {
            Ok(0) => return Ok("disconnected".into()),
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock
                        | io::ErrorKind::TimedOut
                        | io::ErrorKind::Interrupted
                ) =>
            {
                continue
            }
            Err(e) => return Ok(format!("disconnected: {}", words(&e))),
        };
        decoder.push(&buf[..n]);
        loop {
            match decoder.next_event() {
                Ok(None) => break,
                Ok(Some(Event::Hello(v))) if v == proto::VERSION => {
                    hello = true;
                    last_frame = Instant::now();
                    peer.hear();
                }
                Ok(Some(Event::Hello(v))) => {
                    return Err(format!(
                        "protocol version {v} is not supported: this bridge speaks version {}",
                        proto::VERSION
                    ))
                }
                Ok(Some(Event::Frame(Frame::Speeds { robots, .. }))) => {
                    last_frame = Instant::now();
                    peer.hear();
                    for r in robots {
                        match shared.robot(r.mac) {
                            Some(i) => shared.cells[i].put(id, r.wheels),
                            None => {
                                if unknown.insert(r.mac) {
                                    (shared.log)(format!(
                                        "client {addr}: speeds for {}, which this bridge does not drive (ignored)",
                                        r.mac
                                    ));
                                }
                            }
                        }
                    }
                }
                Ok(Some(Event::Frame(Frame::Error(m)))) => return Ok(format!("left: {m}")),
                Err(e @ ProtoError::NotOurs(_)) => return Err(e.to_string()),
                Err(e) => return Err(format!("a bad frame: {e}")),
            }
        }
    }
}

/// A robot's device thread: writes each new command, stops the robot when commands stop or
/// its client leaves, and reopens the device after an error.
fn device(shared: &Shared, index: usize) {
    let robot = &shared.robots[index];
    let cell = &shared.cells[index];
    let log = &shared.log;
    let name = format!("robot {} ({})", robot.mac, robot.device.display());
    let mut file: Option<File> = None;
    let mut next_open = Instant::now();
    let mut backoff = REOPEN_FIRST;
    let mut last_open_error: Option<String> = None;
    let mut written = 0u64;
    // Whether the brick may be moving: the last packets written were not a stop.
    let mut running = false;
    loop {
        let now = Instant::now();
        let mut s = cell.lock();
        // Due: the watchdog (while running) and a reopen (while closed).
        let mut wait = POLL * 2;
        if running && file.is_some() {
            if let Some(c) = &s.latest {
                wait = wait.min((c.at + shared.timeout).saturating_duration_since(now));
            }
        }
        if file.is_none() {
            wait = wait.min(next_open.saturating_duration_since(now));
        }
        if !s.shutdown && s.generation == written && !wait.is_zero() {
            s = cell
                .changed
                .wait_timeout(s, wait)
                .unwrap_or_else(PoisonError::into_inner)
                .0;
        }
        let now = Instant::now();
        let shutdown = s.shutdown;
        let generation = s.generation;
        // The packets due, if any: a fresh command, or a stop.
        let fresh = s
            .latest
            .as_ref()
            .filter(|c| now.duration_since(c.at) < shared.timeout);
        let (packets, stop_reason) = match fresh {
            _ if shutdown => (Some(stop_packets()), Some("the bridge is exiting")),
            Some(c) if generation != written => (Some(robot.motor.packets(&c.wheels)), None),
            Some(_) => (None, None),
            None if running => (
                Some(stop_packets()),
                Some(if s.latest.is_none() {
                    "its client left"
                } else {
                    "no frame within the timeout"
                }),
            ),
            None => (None, None),
        };
        drop(s);

        if file.is_none() && (now >= next_open || shutdown) {
            match serial::open(&robot.device) {
                Ok(mut f) => {
                    // A brick left running (by a bridge killed before it could stop it) is
                    // stopped before anything else.
                    match serial::write_all(&mut f, &stop_packets()) {
                        Ok(()) => {
                            log(format!("{name}: device open"));
                            file = Some(f);
                            backoff = REOPEN_FIRST;
                            last_open_error = None;
                            running = false;
                        }
                        Err(e) => {
                            log(format!(
                                "{name}: writing to the device: {}; reopening",
                                words(&e)
                            ));
                            next_open = now + backoff;
                            backoff = (backoff * 2).min(REOPEN_MAX);
                        }
                    }
                }
                Err(e) => {
                    let text = words(&e);
                    if last_open_error.as_deref() != Some(&text) {
                        log(format!("{name}: cannot open the device: {text}; retrying"));
                        last_open_error = Some(text);
                    }
                    next_open = now + backoff;
                    backoff = (backoff * 2).min(REOPEN_MAX);
                }
            }
        }
        if let (Some(f), Some(p)) = (file.as_mut(), packets) {
            match serial::write_all(f, &p) {
                Ok(()) => {
                    written = generation;
                    running = stop_reason.is_none();
                    if let Some(why) = stop_reason {
                        log(format!("{name}: stopped: {why}"));
                    }
                }
                Err(e) => {
                    log(format!(
                        "{name}: writing to the device: {}; reopening",
                        words(&e)
                    ));
                    file = None;
                    // Nothing more can be done for the brick until the reopen, which stops it.
                    running = false;
                    next_open = Instant::now() + backoff;
                    backoff = (backoff * 2).min(REOPEN_MAX);
                }
            }
        } else if file.is_none() {
            // Nothing can be written: what was due is superseded by whatever comes after the
            // reopen (whose first packets stop the robot).
            written = generation;
        }
        if shutdown {
            return;
        }
    }
}
