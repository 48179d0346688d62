//! `GrSimController`: wheel speeds or body twists to an SSL simulator over UDP (SPEC §8), in
//! grSim's own `grSim_Packet` or in the common SSL simulation protocol's `RobotControl`, and
//! the simulator's `RobotControlResponse` read back for its errors.
//!
//! [`spawn`] starts the controller's thread and gives the [`Slots`] a fast path. Each time the
//! slots are woken (once per tick batch) ONE datagram per team goes out, holding every robot of
//! that team that has a command — sent by the control thread itself when the links are open
//! and free (one non-blocking `send`, a few microseconds, and one thread wake-up fewer between
//! a vision frame and its command), else by the controller's thread:
//! grSim takes both teams on one port (a flag in the packet says which), the simulation
//! protocol one port per team (10301 blue, 10302 yellow). The socket is connected to the
//! destination, so an ICMP "port unreachable" from a simulator that is not running shows as an
//! error on a later send: counted and reported, never fatal. Sends never block (the socket is
//! non-blocking: a full buffer drops the datagram), and between batches the thread waits on
//! the slots with a timeout, so a dead simulator neither blocks nor spins it.
//!
//! Mapping (docs/protocols.md, "grSim and the SSL simulation protocol"): `mode="velocity"`
//! sends the body twist after limits (forward, left, counter-clockwise); `mode="wheels"` sends
//! the limited wheel speeds — grSim's `wheel1..4` are the robot's declared wheels in order,
//! rad/s; the simulation protocol's `wheel_velocity` takes rim speeds (m/s) by position, so
//! each wheel goes to the field its angle γ puts it in (front = cos γ > 0, right = sin γ < 0).

pub mod wire;

#[cfg(test)]
mod tests;

use std::io;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use easyrobots_core::kinematics::{Drive, Wheel, WheelCommand};
use easyrobots_core::model::{
    Application, Controller, ControllerHandle, ControllerKind, EntityHandle, GrSimMode,
    GrSimProtocol, PhysicalRobot, SimTeam,
};
use prost::Message;
use thiserror::Error;

use crate::actuate::{ControllerThread, FastPath, Health, Latest, Slots};
use crate::LocalClock;

/// Longest datagram a decoder accepts (the largest UDP payload over IPv4).
pub const MAX_DATAGRAM_BYTES: usize = 65_507;
/// How long the thread waits for a batch before it looks at its sockets and health again.
pub const WAIT: Duration = Duration::from_millis(100);
/// After a send error the link counts as down until sends have succeeded for this long, so
/// a simulator that is not running (every other send refused) does not flap up and down.
pub const ERROR_HOLD: Duration = Duration::from_secs(1);
/// How long the thread waits before resolving and binding again after that failed.
pub const RETRY: Duration = Duration::from_secs(1);
/// Longest simulator error text kept in [`Health::last_error`], in characters.
pub const MAX_ERROR_CHARS: usize = 200;
/// Responses read per wake-up at most, so a flood cannot hold the thread.
const MAX_READS: usize = 64;

/// One robot a [`spawn`]ed controller drives, in slot order.
#[derive(Debug, Clone, PartialEq)]
pub struct GrSimRobot {
    /// Its team.
    pub team: SimTeam,
    /// Its id in the team, 0–15.
    pub id: u8,
    /// What it is sent.
    pub mode: GrSimMode,
    /// Its declared wheels (empty for a holonomic robot): the simulation protocol's
    /// `wheel_velocity` is placed by their angles and scaled by their radii.
    pub wheels: Vec<Wheel>,
}

/// The robots of `app` that `controller` drives, in file order (the slot order [`spawn`]
/// expects), each with its entity.
pub fn robots_of(
    app: &Application,
    controller: ControllerHandle,
) -> Vec<(EntityHandle, GrSimRobot)> {
    let mut out = Vec::new();
    for (h, e) in app.entities.iter() {
        let Some(r) = e.robot() else { continue };
        if let Some(PhysicalRobot::GrSim {
            team,
            robot,
            mode,
            controller: c,
        }) = &r.physical
        {
            if *c == controller {
                let wheels = match &r.drive {
                    Drive::Omni(o) => o.wheels().to_vec(),
                    _ => Vec::new(),
                };
                out.push((
                    h,
                    GrSimRobot {
                        team: *team,
                        id: *robot,
                        mode: *mode,
                        wheels,
                    },
                ));
            }
        }
    }
    out
}

