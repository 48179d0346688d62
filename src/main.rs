//! The `easyrobots` command: argument parsing, reports and exit codes. The work is done by the
//! library crates; this file only wires them to a terminal.

use std::ffi::OsString;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

mod batch;
mod bridge;
mod run;
mod ui;

use clap::{Parser, Subcommand};
use easyrobots::{plot, report, trace, vision_out};
use easyrobots_config::{ErrorKind, LoadError, Loaded};
use easyrobots_core::model::Application;
use easyrobots_core::text::{self, DefaultUnit};
use easyrobots_core::Twist;
use easyrobots_runtime::registry::{Placement, Registry};
use easyrobots_runtime::{Runtime, RuntimeError};
use easyrobots_sim::Session;
use easyrobots_user::offload::{Cancel, Timing};
use serde_json::Value;
use std::sync::Arc;

/// Control teams of mobile robots from one application file.
#[derive(Parser)]
#[command(name = "easyrobots", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Load and validate an application file; print a summary, or every diagnostic.
    Check {
        /// The application file.
        file: PathBuf,
        /// Print the result as JSON.
        #[arg(long)]
        json: bool,
    },
    /// The wheel speeds (rad/s) a robot's kinematics gives for a body-frame twist, before and
    /// after its limits.
    #[command(allow_negative_numbers = true)]
    Wheels {
        /// The application file.
        file: PathBuf,
        /// The robot's id.
        robot: String,
        /// Body-frame forward velocity, m/s.
        #[arg(value_parser = parse_finite)]
        vx: f64,
        /// Body-frame leftward velocity, m/s.
        #[arg(value_parser = parse_finite)]
        vy: f64,
        /// Angular velocity, rad/s counter-clockwise.
        #[arg(value_parser = parse_finite)]
        omega: f64,
        /// Print the result as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Run the application in the built-in simulator, headless and as fast as it goes (in real
    /// time with `--realtime` or `--vision-out`).
    Sim {
        /// The application file.
        file: PathBuf,
        /// Activate this behaviour at the start (repeatable). Without any, every behaviour is
        /// activated in file order, skipping those whose robots are already taken.
        #[arg(long = "activate", value_name = "ID")]
        activate: Vec<String>,
        /// Simulated duration: `30s`, `500ms`, `2min`, `1h`, `250us`; a bare number is seconds.
        /// Default 10 s; with `--ui`, until Ctrl-C.
        // Hyphen values are let through so that `-5s` reaches our parser and its message.
        #[arg(long = "for", value_name = "DURATION",
              value_parser = parse_duration, allow_hyphen_values = true)]
        duration: Option<Duration>,
        /// Random seed for vision noise and drop-outs (overrides the file's).
        #[arg(long)]
        seed: Option<u64>,
        /// Write one JSON object per simulation step to this file (JSON Lines); a missing
        /// parent directory is created.
        #[arg(long, value_name = "FILE.jsonl")]
        trace: Option<PathBuf>,
        /// Draw every entity's trajectory over the field (`.svg` or `.png`); a missing parent
        /// directory is created.
        #[arg(long, value_name = "FILE.svg")]
        plot: Option<PathBuf>,
        /// Pace the simulation against the wall clock (`--realtime=false`: as fast as it
        /// goes, even with `--vision-out`).
        #[arg(long, value_name = "BOOL", num_args = 0..=1, require_equals = true,
              default_missing_value = "true")]
        realtime: Option<bool>,
        #[command(flatten)]
        vision_out: vision_out::Args,
        #[command(flatten)]
        ui: ui::Args,
        /// Ideal vision: no noise, latency or drop-outs, whatever the file's `<vision>` says.
        #[arg(long)]
        ideal: bool,
        /// Run N times, with seeds SEED, SEED + 1, …, and print one CSV row of metrics per
        /// run instead of the summary (columns in docs/cli.md).
        #[arg(long, value_name = "N")]
        runs: Option<usize>,
        /// With `--runs`: how many runs at a time (default: one per core).
        #[arg(long, value_name = "J", requires = "runs")]
        jobs: Option<usize>,
        /// With `--runs`: write the CSV to this file instead of standard output.
        #[arg(long, value_name = "FILE.csv", requires = "runs")]
        csv: Option<PathBuf>,
    },
    /// Run the application on the wall clock, fed by the network vision its file declares
    /// (SSL-Vision, Doraemon), until Ctrl-C or the end of `--for`. Every robot is sent zero
    /// before exit.
    Run {
        /// The application file.
        file: PathBuf,
        /// Activate this behaviour at the start (repeatable). Without any, every behaviour is
        /// activated in file order, skipping those whose robots are already taken.
        #[arg(long = "activate", value_name = "ID")]
        activate: Vec<String>,
        /// Stop after this long: `30s`, `500ms`, `2min`, `1h`; a bare number is seconds.
        /// Without it, run until Ctrl-C.
        #[arg(long = "for", value_name = "DURATION",
              value_parser = parse_duration, allow_hyphen_values = true)]
        duration: Option<Duration>,
        /// Write one JSON object per wake-up of the control loop to this file (JSON Lines, no
        /// `truth`); a missing parent directory is created.
        #[arg(long, value_name = "FILE.jsonl")]
        trace: Option<PathBuf>,
        #[command(flatten)]
        ui: ui::Args,
    },
    /// The NXT communication server: NXTController clients connect over TCP; each brick is
    /// driven over its serial device (SETOUTPUTSTATE), and stopped when its frames stop, its
    /// client leaves or the bridge exits.
    NxtBridge(bridge::Args),
}

