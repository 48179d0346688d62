//! The NXT bridge protocol, the bridge and the NXTController client on real loopback sockets,
//! with pseudo-terminals as the bricks' serial devices. Frames are written and read here by
//! hand from the layout in docs/protocols.md, and the bytes on the devices are decoded against
//! LEGO's published SETOUTPUTSTATE telegram (Bluetooth Developer Kit, "Direct commands"), not
//! with the crate's own code. Waits are bounded by generous timeouts that only ever cut short
//! a test that is failing anyway.

mod bridge;
mod client;
mod props;
mod proto;

use easyrobots_io::nxt::bridge::Log;
use easyrobots_io::nxt::{Bridge, BridgeConfig, BridgeRobot};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use std::fs::File;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::os::fd::{AsFd, OwnedFd};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Long enough for anything that works; only a broken test waits this long.
pub const PATIENCE: Duration = Duration::from_secs(10);

/// One SETOUTPUTSTATE as LEGO documents it, decoded from the bytes on the device.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Telegram {
    pub port: u8,
    pub power: i8,
    pub mode: u8,
    pub regulation: u8,
    pub turn: i8,
    pub run_state: u8,
    pub tacho: u32,
}

/// What a device received, and when each telegram was complete.
#[derive(Debug, Default)]
pub struct Received {
    pub bytes: Vec<u8>,
    pub telegrams: Vec<(Instant, Telegram)>,
}

/// Decodes Bluetooth packets: 2-byte little-endian length, then the telegram. Each must be a
/// SETOUTPUTSTATE without reply: 0x80 0x04 port power mode regulation turn runstate tacho×4.
fn decode_packets(bytes: &[u8], at: Instant, out: &mut Vec<(Instant, Telegram)>) -> usize {
    let mut used = 0;
    while bytes.len() - used >= 2 {
        let len = usize::from(bytes[used]) | usize::from(bytes[used + 1]) << 8;
        assert_eq!(
            len, 12,
            "a SETOUTPUTSTATE telegram is 12 bytes: {bytes:02x?}"
        );
        if bytes.len() - used < 2 + len {
            break;
        }
        let t = &bytes[used + 2..used + 2 + len];
        assert_eq!(t[0], 0x80, "direct command, no reply");
        assert_eq!(t[1], 0x04, "SETOUTPUTSTATE");
        assert!(t[2] <= 2, "output port {}", t[2]);
        out.push((
            at,
            Telegram {
                port: t[2],
                power: t[3] as i8,
                mode: t[4],
                regulation: t[5],
                turn: t[6] as i8,
                run_state: t[7],
                tacho: u32::from_le_bytes([t[8], t[9], t[10], t[11]]),
            },
        ));
        used += 2 + len;
    }
    used
}

/// A pseudo-terminal standing in for a brick's serial device: the bridge opens `path` (the
/// slave side), and a thread here reads the master and decodes what arrives.
pub struct Pty {
    pub path: PathBuf,
    pub received: Arc<Mutex<Received>>,
    stop: Arc<AtomicBool>,
    reader: Option<JoinHandle<()>>,
    /// Held open so the master never reads "no slave" (EIO) while the bridge reopens.
    _slave: OwnedFd,
}

impl Default for Pty {
    fn default() -> Self {
        Pty::new()
    }
}

