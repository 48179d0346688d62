//! `easyrobots run`: an application on the wall clock, fed by the network vision its file
//! declares (docs/cli.md, docs/ARCHITECTURE.md "Threads").
//!
//! The main thread becomes the control thread: it owns the driver, which owns the runtime.
//! Its plant polls the network sensors' sockets beside the driver's inbox, and reads and
//! decodes each datagram on the control thread, so that a frame and the tick it makes due share
//! one wake-up; Ctrl-C (or SIGTERM) puts a shutdown on the inbox; on a terminal, a status
//! thread asks the driver for a snapshot four times a second and redraws one line. The driver's
//! sink is a `Router`: each robot's commands go into its controller's latest-value slots, and
//! each physical controller (NXT, grSim) sends them from its own thread, reporting its health
//! on the inbox.

use std::io::{IsTerminal, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use easyrobots::{report, trace};
use easyrobots_core::kinematics::WheelCommand;
use easyrobots_core::model::{
    Application, ControllerKind, EntityHandle, GlobalSource, PhysicalRobot, SensorKind,
};
use easyrobots_core::text;
use easyrobots_io::actuate::{ControllerThread, Route, Router, Slots};
use easyrobots_io::net::{self, LocalClock};
use easyrobots_io::realtime::Loaded;
use easyrobots_io::{Listener, RealTime};
use easyrobots_runtime::driver::{Command, Driver, Ended, Inbox, Input, Logic, SourceCounts};
use easyrobots_runtime::registry::Registry;
use easyrobots_runtime::{Generation, Runtime, WheelSink};
use easyrobots_user::offload::{Cancel, Timing};

use crate::{create_parent, load, start_behaviours, Failure};

/// How often the status line is redrawn.
const STATUS_EVERY: Duration = Duration::from_millis(250);

/// Says which robots have no controller, and which sensors nothing feeds in a real run.
fn notes(app: &Application) -> Vec<String> {
    let mut notes = Vec::new();
    let loose: Vec<&str> = app
        .robots()
        .filter(|(_, _, r)| r.physical.is_none())
        .map(|(_, e, _)| e.id.as_str())
        .collect();
    if !loose.is_empty() {
        notes.push(format!(
            "{} no physicalRobot: {} wheel speeds are computed and sent nowhere",
            if loose.len() == 1 {
                format!("robot {:?} has", report::short(loose[0]))
            } else {
                format!(
                    "robots {} have",
                    text::list(loose.iter().map(|r| format!("{:?}", report::short(r))), 8)
                )
            },
            if loose.len() == 1 { "its" } else { "their" }
        ));
    }
    for (_, s) in app.sensors.iter() {
        let fed = !matches!(
            s.kind,
            SensorKind::Plain | SensorKind::Global(GlobalSource::Bare)
        );
        if !fed {
            notes.push(format!(
                "sensor {:?} has no network source, so nothing feeds it in a real run",
                report::short(&s.id)
            ));
        }
    }
    notes
}

/// A run's links to the world, the driver's sink: the controllers behind the router (the
/// network sensors' intakes are the plant's). `POST /api/load` rebuilds them for the new file.
struct Links {
    router: Router,
    controllers: Vec<ControllerThread>,
    /// The hot-reload watcher of the running file's sources, and its stop flag.
    watching: Option<(Arc<AtomicBool>, std::thread::JoinHandle<()>)>,
}

impl WheelSink for Links {
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, now: Duration) {
        self.router.send(robot, command, now);
    }

    fn flush(&mut self, now: Duration) {
        self.router.flush(now);
    }
}

impl Links {
    /// Opens the network sensors' sockets and starts the controllers and watcher of `app`;
    /// what cannot start is added to `problems` and left out. The intakes are for the plant.
    fn start(
        app: &Arc<Application>,
        generation: Generation,
        clock: LocalClock,
        inbox: &Inbox,
        registry: &Arc<Registry>,
        cancel: &Cancel,
        problems: &mut Vec<String>,
    ) -> (Links, Vec<Listener>) {
        let listeners = listeners(app, generation, inbox, problems);
        let (router, controllers) = controllers(app, generation, clock, inbox, problems);
        let watching = watcher(app, registry.clone(), inbox.clone(), cancel.clone());
        let links = Links {
            router,
            controllers,
            watching,
        };
        (links, listeners)
    }

