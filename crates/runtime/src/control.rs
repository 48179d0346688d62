//! What the dashboard asks of a simulated run beyond the facade: the clock (pause, step,
//! speed), moving bodies by hand, the scene's poses and a behaviour's field sampled on a grid.
//!
//! The driver answers these ([`crate::driver::Command`]); the simulated world behind them is
//! the plant's, reached through [`SimControl`] (`Plant::sim`), which only a simulator's plant
//! gives. A real run refuses them with [`SimError::NotSimulated`].

use std::time::Duration;

use easyrobots_core::fields::dot_resolver;
use easyrobots_core::geometry::Vec2;
use easyrobots_core::model::{Application, BehaviourKind, BodyKind, Dot, EntityHandle, EntityKind};
use easyrobots_core::{text, Pose};

use crate::RuntimeError;

/// The slowest and fastest pace a simulation may be given, times real time.
pub const SPEED_RANGE: (f64, f64) = (0.25, 64.0);

/// The longest single step (`Command::Step`), seconds of simulated time.
pub const MAX_STEP_SECONDS: f64 = 10.0;

/// The grid spacing a field may be sampled at, metres.
pub const FIELD_STEP_RANGE: (f64, f64) = (0.05, 2.0);

/// The most points one field sampling may have.
pub const MAX_FIELD_POINTS: usize = 10_000;

/// The simulated world, as the driver reaches it (`Plant::sim`).
pub trait SimControl {
    /// Field length (X) and width (Y), metres; walls at ±length/2 and ±width/2.
    fn field(&self) -> (f64, f64);
    /// An entity's kind of body and its radius, metres.
    fn body(&self, entity: EntityHandle) -> (BodyKind, f64);
    /// Physics steps taken so far.
    fn steps(&self) -> u64;
    /// An entity's true pose.
    fn pose(&self, entity: EntityHandle) -> Pose;
    /// Moves an entity's body to `pose`, at rest. Called only with a pose inside the walls.
    fn teleport(&mut self, entity: EntityHandle, pose: Pose);
}

/// The simulated clock as the driver keeps it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// Simulated time stands still.
    pub paused: bool,
    /// Times real time; `None`: as fast as the machine goes. The binary's pacer reads it.
    pub speed: Option<f64>,
    /// Changes at every speed change and every resume: a pacer re-anchors when it does, so
    /// that time does not jump to catch up.
    pub epoch: u64,
}

impl Clock {
    /// How long a pacer should sleep now: the simulated time since its anchor over the speed,
    /// less the wall time since it; zero when paused, as fast as possible, or behind.
    pub fn ahead(&self, simulated: Duration, wall: Duration) -> Duration {
        match (self.paused, self.speed) {
            (false, Some(speed)) if speed > 0.0 => simulated.div_f64(speed).saturating_sub(wall),
            _ => Duration::ZERO,
        }
    }
}

/// Why a simulation request was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A real run: there is no simulated world (the words say what was asked for).
    #[error("{0}")]
    NotSimulated(&'static str),
    /// Not now: not paused, not active, a step under way, the clock held by `--vision-out`.
    #[error("{0}")]
    Conflict(String),
    /// A value out of range or outside the field.
    #[error("{0}")]
    Invalid(String),
    /// An unknown id (with did-you-mean).
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
}

/// The message of a clock request in a real run.
pub const NO_CLOCK: &str =
    "only a simulation has a clock to pause: this run's time is the wall clock's";

/// The message of a body or scene request in a real run.
pub const NO_WORLD: &str =
    "only a simulation has bodies to move: this run's entities are where its cameras see them";

/// Every entity's true pose, for saving the scene (`Command::Scene`).
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The application file, if it came from one.
    pub file: Option<std::path::PathBuf>,
    /// Each entity's id and pose, in declaration order.
    pub poses: Vec<(String, Pose)>,
}

/// A behaviour's field sampled on a grid (`Command::Field`).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSamples {
    /// The robot placed at each point: the behaviour's first controlled one.
    pub robot: String,
    /// The grid spacing, metres.
    pub step: f64,
    /// `[x, y, vx, vy]`: the point and the global-frame velocity commanded there.
    pub points: Vec<[f64; 4]>,
}

/// The kind of an entity as the API names it: its simulated body (`robot`, `ball`,
/// `obstacle`), or without a simulator `robot`, `ball` (an object whose id says so, as the
/// simulator decides) or `object`; with the radius the simulator uses, or in a real run the
/// defaults of a robot and a ball.
pub fn kind_and_radius(
    app: &Application,
    entity: EntityHandle,
    sim: Option<&dyn SimControl>,
) -> (&'static str, Option<f64>) {
    if let Some(sim) = sim {
        let (kind, radius) = sim.body(entity);
        return (kind.name(), Some(radius));
    }
    let e = &app.entities[entity];
    match (&e.kind, BodyKind::default_for(e)) {
        (EntityKind::Robot(_), _) => ("robot", Some(BodyKind::Robot.default_radius_m())),
        (_, BodyKind::Ball) => ("ball", Some(BodyKind::Ball.default_radius_m())),
        _ => ("object", None),
    }
}

