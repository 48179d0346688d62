//! The child JVM as a process: spawning it so that it cannot outlive us, reading its lines with
//! a bound, and keeping the tail of its stderr for error messages.

use std::collections::VecDeque;
use std::io::{self, Read};
use std::os::fd::AsFd;
use std::os::unix::process::CommandExt;
use std::process::{Child, Command};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use nix::errno::Errno;
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
#[cfg(target_os = "linux")]
use nix::sys::prctl;
use nix::sys::signal::Signal;
use nix::unistd::{getppid, Pid};

use super::protocol::MAX_LINE;

type Job = Box<dyn FnOnce() + Send>;

/// Spawns `cmd` so that the child is killed when this process ends, however it ends.
///
/// `PR_SET_PDEATHSIG` fires when the *thread* that forked the child exits, not the process; the
/// thread that builds a behaviour may be short-lived (a test, a loader), so every child is
/// forked by one thread that lives as long as the process. The child also gets a process group
/// of its own, so that a Ctrl-C in the terminal reaches only us, and we stop it in order.
pub fn spawn(mut cmd: Command) -> io::Result<Child> {
    static SPAWNER: OnceLock<mpsc::Sender<Job>> = OnceLock::new();
    let spawner = SPAWNER.get_or_init(|| {
        let (tx, rx) = mpsc::channel::<Job>();
        let started = std::thread::Builder::new()
            .name("easyrobots-jvm-spawner".into())
            // Bounded by the sender, which lives in a static: the thread lives as long as the
            // process, which is the point.
            .spawn(move || rx.iter().for_each(|job| job()));
        if let Err(e) = started {
            eprintln!("easyrobots: cannot start the JVM spawner thread: {e}");
        }
        tx
    });
    let parent = Pid::from_raw(std::process::id() as i32);
    cmd.process_group(0);
    // SAFETY: the closure runs between fork and exec and makes only two system calls
    // (prctl, getppid); it allocates nothing and takes no lock.
    unsafe {
        cmd.pre_exec(move || {
            // Linux only; elsewhere the child still exits when its stdin closes.
            #[cfg(target_os = "linux")]
            prctl::set_pdeathsig(Signal::SIGKILL)
                .map_err(|e| io::Error::from_raw_os_error(e as i32))?;
            // The parent may have died between fork and prctl: then nobody would kill us.
            if getppid() != parent {
                return Err(io::Error::from_raw_os_error(Errno::ESRCH as i32));
            }
            Ok(())
        });
    }
    let (tx, rx) = mpsc::channel();
    let job: Job = Box::new(move || {
        let _ = tx.send(cmd.spawn());
    });
    spawner
        .send(job)
        .map_err(|_| io::Error::other("the JVM spawner thread is not running"))?;
    rx.recv()
        .map_err(|_| io::Error::other("the JVM spawner thread stopped"))?
}

/// Ends `child`'s process group, which [`spawn`] made for it: the JVM and every process it
/// started that did not leave the group. Call it before the child is reaped (a group's number
/// stays its own while its leader is unreaped).
pub fn kill_group(child: &Child) {
    if let Ok(pid) = i32::try_from(child.id()) {
        let _ = nix::sys::signal::killpg(Pid::from_raw(pid), Signal::SIGKILL);
    }
}

/// Whether `child` has exited, without reaping it (so that its group can still be ended).
pub fn exited(child: &Child) -> bool {
    use nix::sys::wait::{waitid, Id, WaitPidFlag, WaitStatus};
    let Ok(pid) = i32::try_from(child.id()) else {
        return true;
    };
    let flags = WaitPidFlag::WEXITED | WaitPidFlag::WNOHANG | WaitPidFlag::WNOWAIT;
    match waitid(Id::Pid(Pid::from_raw(pid)), flags) {
        Ok(WaitStatus::StillAlive) => false,
        Ok(_) => true,
        // Reaped already, or not ours: nothing is left to wait for.
        Err(_) => true,
    }
}

/// Why a line could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// The other end closed: the child exited or was killed.
    Closed,
    /// A line longer than [`MAX_LINE`].
    TooLong,
    /// Not UTF-8.
    NotUtf8,
    /// The deadline passed first.
    TimedOut,
    /// The read failed.
    Io(io::Error),
}