/// Exit status: the application or run failed.
const FAILED: u8 = 1;
/// Exit status: usage or I/O error.
const USAGE: u8 = 2;

/// Why a command failed: printed to stderr, or as `{"error": …}` on stdout with `--json`.
struct Failure {
    status: u8,
    /// "usage", "io", "invalid" or "failed" (see `report::error_json`).
    kind: &'static str,
    message: String,
    help: Option<String>,
    /// The load error, whose diagnostics say the rest (boxed: it carries the source text).
    load: Option<Box<LoadError>>,
}

impl Failure {
    fn usage(message: impl Into<String>, help: Option<String>) -> Failure {
        Failure {
            status: USAGE,
            kind: "usage",
            message: message.into(),
            help,
            load: None,
        }
    }

    fn io(message: impl Into<String>) -> Failure {
        Failure {
            status: USAGE,
            kind: "io",
            message: message.into(),
            help: None,
            load: None,
        }
    }

    fn failed(message: impl Into<String>) -> Failure {
        Failure {
            status: FAILED,
            kind: "failed",
            message: message.into(),
            help: None,
            load: None,
        }
    }

    fn load(e: LoadError) -> Failure {
        let (status, kind) = match (&e, e.kind()) {
            (_, ErrorKind::Invalid) => (FAILED, "invalid"),
            (LoadError::Io { .. }, _) => (USAGE, "io"),
            (_, ErrorKind::Input) => (USAGE, "usage"),
        };
        Failure {
            status,
            kind,
            message: e.to_string(),
            help: None,
            load: Some(Box::new(e)),
        }
    }

    fn json(&self) -> Value {
        let diagnostics = self.load.as_ref().map(|e| e.errors()).unwrap_or(&[]);
        let mut v = report::error_json(self.kind, &self.message, self.help.as_deref(), diagnostics);
        if let Some(e) = &self.load {
            v["error"]["more_errors"] = e.more_errors().into();
            v["warnings"] = e.warnings().iter().map(report::diagnostic_json).collect();
            v["more_warnings"] = e.more_warnings().into();
        }
        v
    }

