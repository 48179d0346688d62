//! `easyrobots nxt-bridge`, the real binary, with a pseudo-terminal as the brick's serial
//! device: usage errors, SIGTERM stops the brick, and the kill-and-restart of issue 8 with an
//! NXTController thread (`easyrobots_io::nxt::spawn`, real slots) as the client.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::os::fd::{AsFd, OwnedFd};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use easyrobots_core::kinematics::WheelCommand;
use easyrobots_core::model::{Controller, ControllerKind, MacAddress};
use easyrobots_core::Twist;
use easyrobots_io::actuate::{Health, Slots};
use easyrobots_io::LocalClock;
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};

use crate::util::{easyrobots, TempFile};

const PATIENCE: Duration = Duration::from_secs(10);
const MAC: &str = "00:16:53:01:4E:3B";

/// A SETOUTPUTSTATE as LEGO lays it out: (port, power), after checking every other byte is
/// the raw-power telegram docs/protocols.md promises (length 12, 0x80 0x04, MOTORON|BRAKE,
/// regulation IDLE, turn 0, RUNNING, no tacho limit).
fn telegram(p: &[u8]) -> (u8, i8) {
    assert_eq!(p[..2], [12, 0], "the Bluetooth length prefix");
    assert_eq!(p[2..4], [0x80, 0x04], "SETOUTPUTSTATE, no reply");
    assert_eq!(p[6..14], [0x03, 0, 0, 0x20, 0, 0, 0, 0], "{p:02x?}");
    (p[4], p[5] as i8)
}

/// A pseudo-terminal as a brick's serial port; the master is read and decoded here.
struct Pty {
    path: PathBuf,
    got: Arc<Mutex<Vec<(Instant, u8, i8)>>>,
    stop: Arc<AtomicBool>,
    reader: Option<JoinHandle<()>>,
    _slave: OwnedFd,
}

impl Pty {
    fn new() -> Pty {
        let pty = nix::pty::openpty(None, None).unwrap();
        let path = nix::unistd::ttyname(pty.slave.as_fd()).unwrap();
        let got = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let reader = {
            let (got, stop) = (got.clone(), stop.clone());
            let mut master = File::from(pty.master);
            std::thread::spawn(move || {
                let mut pending = Vec::new();
                let mut buf = [0u8; 1024];
                while !stop.load(Ordering::SeqCst) {
                    let mut fds = [PollFd::new(master.as_fd(), PollFlags::POLLIN)];
                    if poll(&mut fds, PollTimeout::from(20u8)).unwrap_or(0) == 0 {
                        continue;
                    }
                    let Ok(n) = master.read(&mut buf) else {
                        continue;
                    };
                    let now = Instant::now();
                    pending.extend_from_slice(&buf[..n]);
                    let whole = pending.len() / 14 * 14;
                    let mut g = got.lock().unwrap();
                    for p in pending[..whole].chunks(14) {
                        let (port, power) = telegram(p);
                        g.push((now, port, power));
                    }
                    pending.drain(..whole);
                }
            })
        };
        Pty {
            path,
            got,
            stop,
            reader: Some(reader),
            _slave: pty.slave,
        }
    }

    fn len(&self) -> usize {
        self.got.lock().unwrap().len()
    }