/// What a simulator said in one `RobotControlResponse`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimulatorResponse {
    /// Its errors: (code, message), either possibly empty.
    pub errors: Vec<(String, String)>,
    /// How many robots it sent feedback for.
    pub feedback: usize,
}

/// Why a response datagram was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ResponseError {
    /// Longer than any UDP datagram.
    #[error("datagram of {len} bytes is longer than the {max}-byte limit")]
    Oversized {
        /// The datagram's length in bytes.
        len: usize,
        /// [`MAX_DATAGRAM_BYTES`].
        max: usize,
    },
    /// Not protobuf, or not a `RobotControlResponse`.
    #[error("not a RobotControlResponse: {reason}")]
    Malformed {
        /// The protobuf decoder's explanation.
        reason: String,
    },
}

/// Decodes a simulator's `RobotControlResponse`.
pub fn decode_response(bytes: &[u8]) -> Result<SimulatorResponse, ResponseError> {
    if bytes.len() > MAX_DATAGRAM_BYTES {
        return Err(ResponseError::Oversized {
            len: bytes.len(),
            max: MAX_DATAGRAM_BYTES,
        });
    }
    let r = wire::RobotControlResponse::decode(bytes).map_err(|e| ResponseError::Malformed {
        reason: e.to_string(),
    })?;
    Ok(SimulatorResponse {
        errors: r
            .errors
            .into_iter()
            .map(|e| (e.code.unwrap_or_default(), e.message.unwrap_or_default()))
            .collect(),
        feedback: r.feedback.len(),
    })
}

/// A simulator error in words for [`Health::last_error`]: control characters replaced, at most
/// [`MAX_ERROR_CHARS`] characters.
pub fn describe_error(code: &str, message: &str) -> String {
    let text = match (code.is_empty(), message.is_empty()) {
        (true, true) => "simulator error (no code, no message)".to_owned(),
        (false, true) => format!("simulator error {code}"),
        (true, false) => format!("simulator error: {message}"),
        (false, false) => format!("simulator error {code}: {message}"),
    };
    let mut out: String = text
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .take(MAX_ERROR_CHARS + 1)
        .collect();
    if out.chars().count() > MAX_ERROR_CHARS {
        out = out.chars().take(MAX_ERROR_CHARS - 1).collect();
        out.push('…');
    }
    out
}

/// How a robot's command becomes its part of a datagram, worked out once at spawn.
#[derive(Debug, Clone)]
enum Move {
    Velocity,
    /// grSim's wheel1..4: the limited speeds in declared order.
    GrSimWheels,
    /// The simulation protocol's wheels: for (front_right, back_right, back_left, front_left),
    /// the index of the declared wheel and its radius.
    SimWheels([(usize, f64); 4]),
}

#[derive(Debug, Clone)]
struct Target {
    team: SimTeam,
    id: u8,
    how: Move,
}

/// The wheel in each of the simulation protocol's places, or why there is none.
fn places(wheels: &[Wheel]) -> Result<[(usize, f64); 4], String> {
    if wheels.len() != 4 {
        return Err(format!("has {} wheels, not 4", wheels.len()));
    }
    // front_right, back_right, back_left, front_left.
    let mut out: [Option<(usize, f64)>; 4] = [None; 4];
    for (i, w) in wheels.iter().enumerate() {
        let (c, s) = (w.gamma.cos(), w.gamma.sin());
        if c.abs() < 1e-6 || s.abs() < 1e-6 {
            return Err(format!(
                "wheel {} is on an axis (gamma = {:.4} rad), neither front nor back or left nor right",
                i + 1,
                w.gamma
            ));
        }
        let place = match (c > 0.0, s < 0.0) {
            (true, true) => 0,
            (false, true) => 1,
            (false, false) => 2,
            (true, false) => 3,
        };
        if out[place].is_some() {
            return Err("has two wheels in one quadrant".into());
        }
        out[place] = Some((i, w.radius_m));
    }
    Ok(out.map(|p| p.expect("four wheels in four distinct places")))
}

/// f64 to the wire's f32; a non-finite value (which the runtime never sends) becomes 0.
fn wire_f32(v: f64) -> f32 {
    let f = v as f32;
    if f.is_finite() {
        f
    } else {
        0.0
    }
}