/// A behaviour's `xsi:type`, as in the file.
pub fn xsi_type(kind: &BehaviourKind) -> &'static str {
    match kind {
        BehaviourKind::Hold => "Strategy",
        BehaviourKind::Fields(_) => "PotentialFieldsStrategy",
        BehaviourKind::Waypoints(_) => "WaypointsStrategy",
        BehaviourKind::Java { .. } => "JavaStrategy",
        BehaviourKind::Native { .. } => "RustStrategy",
        BehaviourKind::Script { .. } => "ScriptStrategy",
    }
}

/// Checks a pace: `None` or within [`SPEED_RANGE`].
pub fn check_speed(speed: Option<f64>) -> Result<(), SimError> {
    let (lo, hi) = SPEED_RANGE;
    match speed {
        Some(s) if !(lo..=hi).contains(&s) => Err(SimError::Invalid(format!(
            "speed {} is out of range: give {lo} to {hi} times real time, or null for as fast as possible",
            text::short(s)
        ))),
        _ => Ok(()),
    }
}

/// Checks a step's length: positive and at most [`MAX_STEP_SECONDS`].
pub fn check_step(seconds: f64) -> Result<Duration, SimError> {
    if !(seconds > 0.0 && seconds <= MAX_STEP_SECONDS) {
        return Err(SimError::Invalid(format!(
            "a step of {} s is out of range: give more than 0 and at most {MAX_STEP_SECONDS} s",
            text::short(seconds)
        )));
    }
    Ok(Duration::from_secs_f64(seconds))
}

/// Checks that a body of `radius` at `pose` is inside walls of `field`, all of it.
pub fn check_inside(pose: Pose, radius: f64, field: (f64, f64)) -> Result<(), SimError> {
    if !(pose.x.is_finite() && pose.y.is_finite() && pose.theta.is_finite()) {
        return Err(SimError::Invalid(
            "the pose must be three finite numbers [x, y, θ]".into(),
        ));
    }
    let (hx, hy) = (field.0 / 2.0 - radius, field.1 / 2.0 - radius);
    if pose.x.abs() > hx || pose.y.abs() > hy {
        return Err(SimError::Invalid(format!(
            "({}, {}) is outside the walls: a body of radius {radius} m fits within x ±{hx:.4}, y ±{hy:.4}",
            text::short(pose.x),
            text::short(pose.y)
        )));
    }
    Ok(())
}

/// The grid over a field: `-length/2 + i·step` for every `i` that stays on the field, and the
/// same along Y; rows of constant y, x increasing.
pub fn grid(field: (f64, f64), step: f64) -> Result<(Vec<f64>, Vec<f64>), SimError> {
    let (lo, hi) = FIELD_STEP_RANGE;
    if !(lo..=hi).contains(&step) {
        return Err(SimError::Invalid(format!(
            "step {} is out of range: give {lo} to {hi} m",
            text::short(step)
        )));
    }
    // A hair of slack, so that a step that divides the field ends on the far wall.
    let axis = |len: f64| -> Vec<f64> {
        let n = (len / step + 1e-9).floor() as usize + 1;
        (0..n).map(|i| -len / 2.0 + i as f64 * step).collect()
    };
    let (xs, ys) = (axis(field.0), axis(field.1));
    let n = xs.len() * ys.len();
    if n > MAX_FIELD_POINTS {
        return Err(SimError::Invalid(format!(
            "step {} m gives {n} points over a {} × {} m field; at most {MAX_FIELD_POINTS}: give a larger step",
            text::short(step),
            text::short(field.0),
            text::short(field.1)
        )));
    }
    Ok((xs, ys))
}