    /// Stops the watcher (it ends within one poll; nobody waits for it).
    fn stop_watching(&mut self) -> Option<std::thread::JoinHandle<()>> {
        let (done, thread) = self.watching.take()?;
        done.store(true, Ordering::Relaxed);
        Some(thread)
    }
}

/// Starts every physical controller's thread, and the router that sends to them. A
/// controller that cannot start is added to `problems`; its robots' commands go nowhere.
fn controllers(
    app: &Application,
    generation: Generation,
    clock: LocalClock,
    inbox: &Inbox,
    problems: &mut Vec<String>,
) -> (Router, Vec<ControllerThread>) {
    let mut routes = vec![None; app.entities.len()];
    let (mut all_slots, mut threads) = (Vec::new(), Vec::new());
    for (h, c) in app.controllers.iter() {
        let mine: Vec<EntityHandle> = app
            .robots()
            .filter(|(_, _, r)| r.physical.as_ref().is_some_and(|p| p.controller() == h))
            .map(|(e, _, _)| e)
            .collect();
        let slots = Slots::new(mine.len());
        let to_driver = inbox.clone();
        let report = Box::new(move |health| {
            to_driver.send(Input::Controller {
                generation,
                controller: h,
                health,
            })
        });
        let started = match &c.kind {
            ControllerKind::Nxt { .. } => {
                let macs = mine
                    .iter()
                    .filter_map(|&e| match app.entities[e].robot()?.physical.as_ref()? {
                        PhysicalRobot::Nxt { mac, .. } => Some(*mac),
                        _ => None,
                    })
                    .collect();
                easyrobots_io::nxt::spawn(c, macs, slots.clone(), clock, report)
            }
            ControllerKind::GrSim { .. } => {
                let robots = easyrobots_io::grsim::robots_of(app, h)
                    .into_iter()
                    .map(|(_, r)| r)
                    .collect();
                easyrobots_io::grsim::spawn(c, robots, slots.clone(), clock, report)
            }
        };
        match started {
            Ok(thread) => {
                for (index, e) in mine.iter().enumerate() {
                    routes[e.index()] = Some(Route {
                        controller: all_slots.len(),
                        index,
                    });
                }
                all_slots.push(slots);
                threads.push(thread);
            }
            Err(e) => problems.push(format!(
                "controller {:?} cannot start: {e}",
                report::short(&c.id)
            )),
        }
    }
    (Router::new(all_slots, routes), threads)
}

/// Opens one intake per network sensor, for the plant to read on the control thread. A
/// sensor that cannot listen is added to `problems`; nothing feeds it.
fn listeners(
    app: &Application,
    generation: Generation,
    inbox: &Inbox,
    problems: &mut Vec<String>,
) -> Vec<Listener> {
    let mut out = Vec::new();
    for (h, s) in app.sensors.iter() {
        let SensorKind::Global(source) = &s.kind else {
            continue;
        };
        if matches!(source, GlobalSource::Bare) {
            continue;
        }
        let listener =
            net::Intake::open(h, source).and_then(|intake| Listener::new(intake, generation));
        let listener = match listener {
            Ok(l) => l,
            Err(e) => {
                problems.push(format!(
                    "sensor {:?} cannot listen: {e}",
                    report::short(&s.id)
                ));
                continue;
            }
        };
        // Counters from the start, so a source that never hears anything says "0 datagrams".
        inbox.send(Input::Source {
            generation,
            sensor: h,
            counts: SourceCounts::default(),
        });
        let endpoint = source.endpoint().copied();
        if let Some(e) = endpoint {
            let how = if e.is_multicast() {
                match e.interface {
                    Some(i) => format!(" (multicast, joined on {i} and loopback)"),
                    None => " (multicast, joined on the default interface and loopback)".to_owned(),
                }
            } else {
                String::new()
            };
            eprintln!(
                "listening: sensor {:?} on {}{how}",
                report::short(&s.id),
                listener.intake().local_addr()
            );
        }
        out.push(listener);
    }
    out
}

