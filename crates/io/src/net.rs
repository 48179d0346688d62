//! The network vision sources: a network sensor's UDP socket, read into [`Delivery`]s for the
//! driver.
//!
//! An [`Intake`] is a sensor's socket ([`bind`]) and its feed ([`crate::feed`]): each datagram
//! read is dated with the shared [`LocalClock`] the moment it is read and handed to the feed,
//! and what came out is a [`Delivery`]. Who reads it is the caller's choice:
//!
//! - the real-time plant polls its intakes beside the driver's inbox and reads them on the
//!   control thread ([`crate::RealTime::listen`]), what `easyrobots run` does;
//! - [`spawn`] gives an intake a thread of its own that passes each delivery to a closure (a
//!   driver whose plant waits on its inbox alone puts them there); dropping the [`Receiver`]
//!   stops the thread and joins it.
//!
//! Either way the intake never touches the runtime.

use crate::feed::{DoraemonFeed, SslFeed};
use crate::ssl::FieldSize;
use easyrobots_core::model::{Endpoint, GlobalSource, Measurement, SensorHandle};
use easyrobots_runtime::driver::SourceCounts;
use socket2::{Domain, Protocol, SockAddr, Socket, Type};
use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a receive waits before the thread looks at its stop flag again: the bound on how
/// long dropping a [`Receiver`] takes.
pub const READ_TIMEOUT: Duration = Duration::from_millis(50);
/// Shortest interval between two deliveries that carry only counters (no measurement).
pub const COUNTERS_EVERY: Duration = Duration::from_millis(100);
/// The receive buffer asked for: 4 MB holds several seconds of a busy SSL-Vision setup, so a
/// control thread that is briefly late loses nothing. The system may grant less
/// (`net.core.rmem_max` on Linux); that is not an error.
pub const RECEIVE_BUFFER_BYTES: usize = 4 << 20;
/// Larger than any UDP payload (65 527 bytes over IPv6), so no datagram is cut short: one that
/// is too long for a decoder reaches it whole and is refused as oversized.
const BUFFER_BYTES: usize = 65_536;

/// The clock shared by the driver and every receiver: time since the driver started.
#[derive(Clone, Copy, Debug)]
pub struct LocalClock {
    start: Instant,
}

impl LocalClock {
    /// A clock that reads zero now.
    pub fn new() -> Self {
        LocalClock {
            start: Instant::now(),
        }
    }

    /// Time since the clock started.
    pub fn now(&self) -> Duration {
        self.start.elapsed()
    }

    /// The local time of `instant` (zero for one before the start).
    pub fn at(&self, instant: Instant) -> Duration {
        instant.saturating_duration_since(self.start)
    }

    /// The instant at local time `local`, for sleeping until it.
    pub fn instant(&self, local: Duration) -> Instant {
        self.start + local
    }
}

impl Default for LocalClock {
    fn default() -> Self {
        Self::new()
    }
}

/// What a receiver hands the driver for one datagram, or for a batch of refused ones.
#[derive(Clone, Debug, PartialEq)]
pub struct Delivery {
    /// The sensor it is for.
    pub sensor: SensorHandle,
    /// The datagram's measurements, dated by capture on the local clock. Empty in a delivery
    /// that carries only counters (at most every [`COUNTERS_EVERY`]) or a new field size.
    pub measurements: Vec<Measurement>,
    /// When the last datagram it accounts for arrived, local time.
    pub arrived: Duration,
    /// The receiver's counters, including this datagram.
    pub stats: SourceCounts,
    /// The field size of the latest geometry packet, once one came (SSL-Vision only).
    pub field: Option<FieldSize>,
}

/// A running receiver thread; dropping it stops the thread and joins it.
#[derive(Debug)]
pub struct Receiver {
    local_addr: SocketAddr,
    stop: Arc<AtomicBool>,
    shared: Arc<Mutex<Shared>>,
    thread: Option<JoinHandle<()>>,
}