/// One team's `grSim_Packet`. A wheels robot whose command has not 4 speeds is left out.
fn grsim_packet(yellow: bool, timestamp_s: f64, robots: &[(&Target, &WheelCommand)]) -> Vec<u8> {
    let robot_commands = robots
        .iter()
        .filter_map(|(t, c)| {
            let (vel, wheels) = match t.how {
                Move::GrSimWheels => {
                    let w = &c.limited;
                    if w.len() != 4 {
                        return None;
                    }
                    ([0.0; 3], Some([w[0], w[1], w[2], w[3]].map(wire_f32)))
                }
                _ => ([c.body.vx, c.body.vy, c.body.omega].map(wire_f32), None),
            };
            Some(wire::GrSimRobotCommand {
                id: t.id.into(),
                kickspeedx: 0.0,
                kickspeedz: 0.0,
                veltangent: vel[0],
                velnormal: vel[1],
                velangular: vel[2],
                spinner: false,
                wheelsspeed: wheels.is_some(),
                wheel1: wheels.map(|w| w[0]),
                wheel2: wheels.map(|w| w[1]),
                wheel3: wheels.map(|w| w[2]),
                wheel4: wheels.map(|w| w[3]),
            })
        })
        .collect();
    wire::GrSimPacket {
        commands: Some(wire::GrSimCommands {
            timestamp: timestamp_s,
            isteamyellow: yellow,
            robot_commands,
        }),
    }
    .encode_to_vec()
}

/// One team's `RobotControl`. A wheels robot whose command has not 4 speeds is left out.
fn robot_control(robots: &[(&Target, &WheelCommand)]) -> Vec<u8> {
    let robot_commands = robots
        .iter()
        .filter_map(|(t, c)| {
            let command = match &t.how {
                Move::SimWheels(places) => {
                    if c.limited.len() != 4 {
                        return None;
                    }
                    let rim = |p: usize| {
                        let (i, r) = places[p];
                        wire_f32(c.limited[i] * r)
                    };
                    wire::MoveCommand::WheelVelocity(wire::MoveWheelVelocity {
                        front_right: rim(0),
                        back_right: rim(1),
                        back_left: rim(2),
                        front_left: rim(3),
                    })
                }
                _ => wire::MoveCommand::LocalVelocity(wire::MoveLocalVelocity {
                    forward: wire_f32(c.body.vx),
                    left: wire_f32(c.body.vy),
                    angular: wire_f32(c.body.omega),
                }),
            };
            Some(wire::RobotCommand {
                id: t.id.into(),
                move_command: Some(wire::RobotMoveCommand {
                    command: Some(command),
                }),
            })
        })
        .collect();
    wire::RobotControl { robot_commands }.encode_to_vec()
}

/// A destination and its socket, once resolved and bound.
struct Link {
    /// The team whose datagrams go here (`None`: both, grSim's one port).
    team: Option<SimTeam>,
    port: u16,
    socket: Option<(UdpSocket, SocketAddr)>,
    /// When to try resolving and binding again.
    retry_at: Instant,
}