/// Redraws the status line until `done`, asking the driver for a snapshot each time.
fn status_thread(inbox: Inbox, done: Arc<AtomicBool>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut before = None;
        while !done.load(Ordering::Relaxed) {
            std::thread::sleep(STATUS_EVERY);
            let Some(now) = inbox.ask(|reply| Command::Status { reply }) else {
                break;
            };
            let width = terminal_width().saturating_sub(1).max(20);
            let line = report::status_line(&now, before.as_ref(), width);
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r\x1b[2K{line}");
            let _ = err.flush();
            before = Some(now);
        }
        let _ = write!(std::io::stderr(), "\r\x1b[2K");
    })
}

/// How often the watcher looks at the behaviours' source files.
const WATCH_EVERY: Duration = Duration::from_millis(250);

/// Hot reload: polls the source file of every behaviour that has one (Java, scripts) and, when
/// one changes, builds the new version here, off the control thread (compiling Java takes a
/// second), and hands it to the driver to swap in ([`Command::Reload`]), saying on stderr what
/// came of it. A version that does not build is reported and the running one goes on. Polling
/// a few files' modification times costs nothing and needs no platform watcher.
fn watcher(
    app: &Arc<Application>,
    registry: Arc<Registry>,
    inbox: Inbox,
    cancel: Cancel,
) -> Option<(Arc<AtomicBool>, std::thread::JoinHandle<()>)> {
    let files: Vec<(easyrobots_core::model::BehaviourHandle, std::path::PathBuf)> = app
        .behaviours
        .iter()
        .filter_map(|(h, b)| Some((h, b.kind.source_file()?.to_path_buf())))
        .collect();
    if files.is_empty() {
        return None;
    }
    let app = app.clone();
    let done = Arc::new(AtomicBool::new(false));
    let stop = done.clone();
    let stamp = |p: &Path| {
        std::fs::metadata(p)
            .ok()
            .map(|m| (m.modified().ok(), m.len()))
    };
    let thread = std::thread::spawn(move || {
        let mut seen: Vec<_> = files.iter().map(|(_, p)| stamp(p)).collect();
        while !done.load(Ordering::Relaxed) {
            std::thread::sleep(WATCH_EVERY);
            for ((h, path), last) in files.iter().zip(seen.iter_mut()) {
                let now = stamp(path);
                if now == *last || now.is_none() {
                    continue;
                }
                *last = now;
                let spec = &app.behaviours[*h];
                let id = report::short(&spec.id).into_owned();
                // The new version starts on its own worker; it is swapped in once it runs, so
                // the running version goes on meanwhile, and for good if the new one fails.
                let built = registry.build(spec, &app).and_then(|mut logic| {
                    // Bounded by the logic's start deadline; a stop ends the wait.
                    loop {
                        match logic.wait_started(WATCH_EVERY) {
                            Ok(true) => return Ok(Some(logic)),
                            Ok(false) if done.load(Ordering::Relaxed) || cancel.is_cancelled() => {
                                return Ok(None)
                            }
                            Ok(false) => {}
                            Err(e) => return Err(e.to_string()),
                        }
                    }
                });
                let logic = match built {
                    Ok(Some(logic)) => logic,
                    Ok(None) => return,
                    Err(e) => {
                        eprintln!(
                            "{} changed but cannot be used; the running version goes on:\n  {e}",
                            path.display()
                        );
                        continue;
                    }
                };
                // Stopped meanwhile (the run ends, or another file was loaded): the new version
                // belongs to an application that is no longer running.
                if done.load(Ordering::Relaxed) {
                    return;
                }
                let answer = inbox.ask(|reply| Command::Reload {
                    id: spec.id.clone(),
                    logic: Some(Logic(logic)),
                    reply: Some(reply),
                });
                match answer {
                    None => return,
                    Some(Ok(true)) => eprintln!("reloaded {id:?} from {}", path.display()),
                    Some(Ok(false)) => {}
                    Some(Err(e)) => eprintln!("{id:?}: {}", report::runtime_error(&e)),
                }
            }
        }
    });
    Some((stop, thread))
}