#[derive(Debug, Default, Clone, Copy)]
struct Shared {
    stats: SourceCounts,
    field: Option<FieldSize>,
}

impl Receiver {
    /// The address the socket is bound to (the group and port, for a multicast endpoint).
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// The counters so far.
    pub fn stats(&self) -> SourceCounts {
        self.shared().stats
    }

    /// The field size of the latest geometry packet, once one came (SSL-Vision only).
    pub fn field(&self) -> Option<FieldSize> {
        self.shared().field
    }

    /// True once the thread has ended (its closure returned false).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    fn shared(&self) -> Shared {
        *self.shared.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl Drop for Receiver {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            // A closure that panicked has already ended the thread; nothing is left to stop.
            let _ = t.join();
        }
    }
}

/// Opens the socket for `sensor`'s `source` and starts its thread.
///
/// `deliver` runs on the receiver thread: for each datagram that yields measurements or a new
/// field size, and, at most every [`COUNTERS_EVERY`], with no measurements when only refused
/// or empty datagrams came since the last delivery (so the driver can publish the counters).
/// When it returns false (the driver is gone) the thread ends. A bare source has no socket:
/// `InvalidInput`.
///
/// `easyrobots run` does not use this thread: its plant reads the same [`Intake`] on the
/// control thread itself ([`crate::RealTime::listen`]), one thread hand-off fewer between a
/// datagram and the command it causes. A receiver thread is for a driver whose plant waits on
/// its inbox alone.
pub fn spawn(
    sensor: SensorHandle,
    source: &GlobalSource,
    clock: LocalClock,
    deliver: Box<dyn FnMut(Delivery) -> bool + Send>,
) -> io::Result<Receiver> {
    let intake = Intake::open(sensor, source)?;
    let local_addr = intake.local_addr();
    let stop = Arc::new(AtomicBool::new(false));
    let shared = Arc::new(Mutex::new(Shared::default()));
    let thread = std::thread::Builder::new()
        .name(format!("vision {local_addr}"))
        .spawn({
            let (stop, shared) = (stop.clone(), shared.clone());
            move || run(intake, clock, deliver, &stop, &shared)
        })?;
    Ok(Receiver {
        local_addr,
        stop,
        shared,
        thread: Some(thread),
    })
}

enum Feed {
    Ssl(Box<SslFeed>),
    Doraemon(DoraemonFeed),
}

impl Feed {
    fn datagram(&mut self, bytes: &[u8], arrived: Duration) -> Vec<Measurement> {
        match self {
            Feed::Ssl(f) => f.datagram(bytes, arrived),
            Feed::Doraemon(f) => f.datagram(bytes, arrived),
        }
    }

    fn shared(&self) -> Shared {
        match self {
            Feed::Ssl(f) => Shared {
                stats: f.stats(),
                field: f.field(),
            },
            Feed::Doraemon(f) => Shared {
                stats: f.stats(),
                field: None,
            },
        }
    }
}

/// A network sensor's socket and its feed: what turns the datagrams read from the socket into
/// [`Delivery`]s, whoever reads it. The thread of [`spawn`] blocks on it; the real-time plant
/// polls it beside its inbox and reads it on the control thread ([`crate::RealTime::listen`]).
pub struct Intake {
    socket: UdpSocket,
    local_addr: SocketAddr,
    sensor: SensorHandle,
    feed: Feed,
    buf: Vec<u8>,
    /// What the driver last heard, and when.
    told: Shared,
    told_at: Option<Duration>,
}

impl std::fmt::Debug for Intake {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Intake")
            .field("local_addr", &self.local_addr)
            .field("sensor", &self.sensor)
            .field("feed", &self.feed)
            .field("stats", &self.stats())
            .finish_non_exhaustive()
    }
}

impl std::fmt::Debug for Feed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Feed::Ssl(_) => "Feed::Ssl",
            Feed::Doraemon(_) => "Feed::Doraemon",
        })
    }
}

