//! What the command line prints: the `check` summary and JSON, the `wheels` table, the end of a
//! simulated run.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

use easyrobots_config::Diagnostic;
use easyrobots_core::kinematics::{Drive, WheelCommand};
use easyrobots_core::model::*;
use easyrobots_core::Twist;
use easyrobots_sim::World;
use serde_json::{json, Value};

use crate::plot::Track;
use crate::session::Session;

/// " (did you mean …?)" for the closest of `candidates`, or nothing.
pub fn suggest<'a>(wanted: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    candidates
        .map(|c| (strsim::normalized_damerau_levenshtein(wanted, c), c))
        .filter(|(score, _)| *score >= 0.6)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| format!(" (did you mean {c:?}?)"))
        .unwrap_or_default()
}

/// "1 robot", "3 robots".
fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

fn ms(d: Duration) -> String {
    let v = d.as_secs_f64() * 1e3;
    if v >= 1.0 && v.fract() == 0.0 {
        format!("{v:.0} ms")
    } else {
        format!("{v} ms")
    }
}

/// The drive of a robot in words.
pub fn drive_text(drive: &Drive) -> String {
    match drive {
        Drive::Holonomic => "holonomic (takes plane velocities)".to_owned(),
        Drive::Omni(o) => format!("omnidirectional, {} wheels", o.wheels().len()),
        Drive::Differential(d) => format!(
            "differential drive, wheel radius {} m, {} m from the centre",
            d.wheel_radius_m, d.track_radius_m
        ),
    }
}

fn sensor_kind(s: &Sensor) -> &'static str {
    match &s.kind {
        SensorKind::Plain => "plain sensor",
        SensorKind::Global(_) => "GlobalPositionSensor",
        SensorKind::Fusion(f) => match (f.method, f.bare) {
            (FusionMethod::Average, true) => "SensorFusion",
            (FusionMethod::Average, false) => "AverageSensorFusion",
            (FusionMethod::FirstFresh { .. }, _) => "FashionSensorFusion",
        },
        SensorKind::Prediction(_) => "PredictionSensor",
    }
}

fn behaviour_kind(b: &Behaviour) -> String {
    match &b.kind {
        BehaviourKind::Hold => "Strategy (holds still)".to_owned(),
        BehaviourKind::Fields(f) => format!("PotentialFieldsStrategy, {}", count(f.len(), "field")),
        BehaviourKind::Waypoints(w) => format!(
            "WaypointsStrategy, {} waypoints at {} m/s, {}",
            w.waypoints.len(),
            w.speed,
            if w.looping {
                "looping".to_owned()
            } else {
                format!("{} laps", w.laps)
            }
        ),
        BehaviourKind::Java { file } => format!("JavaStrategy, {}", file.display()),
    }
}