/// `POST /api/load` in a run: after the old application's robots were sent zero, its links
/// are taken down and the new file's started. The old controllers send their zeros once more
/// and end on a thread of their own (a stuck link must not hold the control loop); the plant
/// has closed the old sockets already, so that the new ones can bind the same ports. What
/// cannot start is said on stderr and in the answer.
fn loader(
    clock: LocalClock,
    inbox: Inbox,
    registry: Arc<Registry>,
    cancel: Cancel,
) -> easyrobots_io::realtime::Loader<Links> {
    Box::new(move |links: &mut Links, app: &Application, generation| {
        let old = std::mem::take(&mut links.controllers);
        std::thread::spawn(move || drop(old));
        let _ = links.stop_watching();
        eprintln!("loaded {:?}", app.name.as_deref().unwrap_or("(unnamed)"));
        for n in notes(app) {
            eprintln!("note: {n}");
        }
        let mut problems = Vec::new();
        let app = Arc::new(app.clone());
        let (new, listeners) = Links::start(
            &app,
            generation,
            clock,
            &inbox,
            &registry,
            &cancel,
            &mut problems,
        );
        *links = new;
        for p in &problems {
            eprintln!("error: {p}");
        }
        Loaded {
            listeners,
            problems,
        }
    })
}

/// Joins `thread` if it ends within `patience`; else leaves it to end with the process.
fn join_within(thread: std::thread::JoinHandle<()>, patience: Duration) {
    let until = std::time::Instant::now() + patience;
    // Bounded by `patience`.
    while !thread.is_finished() && std::time::Instant::now() < until {
        std::thread::sleep(Duration::from_millis(5));
    }
    if thread.is_finished() {
        let _ = thread.join();
    }
}

/// The terminal's width from `COLUMNS`, or 100.
fn terminal_width() -> usize {
    std::env::var("COLUMNS")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(100)
}

