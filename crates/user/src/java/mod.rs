//! `JavaStrategy`: the seed's user behaviours in Java, as written (seed §7.2.1, SPEC §6).
//!
//! The user's class is compiled with the JDK's `javac` at load ([`compile`]), together with the
//! support classes we ship (`AbstractStrategy` and a host program), and run in a child JVM of
//! its own at activation ([`start`]). A JVM in a child process rather than in ours (JNI) keeps
//! a crash, an endless loop or a `System.exit` in user code away from the control loop: the
//! child is killed, the behaviour stopped, the rest runs on. The child and we speak the line
//! protocol of docs/protocols.md over its stdin and stdout; its stderr (and the user's
//! `System.out`) is copied to ours.
//!
//! A tick is blocking: it writes one line and waits for the reply. The runtime runs it off the
//! control thread with a deadline, and stops a hung one with [`BehaviourLogic::interrupter`],
//! which kills the child.

mod child;
mod compile;
mod error;
mod protocol;

use std::io::Write;
use std::process::{Child, ChildStdin, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use easyrobots_core::behaviour::{BehaviourError, BehaviourLogic, Commands, Interrupter, Tick};
use easyrobots_core::geometry::Twist;
use easyrobots_core::model::{Application, Behaviour, BehaviourKind, EntityHandle};
use easyrobots_core::text;

pub use compile::{cache_root, compile, compile_with, Compiled, Jdk};
pub use error::{JavaError, JavacError};
pub use protocol::VERSION;

use child::{Lines, ReadError, Tail};
use protocol::{HelloError, ReplyError};

/// How long the JVM may take to load the user's class and construct it. JVM start-up is a few
/// hundred milliseconds; this only catches a constructor that never returns.
pub const START_TIMEOUT: Duration = Duration::from_secs(30);

/// Compiles the behaviour's file if the cache does not have it yet and starts its JVM: the
/// running logic of one activation.
pub fn build(spec: &Behaviour, app: &Application) -> Result<Box<dyn BehaviourLogic>, JavaError> {
    let BehaviourKind::Java { file } = &spec.kind else {
        return Err(JavaError::NotJava(spec.id.clone()));
    };
    let compiled = compile(file)?;
    Ok(Box::new(start(&compiled, spec, app)?))
}

/// Starts a JVM running `compiled` for behaviour `spec` and waits for its hello.
pub fn start(
    compiled: &Compiled,
    spec: &Behaviour,
    app: &Application,
) -> Result<JavaStrategy, JavaError> {
    start_within(compiled, spec, app, START_TIMEOUT)
}

/// [`start`] with the time the class has to load and construct.
pub fn start_within(
    compiled: &Compiled,
    spec: &Behaviour,
    app: &Application,
    timeout: Duration,
) -> Result<JavaStrategy, JavaError> {
    let entity = |h: EntityHandle| Ent {
        handle: h,
        wire: protocol::escaped(&app.entities[h].id),
        id: app.entities[h].id.clone(),
    };
    let controlled: Vec<Ent> = spec.controlled.iter().map(|&h| entity(h)).collect();
    let mut entities = controlled.clone();
    for &h in &spec.referenced {
        if !entities.iter().any(|e| e.handle == h) {
            entities.push(entity(h));
        }
    }

    let mut cmd = Command::new(&compiled.jdk.java);
    // The serial collector: one GC thread and the quickest start; a behaviour allocates little.
    cmd.args([
        "-XX:+UseSerialGC",
        "-Xshare:auto",
        "-Djava.awt.headless=true",
    ])
    .arg("-cp")
    .arg(&compiled.classes)
    .arg(compile::HOST_CLASS)
    .arg(&compiled.class)
    .arg(controlled.len().to_string())
    .args(entities.iter().map(|e| &e.wire))
    .stdin(Stdio::piped())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    let spawn_error = |source| JavaError::Io {
        what: format!(
            "behaviour {:?}: cannot start the JVM {}",
            spec.id,
            compiled.jdk.java.display()
        ),
        source,
    };
    let mut child = child::spawn(cmd).map_err(spawn_error)?;
    let pid = child.id();
    let (stdin, stdout, stderr) =
        match (child.stdin.take(), child.stdout.take(), child.stderr.take()) {
            (Some(i), Some(o), Some(e)) => (i, o, e),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(spawn_error(std::io::Error::other("no pipes to the JVM")));
            }
        };
    let shared = Arc::new(Shared {
        child: Mutex::new(Some(child)),
        status: Mutex::new(None),
        interrupted: AtomicBool::new(false),
    });
    let (tail, stderr_closed) = match child::drain_stderr(stderr, format!("[{}] ", spec.id)) {
        Ok(t) => t,
        Err(e) => {
            shared.kill();
            return Err(spawn_error(e));
        }
    };
    let mut logic = JavaStrategy {
        id: spec.id.clone(),
        class: compiled.class.clone(),
        pid,
        stdin,
        lines: Lines::new(stdout),
        shared,
        tail,
        stderr_closed,
        speeds: vec![None; controlled.len()],
        controlled_wire: controlled.iter().map(|e| e.wire.clone()).collect(),
        controlled,
        entities,
        seq: 0,
        line: String::new(),
        reply: String::new(),
        waiting: None,
        failed: None,
    };
    let start_error = |logic: &mut JavaStrategy, message: String| {
        logic.shared.kill();
        JavaError::Start {
            behaviour: logic.id.clone(),
            class: logic.class.clone(),
            message,
        }
    };
    let deadline = Instant::now() + timeout;
    let mut reply = String::new();
    // Looked at every 100 ms: a start that is no longer wanted (its behaviour dropped, or its
    // offloader's start deadline passed) kills the JVM instead of waiting out `timeout`.
    let unwanted = crate::offload::build_stop();
    let read = loop {
        let slice = deadline.min(Instant::now() + Duration::from_millis(100));
        match logic.lines.read_line(&mut reply, Some(slice)) {
            Err(ReadError::TimedOut) if Instant::now() < deadline => {
                if unwanted.as_ref().is_some_and(|u| u.load(Ordering::SeqCst)) {
                    return Err(start_error(
                        &mut logic,
                        "its start was called off (the behaviour was stopped, or did not start in time)".into(),
                    ));
                }
            }
            r => break r,
        }
    };
    match read {
        Ok(()) => match protocol::hello(&reply) {
            Ok(()) => Ok(logic),
            Err(HelloError::Failed(m)) => Err(start_error(&mut logic, m)),
            Err(HelloError::Version(v)) => Err(start_error(
                &mut logic,
                format!("its host speaks protocol version {v}, and we speak {VERSION}"),
            )),
            Err(HelloError::Garbage(l)) => Err(start_error(
                &mut logic,
                format!("its first line is not the host's hello: `{l}`"),
            )),
        },
        Err(ReadError::TimedOut) => Err(start_error(
            &mut logic,
            format!(
                "it did not load and construct the class within {}: does its constructor \
                 return?",
                text::human_duration(timeout)
            ),
        )),
        Err(e) => {
            let m = logic.died(&e, "while starting");
            Err(start_error(&mut logic, m))
        }
    }
}