    /// Waits for at least `n` telegrams; returns them all.
    fn wait_for(&self, n: usize) -> Vec<(Instant, u8, i8)> {
        let deadline = Instant::now() + PATIENCE;
        loop {
            let g = self.got.lock().unwrap().clone();
            if g.len() >= n {
                return g;
            }
            assert!(
                Instant::now() < deadline,
                "{} of {n} telegrams: {g:?}",
                g.len()
            );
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

/// The bridge binary, with its stderr read line by line.
struct BridgeProcess {
    child: Child,
    lines: mpsc::Receiver<String>,
}

impl BridgeProcess {
    fn start(args: &[&str]) -> BridgeProcess {
        let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
            .arg("nxt-bridge")
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (tx, lines) = mpsc::channel();
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for l in BufReader::new(err).lines().map_while(Result::ok) {
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        BridgeProcess { child, lines }
    }

    /// Waits for a line of stderr containing `text`; returns it.
    fn wait_line(&self, text: &str) -> String {
        let deadline = Instant::now() + PATIENCE;
        let mut seen = Vec::new();
        while Instant::now() < deadline {
            if let Ok(l) = self.lines.recv_timeout(Duration::from_millis(50)) {
                if l.contains(text) {
                    return l;
                }
                seen.push(l);
            }
        }
        panic!("no line with {text:?} on the bridge's stderr: {seen:?}");
    }

    /// The port from "listening on 127.0.0.1:PORT".
    fn port(&self) -> u16 {
        let l = self.wait_line("listening on 127.0.0.1:");
        l.rsplit(':').next().unwrap().parse().unwrap()
    }
}

impl Drop for BridgeProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[test]
fn bad_robots_and_a_port_in_use_are_usage_errors() {
    let out = easyrobots(["nxt-bridge", "--listen", "127.0.0.1:0"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("error: no robots to drive"), "{err}");
    assert!(err.contains("help: give --robot MAC=DEVICE"), "{err}");

    let out = easyrobots([
        "nxt-bridge",
        "--listen",
        "127.0.0.1:0",
        "--robot",
        "00:16:53:01:4E=/dev/rfcomm0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("\"00:16:53:01:4E\" is not a Bluetooth address"),
        "{err}"
    );

    let out = easyrobots([
        "nxt-bridge",
        "--listen",
        "127.0.0.1:0",
        "--robot",
        &format!("{MAC}=/dev/rfcomm0,signs=+-"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("2 signs for 3 wheels: give one per wheel"),
        "{err}"
    );

    let cfg = TempFile::with(
        "bridge-dup.txt",
        &format!("# two bricks\n{MAC}=/dev/rfcomm0\n\n{MAC}=/dev/rfcomm1 ports=CBA\n"),
    );
    let out = easyrobots([
        "nxt-bridge",
        "--listen",
        "127.0.0.1:0",
        "--config",
        cfg.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!(
            "robot {MAC} is given twice (/dev/rfcomm0 and /dev/rfcomm1)"
        )),
        "{err}"
    );

    let cfg = TempFile::with("bridge-bad.txt", "# one brick\n\nnonsense\n");
    let out = easyrobots([
        "nxt-bridge",
        "--listen",
        "127.0.0.1:0",
        "--config",
        cfg.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bridge-bad.txt:3: \"nonsense\" is not MAC=DEVICE"),
        "{err}"
    );

    let out = easyrobots([
        "nxt-bridge",
        "--listen",
        "127.0.0.1:0",
        "--robot",
        &format!("{MAC}=/dev/rfcomm0"),
        "--timeout",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("the timeout must be more than 0"), "{err}");

    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let out = easyrobots([
        "nxt-bridge",
        "--listen",
        &addr,
        "--robot",
        &format!("{MAC}=/dev/rfcomm0"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!(
            "cannot listen on {addr}: address in use (another program listens on it)"
        )),
        "{err}"
    );

    let out = easyrobots([
        "nxt-bridge",
        "--listen",
        "127.0.0.1",
        "--robot",
        &format!("{MAC}=/dev/rfcomm0"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "cannot listen on 127.0.0.1: invalid input parameter (expected ADDR:PORT, e.g. \
             0.0.0.0:7070)"
        ),
        "{err}"
    );

    // 192.0.2.1 is TEST-NET-1 (RFC 5737): no interface of this machine has it.
    let out = easyrobots([
        "nxt-bridge",
        "--listen",
        "192.0.2.1:7070",
        "--robot",
        &format!("{MAC}=/dev/rfcomm0"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "cannot listen on 192.0.2.1:7070: address not available (no local interface has this \
             address)"
        ),
        "{err}"
    );
}

#[test]
fn sigterm_stops_every_brick_and_exits_0() {
    let (a, b) = (Pty::new(), Pty::new());
    let cfg = TempFile::with(
        "bridge-term.txt",
        &format!(
            "{MAC}={}   # the first\n00:16:53:0A:0B:0C={} ports=CB signs=-+\n",
            a.path.display(),
            b.path.display()
        ),
    );
    let mut bridge = BridgeProcess::start(&[
        "--listen",
        "127.0.0.1:0",
        "--config",
        cfg.path().to_str().unwrap(),
    ]);
    bridge.port();
    // Each brick is stopped when its device opens.
    a.wait_for(3);
    b.wait_for(3);
    let pid = nix::unistd::Pid::from_raw(bridge.child.id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM).unwrap();
    bridge.wait_line("stopping every robot");
    let status = bridge.child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
    for pty in [&a, &b] {
        let t = pty.wait_for(6);
        let last: Vec<(u8, i8)> = t[3..].iter().map(|&(_, p, w)| (p, w)).collect();
        assert_eq!(last, vec![(0, 0), (1, 0), (2, 0)]);
    }
}

fn controller(port: u16) -> Controller {
    Controller {
        id: "nxt".into(),
        kind: ControllerKind::Nxt {
            host: "127.0.0.1".into(),
            port,
            period: Duration::from_millis(20),
        },
    }
}

/// Issue 8: kill the bridge mid-run and start it again. The client reconnects within a second
/// of the new bridge listening (its backoff is at most 500 ms: docs/protocols.md), sends only
/// speeds decided after the reconnect, and the new bridge's first bytes stop the brick.
#[test]
fn a_bridge_killed_and_restarted_is_found_again_and_sent_only_fresh_speeds() {
    let pty = Pty::new();
    // 100 rad/s at full power: a command of n rad/s on wheel 1 is power n, so each telegram
    // names the command it came from (n counts up from 1; wheel 2 carries the hundreds).
    let robot = format!("{MAC}={},fullSpeed=100", pty.path.display());
    let first = BridgeProcess::start(&["--listen", "127.0.0.1:0", "--robot", &robot]);
    let port = first.port();
    let listen = format!("127.0.0.1:{port}");

    let slots = Slots::new(1);
    let clock = LocalClock::new();
    let (tx, health) = mpsc::channel::<Health>();
    let client = easyrobots_io::nxt::spawn(
        &controller(port),
        vec![MAC.parse::<MacAddress>().unwrap()],
        slots.clone(),
        clock,
        Box::new(move |h| tx.send(h).is_ok()),
    )
    .unwrap();
    // The control thread: a new command every 10 ms; when each was put, by number.
    let put_at: Arc<Mutex<Vec<Instant>>> = Arc::new(Mutex::new(vec![Instant::now()]));
    let running = Arc::new(AtomicBool::new(true));
    let paused = Arc::new(AtomicBool::new(false));
    let count = Arc::new(AtomicU64::new(0));
    let driver = {
        let (slots, put_at, running, paused, count) = (
            slots.clone(),
            put_at.clone(),
            running.clone(),
            paused.clone(),
            count.clone(),
        );
        std::thread::spawn(move || {
            let mut n: u64 = 1;
            while running.load(Ordering::SeqCst) && n < 10_000 {
                if paused.load(Ordering::SeqCst) {
                    std::thread::sleep(Duration::from_millis(1));
                    continue;
                }
                let w = [(n % 100) as f64, (n / 100) as f64, 0.0];
                let command = WheelCommand {
                    body: Twist::new(0.0, 0.0, 0.0),
                    wheels: w.into_iter().collect(),
                    limited: w.into_iter().collect(),
                    scale: 1.0,
                };
                slots.put(0, &command, clock.now());
                slots.wake();
                put_at.lock().unwrap().push(Instant::now());
                count.store(n, Ordering::SeqCst);
                n += 1;
                std::thread::sleep(Duration::from_millis(10));
            }
        })
    };
    let connected = |what: &str, connects: u64| -> Instant {
        let deadline = Instant::now() + PATIENCE;
        while Instant::now() < deadline {
            if let Ok(h) = health.recv_timeout(Duration::from_millis(20)) {
                if h.connected && h.connects == connects {
                    return Instant::now();
                }
            }
        }
        panic!("never {what}");
    };
    connected("connected", 1);
    // Driven: telegrams beyond the 3 stops of the opening.
    pty.wait_for(3 + 3 * 5);

    // The control thread decides nothing more while the bridge is gone: its last command
    // stays the latest in the slots, the very one a replay would send.
    paused.store(true, Ordering::SeqCst);
    let mut first = first;
    first.child.kill().unwrap(); // SIGKILL: no chance to stop the brick
    first.child.wait().unwrap();
    let killed = Instant::now();
    let before_restart = pty.len();
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(pty.len(), before_restart, "nothing writes to the brick");

    let restarted = Instant::now();
    let second = BridgeProcess::start(&["--listen", &listen, "--robot", &robot]);
    second.wait_line(&format!("listening on {listen}"));
    let listening = Instant::now();
    let reconnected = connected("reconnected", 2);
    let took = reconnected.duration_since(listening);
    assert!(took < Duration::from_secs(1), "reconnected after {took:?}");

    // Five periods connected with nothing fresh: the brick gets the stops of the opening only.
    std::thread::sleep(Duration::from_millis(100));
    let t = pty.wait_for(before_restart + 3);
    assert_eq!(t.len(), before_restart + 3, "{:?}", &t[before_restart..]);
    paused.store(false, Ordering::SeqCst);
    let t = pty.wait_for(before_restart + 3 + 3 * 5);
    running.store(false, Ordering::SeqCst);
    driver.join().unwrap();
    let after: Vec<(u8, i8)> = t[before_restart..]
        .iter()
        .map(|&(_, p, w)| (p, w))
        .collect();
    // The new bridge's first bytes stop the brick ...
    assert_eq!(after[..3], [(0, 0), (1, 0), (2, 0)], "{after:?}");
    // ... and then come only commands put after it was started: never one from before.
    let put_at = put_at.lock().unwrap();
    for c in after[3..].chunks(3) {
        assert_eq!((c[0].0, c[1].0, c[2].0), (0, 1, 2));
        let n = c[0].1 as usize + 100 * c[1].1 as usize;
        assert!(
            n >= 1 && n < put_at.len(),
            "command {n} of {}",
            put_at.len()
        );
        assert!(
            put_at[n] > restarted,
            "command {n} was put {:?} before the restart (killed {:?} before it)",
            restarted.duration_since(put_at[n]),
            restarted.duration_since(killed)
        );
    }
    drop(client);
    assert!(count.load(Ordering::SeqCst) > 0);
}

/// Issue 17: sixteen connections that send the hello and nothing more used to hold every slot
/// of the bridge, and the real controller was refused ("the bridge already serves 16 clients")
/// for as long as they stayed. Now they are stale once silent past the robots' timeout (300 ms)
/// and closed after 2 s without a frame, and the NXTController, retrying, gets in and drives the
/// brick.
#[test]
fn issue_17_sixteen_clients_that_send_only_the_hello_do_not_lock_the_controller_out() {
    use std::io::Write;
    use std::net::TcpStream;
    let pty = Pty::new();
    // 100 rad/s at full power: 42 rad/s on wheel 1 is power 42.
    let robot = format!("{MAC}={},fullSpeed=100", pty.path.display());
    let bridge = BridgeProcess::start(&["--listen", "127.0.0.1:0", "--robot", &robot]);
    let port = bridge.port();
    pty.wait_for(3);
    let squatters: Vec<TcpStream> = (0..16)
        .map(|_| {
            let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
            s.set_read_timeout(Some(PATIENCE)).unwrap();
            s.write_all(b"ERNX\x01\x00\x00\x00").unwrap();
            let mut h = [0u8; 8];
            s.read_exact(&mut h).unwrap();
            assert_eq!(&h, b"ERNX\x01\x00\x00\x00", "the bridge's hello");
            s
        })
        .collect();

    let slots = Slots::new(1);
    let clock = LocalClock::new();
    let client = easyrobots_io::nxt::spawn(
        &controller(port),
        vec![MAC.parse::<MacAddress>().unwrap()],
        slots.clone(),
        clock,
        Box::new(|_| true),
    )
    .unwrap();
    // Commands keep coming, as from a control loop: the client sends only fresh ones.
    let deadline = Instant::now() + PATIENCE;
    let (port_a, power) = loop {
        let w = [42.0, 0.0, 0.0];
        let command = WheelCommand {
            body: Twist::new(0.0, 0.0, 0.0),
            wheels: w.into_iter().collect(),
            limited: w.into_iter().collect(),
            scale: 1.0,
        };
        slots.put(0, &command, clock.now());
        slots.wake();
        let got = pty.got.lock().unwrap().clone();
        if let Some(&(_, p, w)) = got.iter().find(|&&(_, _, power)| power != 0) {
            break (p, w);
        }
        assert!(
            Instant::now() < deadline,
            "the controller never drove the brick: {got:?}"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!((port_a, power), (0, 42));
    drop(client);
    drop(squatters);
}