    fn print(&self) {
        if let Some(e) = &self.load {
            eprint!("{}", e.render(color()));
            return;
        }
        eprintln!("error: {}", self.message);
        if let Some(help) = &self.help {
            eprintln!("  help: {help}");
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<OsString> = std::env::args_os().collect();
    let cli = match Cli::try_parse_from(&args) {
        Ok(cli) => cli,
        Err(e) => return clap_error(e, wants_json(&args)),
    };
    let (json, result) = match cli.command {
        Command::Check { file, json } => (json, check(&file, json)),
        Command::Wheels {
            file,
            robot,
            vx,
            vy,
            omega,
            json,
        } => (json, wheels(&file, &robot, Twist::new(vx, vy, omega), json)),
        Command::Sim {
            file,
            activate,
            duration,
            seed,
            trace,
            plot,
            realtime,
            vision_out,
            ui,
            ideal,
            runs,
            jobs,
            csv,
        } => (
            false,
            match runs {
                Some(runs) => batch::refuse_with_runs(
                    trace.is_some(),
                    plot.is_some(),
                    realtime,
                    &vision_out,
                    &ui,
                )
                .and_then(|()| {
                    batch::run(&batch::Batch {
                        file: &file,
                        activate: &activate,
                        duration: duration.unwrap_or(SIM_FOR),
                        seed,
                        runs,
                        jobs,
                        ideal,
                        csv: csv.as_deref(),
                    })
                }),
                None => sim(
                    &file,
                    &activate,
                    // Someone steering from the browser decides when it ends.
                    duration.unwrap_or(if ui.ui { Duration::MAX } else { SIM_FOR }),
                    seed,
                    trace.as_deref(),
                    plot.as_deref(),
                    // Someone watching and steering wants the robots at their real pace.
                    vision_out::realtime(realtime, &vision_out)
                        || (ui.ui && realtime != Some(false)),
                    &vision_out,
                    &ui,
                    ideal,
                ),
            },
        ),
        Command::Run {
            file,
            activate,
            duration,
            trace,
            ui,
        } => (
            false,
            run::run(&file, &activate, duration, trace.as_deref(), &ui),
        ),
        Command::NxtBridge(args) => (false, bridge::run(args)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            if json {
                print_json(&f.json());
            } else {
                f.print();
            }
            ExitCode::from(f.status)
        }
    }
}

/// True when `--json` was asked for, before any `--`: clap's own errors then become JSON too.
fn wants_json(args: &[OsString]) -> bool {
    args.iter()
        .skip(1)
        .take_while(|a| *a != "--")
        .any(|a| a == "--json")
}

/// Clap's errors and help: as clap prints them, or as `{"error": …}` with `--json`.
fn clap_error(e: clap::Error, json: bool) -> ExitCode {
    use clap::error::ErrorKind;
    let informational = matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    );
    if !json || informational {
        e.exit();
    }
    // Clap's text is "error: MESSAGE" (maybe continued on indented lines), then paragraphs:
    // a tip, the usage, "For more information, try '--help'.". The message is the first
    // paragraph alone; a "help:" line in it (our duration parser's) and the rest are the help.
    let rendered = e.render().to_string();
    let mut paragraphs = rendered.split("\n\n");
    let first = paragraphs.next().unwrap_or_default();
    let (hints, sentence): (Vec<&str>, Vec<&str>) = first
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .partition(|l| l.starts_with("help:") || l.starts_with("tip:"));
    let message = sentence.join(" ");
    let message = message
        .strip_prefix("error: ")
        .unwrap_or(&message)
        .to_owned();
    let help: Vec<&str> = hints
        .into_iter()
        .chain(paragraphs.flat_map(str::lines).map(str::trim))
        .filter(|l| !l.is_empty())
        .collect();
    let f = Failure::usage(message, (!help.is_empty()).then(|| help.join("\n")));
    print_json(&f.json());
    ExitCode::from(USAGE)
}

fn print_json(v: &Value) {
    out(&format!(
        "{}\n",
        serde_json::to_string_pretty(v).expect("JSON values serialise")
    ));
}

/// Writes to stdout. A reader that went away (`easyrobots … | head`) is no error: what it did
/// not read, it did not want. (`print!` would panic on the broken pipe.)
fn out(text: &str) {
    let mut stdout = std::io::stdout().lock();
    let _ = stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush());
}

fn parse_finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{s:?} is not a finite number")),
        Err(_) => Err(format!("{s:?} is not a number")),
    }
}

/// How long `sim` runs without `--for` (and without `--ui`).
const SIM_FOR: Duration = Duration::from_secs(10);

/// `--for`: the one duration parser, a bare number in seconds.
fn parse_duration(s: &str) -> Result<Duration, String> {
    text::parse_duration(s, DefaultUnit::Seconds)
        .map(|p| p.duration)
        .map_err(|e| format!("{}\n  help: {}", e.label, e.help))
}

fn color() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}

/// Loads a file; warnings go to stderr.
fn load(file: &Path) -> Result<Loaded, Failure> {
    let loaded = easyrobots_config::load(file).map_err(Failure::load)?;
    if !loaded.warnings.is_empty() || loaded.more_warnings > 0 {
        eprint!("{}", loaded.render_warnings(color()));
    }
    Ok(loaded)
}