/// Starts `controller`'s thread, which sends the latest command of each of `robots` (in slot
/// order) from `slots` and reports its health through `report` (false: the driver is gone,
/// the thread ends). Fails if `controller` is not a `GrSimController`, if a robot in
/// `mode="wheels"` has not four wheels, or, for the simulation protocol, if its four wheels
/// are not one per quadrant.
pub fn spawn(
    controller: &Controller,
    robots: Vec<GrSimRobot>,
    slots: Slots,
    clock: LocalClock,
    report: Box<dyn FnMut(Health) -> bool + Send>,
) -> io::Result<ControllerThread> {
    let ControllerKind::GrSim {
        address,
        port,
        protocol,
    } = &controller.kind
    else {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("`{}` is not a GrSimController", controller.id),
        ));
    };
    let invalid = |r: &GrSimRobot, why: String| {
        let team = match r.team {
            SimTeam::Blue => "blue",
            SimTeam::Yellow => "yellow",
        };
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("`{}`: {team} robot {} {why}", controller.id, r.id),
        )
    };
    let mut targets = Vec::with_capacity(robots.len());
    for r in &robots {
        let how = match (r.mode, protocol) {
            (GrSimMode::Velocity, _) => Move::Velocity,
            (GrSimMode::Wheels, GrSimProtocol::GrSim) if r.wheels.len() == 4 => Move::GrSimWheels,
            (GrSimMode::Wheels, GrSimProtocol::GrSim) => {
                return Err(invalid(r, format!("has {} wheels, not 4", r.wheels.len())))
            }
            (GrSimMode::Wheels, GrSimProtocol::Simulation) => {
                Move::SimWheels(places(&r.wheels).map_err(|why| {
                    invalid(
                        r,
                        format!("{why}; the simulation protocol's wheel_velocity needs one wheel front right, back right, back left and front left"),
                    )
                })?)
            }
        };
        targets.push(Target {
            team: r.team,
            id: r.id,
            how,
        });
    }
    let now = Instant::now();
    let links = match protocol {
        GrSimProtocol::GrSim => vec![Link {
            team: None,
            port: port.unwrap_or(protocol.default_port(SimTeam::Blue)),
            socket: None,
            retry_at: now,
        }],
        GrSimProtocol::Simulation => [SimTeam::Blue, SimTeam::Yellow]
            .into_iter()
            .filter(|t| targets.iter().any(|r| r.team == *t))
            .map(|t| Link {
                team: Some(t),
                port: port.unwrap_or(protocol.default_port(t)),
                socket: None,
                retry_at: now,
            })
            .collect(),
    };
    let worker = Worker {
        address: address.clone(),
        protocol: *protocol,
        targets,
        links,
        clock,
        health: Health::default(),
        errors: 0,
        error_at: None,
        buffer: vec![0; MAX_DATAGRAM_BYTES + 1],
        ended: false,
    };
    let worker = Arc::new(Mutex::new(worker));
    let thread_slots = slots.clone();
    let thread_worker = Arc::clone(&worker);
    let thread = std::thread::Builder::new()
        .name(format!("grsim {}", controller.id))
        .spawn(move || run(&thread_worker, &thread_slots, report))?;
    // Datagrams on a non-blocking socket: the control thread may send them itself.
    let _ = slots.set_fast_path(Box::new(Fast(worker)));
    Ok(ControllerThread::new(slots, thread))
}

fn lock(worker: &Mutex<Worker>) -> MutexGuard<'_, Worker> {
    worker.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The controller's thread: opens the links, sends the batches the fast path declined, reads
/// what comes back and reports health. It holds the worker only while it works, never while
/// it waits or reports, so the fast path finds it free but for a few microseconds.
fn run(worker: &Mutex<Worker>, slots: &Slots, report: Box<dyn FnMut(Health) -> bool + Send>) {
    serve(worker, slots, report);
    // The driver is gone or the slots closed: the fast path sends nothing more either.
    lock(worker).ended = true;
}

fn serve(worker: &Mutex<Worker>, slots: &Slots, mut report: Box<dyn FnMut(Health) -> bool + Send>) {
    let mut seen = 0;
    let mut reported: Option<Health> = None;
    let mut reported_at = Instant::now();
    loop {
        let (seq, latest, closed) = slots.wait_newer(seen, WAIT);
        let health = {
            let mut w = lock(worker);
            w.open_links();
            if seq != seen || closed {
                seen = seq;
                w.send_batch(&latest);
            }
            w.read_responses();
            w.settle();
            w.health.clone()
        };
        let due = match &reported {
            None => true,
            Some(r) => {
                r.connected != health.connected
                    || r.last_error.is_some() != health.last_error.is_some()
                    || (*r != health && reported_at.elapsed() >= WAIT)
                    || (closed && *r != health)
            }
        };
        if due {
            if !report(health.clone()) {
                return;
            }
            reported = Some(health);
            reported_at = Instant::now();
        }
        if closed {
            return;
        }
    }
}

/// The fast path: the control thread sends a batch itself when every link is open and the
/// thread is not using them (a non-blocking send: a full buffer drops, nothing waits), and
/// takes in what the simulator sent back meanwhile (non-blocking reads, bounded).
struct Fast(Arc<Mutex<Worker>>);

impl FastPath for Fast {
    fn try_send(&self, latest: &[Option<Latest>]) -> bool {
        let Ok(mut w) = self.0.try_lock() else {
            return false;
        };
        if w.ended || !w.links.iter().all(|l| l.socket.is_some()) {
            return false;
        }
        w.send_batch(latest);
        w.read_responses();
        w.settle();
        true
    }
}

