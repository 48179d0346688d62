//! What the command line prints: the `check` summary and JSON, the `wheels` table, the end of a
//! simulated run.

use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

use easyrobots_config::Diagnostic;
use easyrobots_core::kinematics::{Drive, WheelCommand};
use easyrobots_core::model::*;
use easyrobots_core::text::{self, fixed, human_duration, plural as count, significant};
use easyrobots_core::Twist;
use easyrobots_runtime::driver::{ControllerHealth, ControllerStatus, SensorStatus, Status};
use easyrobots_runtime::BehaviourState;
use easyrobots_sim::{BodyKind, Session, World};
use serde_json::{json, Value};

use crate::plot::{Kind, Track};

/// Lists longer than this are shortened: "r0, r1, … r4999 (5000 robots)".
const LIST_MAX: usize = 8;
/// Sections of the `check` summary show this many rows; `--json` has them all.
const SECTION_MAX: usize = 50;
/// Ids are padded to the width of the longest one shown, if it has at most this many
/// characters: a longer id sticks out rather than pad every line.
const ID_WIDTH_MAX: usize = 24;
/// Ids (and other names from the file) longer than this are shortened in the middle in text
/// output; JSON has them whole.
pub const ID_MAX: usize = 48;

/// The one shortener of the terminal output and the plot's labels.
pub use easyrobots_core::text::shorten;

/// `text` cut to at most `max` characters at its end, with an ellipsis: for a line or a
/// message whose start says what it is about.
fn shorten_end(text: &str, max: usize) -> Cow<'_, str> {
    if text.chars().count() <= max {
        return Cow::Borrowed(text);
    }
    let keep: String = text.chars().take(max.max(1) - 1).collect();
    Cow::Owned(format!("{keep}…"))
}

/// An id as text output shows it: shortened past [`ID_MAX`] characters.
pub fn short(id: &str) -> Cow<'_, str> {
    shorten(id, ID_MAX)
}

/// The width to pad a column of ids to: the longest of those shown, unless that is longer than
/// [`ID_WIDTH_MAX`].
fn id_width<'a>(shown: impl Iterator<Item = &'a str>) -> usize {
    shown
        .map(|id| short(id).chars().count())
        .filter(|&n| n <= ID_WIDTH_MAX)
        .max()
        .unwrap_or(0)
}

/// A number from the file, as a person reads it: at most six significant digits.
fn num(v: f64) -> String {
    huge_or_tiny(v).unwrap_or_else(|| significant(v, 6))
}

/// `x` with at most `decimals` decimals (see [`fixed`]), or in exponent form when huge.
fn dec(x: f64, decimals: usize) -> String {
    if x.is_finite() && x.abs() >= 1e9 {
        return sci(x);
    }
    fixed(x, decimals)
}

/// Exponent form for numbers whose digits would fill a line (`1e300`, not 301 digits) or be
/// mostly zeros (`2.5e-9`).
fn huge_or_tiny(x: f64) -> Option<String> {
    (x.is_finite() && x != 0.0 && (x.abs() >= 1e9 || x.abs() < 1e-6)).then(|| sci(x))
}

/// `1.5e300`: four significant digits, no trailing zeros.
fn sci(x: f64) -> String {
    let s = format!("{x:.3e}");
    match s.split_once('e') {
        Some((mantissa, exponent)) if mantissa.contains('.') => format!(
            "{}e{exponent}",
            mantissa.trim_end_matches('0').trim_end_matches('.')
        ),
        _ => s,
    }
}

/// Ids joined with ", "; a long list is shortened and counted.
fn id_list<'a>(ids: impl ExactSizeIterator<Item = &'a str>, noun: &str) -> String {
    let n = ids.len();
    let joined = text::list(ids.map(short), LIST_MAX);
    if n > LIST_MAX {
        format!("{joined} ({})", count(n, noun))
    } else {
        joined
    }
}

/// The rows of one section, the overflow summarised in a last row.
fn section(s: &mut String, title: &str, noun: &str, rows: impl ExactSizeIterator<Item = String>) {
    let n = rows.len();
    if n == 0 {
        return;
    }
    let _ = writeln!(s, "\n{title}:");
    for row in rows.take(SECTION_MAX) {
        let _ = writeln!(s, "{row}");
    }
    if n > SECTION_MAX {
        let _ = writeln!(
            s,
            "  … {} more ({} in all; `check --json` lists every one)",
            n - SECTION_MAX,
            count(n, noun)
        );
    }
}

/// The drive of a robot in words.
pub fn drive_text(drive: &Drive) -> String {
    match drive {
        Drive::Holonomic => "holonomic (takes plane velocities)".to_owned(),
        Drive::Omni(o) => format!("omnidirectional, {} wheels", o.wheels().len()),
        Drive::Differential(d) => format!(
            "differential drive, wheel radius {} m, {} m from the centre",
            num(d.wheel_radius_m),
            num(d.track_radius_m)
        ),
    }
}

fn sensor_kind(s: &Sensor) -> &'static str {
    match &s.kind {
        SensorKind::Plain => "plain sensor",
        SensorKind::Global(GlobalSource::Bare) => "GlobalPositionSensor",
        SensorKind::Global(GlobalSource::SslVision { .. }) => "SslVisionClient",
        SensorKind::Global(GlobalSource::Doraemon { .. }) => "DoraemonClient",
        SensorKind::Fusion(f) => match (&f.method, f.bare) {
            (FusionMethod::Average, true) => "SensorFusion",
            (FusionMethod::Average, false) => "AverageSensorFusion",
            (FusionMethod::FirstFresh { .. }, _) => "FashionSensorFusion",
            (FusionMethod::Kalman(_), _) => "KalmanSensorFusion",
        },
        SensorKind::Prediction(_) => "PredictionSensor",
    }
}

fn behaviour_kind(b: &Behaviour) -> String {
    match &b.kind {
        BehaviourKind::Hold => "Strategy (holds still)".to_owned(),
        BehaviourKind::Fields(f) => format!("PotentialFieldsStrategy, {}", count(f.len(), "field")),
        BehaviourKind::Waypoints(w) => format!(
            "WaypointsStrategy, {} at {} m/s, {}",
            count(w.waypoints.len(), "waypoint"),
            num(w.speed),
            if w.looping {
                "looping".to_owned()
            } else {
                format!("{} laps", w.laps)
            }
        ),
        BehaviourKind::Java { file } => {
            format!("JavaStrategy, {}", short(&file.display().to_string()))
        }
        BehaviourKind::Native { name } => format!("RustStrategy {:?}", short(name)),
        BehaviourKind::Script {
            file,
            budget,
            memory_bytes,
        } => {
            let mut text = format!("ScriptStrategy, {}", short(&file.display().to_string()));
            if let Some(b) = budget {
                let _ = write!(text, ", at most {b} instructions a tick");
            }
            if let Some(m) = memory_bytes {
                let _ = write!(text, ", {} MB of memory", m >> 20);
            }
            text
        }
    }
}

/// "SSL-Vision client on 224.5.23.2:10006 (multicast), 3 tracks", for a networked source.
fn network_source(g: &GlobalSource) -> Option<String> {
    let (name, tracks) = match g {
        GlobalSource::Bare => return None,
        GlobalSource::SslVision { tracks, .. } => ("SSL-Vision", tracks.len()),
        GlobalSource::Doraemon { tracks, .. } => ("Doraemon", tracks.len()),
    };
    let e = g.endpoint()?;
    let how = match e.interface {
        Some(i) if e.is_multicast() => format!(" (multicast, joined on {i})"),
        _ if e.is_multicast() => " (multicast)".to_owned(),
        _ => String::new(),
    };
    Some(format!(
        "{name} client on {e}{how}, {}",
        count(tracks, "track")
    ))
}