fn check(file: &Path, json: bool) -> Result<(), Failure> {
    if !json {
        let loaded = load(file)?;
        out(&report::summary(&loaded.app, file));
        return Ok(());
    }
    match easyrobots_config::load(file) {
        Ok(loaded) => {
            print_json(&report::check_json(file, &loaded));
            Ok(())
        }
        Err(e) => Err(Failure::load(e)),
    }
}

fn wheels(file: &Path, robot: &str, twist: Twist, json: bool) -> Result<(), Failure> {
    let loaded = load(file)?;
    let app = &loaded.app;
    let robot_ids: Vec<&str> = app.robots().map(|r| r.1.id.as_str()).collect();
    let Some(handle) = app.entities.find(robot) else {
        return Err(Failure::usage(
            format!("there is no robot {:?}", report::short(robot)),
            Some(suggest(robot, &robot_ids, "robot")),
        ));
    };
    let Some(spec) = app.entities[handle].robot() else {
        return Err(Failure::usage(
            format!(
                "{:?} is a tracked object, not a robot",
                report::short(robot)
            ),
            Some(suggest(robot, &robot_ids, "robot")),
        ));
    };
    let command = spec.drive.command(twist, &spec.limits);
    if json {
        let v = serde_json::json!({
            "robot": robot,
            "twist": twist.to_array(),
            "wheels": command.wheels.to_vec(),
            "limited": command.limited.to_vec(),
            "scale": command.scale,
        });
        out(&format!("{v}\n"));
    } else {
        out(&report::wheels_text(robot, spec, twist, &command));
    }
    Ok(())
}

/// Did-you-mean over ids as the messages show them: shortened when long.
fn suggest(word: &str, known: &[&str], noun: &str) -> String {
    let known: Vec<_> = known.iter().map(|k| report::short(k)).collect();
    text::did_you_mean(&report::short(word), known.iter().map(|k| k.as_ref()), noun)
}

/// Creates the parent directory of an output file if it is missing, so that `--plot
/// out/chase.svg` works in a fresh clone.
fn create_parent(path: &Path) -> Result<(), Failure> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => std::fs::create_dir_all(dir).map_err(|e| {
            Failure::io(format!(
                "cannot create the directory {}: {e}",
                dir.display()
            ))
        }),
        _ => Ok(()),
    }
}

/// The behaviour kinds this program runs: the built-in ones, and Java and scripts, which are
/// built and run off the control thread ([`Placement::Offloaded`]) as `timing` says; every
/// wait for them gives up once `cancel` is set (Ctrl-C).
fn registry(timing: Timing, cancel: &Cancel) -> Registry {
    let mut r = Registry::builtin();
    r.set_offloader(easyrobots_user::offload::offloader_with(
        timing,
        cancel.clone(),
        easyrobots_user::offload::START_DEADLINE,
    ));
    r.register(
        "JavaStrategy",
        Placement::Offloaded,
        Arc::new(|spec, app| easyrobots_user::java::build(spec, app).map_err(|e| e.to_string())),
    );
    r.register(
        "ScriptStrategy",
        Placement::Offloaded,
        Arc::new(|spec, app| easyrobots_user::script::build(spec, app).map_err(|e| e.to_string())),
    );
    r
}

/// Refuses `--activate` ids the application does not have, before anything runs.
fn check_ids(app: &Application, activate: &[String]) -> Result<(), Failure> {
    for id in activate {
        if app.behaviours.find(id).is_none() {
            let known: Vec<&str> = app.behaviours.iter().map(|(_, b)| b.id.as_str()).collect();
            return Err(Failure::usage(
                format!("there is no behaviour {:?}", report::short(id)),
                Some(suggest(id, &known, "behaviour")),
            ));
        }
    }
    Ok(())
}

