//! The `easyrobots` command: argument parsing, reports and exit codes. The work is done by the
//! library crates; this file only wires them to a terminal.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use easyrobots::{plot, report, trace};
use easyrobots_config::{Diagnostic, LoadError, Loaded};
use easyrobots_core::Twist;
use easyrobots_sim::Session;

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
    /// Run the application in the built-in simulator, headless and faster than real time.
    Sim {
        /// The application file.
        file: PathBuf,
        /// Activate this behaviour at the start (repeatable). Without any, every behaviour is
        /// activated in file order, skipping those whose robots are already taken.
        #[arg(long = "activate", value_name = "ID")]
        activate: Vec<String>,
        /// Simulated duration: `30s`, `500ms`, `2min`; a bare number is seconds.
        #[arg(long = "for", value_name = "DURATION", default_value = "10s", value_parser = parse_duration)]
        duration: Duration,
        /// Random seed for vision noise and drop-outs (overrides the file's).
        #[arg(long)]
        seed: Option<u64>,
        /// Write one JSON object per simulation step to this file (JSON Lines).
        #[arg(long, value_name = "FILE.jsonl")]
        trace: Option<PathBuf>,
        /// Draw every entity's trajectory over the field (`.svg` or `.png`).
        #[arg(long, value_name = "FILE.svg")]
        plot: Option<PathBuf>,
        /// Pace the simulation against the wall clock.
        #[arg(long)]
        realtime: bool,
    },
}

/// Exit status: the application or run failed.
const FAILED: u8 = 1;
/// Exit status: usage or I/O error.
const USAGE: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { file, json } => check(&file, json),
        Command::Wheels {
            file,
            robot,
            vx,
            vy,
            omega,
            json,
        } => wheels(&file, &robot, Twist::new(vx, vy, omega), json),
        Command::Sim {
            file,
            activate,
            duration,
            seed,
            trace,
            plot,
            realtime,
        } => sim(
            &file,
            &activate,
            duration,
            seed,
            trace.as_deref(),
            plot.as_deref(),
            realtime,
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => ExitCode::from(code),
    }
}

fn parse_finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{s:?} is not a finite number")),
        Err(_) => Err(format!("{s:?} is not a number")),
    }
}

fn parse_duration(s: &str) -> Result<Duration, String> {
    let s = s.trim();
    let split = s.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(s.len());
    let (number, unit) = s.split_at(split);
    let value: f64 = number
        .trim()
        .parse()
        .map_err(|_| format!("not a duration: {s:?}"))?;
    let seconds = match unit.trim() {
        "" | "s" => value,
        "ms" => value / 1e3,
        "us" => value / 1e6,
        "min" | "m" => value * 60.0,
        "h" => value * 3600.0,
        other => return Err(format!("unknown unit {other:?} (use s, ms, us, min or h)")),
    };
    Duration::try_from_secs_f64(seconds).map_err(|_| format!("not a usable duration: {s:?}"))
}

fn color() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}

/// Loads a file, printing diagnostics to stderr; the error is the exit status.
fn load(file: &Path) -> Result<Loaded, u8> {
    match easyrobots_config::load(file) {
        Ok(loaded) => {
            print_warnings(file, &loaded.warnings);
            Ok(loaded)
        }
        Err(e) => {
            eprint!("{}", e.render(color()));
            Err(exit_status(&e))
        }
    }
}

fn exit_status(e: &LoadError) -> u8 {
    match e {
        LoadError::Invalid { .. } => FAILED,
        _ => USAGE,
    }
}

fn print_warnings(file: &Path, warnings: &[Diagnostic]) {
    if warnings.is_empty() {
        return;
    }
    let source = std::fs::read_to_string(file).unwrap_or_default();
    for w in warnings {
        eprintln!("{}", w.render(&source, color()));
    }
}

