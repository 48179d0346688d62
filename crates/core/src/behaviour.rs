//! Behaviours as code: the [`BehaviourLogic`] trait that every behaviour implements — the
//! built-in ones here, user code (Rust natively, Java and scripts through adapters) at the
//! edges — and the per-tick input it reads.
//!
//! A tick is a pure function of a [`Snapshot`] (the poses and twists of the entities the
//! behaviour needs, taken at one instant) to a global-frame twist per controlled robot. The
//! runtime owns scheduling, limits, kinematics and safety; a behaviour owns only its own state
//! (a waypoint tour's progress).

use std::time::Duration;

use crate::fields::{dot_resolver, FieldBatch};
use crate::geometry::{Pose, Twist, Vec2};
use crate::model::{Behaviour, BehaviourKind, EntityHandle, Field, Waypoints};
use crate::waypoints::Progress;

/// What is known of one entity at the instant of a snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Latest pose.
    pub pose: Pose,
    /// Latest twist (estimated from poses, or commanded for robots), global frame.
    pub twist: Twist,
    /// When the pose was measured.
    pub measured_at: Duration,
}

/// The entities' state at one instant, indexed by entity handle.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    /// The instant of the snapshot.
    pub now: Duration,
    entries: Vec<Option<Observation>>,
}

impl Snapshot {
    /// An empty snapshot with room for `entities` entities.
    pub fn new(now: Duration, entities: usize) -> Self {
        Snapshot {
            now,
            entries: vec![None; entities],
        }
    }

    /// Forgets everything and moves to `now`, keeping the allocation, for reuse every tick.
    pub fn reset(&mut self, now: Duration, entities: usize) {
        self.now = now;
        self.entries.clear();
        self.entries.resize(entities, None);
    }

    /// Records what is known of an entity.
    pub fn set(&mut self, entity: EntityHandle, observation: Option<Observation>) {
        let i = entity.index();
        if i >= self.entries.len() {
            self.entries.resize(i + 1, None);
        }
        self.entries[i] = observation;
    }

    /// What is known of an entity, if anything.
    pub fn get(&self, entity: EntityHandle) -> Option<&Observation> {
        self.entries.get(entity.index()).and_then(Option::as_ref)
    }

    /// An entity's pose, if known.
    pub fn pose(&self, entity: EntityHandle) -> Option<Pose> {
        self.get(entity).map(|o| o.pose)
    }

    /// An entity's position, if known.
    pub fn position(&self, entity: EntityHandle) -> Option<Vec2> {
        self.pose(entity).map(Pose::position)
    }
}

/// One tick's input.
#[derive(Debug, Clone, Copy)]
pub struct Tick<'a> {
    /// The entities' state.
    pub world: &'a Snapshot,
    /// The behaviour's period: the time until its next tick.
    pub period: Duration,
    /// The robots it controls, in declared order.
    pub controlled: &'a [EntityHandle],
}

/// Why a behaviour's tick failed. The runtime stops a failing behaviour and reports this.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BehaviourError {
    /// The behaviour's own failure, in its own words.
    #[error("{0}")]
    Failed(String),
}

/// The commands of one tick: a global twist per controlled robot, in the order of
/// [`Tick::controlled`]. A robot left out is commanded to zero.
pub type Commands = Vec<(EntityHandle, Twist)>;

/// A running behaviour. Implement this for a behaviour of your own.
pub trait BehaviourLogic: Send {
    /// Computes this tick's commands into `out` (empty on entry).
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError>;

    /// A short human-readable state ("lap 2/3, to waypoint 1"), for reports and the dashboard.
    fn status(&self) -> Option<String> {
        None
    }

    /// True when the behaviour has nothing more to do (a tour whose laps are done).
    fn finished(&self) -> bool {
        false
    }

    /// A way to stop a `tick` that hangs, callable from another thread (a child process's
    /// kill), for logic that runs off the control thread; `None` when a tick cannot hang.
    fn interrupter(&self) -> Option<Interrupter> {
        None
    }

    /// Waits up to `within` for logic that is built off the control thread (user code: a
    /// script's top-level code, a JVM's start) to be ready: `Ok(true)` once it is, `Ok(false)`
    /// while it is still starting, the reason when it could not start. Until it is ready its
    /// ticks command nothing, so its robots are held at zero. Never called on a running
    /// control loop with a non-zero `within`: a start-up, a watcher's thread and tests wait;
    /// the loop only looks. Logic that is ready when made answers `Ok(true)` at once.
    fn wait_started(&mut self, within: Duration) -> Result<bool, BehaviourError> {
        let _ = within;
        Ok(true)
    }
}