/// What behaviour `id`'s potential fields command its first controlled robot at each point of
/// the grid, with every other entity where `position` says it is (and the robot's own dots
/// moving with it). Refused for an unknown id, another kind, or an inactive behaviour.
pub fn sample_field(
    app: &Application,
    id: &str,
    active: impl Fn(usize) -> bool,
    position: impl Fn(EntityHandle) -> Option<Vec2>,
    field: (f64, f64),
    step: f64,
) -> Result<FieldSamples, SimError> {
    let Some(h) = app.behaviours.find(id) else {
        let known: Vec<&str> = app.behaviours.iter().map(|(_, b)| b.id.as_str()).collect();
        return Err(RuntimeError::Unknown {
            kind: "behaviour",
            id: id.to_owned(),
            help: text::did_you_mean(id, known.iter().copied(), "behaviour"),
        }
        .into());
    };
    let b = &app.behaviours[h];
    let BehaviourKind::Fields(fields) = &b.kind else {
        return Err(SimError::Conflict(format!(
            "behaviour {id:?} is a {}, not a PotentialFieldsStrategy: it has no field to sample",
            xsi_type(&b.kind)
        )));
    };
    if !active(h.index()) {
        return Err(SimError::Conflict(format!(
            "behaviour {id:?} is not active: activate it to see its field"
        )));
    }
    let Some(&robot) = b.controlled.first() else {
        return Err(SimError::Conflict(format!(
            "behaviour {id:?} controls no robot"
        )));
    };
    let (xs, ys) = grid(field, step)?;
    let mut points = Vec::with_capacity(xs.len() * ys.len());
    for &y in &ys {
        for &x in &xs {
            let here = Vec2::new(x, y);
            let at = dot_resolver(|e| if e == robot { Some(here) } else { position(e) });
            let dot_at = |d: &Dot| at(d);
            let v = fields
                .iter()
                .fold(Vec2::ZERO, |sum, f| sum + f.value_at(here, dot_at));
            points.push([x, y, v.x, v.y]);
        }
    }
    Ok(FieldSamples {
        robot: app.entities[robot].id.clone(),
        step,
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_ends_on_the_far_wall_when_the_step_divides_the_field() {
        let (xs, ys) = grid((2.0, 1.0), 0.5).unwrap();
        assert_eq!(xs, [-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert_eq!(ys, [-0.5, 0.0, 0.5]);
        // 0.3 does not divide 1.0: the last row stays on the field.
        let (_, ys) = grid((2.0, 1.0), 0.3).unwrap();
        assert_eq!(ys.len(), 4);
        assert!((ys[3] - 0.4).abs() < 1e-12);
    }

    #[test]
    fn a_grid_refuses_steps_out_of_range_and_too_many_points() {
        for bad in [0.0, 0.04, 2.5, f64::NAN, -1.0] {
            assert!(
                matches!(grid((9.0, 6.0), bad), Err(SimError::Invalid(_))),
                "{bad}"
            );
        }
        // 9 × 6 m at 0.05 m: 181 × 121 = 21,901 points.
        let Err(SimError::Invalid(why)) = grid((9.0, 6.0), 0.05) else {
            panic!("too many points accepted")
        };
        assert!(why.contains("21901 points"), "{why}");
        // At 0.1 m: 91 × 61 = 5,551.
        let (xs, ys) = grid((9.0, 6.0), 0.1).unwrap();
        assert_eq!((xs.len(), ys.len()), (91, 61));
    }

    #[test]
    fn inside_means_the_whole_body_within_the_walls() {
        let f = (2.0, 1.0);
        assert!(check_inside(Pose::new(0.9, 0.4, 0.0), 0.1, f).is_ok());
        assert!(check_inside(Pose::new(0.91, 0.0, 0.0), 0.1, f).is_err());
        assert!(check_inside(Pose::new(0.0, -0.41, 0.0), 0.1, f).is_err());
        assert!(check_inside(Pose::new(f64::NAN, 0.0, 0.0), 0.1, f).is_err());
    }

    #[test]
    fn a_pacer_sleeps_the_simulated_time_over_the_speed_less_the_wall_time() {
        let ms = Duration::from_millis;
        let c = |paused, speed| Clock {
            paused,
            speed,
            epoch: 0,
        };
        // 1 s simulated at 2× is due at 0.5 s of wall time; 0.3 s have passed.
        assert_eq!(c(false, Some(2.0)).ahead(ms(1000), ms(300)), ms(200));
        assert_eq!(c(false, Some(0.25)).ahead(ms(100), ms(100)), ms(300));
        assert_eq!(c(false, Some(1.0)).ahead(ms(100), ms(400)), Duration::ZERO);
        assert_eq!(c(false, None).ahead(ms(1000), ms(0)), Duration::ZERO);
        assert_eq!(c(true, Some(1.0)).ahead(ms(1000), ms(0)), Duration::ZERO);
    }

    #[test]
    fn speeds_and_steps_out_of_range_are_refused() {
        assert!(check_speed(None).is_ok());
        assert!(check_speed(Some(0.25)).is_ok());
        assert!(check_speed(Some(64.0)).is_ok());
        assert!(check_speed(Some(0.2)).is_err());
        assert!(check_speed(Some(65.0)).is_err());
        assert!(check_speed(Some(f64::NAN)).is_err());
        assert_eq!(check_step(0.5).unwrap(), Duration::from_millis(500));
        assert!(check_step(0.0).is_err());
        assert!(check_step(10.5).is_err());
        // Numbers out of range are said in a few characters, not 309 digits (issue 17).
        let said = |r: Result<(), SimError>| match r {
            Err(SimError::Invalid(why)) => why,
            other => panic!("{other:?}"),
        };
        assert!(said(check_speed(Some(1e308))).starts_with("speed 1e308 is out of range"));
        assert!(said(check_step(1e308).map(|_| ())).starts_with("a step of 1e308 s is out"));
        assert!(said(check_step(-1e-300).map(|_| ())).starts_with("a step of -1e-300 s is out"));
        assert!(said(grid((9.0, 6.0), 1e308).map(|_| ())).starts_with("step 1e308 is out"));
    }
}