impl Intake {
    /// Opens and binds the socket of `sensor`'s `source` ([`bind`]); a bare source has none:
    /// `InvalidInput`. The socket waits [`READ_TIMEOUT`] in a receive.
    pub fn open(sensor: SensorHandle, source: &GlobalSource) -> io::Result<Intake> {
        let (endpoint, feed) = match source {
            GlobalSource::Bare => {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "a bare GlobalPositionSensor has no network endpoint to listen on",
                ))
            }
            GlobalSource::SslVision { endpoint, tracks } => {
                (endpoint, Feed::Ssl(Box::new(SslFeed::new(sensor, tracks))))
            }
            GlobalSource::Doraemon { endpoint, tracks } => {
                (endpoint, Feed::Doraemon(DoraemonFeed::new(sensor, tracks)))
            }
        };
        let socket = bind(endpoint)?;
        let local_addr = socket.local_addr()?;
        Ok(Intake {
            socket,
            local_addr,
            sensor,
            feed,
            buf: vec![0u8; BUFFER_BYTES],
            told: Shared::default(),
            told_at: None,
        })
    }

    /// The address the socket is bound to (the group and port, for a multicast endpoint).
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// The socket, to wait on it.
    pub fn socket(&self) -> &UdpSocket {
        &self.socket
    }

    /// The counters so far.
    pub fn stats(&self) -> SourceCounts {
        self.feed.shared().stats
    }

    /// The field size of the latest geometry packet, once one came (SSL-Vision only).
    pub fn field(&self) -> Option<FieldSize> {
        self.feed.shared().field
    }

    /// Reads one datagram from the socket, dates its arrival on `clock` ([`recv_dated`]), and
    /// returns what the driver should hear of it. `Err` is the socket's: `WouldBlock` (or
    /// `TimedOut`) when nothing came.
    pub fn read(&mut self, clock: &LocalClock) -> io::Result<Option<Delivery>> {
        let (n, arrived) = recv_dated(&self.socket, &mut self.buf, clock)?;
        let measurements = self.feed.datagram(&self.buf[..n], arrived);
        Ok(self.after(measurements, arrived))
    }

    /// What the driver should hear when no datagram came: the counters, when refused or empty
    /// datagrams changed them and [`COUNTERS_EVERY`] passed since the last delivery.
    pub fn idle(&mut self, now: Duration) -> Option<Delivery> {
        self.after(Vec::new(), now)
    }

    /// When [`idle`](Intake::idle) will have counters to deliver, if it will.
    pub fn counters_due(&self) -> Option<Duration> {
        let now = self.feed.shared();
        if now.stats == self.told.stats {
            return None;
        }
        Some(self.told_at.map_or(Duration::ZERO, |t| t + COUNTERS_EVERY))
    }

    fn after(&mut self, measurements: Vec<Measurement>, now_local: Duration) -> Option<Delivery> {
        let now = self.feed.shared();
        let due = measurements.is_empty()
            && now.stats != self.told.stats
            && self
                .told_at
                .is_none_or(|t| now_local.saturating_sub(t) >= COUNTERS_EVERY);
        if measurements.is_empty() && now.field == self.told.field && !due {
            return None;
        }
        self.told = now;
        self.told_at = Some(now_local);
        Some(Delivery {
            sensor: self.sensor,
            measurements,
            arrived: now.stats.last_datagram.unwrap_or_default(),
            stats: now.stats,
            field: now.field,
        })
    }
}

fn run(
    mut intake: Intake,
    clock: LocalClock,
    mut deliver: Box<dyn FnMut(Delivery) -> bool + Send>,
    stop: &AtomicBool,
    shared: &Mutex<Shared>,
) {
    while !stop.load(Ordering::Relaxed) {
        let delivery = match intake.read(&clock) {
            Ok(d) => d,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                intake.idle(clock.now())
            }
            // E.g. an ICMP "port unreachable" that Windows reports on a later receive: nothing
            // to do but go on, without spinning if it repeats.
            Err(_) => {
                std::thread::sleep(Duration::from_millis(10));
                intake.idle(clock.now())
            }
        };
        *shared.lock().unwrap_or_else(PoisonError::into_inner) = intake.feed.shared();
        if let Some(d) = delivery {
            if !deliver(d) {
                return;
            }
        }
    }
}