/// Lines from a pipe, each at most [`MAX_LINE`] bytes.
pub struct Lines<R> {
    inner: R,
    buf: Vec<u8>,
    /// Bytes of `buf` already searched for a newline.
    scanned: usize,
}

impl<R: Read + AsFd> Lines<R> {
    /// Lines of `inner`.
    pub fn new(inner: R) -> Self {
        Lines {
            inner,
            buf: Vec::with_capacity(4096),
            scanned: 0,
        }
    }

    /// Reads the next line into `line` (cleared first, without its newline). Waits until
    /// `deadline` if one is given, else as long as it takes.
    pub fn read_line(
        &mut self,
        line: &mut String,
        deadline: Option<Instant>,
    ) -> Result<(), ReadError> {
        line.clear();
        // Bounded: each turn reads at least one byte, and the buffer is capped at MAX_LINE.
        loop {
            if let Some(i) = self.buf[self.scanned..].iter().position(|&b| b == b'\n') {
                let end = self.scanned + i;
                let ok = match std::str::from_utf8(&self.buf[..end]) {
                    Ok(t) => {
                        line.push_str(t);
                        true
                    }
                    Err(_) => false,
                };
                self.buf.drain(..=end);
                self.scanned = 0;
                return if ok { Ok(()) } else { Err(ReadError::NotUtf8) };
            }
            self.scanned = self.buf.len();
            if self.buf.len() > MAX_LINE {
                return Err(ReadError::TooLong);
            }
            if let Some(d) = deadline {
                let left = d.saturating_duration_since(Instant::now());
                let ms = u16::try_from(left.as_millis().max(1)).unwrap_or(u16::MAX);
                let mut fds = [PollFd::new(self.inner.as_fd(), PollFlags::POLLIN)];
                match poll(&mut fds, PollTimeout::from(ms)) {
                    Ok(0) if Instant::now() >= d => return Err(ReadError::TimedOut),
                    Ok(0) | Err(Errno::EINTR) => continue,
                    Ok(_) => {}
                    Err(e) => return Err(ReadError::Io(e.into())),
                }
            }
            let mut chunk = [0u8; 8192];
            match self.inner.read(&mut chunk) {
                Ok(0) => return Err(ReadError::Closed),
                Ok(n) => self.buf.extend_from_slice(&chunk[..n]),
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(ReadError::Io(e)),
            }
        }
    }
}

/// The last lines a child wrote to stderr.
pub type Tail = Arc<Mutex<VecDeque<String>>>;

/// How many stderr lines an error message shows.
pub const TAIL_LINES: usize = 20;

/// Copies a child's stderr to ours, each line prefixed, keeping the last [`TAIL_LINES`]. The
/// returned receiver disconnects when the child's stderr is closed (it has exited).
pub fn drain_stderr(
    mut stderr: impl Read + Send + 'static,
    prefix: String,
) -> io::Result<(Tail, mpsc::Receiver<()>)> {
    let tail: Tail = Arc::default();
    let (done, finished) = mpsc::channel();
    let keep = tail.clone();
    std::thread::Builder::new()
        .name("easyrobots-jvm-stderr".into())
        .spawn(move || {
            let _done = done;
            let mut pending = Vec::new();
            let mut chunk = [0u8; 4096];
            let emit = |bytes: &[u8]| {
                let line = String::from_utf8_lossy(bytes).into_owned();
                eprintln!("{prefix}{line}");
                let mut t = keep.lock().unwrap_or_else(|p| p.into_inner());
                if t.len() == TAIL_LINES {
                    t.pop_front();
                }
                t.push_back(line);
            };
            // Bounded by the child's life: read returns 0 once its stderr is closed.
            loop {
                match stderr.read(&mut chunk) {
                    Ok(0) | Err(_) => break,
                    Ok(n) => pending.extend_from_slice(&chunk[..n]),
                }
                while let Some(i) = pending.iter().position(|&b| b == b'\n') {
                    emit(&pending[..i]);
                    pending.drain(..=i);
                }
                if pending.len() > 4096 {
                    emit(&pending);
                    pending.clear();
                }
            }
            if !pending.is_empty() {
                emit(&pending);
            }
        })?;
    Ok((tail, finished))
}