/// How often a sensor is run or measured: its period, at least the runtime's (fusions,
/// predictors) or the simulated camera's (measuring sensors) shortest.
fn effective_sensor_period(s: &Sensor) -> Duration {
    let min = if s.is_measuring() {
        easyrobots_sim::vision::MIN_PERIOD
    } else {
        easyrobots_runtime::MIN_PERIOD
    };
    s.period.max(min)
}

/// "every 16 ms", or, for a period shorter than anything runs, "every 30 µs → runs every 1 ms".
fn every(period: Duration, effective: Duration) -> String {
    if effective == period {
        format!("every {}", human_duration(period))
    } else {
        format!(
            "every {} → runs every {}",
            human_duration(period),
            human_duration(effective)
        )
    }
}

/// When a behaviour ticks: "every 16 ms", and "and on new data" for `tick="onData"`.
fn ticks(b: &Behaviour) -> String {
    let every = every(b.period, b.period.max(easyrobots_runtime::MIN_PERIOD));
    match b.tick {
        TickMode::Period => every,
        TickMode::OnData => format!("on new data and {every}"),
    }
}

/// A duration in milliseconds for JSON: whole nanoseconds divided once, so 30 µs is `0.03`,
/// not the `0.030000000000000002` of seconds times a thousand.
fn ms(d: Duration) -> f64 {
    d.as_nanos() as f64 / 1e6
}

fn ids(app: &Application, hs: &[EntityHandle], noun: &str) -> String {
    id_list(hs.iter().map(|&h| app.entities[h].id.as_str()), noun)
}

/// The readable summary `check` prints for a loaded application.
pub fn summary(app: &Application, file: &Path) -> String {
    let mut s = String::new();
    let robots = app.robots().count();
    let name = short(app.name.as_deref().unwrap_or("(unnamed)"));
    let _ = writeln!(
        s,
        "{name} ({}): ok — {} ({}), {}, {}, {}",
        file.display(),
        count(app.entities.len(), "entity"),
        count(robots, "robot"),
        count(app.sensors.len(), "sensor"),
        count(app.behaviours.len(), "behaviour"),
        count(app.controllers.len(), "controller")
    );
    let objects: Vec<&Entity> = app
        .entities
        .iter()
        .filter(|(_, e)| e.robot().is_none())
        .map(|(_, e)| e)
        .collect();
    let robot_rows: Vec<(&Entity, &Robot)> = app.robots().map(|(_, e, r)| (e, r)).collect();
    let sensors: Vec<(SensorHandle, &Sensor)> = app.sensors.iter().collect();
    let behaviours: Vec<&Behaviour> = app.behaviours.iter().map(|(_, b)| b).collect();
    let controllers: Vec<&Controller> = app.controllers.iter().map(|(_, c)| c).collect();
    // One width for every section, from the rows each shows.
    let width = id_width(
        objects
            .iter()
            .take(SECTION_MAX)
            .map(|e| e.id.as_str())
            .chain(
                robot_rows
                    .iter()
                    .take(SECTION_MAX)
                    .map(|(e, _)| e.id.as_str()),
            )
            .chain(sensors.iter().take(SECTION_MAX).map(|(_, x)| x.id.as_str()))
            .chain(behaviours.iter().take(SECTION_MAX).map(|b| b.id.as_str()))
            .chain(controllers.iter().take(SECTION_MAX).map(|c| c.id.as_str())),
    );
    section(
        &mut s,
        "entities",
        "tracked object",
        objects.iter().map(|e| {
            format!(
                "  {:width$}  tracked object, position from {}",
                short(&e.id),
                short(&app.sensors[e.sensor].id)
            )
        }),
    );
    section(
        &mut s,
        "robots",
        "robot",
        robot_rows.iter().map(|(e, r)| {
            let mut line = format!("  {:width$}  {}", short(&e.id), drive_text(&r.drive));
            if let Some(m) = r.limits.max_speed {
                let _ = write!(
                    line,
                    "; maxspeed ({}, {}, {})",
                    num(m.vx),
                    num(m.vy),
                    num(m.omega)
                );
            }
            if let Some(w) = r.limits.max_wheel_rim_m_s {
                let _ = write!(line, "; wheel rim ≤ {} m/s", num(w));
            }
            match &r.physical {
                Some(PhysicalRobot::Nxt { mac, controller }) => {
                    let _ = write!(
                        line,
                        "; NXT {mac} via {}",
                        short(&app.controllers[*controller].id)
                    );
                }
                Some(PhysicalRobot::GrSim {
                    team,
                    robot,
                    mode,
                    controller,
                }) => {
                    let _ = write!(
                        line,
                        "; {} robot {robot} ({}) via {}",
                        match team {
                            SimTeam::Blue => "blue",
                            SimTeam::Yellow => "yellow",
                        },
                        match mode {
                            GrSimMode::Velocity => "velocity",
                            GrSimMode::Wheels => "wheels",
                        },
                        short(&app.controllers[*controller].id)
                    );
                }
                None => {}
            }
            let _ = write!(line, "; position from {}", short(&app.sensors[e.sensor].id));
            line
        }),
    );
    section(
        &mut s,
        "sensors",
        "sensor",
        sensors.iter().map(|&(h, x)| {
            let mut line = format!(
                "  {:width$}  {}, {}, confidence {}",
                short(&x.id),
                sensor_kind(x),
                every(x.period, effective_sensor_period(x)),
                num(x.confidence)
            );
            match &x.kind {
                SensorKind::Fusion(f) => {
                    let fused = id_list(
                        f.fused.iter().map(|&h| app.sensors[h].id.as_str()),
                        "sensor",
                    );
                    let _ = write!(
                        line,
                        "; fuses {fused} for {}",
                        short(&app.entities[f.managed].id)
                    );
                    match &f.method {
                        FusionMethod::FirstFresh { check_threshold } => {
                            let _ = write!(
                                line,
                                " (fresher than {})",
                                human_duration(*check_threshold)
                            );
                        }
                        FusionMethod::Kalman(k) => {
                            let _ = write!(
                                line,
                                " (acceleration {} m/s², gate {})",
                                num(k.acceleration),
                                num(k.gate)
                            );
                        }
                        FusionMethod::Average => {}
                    }
                }
                SensorKind::Prediction(p) => {
                    let _ = write!(line, "; predicts {}", short(&app.entities[p.managed].id));
                    if let Some(r) = p.reference {
                        let _ = write!(line, " from {}", short(&app.sensors[r].id));
                    }
                }
                SensorKind::Global(g) => {
                    if let Some(source) = network_source(g) {
                        let _ = write!(line, "; {source}");
                    }
                }
                SensorKind::Plain => {}
            }
            let fed: Vec<EntityHandle> = app.entities_of(h).collect();
            if !fed.is_empty() {
                let _ = write!(line, "; feeds {}", ids(app, &fed, "entity"));
            }
            line
        }),
    );
    section(
        &mut s,
        "behaviours",
        "behaviour",
        behaviours.iter().map(|b| {
            let mut line = format!(
                "  {:width$}  {}, {}, controls {}",
                short(&b.id),
                behaviour_kind(b),
                ticks(b),
                ids(app, &b.controlled, "robot")
            );
            if !b.referenced.is_empty() {
                let _ = write!(line, "; references {}", ids(app, &b.referenced, "entity"));
            }
            line
        }),
    );
    section(
        &mut s,
        "controllers",
        "controller",
        controllers.iter().map(|c| match &c.kind {
            ControllerKind::Nxt { host, port, period } => format!(
                "  {:width$}  NXTController {}:{port}, every {}",
                short(&c.id),
                short(host),
                human_duration(*period)
            ),
            ControllerKind::GrSim {
                address,
                port,
                protocol,
            } => {
                let (name, port) = match (protocol, port) {
                    (GrSimProtocol::GrSim, p) => (
                        "grsim",
                        p.unwrap_or(protocol.default_port(SimTeam::Blue))
                            .to_string(),
                    ),
                    (GrSimProtocol::Simulation, Some(p)) => ("simulation", p.to_string()),
                    (GrSimProtocol::Simulation, None) => {
                        ("simulation", "10301 (blue), 10302 (yellow)".to_owned())
                    }
                };
                format!(
                    "  {:width$}  GrSimController ({name}) {}:{port}",
                    short(&c.id),
                    short(address)
                )
            }
        }),
    );
    s
}