fn ids(app: &Application, hs: &[EntityHandle]) -> String {
    hs.iter()
        .map(|&h| app.entities[h].id.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The readable summary `check` prints for a loaded application.
pub fn summary(app: &Application, file: &Path) -> String {
    let mut s = String::new();
    let robots = app.robots().count();
    let name = app.name.as_deref().unwrap_or("(unnamed)");
    let _ = writeln!(
        s,
        "{name} ({}): ok — {} ({}), {}, {}, {}",
        file.display(),
        if app.entities.len() == 1 {
            "1 entity".to_owned()
        } else {
            format!("{} entities", app.entities.len())
        },
        count(robots, "robot"),
        count(app.sensors.len(), "sensor"),
        count(app.behaviours.len(), "behaviour"),
        count(app.controllers.len(), "controller")
    );
    let width = app
        .entities
        .iter()
        .map(|(_, e)| e.id.len())
        .chain(app.sensors.iter().map(|(_, x)| x.id.len()))
        .chain(app.behaviours.iter().map(|(_, x)| x.id.len()))
        .chain(app.controllers.iter().map(|(_, x)| x.id.len()))
        .max()
        .unwrap_or(0);
    if app.entities.iter().any(|(_, e)| e.robot().is_none()) {
        s.push_str("\nentities:\n");
        for (_, e) in app.entities.iter().filter(|(_, e)| e.robot().is_none()) {
            let _ = writeln!(
                s,
                "  {:width$}  tracked object, position from {}",
                e.id, app.sensors[e.sensor].id
            );
        }
    }
    if robots > 0 {
        s.push_str("\nrobots:\n");
        for (_, e, r) in app.robots() {
            let mut line = format!("  {:width$}  {}", e.id, drive_text(&r.drive));
            if let Some(m) = r.limits.max_speed {
                let _ = write!(line, "; maxspeed ({}, {}, {})", m.vx, m.vy, m.omega);
            }
            if let Some(w) = r.limits.max_wheel_rim_m_s {
                let _ = write!(line, "; wheel rim ≤ {w} m/s");
            }
            if let Some(PhysicalRobot::Nxt { mac, controller }) = &r.physical {
                let _ = write!(line, "; NXT {mac} via {}", app.controllers[*controller].id);
            }
            let _ = writeln!(line, "; position from {}", app.sensors[e.sensor].id);
            s.push_str(&line);
        }
    }
    if !app.sensors.is_empty() {
        s.push_str("\nsensors:\n");
        for (h, x) in app.sensors.iter() {
            let mut line = format!(
                "  {:width$}  {}, every {}, confidence {}",
                x.id,
                sensor_kind(x),
                ms(x.period),
                x.confidence
            );
            match &x.kind {
                SensorKind::Fusion(f) => {
                    let fused: Vec<&str> = f
                        .fused
                        .iter()
                        .map(|&h| app.sensors[h].id.as_str())
                        .collect();
                    let _ = write!(
                        line,
                        "; fuses {} for {}",
                        fused.join(", "),
                        app.entities[f.managed].id
                    );
                    if let FusionMethod::FirstFresh { check_threshold } = f.method {
                        let _ = write!(line, " (fresher than {})", ms(check_threshold));
                    }
                }
                SensorKind::Prediction(p) => {
                    let _ = write!(line, "; predicts {}", app.entities[p.managed].id);
                    if let Some(r) = p.reference {
                        let _ = write!(line, " from {}", app.sensors[r].id);
                    }
                }
                SensorKind::Plain | SensorKind::Global(_) => {}
            }
            let fed: Vec<EntityHandle> = app.entities_of(h).collect();
            if !fed.is_empty() {
                let _ = write!(line, "; feeds {}", ids(app, &fed));
            }
            let _ = writeln!(s, "{line}");
        }
    }
    if !app.behaviours.is_empty() {
        s.push_str("\nbehaviours:\n");
        for (_, b) in app.behaviours.iter() {
            let _ = write!(
                s,
                "  {:width$}  {}, every {}, controls {}",
                b.id,
                behaviour_kind(b),
                ms(b.period),
                ids(app, &b.controlled)
            );
            if !b.referenced.is_empty() {
                let _ = write!(s, "; references {}", ids(app, &b.referenced));
            }
            s.push('\n');
        }
    }
    if !app.controllers.is_empty() {
        s.push_str("\ncontrollers:\n");
        for (_, c) in app.controllers.iter() {
            let ControllerKind::Nxt { host, port, period } = &c.kind;
            let _ = writeln!(
                s,
                "  {:width$}  NXTController {host}:{port}, every {}",
                c.id,
                ms(*period)
            );
        }
    }
    s
}

fn diagnostic_json(d: &Diagnostic) -> Value {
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

/// `check --json`: `{"file", "ok", "errors", "warnings", "summary"}`.
pub fn check_json(
    file: &Path,
    app: Option<&Application>,
    errors: &[Diagnostic],
    warnings: &[Diagnostic],
    fatal: Option<String>,
) -> Value {
    let summary = app.map(|app| {
        json!({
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
                "period_ms": x.period.as_secs_f64() * 1e3,
                "confidence": x.confidence,
                "feeds": app.entities_of(h).map(|e| app.entities[e].id.clone()).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "behaviours": app.behaviours.iter().map(|(_, b)| json!({
                "id": b.id,
                "type": behaviour_kind(b),
                "period_ms": b.period.as_secs_f64() * 1e3,
                "controls": b.controlled.iter().map(|&h| app.entities[h].id.clone()).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "controllers": app.controllers.iter().map(|(_, c)| c.id.clone()).collect::<Vec<_>>(),
        })
    });
    let mut errors: Vec<Value> = errors.iter().map(diagnostic_json).collect();
    if let Some(message) = fatal {
        errors.push(
            json!({ "severity": "error", "message": message, "file": file.display().to_string() }),
        );
    }
    json!({
        "file": file.display().to_string(),
        "ok": app.is_some(),
        "errors": errors,
        "warnings": warnings.iter().map(diagnostic_json).collect::<Vec<_>>(),
        "summary": summary,
    })
}

/// The `wheels` table.
pub fn wheels_text(id: &str, robot: &Robot, twist: Twist, c: &WheelCommand) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "robot {id}: {}", drive_text(&robot.drive));
    let _ = writeln!(
        s,
        "body twist (vx, vy, omega): ({}, {}, {})",
        twist.vx, twist.vy, twist.omega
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
            let _ = writeln!(s, "{:>5}  {:>14.6}  {:>14.6}", i + 1, w, l);
        }
    }
    let _ = writeln!(s, "scale: {}", c.scale);
    let b = c.body;
    let _ = writeln!(s, "twist after limits: ({}, {}, {})", b.vx, b.vy, b.omega);
    s
}

/// Trajectories recorded during a run, for the plot and the distances in the summary.
pub struct Tracks {
    points: Vec<Vec<(f64, f64)>>,
    distance: Vec<f64>,
    ids: Vec<(String, bool)>,
}

impl Tracks {
    /// Starts recording from the world's current poses.
    pub fn new(app: &Application, world: &World) -> Tracks {
        let ids: Vec<(String, bool)> = app
            .entities
            .iter()
            .map(|(_, e)| (e.id.clone(), e.robot().is_some()))
            .collect();
        let points = app
            .entities
            .handles()
            .map(|h| {
                let p = world.pose(h);
                vec![(p.x, p.y)]
            })
            .collect();
        Tracks {
            points,
            distance: vec![0.0; ids.len()],
            ids,
        }
    }

    /// Records the world's poses; points closer than 5 mm to the last one are skipped for the
    /// plot, but every step counts towards the distance.
    pub fn record(&mut self, world: &World) {
        for (i, pts) in self.points.iter_mut().enumerate() {
            let p = world.pose(EntityHandle::from_index(i));
            let last = *pts.last().expect("started with one point");
            let d = (p.x - last.0).hypot(p.y - last.1);
            if d >= 0.005 {
                self.distance[i] += d;
                pts.push((p.x, p.y));
            }
        }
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
                Track {
                    id: self.ids[i].0.clone(),
                    robot: self.ids[i].1,
                    radius: world.radius(h),
                    points: pts.clone(),
                    heading: world.pose(h).theta,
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
    let t = session.now().as_secs_f64();
    let speedup = t / wall.as_secs_f64().max(1e-9);
    let _ = writeln!(
        s,
        "simulated {t:.3} s in {:.3} s of wall time ({speedup:.0}× real time), {} steps",
        wall.as_secs_f64(),
        session.steps()
    );
    let width = app
        .entities
        .iter()
        .map(|(_, e)| e.id.len())
        .chain(app.behaviours.iter().map(|(_, b)| b.id.len()))
        .max()
        .unwrap_or(0);
    if app.robots().next().is_some() {
        s.push_str("\nrobots:\n");
        for (h, e, _) in app.robots() {
            let p = session.world.pose(h);
            let _ = writeln!(
                s,
                "  {:width$}  travelled {:.3} m, final pose ({:.3}, {:.3}, {:.3})",
                e.id,
                tracks.distance(h),
                p.x,
                p.y,
                p.theta
            );
        }
    }
    let others: Vec<_> = app
        .entities
        .iter()
        .filter(|(_, e)| e.robot().is_none())
        .collect();
    if !others.is_empty() {
        s.push_str("\nobjects:\n");
        for (h, e) in others {
            let p = session.world.pose(h);
            let _ = writeln!(
                s,
                "  {:width$}  travelled {:.3} m, final position ({:.3}, {:.3})",
                e.id,
                tracks.distance(h),
                p.x,
                p.y
            );
        }
    }
    if !app.behaviours.is_empty() {
        s.push_str("\nbehaviours:\n");
        for b in session.runtime.behaviours() {
            let _ = write!(
                s,
                "  {:width$}  {}, {} ticks, {} failures",
                b.id, b.state, b.ticks, b.failures
            );
            if let Some(status) = b.status {
                let _ = write!(s, " — {status}");
            }
            s.push('\n');
        }
    }
    s
}