fn check(file: &Path, json: bool) -> Result<(), u8> {
    if !json {
        let loaded = load(file)?;
        print!("{}", report::summary(&loaded.app, file));
        return Ok(());
    }
    let (value, status) = match easyrobots_config::load(file) {
        Ok(loaded) => (
            report::check_json(file, Some(&loaded.app), &[], &loaded.warnings, None),
            Ok(()),
        ),
        Err(e) => {
            let fatal = match &e {
                LoadError::Invalid { .. } => None,
                other => Some(other.to_string()),
            };
            let v = report::check_json(file, None, e.errors(), e.warnings(), fatal);
            (v, Err(exit_status(&e)))
        }
    };
    println!(
        "{}",
        serde_json::to_string_pretty(&value).expect("JSON values serialise")
    );
    status
}

fn wheels(file: &Path, robot: &str, twist: Twist, json: bool) -> Result<(), u8> {
    let loaded = load(file)?;
    let app = &loaded.app;
    let Some(handle) = app.entities.find(robot) else {
        eprintln!(
            "error: there is no entity {robot:?}{}",
            report::suggest(robot, app.robots().map(|r| r.1.id.as_str()))
        );
        return Err(USAGE);
    };
    let Some(spec) = app.entities[handle].robot() else {
        eprintln!("error: {robot:?} is not a robot, it is a tracked object");
        return Err(USAGE);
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
        println!("{v}");
    } else {
        print!("{}", report::wheels_text(robot, spec, twist, &command));
    }
    Ok(())
}

fn sim(
    file: &Path,
    activate: &[String],
    duration: Duration,
    seed: Option<u64>,
    trace_path: Option<&Path>,
    plot_path: Option<&Path>,
    realtime: bool,
) -> Result<(), u8> {
    let loaded = load(file)?;
    let app = std::sync::Arc::new(loaded.app.clone());
    let mut session = Session::new(loaded.app, seed);
    if activate.is_empty() {
        for (_, b) in app.behaviours.iter() {
            if let Err(e) = session.activate(&b.id) {
                eprintln!("note: not activating {:?}: {e}", b.id);
            }
        }
    } else {
        for id in activate {
            if let Err(e) = session.activate(id) {
                eprintln!("error: {e}");
                return Err(FAILED);
            }
        }
    }
    let mut trace_out = match trace_path {
        Some(p) => match std::fs::File::create(p) {
            Ok(f) => Some(trace::Writer::new(
                std::io::BufWriter::new(f),
                &mut session.runtime,
            )),
            Err(e) => {
                eprintln!("error: cannot create {}: {e}", p.display());
                return Err(USAGE);
            }
        },
        None => None,
    };
    let mut tracks = report::Tracks::new(&app, &session.world);
    let started = Instant::now();
    let mut bar: Option<indicatif::ProgressBar> = None;
    let mut io_error = None;
    session.run_until(duration, |s| {
        tracks.record(&s.world);
        if let Some(out) = trace_out.as_mut() {
            let truth = |h| s.world.pose(h).to_array();
            if let Err(e) = out.frame(&s.runtime, Some(&truth)) {
                io_error.get_or_insert(e);
            }
        }
        if realtime {
            let ahead = s.now().saturating_sub(started.elapsed());
            if !ahead.is_zero() {
                std::thread::sleep(ahead);
            }
        }
        if bar.is_none()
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
                b.set_message(format!("{:.1} s", s.now().as_secs_f64()));
            }
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let wall = started.elapsed();
    if let Some(mut out) = trace_out {
        if let Err(e) = out.flush() {
            io_error.get_or_insert(e);
        }
    }
    if let Some(e) = io_error {
        eprintln!("error: writing the trace: {e}");
        return Err(USAGE);
    }
    if let Some(p) = plot_path {
        let (length, width) = session.world.field();
        if let Err(e) = plot::draw(p, length, width, &tracks.finish(&session.world)) {
            eprintln!("error: {e}");
            return Err(USAGE);
        }
    }
    let summary = report::sim_summary(&app, &session, &tracks, wall);
    print!("{summary}");
    std::io::stdout().flush().ok();
    let failed = session
        .runtime
        .behaviours()
        .iter()
        .any(|b| matches!(b.state, easyrobots_runtime::BehaviourState::Failed(_)));
    if failed {
        Err(FAILED)
    } else {
        Ok(())
    }
}