/// A runtime error as text output shows it: the ids it names shortened.
pub fn runtime_error(e: &easyrobots_runtime::RuntimeError) -> String {
    use easyrobots_runtime::RuntimeError;
    match e {
        RuntimeError::Conflict {
            wanted,
            robot,
            holder,
        } => format!(
            "cannot activate {:?}: robot {:?} is already controlled by active behaviour {:?}",
            short(wanted),
            short(robot),
            short(holder)
        ),
        RuntimeError::Unknown { kind, id, help } => {
            format!("there is no {kind} {:?} ({help})", short(id))
        }
        other => other.to_string(),
    }
}

/// One diagnostic as JSON: severity, message, file, line, column, span, label, help.
pub fn diagnostic_json(d: &Diagnostic) -> Value {
    json!({
        "severity": d.severity.to_string(),
        "message": d.message,
        "file": d.file,
        "line": d.line,
        "column": d.column,
        "span": [d.span.start, d.span.end],
        "label": d.label,
        "help": d.help,
    })
}

/// A command that failed, as `--json` reports it: `{"error": {"kind", "message", "help",
/// "diagnostics"}}`. `kind` is "invalid" (the file does not load: exit 1), "failed" (the run
/// failed: exit 1), "usage" or "io" (exit 2).
pub fn error_json(
    kind: &str,
    message: &str,
    help: Option<&str>,
    diagnostics: &[Diagnostic],
) -> Value {
    json!({
        "error": {
            "kind": kind,
            "message": message,
            "help": help,
            "diagnostics": diagnostics.iter().map(diagnostic_json).collect::<Vec<_>>(),
        }
    })
}