/// The longest a datagram may have waited in its socket for the kernel's receive time to be
/// believed; longer, and it is dated when read. A wall clock stepped between the kernel's
/// stamp and our read misdates one datagram by at most this.
pub const MAX_KERNEL_DELAY: Duration = Duration::from_millis(500);

/// Reads one datagram into `buf`: its length and when it arrived, local time. Where the system
/// gives a receive time (Linux: `SO_TIMESTAMPNS`, asked for by [`bind`]), that is the arrival,
/// so a datagram read late — a backlog left by a long control-thread turn — keeps the instant
/// it came; elsewhere, or when the stamp is missing or implausible, the moment it is read.
pub fn recv_dated(
    socket: &UdpSocket,
    buf: &mut [u8],
    clock: &LocalClock,
) -> io::Result<(usize, Duration)> {
    #[cfg(any(target_os = "linux", target_os = "android"))]
    {
        use nix::sys::socket::{recvmsg, ControlMessageOwned, MsgFlags, SockaddrStorage};
        use std::os::fd::AsRawFd;
        let mut iov = [io::IoSliceMut::new(buf)];
        let mut space = nix::cmsg_space!(nix::sys::time::TimeSpec);
        let msg = recvmsg::<SockaddrStorage>(
            socket.as_raw_fd(),
            &mut iov,
            Some(&mut space),
            MsgFlags::empty(),
        )
        .map_err(io::Error::from)?;
        // The kernel stamps with the wall clock: how long ago, by the wall clock now, is how
        // long before now on ours.
        let (now, wall) = (clock.now(), std::time::SystemTime::now());
        let waited = msg.cmsgs().ok().and_then(|mut c| {
            c.find_map(|c| match c {
                ControlMessageOwned::ScmTimestampns(ts) => {
                    let secs = u64::try_from(ts.tv_sec()).ok()?;
                    let stamp = std::time::UNIX_EPOCH
                        + Duration::new(secs, u32::try_from(ts.tv_nsec()).ok()?);
                    wall.duration_since(stamp).ok()
                }
                _ => None,
            })
        });
        let arrived = match waited {
            Some(w) if w <= MAX_KERNEL_DELAY => now.saturating_sub(w),
            _ => now,
        };
        Ok((msg.bytes, arrived))
    }
    #[cfg(not(any(target_os = "linux", target_os = "android")))]
    {
        let n = socket.recv(buf)?;
        Ok((n, clock.now()))
    }
}