/// Activates the behaviours asked for, or, when none is, every behaviour in file order,
/// noting those whose robots are already taken, and waits for user code to start (off the
/// control thread, before the loop turns). A behaviour that cannot be built (a script's syntax
/// error, a Java compile error, an unregistered Rust name) fails the command either way: a run
/// that quietly leaves it out would exit 0 with its robots standing still. A Ctrl-C meanwhile
/// (`cancel`) ends the wait; the run then ends at its first turn, with its summary.
fn start_behaviours(
    app: &Application,
    activate: &[String],
    runtime: &mut Runtime,
    cancel: &Cancel,
) -> Result<(), Failure> {
    let refused = |id: &str, e: RuntimeError| match e {
        RuntimeError::Conflict { .. } => Failure::failed(report::runtime_error(&e)),
        other => Failure::failed(format!(
            "cannot activate {:?}: {}",
            report::short(id),
            report::runtime_error(&other)
        )),
    };
    if activate.is_empty() {
        for (_, b) in app.behaviours.iter() {
            match runtime.activate(&b.id) {
                Ok(()) => {}
                Err(e @ RuntimeError::Conflict { .. }) => eprintln!(
                    "note: not activating {:?}: {}",
                    report::short(&b.id),
                    report::runtime_error(&e)
                ),
                Err(e) => return Err(refused(&b.id, e)),
            }
        }
    } else {
        for id in activate {
            runtime.activate(id).map_err(|e| refused(id, e))?;
        }
    }
    // Bounded by each behaviour's start deadline (offload::START_DEADLINE).
    while !cancel.is_cancelled() {
        match runtime.wait_started(Duration::from_millis(100)) {
            Ok(starting) if starting.is_empty() => break,
            Ok(_) => {}
            Err((id, why)) => {
                return Err(refused(&id, RuntimeError::Unsupported(why)));
            }
        }
    }
    Ok(())
}

