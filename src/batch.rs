//! `sim --runs N [--jobs J]`: one application run under N seeds, J at a time, one CSV row of
//! metrics per run (columns in docs/cli.md).
//!
//! Each run is a whole [`Session`] of its own on a thread of its own: sessions share nothing,
//! so runs in parallel give the same rows as runs one after another, and the same seeds give
//! the same rows again (all but the wall time). Rows are written in run order as soon as every
//! earlier run is done, so a long batch can be watched and a killed one keeps its first rows.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use easyrobots_core::model::Application;
use easyrobots_runtime::BehaviourState;
use easyrobots_sim::Session;
use easyrobots_user::offload::{Cancel, Timing};

use crate::{check_ids, create_parent, load, registry, start_behaviours, Failure};
use easyrobots::report;

/// What a batch runs.
pub struct Batch<'a> {
    /// The application file.
    pub file: &'a Path,
    /// Behaviours to activate (none: all, as `sim` does).
    pub activate: &'a [String],
    /// Simulated duration of every run.
    pub duration: Duration,
    /// The first run's seed (the file's unless `--seed`); run k uses seed + k.
    pub seed: Option<u64>,
    /// How many runs.
    pub runs: usize,
    /// How many at a time (`None`: one per core).
    pub jobs: Option<usize>,
    /// Ideal vision (`--ideal`).
    pub ideal: bool,
    /// Where the CSV goes (`None`: standard output).
    pub csv: Option<&'a Path>,
}

/// One run's row, and its failed behaviours with why.
struct Row {
    line: String,
    failed: Vec<(String, String)>,
}

/// Runs the batch; the exit status is the worst run's: a behaviour that failed in any run
/// fails the command, after every row is written.
pub fn run(b: &Batch) -> Result<(), Failure> {
    if b.runs == 0 {
        return Err(Failure::usage("--runs must be at least 1", None));
    }
    if b.jobs == Some(0) {
        return Err(Failure::usage("--jobs must be at least 1", None));
    }
    let loaded = load(b.file)?;
    let mut app = loaded.app;
    if b.ideal {
        easyrobots_sim::make_ideal(&mut app);
    }
    check_ids(&app, b.activate)?;
    let first_seed = b
        .seed
        .unwrap_or_else(|| app.simulation.as_ref().map_or(0, |s| s.seed));
    let mut out: Box<dyn Write> = match b.csv {
        Some(p) => {
            create_parent(p)?;
            let f = std::fs::File::create(p)
                .map_err(|e| Failure::io(format!("cannot create {}: {e}", p.display())))?;
            Box::new(std::io::BufWriter::new(f))
        }
        None => Box::new(std::io::stdout().lock()),
    };
    let write_err = |e: std::io::Error| Failure::io(format!("writing the CSV: {e}"));
    writeln!(out, "{}", header(&app).join(",")).map_err(write_err)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = b.jobs.unwrap_or(cores).min(b.runs);
    let app = Arc::new(app);
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(usize, Result<Row, Failure>)>();
    let mut failed: Vec<String> = Vec::new();
    let mut first_error = None;
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            let (tx, app, next) = (tx.clone(), app.clone(), &next);
            scope.spawn(move || loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= b.runs {
                    break;
                }
                let seed = first_seed.wrapping_add(k as u64);
                let row = one_run(&app, b, k, seed);
                if tx.send((k, row)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        // Rows in run order: a finished run waits here until the runs before it are written.
        let mut done: BTreeMap<usize, Result<Row, Failure>> = BTreeMap::new();
        let mut written = 0;
        for (k, row) in rx {
            done.insert(k, row);
            while let Some(row) = done.remove(&written) {
                written += 1;
                match row {
                    Ok(row) => {
                        // Flushed row by row: a batch stopped midway keeps what it wrote.
                        if let Err(e) = writeln!(out, "{}", row.line).and_then(|()| out.flush()) {
                            first_error.get_or_insert(write_err(e));
                            // Stop handing out runs; those running finish.
                            next.store(b.runs, Ordering::Relaxed);
                        }
                        failed.extend(
                            row.failed
                                .into_iter()
                                .map(|(id, why)| format!("{id:?} in run {} ({why})", written - 1)),
                        );
                    }
                    Err(f) => {
                        first_error.get_or_insert(f);
                        next.store(b.runs, Ordering::Relaxed);
                    }
                }
            }
        }
    });
    if let Err(e) = out.flush() {
        first_error.get_or_insert(write_err(e));
    }
    if let Some(f) = first_error {
        return Err(f);
    }
    crate::failed_behaviours(&failed)
}