struct Worker {
    address: String,
    protocol: GrSimProtocol,
    targets: Vec<Target>,
    links: Vec<Link>,
    clock: LocalClock,
    health: Health,
    /// Errors since the link last came up (send errors and simulator errors).
    errors: u64,
    /// When the last send error was.
    error_at: Option<Instant>,
    buffer: Vec<u8>,
    /// The thread has ended.
    ended: bool,
}

impl Worker {
    /// Resolves and binds the links that have no socket yet, at most every [`RETRY`].
    fn open_links(&mut self) {
        let now = Instant::now();
        for i in 0..self.links.len() {
            let link = &mut self.links[i];
            if link.socket.is_some() || now < link.retry_at {
                continue;
            }
            link.retry_at = now + RETRY;
            let port = link.port;
            match open(&self.address, port) {
                Ok(s) => self.links[i].socket = Some(s),
                Err(e) => self.fail(format!("{}:{port}: {e}", self.address)),
            }
        }
    }

    fn send_batch(&mut self, latest: &[Option<Latest>]) {
        // Per link, its datagrams (one per team) and how many robots each carries.
        let mut out: Vec<Vec<(Vec<u8>, u64)>> = vec![Vec::new(); self.links.len()];
        for team in [SimTeam::Blue, SimTeam::Yellow] {
            let robots: Vec<(&Target, &WheelCommand)> = self
                .targets
                .iter()
                .zip(latest)
                .filter(|(t, _)| t.team == team)
                .filter_map(|(t, l)| l.as_ref().map(|l| (t, &l.command)))
                .collect();
            if robots.is_empty() {
                continue;
            }
            let bytes = match self.protocol {
                GrSimProtocol::GrSim => grsim_packet(
                    team == SimTeam::Yellow,
                    self.clock.now().as_secs_f64(),
                    &robots,
                ),
                GrSimProtocol::Simulation => robot_control(&robots),
            };
            let n = robots.len() as u64;
            match self
                .links
                .iter()
                .position(|l| l.team.is_none() || l.team == Some(team))
            {
                Some(i) => out[i].push((bytes, n)),
                None => self.health.dropped += n,
            }
        }
        for (i, datagrams) in out.iter().enumerate() {
            if !datagrams.is_empty() {
                self.send_on(i, datagrams);
            }
        }
    }

    /// Sends one link's datagrams, in one system call where the system has one (`sendmmsg`):
    /// grSim's receiver then wakes once for both teams, not once per team, and the second
    /// team's datagram does not wait for it.
    fn send_on(&mut self, link: usize, datagrams: &[(Vec<u8>, u64)]) {
        let Some((socket, dest)) = self.links[link].socket.as_ref() else {
            self.health.dropped += datagrams.iter().map(|d| d.1).sum::<u64>();
            return;
        };
        let dest = *dest;
        let results = send_all(socket, datagrams.iter().map(|d| d.0.as_slice()));
        for (result, (_, n)) in results.into_iter().zip(datagrams) {
            match result {
                Ok(()) => {
                    self.health.sent += 1;
                    self.health.last_sent = Some(self.clock.now());
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    // The system's buffer is full: drop, do not wait.
                    self.health.dropped += n;
                }
                Err(e) => {
                    self.health.dropped += n;
                    self.fail(format!("sending to {dest}: {}", send_error(&e)));
                }
            }
        }
    }

    /// Reads what the simulator sent back, at most [`MAX_READS`] datagrams per link.
    fn read_responses(&mut self) {
        for i in 0..self.links.len() {
            for _ in 0..MAX_READS {
                let Some((socket, dest)) = self.links[i].socket.as_ref() else {
                    break;
                };
                let dest = *dest;
                match socket.recv(&mut self.buffer) {
                    Ok(len) => {
                        if self.protocol == GrSimProtocol::GrSim {
                            continue; // grSim answers nothing; whatever comes is ignored
                        }
                        match decode_response(&self.buffer[..len]) {
                            Ok(r) => {
                                for (code, message) in &r.errors {
                                    self.errors += 1;
                                    self.health.last_error = Some(format!(
                                        "{} ({})",
                                        describe_error(code, message),
                                        tally(self.errors, self.health.connects)
                                    ));
                                }
                            }
                            Err(e) => {
                                self.errors += 1;
                                self.health.last_error = Some(format!(
                                    "from {dest}: {e} ({})",
                                    tally(self.errors, self.health.connects)
                                ));
                            }
                        }
                    }
                    Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                    Err(e) => {
                        // An ICMP error (port unreachable) shows here as well as on a send.
                        self.fail(format!("sending to {dest}: {}", send_error(&e)));
                        break;
                    }
                }
            }
        }
    }