/// `easyrobots run FILE`.
pub fn run(
    file: &Path,
    activate: &[String],
    duration: Option<Duration>,
    trace_path: Option<&Path>,
    ui_args: &crate::ui::Args,
) -> Result<(), Failure> {
    let loaded = load(file)?;
    crate::check_ids(&loaded.app, activate)?;
    let trace_out = match trace_path {
        Some(p) => {
            create_parent(p)?;
            let f = std::fs::File::create(p)
                .map_err(|e| Failure::io(format!("cannot create {}: {e}", p.display())))?;
            Some(std::io::BufWriter::new(f))
        }
        None => None,
    };
    for n in notes(&loaded.app) {
        eprintln!("note: {n}");
    }
    let clock = LocalClock::new();
    let (inbox, mailbox) = easyrobots_io::realtime::inbox()
        .map_err(|e| Failure::io(format!("cannot make the driver's inbox: {e}")))?;
    let mut runtime = Runtime::new(loaded.app);
    // User code never holds a tick: each tick uses its last completed result.
    let cancel = Cancel::default();
    let registry = Arc::new(crate::registry(Timing::REAL_TIME, &cancel));
    runtime.set_registry(registry.clone());
    let app = runtime.app().clone();
    // Receivers before anything runs: a port in use is an error before a robot moves.
    let mut problems = Vec::new();
    let (links, listeners) = Links::start(
        &app,
        runtime.generation(),
        clock,
        &inbox,
        &registry,
        &cancel,
        &mut problems,
    );
    if !problems.is_empty() {
        return Err(Failure::io(problems.join("\n")));
    }
    {
        let (inbox, cancel) = (inbox.clone(), cancel.clone());
        ctrlc::set_handler(move || {
            cancel.cancel();
            inbox.send(Input::Shutdown);
        })
        .map_err(|e| Failure::io(format!("cannot catch Ctrl-C: {e}")))?;
    }
    let api = crate::ui::start(ui_args, file, &mut runtime, inbox.clone())?;
    let mut plant = RealTime::new(clock, inbox.clone(), mailbox, links);
    for l in listeners {
        plant.listen(l);
    }
    if api.is_some() {
        plant = plant.with_loader(loader(
            clock,
            inbox.clone(),
            registry.clone(),
            cancel.clone(),
        ));
    }
    let mut driver = Driver::new(runtime, plant);
    start_behaviours(&app, activate, driver.runtime_mut(), &cancel)?;
    driver.settle();
    let mut trace_out = trace_out.map(|buf| trace::Writer::new(buf, driver.runtime_mut()));
    let mut io_error = None;
    if let Some(out) = trace_out.as_mut() {
        if let Err(e) = out.frame(driver.runtime(), None) {
            io_error.get_or_insert(e);
        }
    }
    let done = Arc::new(AtomicBool::new(false));
    let status_thread = std::io::stderr()
        .is_terminal()
        .then(|| status_thread(inbox.clone(), done.clone()));
    let end = duration.unwrap_or(Duration::MAX);
    // The trace is flushed after every line: a real run's trace can be followed as it grows.
    let mut frame = |runtime: &Runtime, io_error: &mut Option<std::io::Error>| {
        if let Some(out) = trace_out.as_mut() {
            if let Err(e) = out.frame(runtime, None).and_then(|()| out.flush()) {
                io_error.get_or_insert(e);
            }
        }
    };
    let ended = driver.run_until(end, |d| frame(d.runtime(), &mut io_error));
    // The last line shows what the robots were left with: zero, sent by `run_until`.
    frame(driver.runtime(), &mut io_error);
    // The API first: nothing can ask the driver any more.
    drop(api);
    // Every robot has been sent zero; now the threads around the driver end. The controllers
    // first: each sends its latest commands, the zeros, once more, reports, and ends. Then the
    // reports are taken in for the summary. Dropping the driver drops its inbox, so a status
    // request still queued there is answered with `None`.
    let links = driver.plant_mut().sink_mut();
    drop(std::mem::take(&mut links.controllers));
    let watching = links.stop_watching();
    for input in driver.plant_mut().pending() {
        if !matches!(input, Input::Shutdown | Input::Command(_)) {
            driver.handle(input);
        }
    }
    let unrouted = driver.plant().sink_ref().router.unrouted();
    let status = driver.status();
    // The application running at the end (another one if the API loaded it).
    let app = driver.runtime().app().clone();
    done.store(true, Ordering::Relaxed);
    let fields: Vec<String> = driver
        .plant()
        .listeners()
        .iter()
        .filter_map(|l| {
            let f = l.intake().field()?;
            // `sim --vision-out` sends no boundary: its walls are the field's edge.
            let boundary = match f.boundary_width_m {
                b if b > 0.0 => format!("boundary {} m", text::significant(b, 3)),
                _ => "no boundary".to_owned(),
            };
            Some(format!(
                "SSL-Vision geometry: the field is {} m × {} m (between the lines; {boundary})",
                text::significant(f.field_length_m, 4),
                text::significant(f.field_width_m, 4),
            ))
        })
        .collect();
    drop(driver);
    if let Some(t) = status_thread {
        let _ = t.join();
    }
    // The watcher ends within one look (it never waits long for anything); should it not, the
    // run does not wait for it: the process ends with it.
    if let Some(t) = watching {
        join_within(t, Duration::from_secs(1));
    }
    if let Some(mut out) = trace_out {
        if let Err(e) = out.flush() {
            io_error.get_or_insert(e);
        }
    }
    // A trace piped to a reader that went away (`--trace /dev/stdout | head`) is no error,
    // as for stdout: what it did not read, it did not want.
    if let Some(e) = io_error.filter(|e| e.kind() != std::io::ErrorKind::BrokenPipe) {
        return Err(Failure::io(format!("writing the trace: {e}")));
    }
    let mut summary = report::run_summary(
        &app,
        &status,
        status.now,
        ended == Ended::Shutdown,
        unrouted,
    );
    for f in fields {
        summary += &f;
        summary.push('\n');
    }
    crate::out(&summary);
    crate::none_failed(&status.behaviours)
}