/// The CSV's columns: the run, then per robot its distance and final pose, per behaviour its
/// ticks and failures, then the run's wall time.
fn header(app: &Application) -> Vec<String> {
    let mut h: Vec<String> = ["run", "seed", "simulated_s", "steps"]
        .map(String::from)
        .to_vec();
    for (_, e, _) in app.robots() {
        for what in ["distance_m", "x_m", "y_m", "theta_rad"] {
            h.push(csv_field(&format!("{}.{what}", e.id)));
        }
    }
    for (_, beh) in app.behaviours.iter() {
        for what in ["ticks", "failures"] {
            h.push(csv_field(&format!("{}.{what}", beh.id)));
        }
    }
    h.push("wall_s".into());
    h
}

/// A number in the shortest text that reads back as the same `f64`; very small and very large
/// ones in exponent form (`-3.05e-15`, not sixteen zeros first), which CSV readers take too.
fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && (v.abs() < 1e-4 || v.abs() >= 1e15) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A field quoted when it must be (RFC 4180): ids may hold commas or quotes.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// One whole run, as `sim` runs it headless, into its row.
fn one_run(app: &Application, b: &Batch, k: usize, seed: u64) -> Result<Row, Failure> {
    let started = Instant::now();
    let mut session = Session::new(app.clone(), Some(seed));
    let cancel = Cancel::default();
    session
        .runtime_mut()
        .set_registry(Arc::new(registry(Timing::SIMULATED, &cancel)));
    start_behaviours(app, b.activate, session.runtime_mut(), &cancel)?;
    session.settle();
    let mut tracks = report::Tracks::distances_only(app, session.world());
    session.run_until(b.duration, |s| tracks.record(s.world()));
    session.halt();
    let wall = started.elapsed();
    // Shortest round-trip formatting: the same run gives the same text.
    let mut cells: Vec<String> = vec![
        k.to_string(),
        seed.to_string(),
        num(session.now().as_secs_f64()),
        session.steps().to_string(),
    ];
    for (h, _, _) in app.robots() {
        let p = session.world().pose(h);
        cells.push(num(tracks.distance(h)));
        cells.extend([p.x, p.y, p.theta].map(num));
    }
    let mut failed = Vec::new();
    for r in session.runtime().behaviours() {
        cells.push(r.ticks.to_string());
        cells.push(r.failures.to_string());
        if let BehaviourState::Failed(why) = &r.state {
            failed.push((report::short(&r.id).into_owned(), why.clone()));
        }
    }
    cells.push(num(wall.as_secs_f64()));
    Ok(Row {
        line: cells.join(","),
        failed,
    })
}

/// The options of a single run that a batch cannot honour are refused, not ignored: N runs
/// have no one trace or plot, and a batch runs as fast as it goes, watched by nobody.
pub fn refuse_with_runs(
    trace: bool,
    plot: bool,
    realtime: Option<bool>,
    vision: &easyrobots::vision_out::Args,
    ui: &crate::ui::Args,
) -> Result<(), Failure> {
    let clashing = [
        (trace, "--trace"),
        (plot, "--plot"),
        (realtime == Some(true), "--realtime"),
        (vision.to.is_some(), "--vision-out"),
        (ui.ui, "--ui"),
    ];
    match clashing.iter().find(|(on, _)| *on) {
        Some((_, flag)) => Err(Failure::usage(
            format!("{flag} cannot be used with --runs"),
            Some("run one seed without --runs for a trace, a plot or a live view".into()),
        )),
        None => Ok(()),
    }
}