/// Stops a hung [`BehaviourLogic::tick`] from another thread; after it, that tick returns (an
/// error) and the logic is not ticked again.
pub type Interrupter = std::sync::Arc<dyn Fn() + Send + Sync>;

/// A built-in behaviour kind that has no implementation in this build.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("behaviour {id:?} is a {kind}, which this build cannot run yet")]
pub struct Unsupported {
    /// The behaviour's id.
    pub id: String,
    /// Its `xsi:type`.
    pub kind: &'static str,
}

/// The running logic of a declared built-in behaviour (`Strategy`, `PotentialFieldsStrategy`,
/// `WaypointsStrategy`). User code (Java, scripts, Rust registered by name) is built by the
/// runtime's registry, which knows the factories the program registered.
pub fn build(spec: &Behaviour) -> Result<Box<dyn BehaviourLogic>, Unsupported> {
    Ok(match &spec.kind {
        BehaviourKind::Hold => Box::new(Hold),
        BehaviourKind::Fields(fields) => Box::new(PotentialFields::new(fields.clone())),
        BehaviourKind::Waypoints(w) => Box::new(Tour::new(w.clone(), spec.controlled.len())),
        BehaviourKind::Java { .. } => {
            return Err(Unsupported {
                id: spec.id.clone(),
                kind: "JavaStrategy",
            })
        }
        BehaviourKind::Native { .. } => {
            return Err(Unsupported {
                id: spec.id.clone(),
                kind: "RustStrategy",
            })
        }
        BehaviourKind::Script { .. } => {
            return Err(Unsupported {
                id: spec.id.clone(),
                kind: "ScriptStrategy",
            })
        }
    })
}

/// The base `Strategy`: holds its robots still.
#[derive(Debug, Clone, Copy, Default)]
pub struct Hold;

impl BehaviourLogic for Hold {
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        out.extend(tick.controlled.iter().map(|&r| (r, Twist::ZERO)));
        Ok(())
    }
}

/// `PotentialFieldsStrategy`: (vx, vy) = the sum of the fields at the robot, ω = 0.
#[derive(Debug, Clone)]
pub struct PotentialFields {
    fields: Vec<Field>,
    /// Fields with an entity dot: the only ones re-resolved each tick.
    dynamic: Vec<usize>,
    batch: Option<FieldBatch>,
    xs: Vec<f64>,
    ys: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    robots: Vec<EntityHandle>,
}

impl PotentialFields {
    /// The behaviour for these fields.
    pub fn new(fields: Vec<Field>) -> Self {
        let dynamic = fields
            .iter()
            .enumerate()
            .filter(|(_, f)| f.dots().any(|d| d.entity().is_some()))
            .map(|(i, _)| i)
            .collect();
        PotentialFields {
            fields,
            dynamic,
            batch: None,
            xs: Vec::new(),
            ys: Vec::new(),
            vx: Vec::new(),
            vy: Vec::new(),
            robots: Vec::new(),
        }
    }
}

impl BehaviourLogic for PotentialFields {
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        let world = tick.world;
        let dot_at = dot_resolver(|h| world.position(h));
        let batch = match &mut self.batch {
            Some(b) => {
                b.refresh(&self.fields, &self.dynamic, dot_at);
                b
            }
            None => self.batch.insert(FieldBatch::new(&self.fields, dot_at)),
        };
        self.xs.clear();
        self.ys.clear();
        self.robots.clear();
        for &r in tick.controlled {
            if let Some(p) = world.position(r) {
                self.robots.push(r);
                self.xs.push(p.x);
                self.ys.push(p.y);
            }
        }
        self.vx.resize(self.xs.len(), 0.0);
        self.vy.resize(self.xs.len(), 0.0);
        batch.eval(&self.xs, &self.ys, &mut self.vx, &mut self.vy);
        for (i, &r) in self.robots.iter().enumerate() {
            out.push((r, Twist::new(self.vx[i], self.vy[i], 0.0)));
        }
        Ok(())
    }
}

/// `WaypointsStrategy`: each controlled robot tours the waypoints on its own.
#[derive(Debug, Clone)]
pub struct Tour {
    spec: Waypoints,
    progress: Vec<Progress>,
}