/// `check --json` for a file that loads: `{"file", "ok": true, "warnings", "more_warnings",
/// "summary"}` (`more_warnings`: those past the first `MAX_REPORTED`, counted only).
pub fn check_json(file: &Path, loaded: &easyrobots_config::Loaded) -> Value {
    let app = &loaded.app;
    let summary = json!({
        "name": app.name,
        "entities": app.entities.iter().map(|(_, e)| json!({
            "id": e.id,
            "robot": e.robot().is_some(),
            "drive": e.robot().map(|r| match r.drive {
                Drive::Holonomic => "holonomic",
                Drive::Omni(_) => "omnidirectional",
                Drive::Differential(_) => "differential",
            }),
            "wheels": e.robot().map(|r| r.drive.wheel_count()),
            "sensor": app.sensors[e.sensor].id,
        })).collect::<Vec<_>>(),
        "sensors": app.sensors.iter().map(|(h, x)| json!({
            "id": x.id,
            "type": sensor_kind(x),
            "period_ms": ms(x.period),
            "effective_period_ms": ms(effective_sensor_period(x)),
            "confidence": x.confidence,
            "feeds": app.entities_of(h).map(|e| app.entities[e].id.clone()).collect::<Vec<_>>(),
            "source": match &x.kind {
                SensorKind::Global(g) => g.endpoint().map(|e| json!({
                    "address": e.address.to_string(),
                    "port": e.port,
                    "interface": e.interface.map(|i| i.to_string()),
                    "multicast": e.is_multicast(),
                    "tracks": g.tracked().iter().map(|&t| app.entities[t].id.clone()).collect::<Vec<_>>(),
                })),
                _ => None,
            },
        })).collect::<Vec<_>>(),
        "behaviours": app.behaviours.iter().map(|(_, b)| json!({
            "id": b.id,
            "type": behaviour_kind(b),
            "period_ms": ms(b.period),
            "tick": match b.tick { TickMode::Period => "period", TickMode::OnData => "onData" },
            "effective_period_ms": ms(b.period.max(easyrobots_runtime::MIN_PERIOD)),
            "controls": b.controlled.iter().map(|&h| app.entities[h].id.clone()).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "controllers": app.controllers.iter().map(|(_, c)| c.id.clone()).collect::<Vec<_>>(),
    });
    json!({
        "file": file.display().to_string(),
        "ok": true,
        "warnings": loaded.warnings.iter().map(diagnostic_json).collect::<Vec<_>>(),
        "more_warnings": loaded.more_warnings,
        "summary": summary,
    })
}

/// The `wheels` table: speeds in rad/s to the millimetre-per-second of a typical wheel (three
/// decimals), so that a wheel that does not turn reads `0`, not `0.000001`.
pub fn wheels_text(id: &str, robot: &Robot, twist: Twist, c: &WheelCommand) -> String {
    let mut s = String::new();
    let v = |x: f64| dec(x, 4);
    let _ = writeln!(s, "robot {}: {}", short(id), drive_text(&robot.drive));
    let _ = writeln!(
        s,
        "body twist (vx, vy, omega): ({}, {}, {})",
        v(twist.vx),
        v(twist.vy),
        v(twist.omega)
    );
    if c.wheels.is_empty() {
        let _ = writeln!(s, "no wheels: the twist is sent as it is");
    } else {
        let _ = writeln!(
            s,
            "{:>5}  {:>14}  {:>14}",
            "wheel", "rad/s", "limited rad/s"
        );
        for (i, (w, l)) in c.wheels.iter().zip(&c.limited).enumerate() {
            let _ = writeln!(s, "{:>5}  {:>14}  {:>14}", i + 1, dec(*w, 3), dec(*l, 3));
        }
    }
    let _ = writeln!(s, "scale: {}", num(c.scale));
    let b = c.body;
    let _ = writeln!(
        s,
        "twist after limits: ({}, {}, {})",
        v(b.vx),
        v(b.vy),
        v(b.omega)
    );
    s
}

/// Trajectories recorded during a run, for the plot and the distances in the summary.
///
/// Memory is bounded whatever the swarm and the run's length: all tracks together keep at
/// most [`TRACK_POINTS`] points; a track that reaches its share drops every other point and
/// from then on keeps points twice as far apart. The distance travelled does not depend on
/// what the plot keeps: it sums every move of 5 mm or more.
pub struct Tracks {
    points: Vec<Vec<(f64, f64)>>,
    /// Per track: the spacing of its kept points, metres (doubles at each thinning).
    spacing: Vec<f64>,
    /// Per track: the position the distance was last measured from.
    last: Vec<(f64, f64)>,
    distance: Vec<f64>,
    ids: Vec<String>,
    /// Per track: the world's count of hand moves of its body, as last seen.
    teleports: Vec<u64>,
    /// Points one track may keep before it is thinned.
    cap: usize,
}

/// The most points all tracks keep together: 64 MB of positions, or 6,400 points for each of
/// 10,000 robots; a team's few tracks are never thinned in practice.
pub const TRACK_POINTS: usize = 4_000_000;
/// The finest spacing of a track's points, metres: closer moves are not worth a point.
const TRACK_STEP_M: f64 = 0.005;

impl Tracks {
    /// Starts recording from the world's current poses.
    pub fn new(app: &Application, world: &World) -> Tracks {
        Tracks::with_budget(app, world, TRACK_POINTS)
    }

    /// Starts recording, with `points` in place of [`TRACK_POINTS`] (each track keeps at
    /// least 64).
    pub fn with_budget(app: &Application, world: &World, points: usize) -> Tracks {
        let ids: Vec<String> = app.entities.iter().map(|(_, e)| e.id.clone()).collect();
        let last: Vec<(f64, f64)> = app
            .entities
            .handles()
            .map(|h| {
                let p = world.pose(h);
                (p.x, p.y)
            })
            .collect();
        Tracks {
            points: last.iter().map(|&p| vec![p]).collect(),
            spacing: vec![TRACK_STEP_M; ids.len()],
            distance: vec![0.0; ids.len()],
            teleports: app.entities.handles().map(|h| world.teleports(h)).collect(),
            cap: (points / ids.len().max(1)).max(64),
            last,
            ids,
        }
    }

    /// Records the world's poses; points closer than 5 mm to the last one are skipped, but
    /// every step counts towards the distance.
    pub fn record(&mut self, world: &World) {
        for (i, pts) in self.points.iter_mut().enumerate() {
            let h = EntityHandle::from_index(i);
            let p = world.pose(h);
            // A body moved by hand (the API's teleport) did not travel the jump: the plot
            // breaks the track there (a NaN point) instead of drawing the jump as motion.
            if world.teleports(h) != self.teleports[i] {
                self.teleports[i] = world.teleports(h);
                self.last[i] = (p.x, p.y);
                pts.push((f64::NAN, f64::NAN));
                pts.push((p.x, p.y));
                continue;
            }
            let last = self.last[i];
            let d = (p.x - last.0).hypot(p.y - last.1);
            if d < TRACK_STEP_M {
                continue;
            }
            self.distance[i] += d;
            self.last[i] = (p.x, p.y);
            let kept = *pts.last().expect("started with one point");
            if (p.x - kept.0).hypot(p.y - kept.1) < self.spacing[i] {
                continue;
            }
            pts.push((p.x, p.y));
            if pts.len() >= self.cap {
                // Every other point, the first and the latest kept, and every break with the
                // point after it (where the body was put down).
                let latest = *pts.last().expect("full");
                let (mut k, mut after_break) = (0, false);
                pts.retain(|q| {
                    let keep = q.0.is_nan() || after_break || {
                        k += 1;
                        k % 2 == 1
                    };
                    after_break = q.0.is_nan();
                    keep
                });
                if pts.last() != Some(&latest) {
                    pts.push(latest);
                }
                self.spacing[i] *= 2.0;
            }
        }
    }

    /// Distances only, no points for a plot (`sim --runs`).
    pub fn distances_only(app: &Application, world: &World) -> Tracks {
        let mut t = Tracks::new(app, world);
        t.spacing.fill(f64::INFINITY);
        t
    }

    /// How many points the tracks hold now (for tests of the memory bound).
    pub fn points_kept(&self) -> usize {
        self.points.iter().map(Vec::len).sum()
    }

    /// Distance travelled by an entity so far, metres.
    pub fn distance(&self, entity: EntityHandle) -> f64 {
        self.distance[entity.index()]
    }

    /// The tracks for the plot, ending at the world's current poses.
    pub fn finish(&self, world: &World) -> Vec<Track> {
        self.points
            .iter()
            .enumerate()
            .map(|(i, pts)| {
                let h = EntityHandle::from_index(i);
                let end = world.pose(h);
                let mut points = pts.clone();
                if self.last[i] != *points.last().expect("one point at least") {
                    points.push(self.last[i]);
                }
                if points.last() != Some(&(end.x, end.y)) {
                    points.push((end.x, end.y));
                }
                Track {
                    id: self.ids[i].clone(),
                    kind: match world.kind(h) {
                        BodyKind::Robot => Kind::Robot,
                        BodyKind::Ball => Kind::Ball,
                        BodyKind::Obstacle => Kind::Object,
                    },
                    radius: world.radius(h),
                    points,
                    heading: end.theta,
                }
            })
            .collect()
    }
}

/// The summary at the end of `sim`.
pub fn sim_summary(
    app: &Application,
    session: &Session,
    tracks: &Tracks,
    wall: Duration,
) -> String {
    let mut s = String::new();
    let t = session.now();
    // A run too short for the clock to see still took some time: say under a microsecond.
    let wall = wall.max(Duration::from_micros(1));
    let speedup = t.as_secs_f64() / wall.as_secs_f64();
    let _ = writeln!(
        s,
        "simulated {} in {} of wall time ({}× real time), {}",
        human_duration(t),
        human_duration(wall),
        significant(speedup, 3),
        count(session.steps() as usize, "step")
    );
    let m = |v: f64| dec(v, 3);
    let robots: Vec<(EntityHandle, &Entity)> = app.robots().map(|(h, e, _)| (h, e)).collect();
    let others: Vec<(EntityHandle, &Entity)> = app
        .entities
        .iter()
        .filter(|(_, e)| e.robot().is_none())
        .collect();
    let behaviours = session.runtime().behaviours();
    let width = id_width(
        robots
            .iter()
            .take(SECTION_MAX)
            .map(|(_, e)| e.id.as_str())
            .chain(others.iter().take(SECTION_MAX).map(|(_, e)| e.id.as_str()))
            .chain(behaviours.iter().take(SECTION_MAX).map(|b| b.id.as_str())),
    );
    if robots.len() > SECTION_MAX {
        swarm_section(&mut s, session.world(), tracks, &robots);
    } else {
        section(
            &mut s,
            "robots",
            "robot",
            robots.iter().map(|&(h, e)| {
                let p = session.world().pose(h);
                format!(
                    "  {:width$}  travelled {} m, final pose ({}, {}, {})",
                    short(&e.id),
                    m(tracks.distance(h)),
                    m(p.x),
                    m(p.y),
                    m(p.theta)
                )
            }),
        );
    }
    section(
        &mut s,
        "objects",
        "object",
        others.iter().map(|&(h, e)| {
            let p = session.world().pose(h);
            format!(
                "  {:width$}  travelled {} m, final position ({}, {})",
                short(&e.id),
                m(tracks.distance(h)),
                m(p.x),
                m(p.y)
            )
        }),
    );
    section(
        &mut s,
        "behaviours",
        "behaviour",
        behaviours.iter().map(|b| {
            let mut line = behaviour_line(&short(&b.id), width, &b.state, b.ticks, b.failures);
            if let Some(status) = &b.status {
                let _ = write!(line, " — {status}");
            }
            line
        }),
    );
    s
}

/// A swarm's robots as aggregates instead of one line each: how far they went (the spread of
/// distances, their sum), where they ended (the box and centroid of their final positions,
/// their mean distance from it), and how many did not move at all.
fn swarm_section(
    s: &mut String,
    world: &World,
    tracks: &Tracks,
    robots: &[(EntityHandle, &Entity)],
) {
    let n = robots.len();
    let mut d: Vec<f64> = robots.iter().map(|&(h, _)| tracks.distance(h)).collect();
    d.sort_by(f64::total_cmp);
    let total: f64 = d.iter().sum();
    let median = if n % 2 == 1 {
        d[n / 2]
    } else {
        (d[n / 2 - 1] + d[n / 2]) / 2.0
    };
    let ends: Vec<(f64, f64)> = robots
        .iter()
        .map(|&(h, _)| {
            let p = world.pose(h);
            (p.x, p.y)
        })
        .collect();
    let (cx, cy) = (
        ends.iter().map(|p| p.0).sum::<f64>() / n as f64,
        ends.iter().map(|p| p.1).sum::<f64>() / n as f64,
    );
    let spread = ends.iter().map(|p| (p.0 - cx).hypot(p.1 - cy)).sum::<f64>() / n as f64;
    let lo_hi = |f: fn(&(f64, f64)) -> f64| {
        ends.iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let ((x0, x1), (y0, y1)) = (lo_hi(|p| p.0), lo_hi(|p| p.1));
    let still = d.iter().filter(|&&v| v == 0.0).count();
    let m = |v: f64| dec(v, 3);
    let _ = writeln!(s, "\nrobots ({}, aggregated):", count(n, "robot"));
    let _ = writeln!(
        s,
        "  travelled      min {} m, median {} m, mean {} m, max {} m; {} m in all",
        m(d[0]),
        m(median),
        m(total / n as f64),
        m(d[n - 1]),
        m(total)
    );
    let _ = writeln!(
        s,
        "  final places   x {} … {} m, y {} … {} m; centroid ({}, {}), mean distance from it {} m",
        m(x0),
        m(x1),
        m(y0),
        m(y1),
        m(cx),
        m(cy),
        m(spread)
    );
    let _ = writeln!(s, "  never moved    {}", count(still, "robot"));
}

/// One behaviour of a summary. A failure's message goes last, after the counts: it can end in
/// a did-you-mean or span lines (a JVM's last output), and counts after it read as part of it.
fn behaviour_line(
    id: &str,
    width: usize,
    state: &easyrobots_runtime::events::BehaviourState,
    ticks: u64,
    failures: u64,
) -> String {
    let counts = format!(
        "{}, {}",
        count(ticks as usize, "tick"),
        count(failures as usize, "failure")
    );
    match state {
        easyrobots_runtime::events::BehaviourState::Failed(why) => {
            format!("  {id:width$}  failed ({counts}): {why}")
        }
        other => format!("  {id:width$}  {other}, {counts}"),
    }
}

/// Measurement rates of every sensor between two snapshots, per second (`None` where there is
/// no earlier snapshot or no time passed).
pub fn rates(now: &Status, before: Option<&Status>) -> Vec<Option<f64>> {
    now.sensors
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let b = before?;
            let span = now.now.checked_sub(b.now)?.as_secs_f64();
            let earlier = b.sensors.get(i)?;
            (span > 0.0)
                .then(|| s.stats.delivered.saturating_sub(earlier.stats.delivered) as f64 / span)
        })
        .collect()
}

/// A sensor's health in a few words: "120/s, 4 ms old" (+ ", 3 dropped, 1 malformed").
fn sensor_health(s: &SensorStatus, rate: Option<f64>) -> String {
    // Measurements per second: a camera seeing 6 entities at 60 Hz takes in 360/s.
    let mut out = match rate {
        Some(r) => format!("{}/s", significant(r, 3)),
        None => "—/s".to_owned(),
    };
    match s.age {
        Some(age) => {
            let _ = write!(out, ", {} old", human_duration(age));
        }
        None => out.push_str(", nothing yet"),
    }
    let source = s.source.unwrap_or_default();
    let filter = s.filter.unwrap_or_default();
    let dropped = s.stats.out_of_order
        + s.stats.non_finite
        + source.dropped()
        + filter.rejected
        + filter.too_late;
    if dropped > 0 {
        let _ = write!(out, ", {dropped} dropped");
    }
    if source.malformed > 0 {
        let _ = write!(out, ", {} malformed", source.malformed);
    }
    out
}

/// A controller in a few words: "up, 60 sent/s", "down: connection refused" (+ drops).
fn controller_health(
    c: &ControllerStatus,
    before: Option<&ControllerHealth>,
    span_s: Option<f64>,
) -> String {
    let Some(h) = &c.health else {
        return "starting".to_owned();
    };
    let mut out = if h.connected {
        "up".to_owned()
    } else {
        "DOWN".to_owned()
    };
    if let (Some(b), Some(span)) = (before, span_s) {
        let _ = write!(
            out,
            ", {} sent/s",
            significant(h.sent.saturating_sub(b.sent) as f64 / span, 3)
        );
    }
    if h.dropped > 0 {
        let _ = write!(out, ", {} dropped", h.dropped);
    }
    if let Some(e) = &h.last_error {
        let _ = write!(out, ": {}", shorten_end(e, 60));
    }
    out
}

/// The live line `run` keeps at the bottom of a terminal: time, then each sensor's rate, age
/// and drops, then each active behaviour's state. At most `width` characters.
pub fn status_line(now: &Status, before: Option<&Status>, width: usize) -> String {
    let rates = rates(now, before);
    let mut parts = vec![human_duration(now.now)];
    for (s, rate) in now.sensors.iter().zip(&rates) {
        // Stale only once it had something: before the first measurement, "nothing yet" says it.
        let mark = if s.healthy || s.age.is_none() {
            ""
        } else {
            " (stale)"
        };
        parts.push(format!(
            "{}{mark} {}",
            short(&s.id),
            sensor_health(s, *rate)
        ));
    }
    for b in &now.behaviours {
        if b.state != BehaviourState::Inactive {
            parts.push(format!("{} {}", short(&b.id), b.state));
        }
    }
    for (i, c) in now.controllers.iter().enumerate() {
        let earlier = before
            .and_then(|b| b.controllers.get(i))
            .and_then(|c| c.health.as_ref());
        let span = before
            .and_then(|b| now.now.checked_sub(b.now))
            .map(|d| d.as_secs_f64())
            .filter(|s| *s > 0.0);
        parts.push(format!(
            "{} {}",
            short(&c.id),
            controller_health(c, earlier, span)
        ));
    }
    // Cut at the end, not in the middle: a middle cut splices two cells into one
    // ("grsi…Connection r…e the link came up)"), losing both.
    shorten_end(&parts.join(" │ "), width).into_owned()
}

/// What `run` prints at its end: how long it ran, every sensor's and behaviour's health, and
/// that the robots were stopped.
pub fn run_summary(
    app: &Application,
    status: &Status,
    wall: Duration,
    shutdown: bool,
    unrouted: u64,
) -> String {
    let mut s = String::new();
    let why = if shutdown {
        "stopped by Ctrl-C"
    } else {
        "as asked"
    };
    let _ = writeln!(s, "ran {} on the wall clock ({why})", human_duration(wall));
    let width = id_width(
        status
            .sensors
            .iter()
            .take(SECTION_MAX)
            .map(|x| x.id.as_str())
            .chain(
                status
                    .behaviours
                    .iter()
                    .take(SECTION_MAX)
                    .map(|b| b.id.as_str()),
            ),
    );
    let secs = status.now.as_secs_f64();
    section(
        &mut s,
        "sensors",
        "sensor",
        status.sensors.iter().map(|x| {
            let rate = (secs > 0.0).then(|| x.stats.delivered as f64 / secs);
            let mut line = format!(
                "  {:width$}  {}, {}",
                short(&x.id),
                count(x.stats.delivered as usize, "measurement"),
                sensor_health(x, rate)
            );
            if let Some(f) = x.filter {
                let _ = write!(
                    line,
                    "; {} refused, {} too late, {}",
                    count(f.rejected as usize, "outlier"),
                    f.too_late,
                    count(f.restarts as usize, "restart")
                );
            }
            if let Some(src) = x.source {
                let _ = write!(line, "; {}", count(src.datagrams as usize, "datagram"));
                if src.absurd > 0 {
                    let _ = write!(line, ", {} absurd", src.absurd);
                }
                if src.untracked > 0 {
                    let _ = write!(line, ", {} untracked detections", src.untracked);
                }
                if src.headless > 0 {
                    let _ = write!(line, ", {} without a heading", src.headless);
                }
                if src.clock_resets > 0 {
                    let _ = write!(
                        line,
                        ", {}",
                        count(src.clock_resets as usize, "clock reset")
                    );
                }
            }
            line
        }),
    );
    section(
        &mut s,
        "behaviours",
        "behaviour",
        status.behaviours.iter().map(|b| {
            let mut line = behaviour_line(&short(&b.id), width, &b.state, b.ticks, b.failures);
            if let Some(st) = &b.status {
                let _ = write!(line, " — {st}");
            }
            line
        }),
    );
    section(
        &mut s,
        "controllers",
        "controller",
        status.controllers.iter().map(|c| {
            let line = match &c.health {
                None => "never started".to_owned(),
                Some(h) => {
                    let mut line = format!(
                        "{}, {} sent, {} dropped while down, {}",
                        if h.connected {
                            "connected"
                        } else {
                            "not connected"
                        },
                        count(h.sent as usize, "frame"),
                        h.dropped,
                        count(h.connects as usize, "connection")
                    );
                    if let Some(e) = &h.last_error {
                        let _ = write!(line, "; last error: {e}");
                    }
                    line
                }
            };
            format!("  {:width$}  {line}", short(&c.id))
        }),
    );
    let robots = app.robots().count();
    if robots > 0 {
        let _ = write!(s, "\n{} sent zero at the end", count(robots, "robot"));
        if unrouted > 0 {
            let _ = write!(
                s,
                "; {} went to no controller",
                count(unrouted as usize, "wheel command")
            );
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn tracks_keep_their_budget_and_the_whole_distance() {
        let xml = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
            <sensor id="cam" period="10ms"/>
            <entity xsi:type="AbstractRobot" id="a" positionId="cam"/>
            <entity xsi:type="AbstractRobot" id="b" positionId="cam"/>
          </application>"#;
        let app = easyrobots_config::parse_str(xml, &easyrobots_config::Origin::named("t.xml"))
            .unwrap()
            .app;
        let s = easyrobots_core::model::Simulation {
            field_length: 40.0,
            ..Default::default()
        };
        let mut world = super::World::new(&app, &s);
        let (a, b) = (EntityHandle::from_index(0), EntityHandle::from_index(1));
        world.set_pose(a, easyrobots_core::Pose::new(-10.0, 1.0, 0.0));
        world.set_pose(b, easyrobots_core::Pose::new(-10.0, -1.0, 0.0));
        // 128 points for two tracks: 64 each. Robot a moves 2,000 × 1 cm along +X; b stays.
        let mut tracks = super::Tracks::with_budget(&app, &world, 128);
        for k in 1..=2000 {
            world.set_pose(
                a,
                easyrobots_core::Pose::new(-10.0 + 0.01 * k as f64, 1.0, 0.0),
            );
            tracks.record(&world);
        }
        assert!(tracks.points_kept() <= 128 + 1, "{}", tracks.points_kept());
        // The distance is every centimetre (rapier keeps f32: 1e-6 m per move at most).
        assert!(
            (tracks.distance(a) - 20.0).abs() < 2e-3,
            "{}",
            tracks.distance(a)
        );
        assert_eq!(tracks.distance(b), 0.0);
        // The thinned track still runs from the start to the end, in order.
        let done = tracks.finish(&world);
        let pts = &done[0].points;
        assert!((pts[0].0 + 10.0).abs() < 1e-5 && (pts.last().unwrap().0 - 10.0).abs() < 1e-5);
        assert!(pts.windows(2).all(|w| w[1].0 > w[0].0), "{pts:?}");
        assert!(pts.len() > 32, "{} points", pts.len());
    }

    /// A failure's message, which may end in a question or span lines, comes after the counts.
    #[test]
    fn a_failed_behaviour_line_puts_its_message_last() {
        use easyrobots_runtime::events::BehaviourState;
        let failed = BehaviourState::Failed(
            "the JVM exited (exit status: 3); its last output:\n  giving up".into(),
        );
        assert_eq!(
            super::behaviour_line("strike", 8, &failed, 2, 1),
            "  strike    failed (2 ticks, 1 failure): the JVM exited (exit status: 3); its last \
             output:\n  giving up"
        );
        assert_eq!(
            super::behaviour_line("patrol", 6, &BehaviourState::Active, 63, 0),
            "  patrol  active, 63 ticks, 0 failures"
        );
    }

    use easyrobots_config::{parse_str, Origin};
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestRunner};

    use super::*;

    /// A status as the driver would give it: `cam` (a network camera) and `kf` (a Kalman
    /// fusion of it), and one behaviour.
    fn status(now_ms: u64, delivered: u64) -> Status {
        use easyrobots_runtime::driver::SourceCounts;
        use easyrobots_runtime::{BehaviourReport, FilterCounts, SensorStats};
        let stats = SensorStats {
            delivered,
            out_of_order: 1,
            last_delivery: Some(Duration::from_millis(now_ms - 4)),
            ..SensorStats::default()
        };
        Status {
            now: Duration::from_millis(now_ms),
            sensors: vec![
                SensorStatus {
                    id: "cam".into(),
                    healthy: true,
                    stats,
                    source: Some(SourceCounts {
                        datagrams: 500,
                        malformed: 2,
                        absurd: 1,
                        untracked: 7,
                        headless: 0,
                        clock_resets: 1,
                        last_datagram: None,
                    }),
                    filter: None,
                    age: Some(Duration::from_millis(4)),
                    detections: vec![],
                },
                SensorStatus {
                    id: "kf".into(),
                    healthy: false,
                    stats: SensorStats::default(),
                    source: None,
                    filter: Some(FilterCounts {
                        rejected: 3,
                        restarts: 1,
                        too_late: 2,
                    }),
                    age: None,
                    detections: vec![],
                },
            ],
            behaviours: vec![BehaviourReport {
                id: "chase".into(),
                state: BehaviourState::Active,
                ticks: 600,
                failures: 0,
                status: None,
            }],
            controllers: vec![],
            entities: vec![],
            robots: vec![],
            behaviour_info: vec![],
            field: None,
            sim: None,
        }
    }

    #[test]
    fn a_body_moved_by_hand_has_not_travelled_the_jump() {
        let text = "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <sensor id=\"cam\" />\n  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"cam\" />\n  <simulation><place entity=\"ball\" x=\"0\" y=\"0\" /></simulation>\n</application>\n";
        let app = parse_str(text, &Origin::named("t.xml")).unwrap().app;
        let mut world = World::new(&app, app.simulation.as_ref().unwrap());
        let ball = app.entities.find("ball").unwrap();
        let mut tracks = Tracks::new(&app, &world);
        world.teleport(ball, easyrobots_core::Pose::new(2.0, 1.0, 0.0));
        tracks.record(&world);
        assert_eq!(tracks.distance(ball), 0.0);
        // Rolled 0.5 m from there by a push: that counts.
        world.set_pose(ball, easyrobots_core::Pose::new(2.5, 1.0, 0.0));
        tracks.record(&world);
        assert!((tracks.distance(ball) - 0.5).abs() < 1e-6);
        // The plot's track breaks at the jump: start, break, where it was put, where it rolled.
        let t = tracks.finish(&world);
        assert_eq!(t[0].points.len(), 4);
        assert!(t[0].points[1].0.is_nan());
        assert_eq!(t[0].points[2], (2.0, 1.0));
    }

    #[test]
    fn a_thinned_track_keeps_its_hand_move_break_and_where_the_body_was_put() {
        let text = "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <sensor id=\"cam\" />\n  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"cam\" />\n  <simulation fieldLength=\"40\"><place entity=\"ball\" x=\"-10\" y=\"0\" /></simulation>\n</application>\n";
        let app = parse_str(text, &Origin::named("t.xml")).unwrap().app;
        let mut world = World::new(&app, app.simulation.as_ref().unwrap());
        let ball = app.entities.find("ball").unwrap();
        // 64 points at most: 600 moves of 1 cm, a hand move to y = 2, 600 more: thinned often.
        let mut tracks = Tracks::with_budget(&app, &world, 64);
        let roll = |world: &mut World, tracks: &mut Tracks, y: f64, from: f64| {
            for k in 1..=600 {
                let p = easyrobots_core::Pose::new(from + 0.01 * k as f64, y, 0.0);
                world.set_pose(ball, p);
                tracks.record(world);
            }
        };
        roll(&mut world, &mut tracks, 0.0, -10.0);
        world.teleport(ball, easyrobots_core::Pose::new(-4.0, 2.0, 0.0));
        tracks.record(&world);
        roll(&mut world, &mut tracks, 2.0, -4.0);
        assert!((tracks.distance(ball) - 12.0).abs() < 2e-3);
        let t = tracks.finish(&world);
        let pts = &t[0].points;
        assert!(pts.len() <= 65, "{} points", pts.len());
        // One break, right after a point of the first roll and right before where it was put.
        let breaks: Vec<usize> = (0..pts.len()).filter(|&i| pts[i].0.is_nan()).collect();
        assert_eq!(breaks.len(), 1, "{pts:?}");
        let b = breaks[0];
        assert!(b > 0 && pts[b - 1].1.abs() < 1e-6, "{pts:?}");
        assert!((pts[b + 1].0 + 4.0).abs() < 1e-5 && (pts[b + 1].1 - 2.0).abs() < 1e-5);
    }

    fn two_sensor_app() -> Application {
        let text = "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"kf\" />\n  <sensor xsi:type=\"SslVisionClient\" id=\"cam\"><track entity=\"r\" team=\"blue\" robot=\"0\" /></sensor>\n  <sensor xsi:type=\"KalmanSensorFusion\" id=\"kf\" managedEntityId=\"r\"><fusionedSensorId>cam</fusionedSensorId></sensor>\n  <strategy xsi:type=\"Strategy\" id=\"chase\"><controlledRobot>r</controlledRobot></strategy>\n</application>\n";
        parse_str(text, &Origin::named("t.xml"))
            .unwrap_or_else(|e| panic!("{}", e.render(false)))
            .app
    }

    #[test]
    fn the_status_line_shows_rates_between_snapshots_ages_drops_and_states() {
        // 120 measurements in the 250 ms between two snapshots: 480/s. Dropped: 1 out of order
        // + 2 malformed + 1 absurd = 4 at the camera; 3 outliers + 2 too late at the filter.
        let line = status_line(&status(10_250, 1120), Some(&status(10_000, 1000)), 200);
        assert_eq!(
            line,
            "10.25 s │ cam 480/s, 4 ms old, 4 dropped, 2 malformed │ kf 0/s, nothing yet, 5 dropped │ chase active"
        );
        // Cut to the terminal's width, never longer, at the end: the time and the first cells
        // stay whole, no two cells are spliced together.
        let narrow = status_line(&status(10_250, 1120), None, 40);
        assert_eq!(narrow, "10.25 s │ cam —/s, 4 ms old, 4 dropped,…");
        assert_eq!(narrow.chars().count(), 40);
    }

    #[test]
    fn the_run_summary_counts_measurements_datagrams_and_filter_decisions() {
        let app = two_sensor_app();
        let s = run_summary(
            &app,
            &status(10_000, 1000),
            Duration::from_secs(10),
            true,
            625,
        );
        assert!(
            s.starts_with("ran 10 s on the wall clock (stopped by Ctrl-C)\n"),
            "{s}"
        );
        // 1000 measurements in 10 s.
        assert!(
            s.contains("  cam    1000 measurements, 100/s, 4 ms old, 4 dropped, 2 malformed; 500 datagrams, 1 absurd, 7 untracked detections, 1 clock reset"),
            "{s}"
        );
        assert!(s.contains("  kf     0 measurements, 0/s, nothing yet, 5 dropped; 3 outliers refused, 2 too late, 1 restart"), "{s}");
        assert!(s.contains("  chase  active, 600 ticks, 0 failures"), "{s}");
        assert!(
            s.ends_with("1 robot sent zero at the end; 625 wheel commands went to no controller\n"),
            "{s}"
        );
    }

    #[test]
    fn controllers_show_their_link_their_send_rate_and_their_last_error() {
        let app = two_sensor_app();
        let with = |sent: u64, connected: bool, error: Option<&str>| {
            let mut s = status(10_000, 1000);
            s.controllers = vec![ControllerStatus {
                id: "grsim".into(),
                health: Some(ControllerHealth {
                    connected,
                    last_error: error.map(str::to_owned),
                    sent,
                    dropped: 4,
                    connects: 2,
                    last_sent: None,
                }),
            }];
            s
        };
        let mut later = with(
            630,
            false,
            Some("sending to 127.0.0.1:20011: connection refused"),
        );
        later.now = Duration::from_millis(10_500);
        // 30 datagrams in 0.5 s.
        let line = status_line(&later, Some(&with(600, true, None)), 300);
        assert!(
            line.ends_with("│ grsim DOWN, 60 sent/s, 4 dropped: sending to 127.0.0.1:20011: connection refused"),
            "{line}"
        );
        let s = run_summary(
            &app,
            &with(600, true, None),
            Duration::from_secs(10),
            false,
            0,
        );
        assert!(
            s.contains("\ncontrollers:\n  grsim  connected, 600 frames sent, 4 dropped while down, 2 connections\n"),
            "{s}"
        );
        assert!(s.ends_with("\n1 robot sent zero at the end\n"), "{s}");
    }

    #[test]
    fn the_summary_shows_a_behaviours_tick_mode_and_a_scripts_limits() {
        let dir = std::env::temp_dir();
        let lua = dir.join(format!("report-{}.lua", std::process::id()));
        std::fs::write(&lua, "function speeds() return {} end\n").unwrap();
        let text = format!(
            "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <sensor xsi:type=\"GlobalPositionSensor\" id=\"cam\" />\n  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"cam\" />\n  <strategy xsi:type=\"ScriptStrategy\" id=\"s\" filePath=\"{}\" tick=\"onData\" budget=\"5000\" memory=\"2\"><controlledRobot>r</controlledRobot></strategy>\n</application>\n",
            lua.display()
        );
        let app = parse_str(&text, &Origin::named("t.xml")).unwrap().app;
        let s = summary(&app, Path::new("t.xml"));
        let _ = std::fs::remove_file(&lua);
        assert!(
            s.contains("at most 5000 instructions a tick, 2 MB of memory, on new data and every 16 ms, controls r"),
            "{s}"
        );
    }

    #[test]
    fn network_sources_say_where_they_listen() {
        let text = "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <entity xsi:type=\"Entity\" id=\"b\" positionId=\"s\" />\n  <sensor xsi:type=\"SslVisionClient\" id=\"s\" address=\"239.0.0.9\" port=\"4000\" interface=\"10.1.2.3\"><track entity=\"b\" ball=\"true\" /></sensor>\n  <sensor xsi:type=\"DoraemonClient\" id=\"d\" address=\"127.0.0.1\" />\n  <sensor xsi:type=\"GlobalPositionSensor\" id=\"g\" />\n</application>\n";
        let app = parse_str(text, &Origin::named("t.xml")).unwrap().app;
        let source = |id: &str| match &app.sensors[app.sensors.find(id).unwrap()].kind {
            SensorKind::Global(g) => network_source(g),
            _ => unreachable!(),
        };
        assert_eq!(
            source("s").as_deref(),
            Some("SSL-Vision client on 239.0.0.9:4000 (multicast, joined on 10.1.2.3), 1 track")
        );
        assert_eq!(
            source("d").as_deref(),
            Some("Doraemon client on 127.0.0.1:10100, 0 tracks")
        );
        assert_eq!(source("g"), None);
        let summary = summary(&app, Path::new("t.xml"));
        assert!(
            summary.contains("  d  DoraemonClient, every 33 ms, confidence 1; Doraemon client on"),
            "{summary}"
        );
    }

    #[test]
    fn a_kalman_fusion_is_named_with_its_settings() {
        let text = "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <entity xsi:type=\"Entity\" id=\"b\" positionId=\"k\" />\n  <sensor id=\"cam\" />\n  <sensor xsi:type=\"KalmanSensorFusion\" id=\"k\" managedEntityId=\"b\" period=\"10ms\" gate=\"0.95\"><fusionedSensorId noise=\"0.01\">cam</fusionedSensorId></sensor>\n</application>\n";
        let app = parse_str(text, &Origin::named("t.xml")).unwrap().app;
        let summary = summary(&app, Path::new("t.xml"));
        assert!(
            summary.contains("  k    KalmanSensorFusion, every 10 ms, confidence 1; fuses cam for b (acceleration 2 m/s², gate 0.95)"),
            "{summary}"
        );
    }

    /// Numbers a machine-written file might hold: positive ones, tiny to the largest the loader
    /// takes, which load.
    const POSITIVE: [&str; 7] = [
        "0.03",
        "0.08",
        "1.5",
        "1e-300",
        "4.9e-324",
        "99.99999999999999",
        "0.000001",
    ];
    /// And ones that may not: out of their ranges (the loader's limits are at most 100 m/s for
    /// a speed), unparsable, not finite.
    const HOSTILE: [&str; 8] = [
        "0",
        "-1e300",
        "-0.000001",
        "1e400",
        "NaN",
        "1e300",
        "1.7976931348623157e308",
        "123456789.123456789",
    ];

    #[test]
    fn shorten_keeps_both_ends_in_at_most_max_characters() {
        assert_eq!(shorten("robot-12", 48), "robot-12");
        // 10 kept: 7 of the start, 3 of the end.
        assert_eq!(shorten("abcdefghijklmnopqrstuvwxyz", 11), "abcdefg…xyz");
        // Characters, not bytes: no panic inside a multi-byte one.
        assert_eq!(shorten("ééééééééé", 5), "ééé…é");
        assert_eq!(shorten("abc", 1), "…");
        assert_eq!(shorten("abc", 0), "…");
        let long = "x".repeat(200_000);
        assert_eq!(short(&long).chars().count(), ID_MAX);
    }

    fn number() -> impl Strategy<Value = &'static str> {
        prop::sample::select(POSITIVE.to_vec())
    }

    fn twist_part() -> impl Strategy<Value = &'static str> {
        prop::sample::select(vec![
            "0",
            "1",
            "-1e300",
            "1e300",
            "-4.9e-324",
            "1.7976931348623157e308",
        ])
    }

    /// Mostly positive numbers; a few cases get a hostile one somewhere.
    fn maybe_hostile() -> impl Strategy<Value = &'static str> {
        prop_oneof![9 => number(), 1 => prop::sample::select(HOSTILE.to_vec())]
    }

    #[derive(Debug, Clone)]
    struct RobotCase {
        kind: u8,
        d: &'static str,
        r: &'static str,
        max_rim: &'static str,
        max_speed: &'static str,
    }

    fn robot() -> impl Strategy<Value = RobotCase> {
        // Wheel geometry has range checks of its own (a 1e300 m wheel is refused): keep it sane
        // and let the limits be extreme.
        let d = prop::sample::select(vec!["0.08", "0.1", "0.5"]);
        let r = prop::sample::select(vec!["0.03", "0.05"]);
        (0u8..3, d, r, number(), number()).prop_map(|(kind, d, r, max_rim, max_speed)| RobotCase {
            kind,
            d,
            r,
            max_rim,
            max_speed,
        })
    }

    fn xml(ids: &[String], robots: &[RobotCase], speed: &str, period: &str) -> String {
        let mut x = format!(
            "<application name=\"{}\" xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  \
             <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" period=\"{period}\" />\n  \
             <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"vision\" />\n",
            ids[0]
        );
        for (id, r) in ids.iter().zip(robots) {
            let limits = format!(
                "maxwheelrotation=\"{}\"><maxspeed>{s}</maxspeed><maxspeed>{s}</maxspeed><maxspeed>{s}</maxspeed>",
                r.max_rim,
                s = r.max_speed
            );
            match r.kind {
                0 => x.push_str(&format!(
                    "  <entity xsi:type=\"AbstractRobot\" id=\"{id}\" positionId=\"vision\" {limits}</entity>\n"
                )),
                1 => {
                    x.push_str(&format!(
                        "  <entity xsi:type=\"OmnidirectionalRobot\" id=\"{id}\" positionId=\"vision\" {limits}\n"
                    ));
                    for g in ["0", "2.0943951", "4.1887902"] {
                        x.push_str(&format!(
                            "    <wheel gamma=\"{g}\" beta=\"{g}\" alpha=\"1.5707963\" d=\"{}\" radius=\"{}\" />\n",
                            r.d, r.r
                        ));
                    }
                    x.push_str("  </entity>\n");
                }
                _ => x.push_str(&format!(
                    "  <entity xsi:type=\"BiWheeledRobot\" id=\"{id}\" positionId=\"vision\" robotRadius=\"{}\" robotWheelRadius=\"{}\" {limits}</entity>\n",
                    r.d, r.r
                )),
            }
        }
        x.push_str(&format!(
            "  <strategy xsi:type=\"WaypointsStrategy\" id=\"{}tour\" epsilon=\"0.05\" speed=\"{speed}\" period=\"{period}\">\n",
            ids[ids.len() - 1]
        ));
        for id in ids {
            x.push_str(&format!("    <controlledRobot>{id}</controlledRobot>\n"));
        }
        x.push_str(&format!(
            "    <waypoint><position>{speed}</position><position>-{speed}</position></waypoint>\n  </strategy>\n</application>\n"
        ));
        x
    }

    #[test]
    fn huge_and_tiny_numbers_print_in_exponent_form() {
        assert_eq!(num(1e300), "1e300");
        assert_eq!(num(-1.5e300), "-1.5e300");
        assert_eq!(num(f64::MAX), "1.798e308");
        assert_eq!(num(2.5e-9), "2.5e-9");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.23456789), "1.23457");
        assert_eq!(num(123_456_789.123_456), "123456789");
        assert_eq!(dec(1e300, 3), "1e300");
        assert_eq!(dec(0.000001, 3), "0");
        assert_eq!(dec(-28.86751, 3), "-28.868");
    }

    /// Long ids (up to 3000 characters, some not ASCII), up to 300 robots, extreme numbers:
    /// every summary, JSON document and wheel table renders without panicking, and a file
    /// that loads is summarised with the right robot count.
    #[test]
    fn summaries_of_hostile_applications_never_panic() {
        let loaded = AtomicUsize::new(0);
        let refused = AtomicUsize::new(0);
        let case = (
            prop::collection::vec(robot(), 1..300),
            "[a-zA-Z_é机][a-zA-Z0-9_é机-]{0,3000}",
            maybe_hostile(),
            prop::sample::select(vec!["16ms", "0.001", "1e-300", "1e300s", "2h", "0.03"]),
            (twist_part(), twist_part(), twist_part()),
        );
        let mut runner = TestRunner::new(Config {
            cases: 40,
            failure_persistence: None,
            ..Config::default()
        });
        runner
            .run(&case, |(robots, stem, speed, period, twist)| {
                let ids: Vec<String> = (0..robots.len()).map(|i| format!("{stem}{i}")).collect();
                let text = xml(&ids, &robots, speed, period);
                let file = Path::new("hostile.xml");
                match parse_str(&text, &Origin::named("hostile.xml")) {
                    Ok(l) => {
                        loaded.fetch_add(1, Ordering::Relaxed);
                        let s = summary(&l.app, file);
                        let want = format!("({})", count(robots.len(), "robot"));
                        prop_assert!(s.lines().next().unwrap().contains(&want));
                        let json = check_json(file, &l);
                        prop_assert!(serde_json::to_string(&json).is_ok());
                        let t: Vec<f64> = [twist.0, twist.1, twist.2]
                            .iter()
                            .map(|v| v.parse().unwrap())
                            .collect();
                        let twist = Twist::new(t[0], t[1], t[2]);
                        for (_, e, r) in l.app.robots() {
                            let c = r.drive.command(twist, &r.limits);
                            let table = wheels_text(&e.id, r, twist, &c);
                            prop_assert!(table.starts_with("robot "));
                        }
                    }
                    Err(e) => {
                        refused.fetch_add(1, Ordering::Relaxed);
                        let v = error_json("invalid", &e.to_string(), None, e.errors());
                        prop_assert!(serde_json::to_string(&v).is_ok());
                    }
                }
                Ok(())
            })
            .unwrap();
        // Both paths were taken, or the test checked less than it claims.
        assert!(loaded.into_inner() > 0, "no case loaded");
        assert!(refused.into_inner() > 0, "no case was refused");
    }
}