    /// A send or socket error: the link is down until [`ERROR_HOLD`] passes without one.
    fn fail(&mut self, what: String) {
        self.errors += 1;
        self.error_at = Some(Instant::now());
        self.health.connected = false;
        self.health.last_error = Some(format!(
            "{what} ({})",
            tally(self.errors, self.health.connects)
        ));
    }

    /// Brings the link up once every destination is open and no send failed for
    /// [`ERROR_HOLD`].
    fn settle(&mut self) {
        let open = self.links.iter().all(|l| l.socket.is_some());
        let quiet = self.error_at.is_none_or(|t| t.elapsed() >= ERROR_HOLD);
        if open && quiet && !self.health.connected {
            self.health.connected = true;
            self.health.connects += 1;
            self.health.last_error = None;
            self.errors = 0;
            self.error_at = None;
        }
    }
}

/// Sends each datagram on the connected `socket`; one result per datagram, in order.
#[cfg(any(target_os = "linux", target_os = "android"))]
fn send_all<'a>(
    socket: &UdpSocket,
    datagrams: impl ExactSizeIterator<Item = &'a [u8]>,
) -> Vec<io::Result<()>> {
    use nix::sys::socket::{sendmmsg, MsgFlags, MultiHeaders, SockaddrStorage};
    use std::io::IoSlice;
    use std::os::fd::AsRawFd;
    let slices: Vec<[IoSlice<'_>; 1]> = datagrams.map(|d| [IoSlice::new(d)]).collect();
    if slices.len() < 2 {
        return slices
            .iter()
            .map(|s| socket.send(&s[0]).map(drop))
            .collect();
    }
    let mut headers = MultiHeaders::<SockaddrStorage>::preallocate(slices.len(), None);
    let to: Vec<Option<SockaddrStorage>> = vec![None; slices.len()];
    let sent = sendmmsg(
        socket.as_raw_fd(),
        &mut headers,
        &slices,
        &to,
        [],
        MsgFlags::empty(),
    )
    .map(Iterator::count);
    match sent {
        // The first failed: what it says is the first one's result; the rest are tried alone.
        Err(e) => std::iter::once(Err(io::Error::from(e)))
            .chain(slices[1..].iter().map(|s| socket.send(&s[0]).map(drop)))
            .collect(),
        // The first k went; what stopped the rest shows when each is tried alone.
        Ok(k) => (0..slices.len())
            .map(|i| {
                if i < k {
                    Ok(())
                } else {
                    socket.send(&slices[i][0]).map(drop)
                }
            })
            .collect(),
    }
}

/// Sends each datagram on the connected `socket`; one result per datagram, in order.
#[cfg(not(any(target_os = "linux", target_os = "android")))]
fn send_all<'a>(
    socket: &UdpSocket,
    datagrams: impl ExactSizeIterator<Item = &'a [u8]>,
) -> Vec<io::Result<()>> {
    datagrams.map(|d| socket.send(d).map(drop)).collect()
}

/// How many errors there were, and since when: a link that never came up has no "since".
fn tally(errors: u64, connects: u64) -> String {
    if connects == 0 {
        format!("{errors} since the start")
    } else {
        format!("{errors} since the link came up")
    }
}

/// A send error as a user reads it: UDP's "connection refused" is an ICMP port unreachable,
/// that is, nothing listens there.
fn send_error(e: &io::Error) -> String {
    if e.kind() == io::ErrorKind::ConnectionRefused {
        format!("{e}: nothing listens there (is the simulator running, on this port?)")
    } else {
        e.to_string()
    }
}

/// A non-blocking UDP socket connected to `address:port`.
fn open(address: &str, port: u16) -> io::Result<(UdpSocket, SocketAddr)> {
    let dest = (address, port)
        .to_socket_addrs()?
        .next()
        .ok_or_else(|| io::Error::new(io::ErrorKind::NotFound, "the name has no address"))?;
    let local: SocketAddr = if dest.is_ipv4() {
        (std::net::Ipv4Addr::UNSPECIFIED, 0).into()
    } else {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    };
    let socket = UdpSocket::bind(local)?;
    socket.connect(dest)?;
    socket.set_nonblocking(true)?;
    Ok((socket, dest))
}