impl Tour {
    /// A tour for `robots` robots, each at the start.
    pub fn new(spec: Waypoints, robots: usize) -> Self {
        let progress = vec![Progress::start(&spec); robots];
        Tour { spec, progress }
    }

    /// Each robot's progress, in the order of the controlled robots.
    pub fn progress(&self) -> &[Progress] {
        &self.progress
    }
}

impl BehaviourLogic for Tour {
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        let world = tick.world;
        self.progress
            .resize(tick.controlled.len(), Progress::start(&self.spec));
        for (progress, &r) in self.progress.iter_mut().zip(tick.controlled) {
            let twist = match world.position(r) {
                Some(p) => progress.step(
                    &self.spec,
                    p,
                    dot_resolver(|h| world.position(h)),
                    tick.period,
                ),
                None => Twist::ZERO,
            };
            out.push((r, twist));
        }
        Ok(())
    }

    fn status(&self) -> Option<String> {
        let n = self.spec.waypoints.len();
        let parts: Vec<String> = self
            .progress
            .iter()
            .map(|p| match (p.finished, self.spec.looping) {
                (true, _) if p.laps_done == 1 => "done (1 lap)".to_owned(),
                (true, _) => format!("done ({} laps)", p.laps_done),
                (false, true) => format!(
                    "looping, lap {}, to waypoint {}/{n}",
                    p.laps_done + 1,
                    p.next + 1
                ),
                (false, false) => {
                    format!(
                        "lap {}/{}, to waypoint {}/{n}",
                        p.laps_done + 1,
                        self.spec.laps,
                        p.next + 1
                    )
                }
            })
            .collect();
        Some(parts.join("; "))
    }

    fn finished(&self) -> bool {
        self.progress.iter().all(|p| p.finished)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Dot, Window};

    fn snapshot(entries: &[(usize, f64, f64)]) -> Snapshot {
        let mut s = Snapshot::new(Duration::ZERO, 4);
        for &(i, x, y) in entries {
            let o = Observation {
                pose: Pose::new(x, y, 0.0),
                twist: Twist::ZERO,
                measured_at: Duration::ZERO,
            };
            s.set(EntityHandle::from_index(i), Some(o));
        }
        s
    }

    #[test]
    fn fields_chase_a_moving_ball() {
        let robot = EntityHandle::from_index(0);
        let ball = EntityHandle::from_index(1);
        let window = Window {
            min_width: 0.1,
            max_width: 5.0,
            pow_start: -3.0,
            pow_end: -3.0,
        };
        let mut b = PotentialFields::new(vec![Field::Circle {
            center: Dot::Entity(ball),
            window,
        }]);
        let mut out = Commands::new();
        let world = snapshot(&[(0, 0.0, 0.0), (1, 2.0, 0.0)]);
        let tick = Tick {
            world: &world,
            period: Duration::from_millis(16),
            controlled: &[robot],
        };
        b.tick(&tick, &mut out).unwrap();
        // Attracting with magnitude 3 towards the ball at +X.
        assert_eq!(out, vec![(robot, Twist::new(3.0, 0.0, 0.0))]);
        let world = snapshot(&[(0, 0.0, 0.0), (1, 0.0, -1.0)]);
        out.clear();
        b.tick(
            &Tick {
                world: &world,
                ..tick
            },
            &mut out,
        )
        .unwrap();
        assert_eq!(out, vec![(robot, Twist::new(0.0, -3.0, 0.0))]);
    }

    #[test]
    fn hold_commands_zero_and_robots_without_pose_are_left_out() {
        let r0 = EntityHandle::from_index(0);
        let r2 = EntityHandle::from_index(2);
        let mut out = Commands::new();
        let world = snapshot(&[(0, 1.0, 1.0)]);
        let tick = Tick {
            world: &world,
            period: Duration::from_millis(16),
            controlled: &[r0, r2],
        };
        Hold.tick(&tick, &mut out).unwrap();
        assert_eq!(out, vec![(r0, Twist::ZERO), (r2, Twist::ZERO)]);
        let mut f = PotentialFields::new(vec![Field::Uniform {
            value: Vec2::new(1.0, 0.0),
        }]);
        out.clear();
        f.tick(&tick, &mut out).unwrap();
        assert_eq!(out, vec![(r0, Twist::new(1.0, 0.0, 0.0))]);
    }
}