// One parameter per option of `sim`.
#[allow(clippy::too_many_arguments)]
fn sim(
    file: &Path,
    activate: &[String],
    duration: Duration,
    seed: Option<u64>,
    trace_path: Option<&Path>,
    plot_path: Option<&Path>,
    realtime: bool,
    vision_args: &vision_out::Args,
    ui_args: &ui::Args,
    ideal: bool,
) -> Result<(), Failure> {
    // Usage errors first: nothing should run for minutes and then refuse the plot's name.
    if let Some(p) = plot_path {
        plot::Format::of(p).map_err(|e| Failure::usage(e, None))?;
    }
    let mut loaded = load(file)?;
    if ideal {
        easyrobots_sim::make_ideal(&mut loaded.app);
    }
    let mut session = Session::new(loaded.app, seed);
    // User code waits for each of its results (up to 1 s of wall clock), so runs replay.
    let cancel = Cancel::default();
    session
        .runtime_mut()
        .set_registry(Arc::new(registry(Timing::SIMULATED, &cancel)));
    let app = session.runtime().app().clone();
    check_ids(&app, activate)?;
    // `--vision-out`: the socket is opened before anything runs; a bad one is a usage error.
    let mut vision =
        vision_out::VisionOut::open(vision_args, &session).map_err(|e| Failure::usage(e, None))?;
    if let Some(p) = plot_path {
        create_parent(p)?;
    }
    let trace_out = match trace_path {
        Some(p) => {
            create_parent(p)?;
            let f = std::fs::File::create(p)
                .map_err(|e| Failure::io(format!("cannot create {}: {e}", p.display())))?;
            Some(std::io::BufWriter::new(f))
        }
        None => None,
    };
    {
        // Ctrl-C ends the run as the end of `--for` does: robots stopped, summary printed. It
        // also ends every wait for user code (a start, a tick), so it is heard within one.
        let inbox = session.inbox();
        let cancel = cancel.clone();
        ctrlc::set_handler(move || {
            cancel.cancel();
            inbox.send(easyrobots_runtime::driver::Input::Shutdown);
        })
        .map_err(|e| Failure::io(format!("cannot catch Ctrl-C: {e}")))?;
    }
    start_behaviours(&app, activate, session.runtime_mut(), &cancel)?;
    // The trace's first line is t = 0 under the rule of every line: the state once the
    // instant's work (the first ticks) is done, the world not yet moved.
    session.settle();
    // JSON on a thread of its own: at swarm scale it costs more than the simulation.
    let mut trace_out = trace_out
        .map(|buf| trace::Writer::in_background(buf, session.runtime_mut()))
        .transpose()
        .map_err(|e| Failure::io(format!("cannot start the trace writer: {e}")))?;
    if let Some(out) = trace_out.as_mut() {
        let truth = |h| session.world().pose(h).to_array();
        out.frame(session.runtime(), Some(&truth))
            .map_err(|e| Failure::io(format!("writing the trace: {e}")))?;
    }
    if let Some(v) = vision.as_mut() {
        v.step(&session);
    }
    let inbox = session.inbox();
    let api = ui::start(ui_args, file, session.runtime_mut(), inbox)?;
    // `POST /api/load` may replace the application: tracks and summary follow the new one.
    // Not with `--vision-out`, whose sender keeps the first application's object table.
    session.set_loadable(api.is_some() && vision.is_none());
    let mut generation = session.runtime().generation();
    let mut tracks = report::Tracks::new(&app, session.world());
    if realtime {
        session.driver_mut().set_speed(Some(1.0));
    }
    if vision.is_some() {
        session.driver_mut().hold_clock(
            "--vision-out sends this simulation's vision at real time: it cannot be paused or \
             run at another speed",
        );
    }
    let started = Instant::now();
    // (epoch, simulated time, wall time) of the pace's anchor.
    let mut pace = (session.driver().clock().epoch, Duration::ZERO, started);
    let mut bar: Option<indicatif::ProgressBar> = None;
    let mut io_error = None;
    let ended = session.run_until(duration, |s| {
        if s.runtime().generation() != generation {
            generation = s.runtime().generation();
            tracks = report::Tracks::new(s.runtime().app(), s.world());
        }
        tracks.record(s.world());
        if let Some(out) = trace_out.as_mut() {
            let truth = |h| s.world().pose(h).to_array();
            if let Err(e) = out.frame(s.runtime(), Some(&truth)) {
                io_error.get_or_insert(e);
            }
        }
        // The pace is the driver's (the API may change it): simulated time since the anchor
        // over the speed, against wall time since it; re-anchored at every change and resume.
        let clock = s.driver().clock();
        if pace.0 != clock.epoch {
            pace = (clock.epoch, s.now(), Instant::now());
        }
        let ahead = clock.ahead(s.now().saturating_sub(pace.1), pace.2.elapsed());
        if !ahead.is_zero() {
            std::thread::sleep(ahead);
        }
        if let Some(v) = vision.as_mut() {
            v.step(s);
        }
        if bar.is_none()
            && duration != Duration::MAX
            && started.elapsed() > Duration::from_secs(2)
            && std::io::stderr().is_terminal()
        {
            let b = indicatif::ProgressBar::new(duration.as_millis() as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {msg} simulated, eta {eta}")
                    .expect("valid template"),
            );
            bar = Some(b);
        }
        if let Some(b) = &bar {
            if s.steps() % 256 == 0 {
                b.set_position(s.now().as_millis() as u64);
                b.set_message(text::human_duration(s.now()));
            }
        }
    });
    // Every motor at zero, as on hardware; behaviours keep their states for the summary.
    session.halt();
    drop(api);
    if ended == easyrobots_runtime::driver::Ended::Shutdown {
        eprintln!(
            "stopped by Ctrl-C at {}",
            text::human_duration(session.now())
        );
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some(v) = vision {
        v.finish();
    }
    let wall = started.elapsed();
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
    if let Some(p) = plot_path {
        let tracks = tracks.finish(session.world());
        let scene = plot::Scene {
            title: format!(
                "{} — {} simulated, seed {}",
                file.display(),
                text::human_duration(session.now()),
                session.settings().seed
            ),
            field: session.world().field(),
            tracks: &tracks,
        };
        plot::draw(p, &scene).map_err(Failure::io)?;
    }
    // The application running at the end (another one if the API loaded it).
    let app = session.runtime().app().clone();
    let summary = report::sim_summary(&app, &session, &tracks, wall);
    out(&summary);
    none_failed(&session.runtime().behaviours())
}

/// The end of a run: status 1 naming the behaviours that failed, if any did.
fn none_failed(behaviours: &[easyrobots_runtime::BehaviourReport]) -> Result<(), Failure> {
    let failed: Vec<String> = behaviours
        .iter()
        .filter(|b| matches!(b.state, easyrobots_runtime::BehaviourState::Failed(_)))
        .map(|b| format!("{:?}", report::short(&b.id)))
        .collect();
    failed_behaviours(&failed)
}

/// Status 1 listing `failed` (each a behaviour as the message should name it), if any.
fn failed_behaviours(failed: &[String]) -> Result<(), Failure> {
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure::failed(format!(
            "{} failed: {}",
            text::plural(failed.len(), "behaviour"),
            text::list(failed.iter(), 8)
        )))
    }
}