/// An entity a tick sends.
#[derive(Debug, Clone)]
struct Ent {
    handle: EntityHandle,
    /// The id escaped for the wire.
    wire: String,
    /// The id as in the application file.
    id: String,
}

/// The child process, shared with the interrupter.
struct Shared {
    /// `None` once it has been killed and reaped: a pid is never signalled after it is reaped,
    /// so it cannot hit a process that reused the number.
    child: Mutex<Option<Child>>,
    status: Mutex<Option<ExitStatus>>,
    interrupted: AtomicBool,
}

impl Shared {
    /// Kills the child's whole process group (the JVM and anything it started: it runs in a
    /// group of its own, `child::spawn`), then reaps the JVM. The group is signalled while the
    /// JVM is not reaped yet, so its number cannot have been reused by another group.
    fn kill(&self) {
        let mut child = self.child.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(mut c) = child.take() {
            child::kill_group(&c);
            let _ = c.kill();
            if let Ok(s) = c.wait() {
                *self.status.lock().unwrap_or_else(|p| p.into_inner()) = Some(s);
            }
        }
    }

    /// The child's exit status, waiting up to `patience` for it to exit on its own, then
    /// killing it. Either way its process group is ended too.
    fn exit_status(&self, patience: Duration) -> Option<ExitStatus> {
        {
            let mut child = self.child.lock().unwrap_or_else(|p| p.into_inner());
            if let Some(c) = child.as_mut() {
                let until = Instant::now() + patience;
                // Bounded by `patience`. The JVM is looked at without being reaped, so that its
                // group can still be ended safely once it has exited.
                while Instant::now() < until && !child::exited(c) {
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
        }
        self.kill();
        *self.status.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// A running JavaStrategy: one child JVM, one line exchanged per tick.
pub struct JavaStrategy {
    id: String,
    class: String,
    pid: u32,
    stdin: ChildStdin,
    lines: Lines<ChildStdout>,
    shared: Arc<Shared>,
    tail: Tail,
    stderr_closed: mpsc::Receiver<()>,
    /// Controlled robots, then referenced entities not among them.
    entities: Vec<Ent>,
    controlled: Vec<Ent>,
    /// The controlled robots' ids as on the wire.
    controlled_wire: Vec<String>,
    speeds: Vec<Option<Twist>>,
    seq: u64,
    line: String,
    reply: String,
    /// The ids whose pose is not known yet, while the behaviour waits for them.
    waiting: Option<String>,
    /// Why an earlier tick failed: the logic is not ticked again.
    failed: Option<String>,
}

impl JavaStrategy {
    /// The child JVM's process id.
    pub fn pid(&self) -> u32 {
        self.pid
    }

    /// The user's class, fully qualified.
    pub fn class(&self) -> &str {
        &self.class
    }

    fn fail(&mut self, message: String) -> BehaviourError {
        self.shared.kill();
        let message = format!("behaviour {:?} ({}): {message}", self.id, self.class);
        self.failed = Some(message.clone());
        BehaviourError::Failed(message)
    }

    /// What to say when the child's pipe closed or broke `when`.
    fn died(&mut self, e: &ReadError, when: &str) -> String {
        match e {
            ReadError::TooLong => {
                return format!(
                    "the JVM wrote a line longer than {} {when}",
                    text::plural(protocol::MAX_LINE, "byte")
                )
            }
            ReadError::NotUtf8 => return format!("the JVM wrote a line that is not UTF-8 {when}"),
            ReadError::Io(e) => {
                return format!("reading the JVM's reply {when} failed: {e}");
            }
            ReadError::TimedOut | ReadError::Closed => {}
        }
        if self.shared.interrupted.load(Ordering::SeqCst) {
            return format!("the JVM was stopped {when}: its getSpeeds did not return in time");
        }
        let status = self.shared.exit_status(Duration::from_secs(1));
        // The last of stderr arrives when the child has exited; its drain closes then.
        let _ = self.stderr_closed.recv_timeout(Duration::from_secs(1));
        let mut m = match status {
            Some(s) => format!("the JVM exited {when} ({s})"),
            None => format!("the JVM stopped answering {when}"),
        };
        let tail = self.tail.lock().unwrap_or_else(|p| p.into_inner());
        if !tail.is_empty() {
            m.push_str("; its last output:");
            for l in tail.iter() {
                m.push_str("\n  ");
                m.push_str(l);
            }
        }
        m
    }
}

impl BehaviourLogic for JavaStrategy {
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        if let Some(m) = &self.failed {
            return Err(BehaviourError::Failed(m.clone()));
        }
        if self.shared.interrupted.load(Ordering::SeqCst) {
            return Err(
                self.fail("the JVM was stopped: its getSpeeds did not return in time".into())
            );
        }
        // getSpeeds is called only when every entity it reads is known: the seed's code
        // (positions.get(id)[0]) assumes so. Until then the robots stand still.
        let unseen = |e: &&Ent| tick.world.get(e.handle).is_none();
        if self.entities.iter().any(|e| unseen(&e)) {
            let missing = self.entities.iter().filter(unseen);
            self.waiting = Some(text::list(missing.map(|e| format!("`{}`", e.id)), 4));
            out.extend(tick.controlled.iter().map(|&r| (r, Twist::ZERO)));
            return Ok(());
        }
        self.waiting = None;
        self.seq += 1;
        let world = tick.world;
        protocol::tick_line(
            self.seq,
            self.entities.iter().map(|e| {
                let o = world.get(e.handle).expect("checked above");
                (e.wire.as_str(), o.pose, o.twist)
            }),
            &mut self.line,
        );
        // Formatted only on a failure: nothing is allocated on the way of a good tick.
        let when = |seq| format!("during getSpeeds (tick {seq})");
        if self.stdin.write_all(self.line.as_bytes()).is_err() {
            let m = self.died(&ReadError::Closed, &when(self.seq));
            return Err(self.fail(m));
        }
        let mut reply = std::mem::take(&mut self.reply);
        let read = self.lines.read_line(&mut reply, None);
        let parsed = read
            .map(|()| protocol::reply(&reply, self.seq, &self.controlled_wire, &mut self.speeds));
        let result = match parsed {
            Err(e) => {
                let m = self.died(&e, &when(self.seq));
                Err(self.fail(m))
            }
            Ok(Err(e)) => {
                let m = self.reply_error(e);
                Err(self.fail(m))
            }
            Ok(Ok(())) => {
                for &r in tick.controlled {
                    let twist = self
                        .controlled
                        .iter()
                        .position(|e| e.handle == r)
                        .and_then(|i| self.speeds[i])
                        .unwrap_or(Twist::ZERO);
                    out.push((r, twist));
                }
                Ok(())
            }
        };
        self.reply = reply;
        result
    }

    fn status(&self) -> Option<String> {
        if let Some(f) = &self.failed {
            return Some(format!("failed: {f}"));
        }
        self.waiting
            .as_ref()
            .map(|w| format!("waiting for a pose of {w}"))
    }

    fn interrupter(&self) -> Option<Interrupter> {
        let shared = self.shared.clone();
        Some(Arc::new(move || {
            shared.interrupted.store(true, Ordering::SeqCst);
            shared.kill();
        }))
    }
}

impl JavaStrategy {
    fn reply_error(&self, e: ReplyError) -> String {
        let ids = || self.controlled.iter().map(|e| e.id.as_str());
        match e {
            // The host's own checks of a result already say what getSpeeds did; an
            // exception's text starts with its class name, which has no space.
            ReplyError::Threw(m) if m.starts_with("getSpeeds ") || m.starts_with("the host ") => m,
            ReplyError::Threw(m) => format!("getSpeeds threw {m}"),
            ReplyError::NotControlled(id) => {
                let hint = text::closest(&id, ids())
                    .map(|c| format!("; did you mean `{c}`?"))
                    .unwrap_or_default();
                format!(
                    "getSpeeds returned a speed for `{id}`, which this behaviour does not \
                     control (it controls {}){hint}",
                    text::list(ids().map(|i| format!("`{i}`")), 4)
                )
            }
            ReplyError::NotFinite(id, v) => format!(
                "getSpeeds returned a speed for `{id}` that is not a finite number: {{{}}}",
                v.join(", ")
            ),
            ReplyError::Garbage(why, excerpt) => {
                format!("the JVM wrote a line that is not the protocol's ({why}): `{excerpt}`")
            }
        }
    }
}

impl Drop for JavaStrategy {
    fn drop(&mut self) {
        self.shared.kill();
    }
}