impl Pty {
    pub fn new() -> Pty {
        let pty = nix::pty::openpty(None, None).expect("a pseudo-terminal");
        let path = nix::unistd::ttyname(pty.slave.as_fd()).expect("the slave's name");
        let received = Arc::new(Mutex::new(Received::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let reader = {
            let (received, stop) = (received.clone(), stop.clone());
            let mut master = File::from(pty.master);
            std::thread::spawn(move || {
                let mut pending = Vec::new();
                let mut buf = [0u8; 1024];
                while !stop.load(Ordering::SeqCst) {
                    let mut fds = [PollFd::new(master.as_fd(), PollFlags::POLLIN)];
                    match poll(&mut fds, PollTimeout::from(20u8)) {
                        Ok(0) => continue,
                        Ok(_) => {}
                        Err(_) => break,
                    }
                    let n = match master.read(&mut buf) {
                        Ok(0) | Err(_) => {
                            std::thread::sleep(Duration::from_millis(5));
                            continue;
                        }
                        Ok(n) => n,
                    };
                    let now = Instant::now();
                    pending.extend_from_slice(&buf[..n]);
                    let mut r = received.lock().unwrap();
                    r.bytes.extend_from_slice(&buf[..n]);
                    let used = decode_packets(&pending, now, &mut r.telegrams);
                    pending.drain(..used);
                }
            })
        };
        Pty {
            path,
            received,
            stop,
            reader: Some(reader),
            _slave: pty.slave,
        }
    }

    /// Telegrams received so far.
    pub fn telegrams(&self) -> Vec<(Instant, Telegram)> {
        self.received.lock().unwrap().telegrams.clone()
    }

    /// Waits until at least `n` telegrams arrived; returns them all.
    pub fn wait_for(&self, n: usize) -> Vec<(Instant, Telegram)> {
        let deadline = Instant::now() + PATIENCE;
        loop {
            let t = self.telegrams();
            if t.len() >= n {
                return t;
            }
            assert!(
                Instant::now() < deadline,
                "{} of {n} telegrams after {PATIENCE:?}: {t:?}",
                t.len()
            );
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// Waits until `pred` holds for the telegrams received so far.
    pub fn wait_until(
        &self,
        what: &str,
        pred: impl Fn(&[(Instant, Telegram)]) -> bool,
    ) -> Vec<(Instant, Telegram)> {
        let deadline = Instant::now() + PATIENCE;
        loop {
            let t = self.telegrams();
            if pred(&t) {
                return t;
            }
            assert!(Instant::now() < deadline, "never {what}: {t:?}");
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

impl Drop for Pty {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
    }
}

/// The telegram LEGO's layout gives for raw power on an output: MOTORON|BRAKE (0x03),
/// regulation IDLE, turn 0, RUNNING (0x20), no tacho limit — the bytes docs/protocols.md
/// promises.
pub fn raw(port: u8, power: i8) -> Telegram {
    Telegram {
        port,
        power,
        mode: 0x01 | 0x02,
        regulation: 0,
        turn: 0,
        run_state: 0x20,
        tacho: 0,
    }
}

/// The three telegrams that stop a brick: power 0 on A, B and C.
pub fn stop() -> Vec<Telegram> {
    (0..3).map(|p| raw(p, 0)).collect()
}

pub fn only(t: &[(Instant, Telegram)]) -> Vec<Telegram> {
    t.iter().map(|(_, t)| *t).collect()
}

/// A log that keeps its lines, for tests to read.
pub fn log() -> (Log, Arc<Mutex<Vec<String>>>) {
    let lines = Arc::new(Mutex::new(Vec::new()));
    let l = lines.clone();
    (Arc::new(move |s| l.lock().unwrap().push(s)), lines)
}

pub fn robot(spec: &str) -> BridgeRobot {
    spec.parse().unwrap_or_else(|e| panic!("{spec}: {e}"))
}

/// A bridge on a free loopback port, closing idle clients after the default 2 s.
pub fn bridge(robots: Vec<BridgeRobot>, timeout: Duration) -> (Bridge, Arc<Mutex<Vec<String>>>) {
    bridge_idle(robots, timeout, easyrobots_io::nxt::bridge::IDLE_TIMEOUT)
}

/// A bridge on a free loopback port that closes a client after `idle` without a frame.
pub fn bridge_idle(
    robots: Vec<BridgeRobot>,
    timeout: Duration,
    idle: Duration,
) -> (Bridge, Arc<Mutex<Vec<String>>>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let (log, lines) = log();
    let config = BridgeConfig {
        robots,
        timeout,
        idle,
    };
    let b = Bridge::start(listener, config, log).unwrap();
    (b, lines)
}

// --- The wire protocol, written by hand from docs/protocols.md. ---

/// A hello: "ERNX", version (u16 LE), two zero bytes.
pub fn hello(version: u16) -> Vec<u8> {
    let mut h = b"ERNX".to_vec();
    h.extend_from_slice(&version.to_le_bytes());
    h.extend_from_slice(&[0, 0]);
    h
}

/// A speeds frame: u16 LE body length, then 1, seq (u32 LE), time µs (u64 LE), count, and per
/// robot the MAC, the wheel count and the speeds as f32 LE.
pub fn speeds(seq: u32, time_us: u64, robots: &[([u8; 6], &[f32])]) -> Vec<u8> {
    let mut body = vec![1];
    body.extend_from_slice(&seq.to_le_bytes());
    body.extend_from_slice(&time_us.to_le_bytes());
    body.push(robots.len() as u8);
    for (mac, wheels) in robots {
        body.extend_from_slice(mac);
        body.push(wheels.len() as u8);
        for w in *wheels {
            body.extend_from_slice(&w.to_le_bytes());
        }
    }
    let mut f = (body.len() as u16).to_le_bytes().to_vec();
    f.extend_from_slice(&body);
    f
}

/// A client of the bridge speaking by hand: connects, sends `hello`, reads the bridge's.
pub struct RawClient {
    pub stream: TcpStream,
}

impl RawClient {
    pub fn connect(b: &Bridge, version: u16) -> RawClient {
        let mut stream = TcpStream::connect(b.local_addr()).unwrap();
        stream.set_read_timeout(Some(PATIENCE)).unwrap();
        stream.write_all(&hello(version)).unwrap();
        let mut h = [0u8; 8];
        stream.read_exact(&mut h).unwrap();
        assert_eq!(h.to_vec(), hello(1), "the bridge's hello");
        RawClient { stream }
    }

    /// Like [`RawClient::connect`], from the local address `ip` (one of the loopback's).
    pub fn connect_from(b: &Bridge, ip: &str) -> RawClient {
        use socket2::{Domain, Socket, Type};
        let socket = Socket::new(Domain::IPV4, Type::STREAM, None).unwrap();
        let local: std::net::SocketAddr = format!("{ip}:0").parse().unwrap();
        socket.bind(&local.into()).unwrap();
        socket.connect(&b.local_addr().into()).unwrap();
        let mut stream: TcpStream = socket.into();
        stream.set_read_timeout(Some(PATIENCE)).unwrap();
        stream.write_all(&hello(1)).unwrap();
        let mut h = [0u8; 8];
        stream.read_exact(&mut h).unwrap();
        assert_eq!(h.to_vec(), hello(1), "the bridge's hello");
        RawClient { stream }
    }

    pub fn send(&mut self, bytes: &[u8]) {
        self.stream.write_all(bytes).unwrap();
    }

    /// Everything until the bridge closes the connection.
    pub fn read_to_end(&mut self) -> Vec<u8> {
        let mut out = Vec::new();
        self.stream.read_to_end(&mut out).unwrap();
        out
    }
}

/// An error frame's text: u16 LE length, kind 2, UTF-8.
pub fn error_text(bytes: &[u8]) -> String {
    assert!(bytes.len() >= 3, "no error frame: {bytes:?}");
    let len = usize::from(u16::from_le_bytes([bytes[0], bytes[1]]));
    assert_eq!(bytes.len(), 2 + len, "one frame, then the end: {bytes:?}");
    assert_eq!(bytes[2], 2, "an error frame");
    String::from_utf8(bytes[3..].to_vec()).unwrap()
}

pub const MAC_A: [u8; 6] = [0x00, 0x16, 0x53, 0x01, 0x4e, 0x3b];
pub const MAC_B: [u8; 6] = [0x00, 0x16, 0x53, 0x0a, 0x0b, 0x0c];