/// Opens and binds the UDP socket of `endpoint`, with a read timeout of [`READ_TIMEOUT`].
///
/// - An IPv4 multicast group: `SO_REUSEADDR` (and `SO_REUSEPORT` on Unix), so several programs
///   on one machine can listen to the same group; bound to the group's address and port on Unix
///   (only that group's datagrams arrive), to `0.0.0.0` elsewhere; the group joined on the
///   endpoint's `interface`, or on the system's default one, and also on loopback (127.0.0.1),
///   so that a sender on this machine (the simulator as a vision server, a test) is heard
///   whatever interface it sends on. Should the default interface have no route for multicast
///   (a machine without a network) the loopback join alone is kept; a given `interface` that
///   cannot join is an error.
/// - IPv6 multicast: refused (`Unsupported`) for now.
/// - Any other address (unicast, `0.0.0.0`, `::`): bound as it is, without address reuse, so
///   another program holding the port is an error rather than a silent split of the datagrams.
///
/// A receive buffer of [`RECEIVE_BUFFER_BYTES`] is asked for, and on Linux the kernel's
/// receive time of each datagram ([`recv_dated`]). Every error names the endpoint:
/// "cannot bind 0.0.0.0:10100: address in use (another program listens on it)".
pub fn bind(endpoint: &Endpoint) -> io::Result<UdpSocket> {
    let addr = SocketAddr::new(endpoint.address, endpoint.port);
    let fail = |what: String| {
        move |e: io::Error| io::Error::new(e.kind(), format!("{what}: {}", explain(&e)))
    };
    let socket = Socket::new(Domain::for_address(addr), Type::DGRAM, Some(Protocol::UDP))
        .map_err(fail(format!("cannot open a UDP socket for {addr}")))?;
    // Less than asked for is still a working socket.
    let _ = socket.set_recv_buffer_size(RECEIVE_BUFFER_BYTES);
    match endpoint.address {
        IpAddr::V4(group) if group.is_multicast() => {
            socket
                .set_reuse_address(true)
                .map_err(fail(format!("cannot share {addr}")))?;
            #[cfg(all(
                unix,
                not(any(target_os = "solaris", target_os = "illumos", target_os = "cygwin"))
            ))]
            socket
                .set_reuse_port(true)
                .map_err(fail(format!("cannot share {addr}")))?;
            let local = if cfg!(unix) {
                group
            } else {
                Ipv4Addr::UNSPECIFIED
            };
            socket
                .bind(&SockAddr::from(SocketAddr::new(
                    local.into(),
                    endpoint.port,
                )))
                .map_err(fail(format!("cannot bind {addr}")))?;
            join(&socket, group, endpoint.interface, addr)?;
        }
        IpAddr::V6(group) if group.is_multicast() => {
            return Err(io::Error::new(
                io::ErrorKind::Unsupported,
                format!(
                    "cannot listen on {addr}: IPv6 multicast groups are not supported yet; give an \
                     IPv4 group or an IPv6 unicast address"
                ),
            ));
        }
        _ => socket
            .bind(&SockAddr::from(addr))
            .map_err(fail(format!("cannot bind {addr}")))?,
    }
    socket
        .set_read_timeout(Some(READ_TIMEOUT))
        .map_err(fail(format!("cannot set a read timeout on {addr}")))?;
    // The kernel's receive time with each datagram ([`recv_dated`]); without it, the moment
    // of reading.
    #[cfg(any(target_os = "linux", target_os = "android"))]
    let _ = nix::sys::socket::setsockopt(
        &socket,
        nix::sys::socket::sockopt::ReceiveTimestampns,
        &true,
    );
    Ok(socket.into())
}

fn join(
    socket: &Socket,
    group: Ipv4Addr,
    interface: Option<Ipv4Addr>,
    addr: SocketAddr,
) -> io::Result<()> {
    let on = interface.unwrap_or(Ipv4Addr::UNSPECIFIED);
    let main = socket.join_multicast_v4(&group, &on);
    // Joining loopback twice (it is the interface given, or the default one) fails with "address
    // in use": the group is joined there either way.
    let looped = if on == Ipv4Addr::LOCALHOST {
        Ok(())
    } else {
        socket.join_multicast_v4(&group, &Ipv4Addr::LOCALHOST)
    };
    match (main, looped) {
        (Ok(()), _) => Ok(()),
        (Err(_), Ok(())) if interface.is_none() => Ok(()),
        (Err(e), _) => {
            let on = match interface {
                Some(i) => format!("on interface {i}"),
                None => "on the default interface".to_owned(),
            };
            Err(io::Error::new(
                e.kind(),
                format!("cannot join multicast group {addr} {on}: {}", explain(&e)),
            ))
        }
    }
}

/// The system's message, with what it usually means for a vision socket.
fn explain(e: &io::Error) -> String {
    match e.kind() {
        io::ErrorKind::AddrInUse => "address in use (another program listens on it)".to_owned(),
        io::ErrorKind::AddrNotAvailable => {
            "address not available (no local interface has this address)".to_owned()
        }
        io::ErrorKind::PermissionDenied => {
            "permission denied (ports below 1024 need privileges)".to_owned()
        }
        _ => e.to_string(),
    }
}
