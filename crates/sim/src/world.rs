//! The simulated field: one rapier2d body per entity, walls around the field, ideal motors.
//!
//! Robots are dynamic discs whose velocity is overwritten before every physics step with the
//! motion their wheels produce (forward kinematics of the last wheel speeds sent, turned to the
//! global frame with the robot's current heading). So the motors track commands perfectly, yet
//! the contact solver still acts within the step: a robot driven into a wall stops at it, robots
//! shove each other, and a robot pushes the ball. Not modelling motor torque keeps the
//! simulator's motion exactly the one the kinematics predicts in free space, which is what a
//! user checking a wheel declaration wants to see.
//!
//! Non-robot entities are balls or obstacles, as the `<simulation>` declares them
//! ([`Simulation::body_kind`]); see the crate documentation for their physical constants and why
//! they were chosen.

use std::time::Duration;

use easyrobots_core::geometry::wrap_angle;
use easyrobots_core::kinematics::Drive;
use easyrobots_core::model::{Application, EntityHandle, Simulation};
use easyrobots_core::{Pose, Twist};
use rapier2d::prelude::{
    CoefficientCombineRule, ColliderBuilder, IntegrationParameters, PhysicsWorld, Pose as Pose2,
    RigidBodyBuilder, RigidBodyHandle, Rotation, Vector,
};

/// Body radius of a robot without a `<place radius=…>`, metres.
pub const ROBOT_RADIUS_M: f64 = BodyKind::Robot.default_radius_m();
/// Mass of a robot, kg (a small-size-league robot).
pub const ROBOT_MASS_KG: f64 = 2.5;
/// Radius of a ball, metres (a golf ball, as in the RoboCup small-size league).
pub const BALL_RADIUS_M: f64 = BodyKind::Ball.default_radius_m();
/// Mass of a ball, kg.
pub const BALL_MASS_KG: f64 = 0.046;
/// Rolling resistance of the ball: a constant deceleration while it rolls, m/s².
///
/// Rolling friction is a force of nearly constant size, so a kicked ball stops after a finite
/// time and distance (v²/2a), which exponential damping alone never does.
pub const BALL_ROLLING_DECEL_M_S2: f64 = 0.3;
/// Speed-proportional drag on the ball, 1/s (air and carpet).
pub const BALL_LINEAR_DAMPING: f64 = 0.2;
/// Restitution of the ball against walls and robots.
pub const BALL_RESTITUTION: f64 = 0.6;
/// Body radius of an obstacle without a `<place radius=…>`, metres.
pub const OBSTACLE_RADIUS_M: f64 = BodyKind::Obstacle.default_radius_m();
/// Mass of an obstacle, kg: heavy, so that robots push it only slowly.
pub const OBSTACLE_MASS_KG: f64 = 20.0;
/// Linear and angular damping of an obstacle, 1/s: it stops soon after it stops being pushed.
pub const OBSTACLE_DAMPING: f64 = 10.0;
/// Longest physics step: a longer `dt` is split into equal sub-steps of at most this.
pub const MAX_SUBSTEP: Duration = Duration::from_millis(20);

/// Extra clearance, beyond what bodies' speeds cover in a step, below which a step runs rapier
/// instead of free flight, metres: above rapier's contact prediction distance of 0.02 m.
const FREE_FLIGHT_MARGIN_M: f64 = 0.025;
/// Half thickness of the wall cuboids, metres. Thick walls cannot be tunnelled through.
const WALL_HALF_THICKNESS_M: f64 = 0.5;
/// Clearance between default spots, metres.
const SPOT_GAP_M: f64 = 0.05;

/// Smallest spacing of the default start spots, metres: unplaced bodies start well apart.
pub const SPOT_PITCH_M: f64 = 0.6;

/// What kind of physical body an entity is: declared in the model, so that the loader can
/// check that the bodies fit on the field.
pub use easyrobots_core::model::BodyKind;

/// One entity's body.
#[derive(Debug, Clone)]
struct Body {
    handle: RigidBodyHandle,
    kind: BodyKind,
    radius_m: f64,
    /// The robot's drive, for forward kinematics.
    drive: Option<Drive>,
    /// The commanded body-frame twist (zero until commanded).
    command: Twist,
}

/// The simulated world: ground truth for every entity of an application.
pub struct World {
    physics: PhysicsWorld,
    /// Indexed by entity index.
    bodies: Vec<Body>,
    /// Entity indices of robots and balls, the bodies touched before every step.
    robots: Vec<usize>,
    balls: Vec<usize>,
    field: (f64, f64),
    time: Duration,
    ignored_commands: u64,
    free_flight: bool,
    physics_steps: u64,
    free_steps: u64,
    /// Per-body (x, y, reach) for the contact check, kept to avoid allocating every step.
    scratch: Vec<(f64, f64, f64)>,
    /// Hand moves per entity ([`World::teleport`]).
    teleports: Vec<u64>,
    /// The contact check's grid: ((row, column), body), sorted.
    cells: Vec<((i64, i64), u32)>,
    /// Distance tests the contact check has made, for showing that they grow linearly.
    pair_checks: u64,
}

impl World {
    /// Bodies for every entity of the application; field walls from settings.
    ///
    /// Start poses come from `settings.places` (a place for an unknown entity is ignored);
    /// unplaced entities start at [`default_spots`].
    pub fn new(app: &Application, settings: &Simulation) -> World {
        let (length, width) = (settings.field_length, settings.field_width);
        let mut physics = PhysicsWorld {
            gravity: Vector::ZERO,
            integration_parameters: integration_parameters(),
            ..PhysicsWorld::default()
        };
        add_walls(&mut physics, length, width);

        let kinds: Vec<BodyKind> = settings.bodies(app).iter().map(|b| b.0).collect();
        let mut radii: Vec<f64> = kinds.iter().map(|k| k.default_radius_m()).collect();
        let mut poses: Vec<Option<Pose>> = vec![None; kinds.len()];
        for place in &settings.places {
            let i = place.entity.index();
            if i < kinds.len() && poses[i].is_none() {
                poses[i] = place.pose;
                if let Some(r) = place.radius_m.filter(|r| r.is_finite() && *r > 0.0) {
                    radii[i] = r;
                }
            }
        }
        let poses = default_spots(&poses, &radii, length, width);

        let mut bodies = Vec::with_capacity(kinds.len());
        for (((_, entity), kind), (pose, radius)) in app
            .entities
            .iter()
            .zip(&kinds)
            .zip(poses.iter().zip(&radii))
        {
            let handle = add_body(&mut physics, *kind, *pose, *radius);
            bodies.push(Body {
                handle,
                kind: *kind,
                radius_m: *radius,
                drive: entity.robot().map(|r| r.drive.clone()),
                command: Twist::ZERO,
            });
        }
        let of_kind = |k: BodyKind| -> Vec<usize> {
            (0..bodies.len()).filter(|&i| bodies[i].kind == k).collect()
        };
        let mut world = World {
            robots: of_kind(BodyKind::Robot),
            balls: of_kind(BodyKind::Ball),
            bodies,
            physics,
            field: (length, width),
            time: Duration::ZERO,
            ignored_commands: 0,
            free_flight: true,
            physics_steps: 0,
            free_steps: 0,
            scratch: Vec::new(),
            teleports: vec![0; kinds.len()],
            cells: Vec::new(),
            pair_checks: 0,
        };
        // A kicked ball: the start velocities the file declares (never for robots).
        for place in &settings.places {
            if place.entity.index() < world.bodies.len() && place.twist != Twist::ZERO {
                world.set_twist(place.entity, place.twist);
            }
        }
        world
    }

    /// Commands a robot by wheel speeds (rad/s, in the robot's wheel order): the body moves by
    /// the forward kinematics of these speeds ([`Drive::forward`]), so a wrong wheel
    /// declaration shows as wrong motion. For a holonomic robot use [`World::command_twist`].
    ///
    /// A command that cannot apply — not a robot, a holonomic robot, the wrong number of wheel
    /// speeds, a non-finite speed — is ignored and counted in [`World::ignored_commands`]; the
    /// robot keeps its previous command.
    pub fn command_wheels(&mut self, robot: EntityHandle, wheels: &[f64]) {
        let twist = self
            .bodies
            .get(robot.index())
            .and_then(|b| b.drive.as_ref())
            .filter(|d| d.wheel_count() == wheels.len() && wheels.iter().all(|w| w.is_finite()))
            .and_then(|d| d.forward(wheels));
        match twist {
            Some(t) => self.bodies[robot.index()].command = t,
            None => self.ignored_commands += 1,
        }
    }

    /// Commands a robot by body-frame twist (holonomic robots; also used to stop).
    ///
    /// A wheeled robot makes the part of the twist its wheels can produce (forward ∘ inverse
    /// kinematics: a differential robot drops the sideways component). A non-robot or a
    /// non-finite twist is ignored and counted.
    pub fn command_twist(&mut self, robot: EntityHandle, body: Twist) {
        let twist = self
            .bodies
            .get(robot.index())
            .and_then(|b| b.drive.as_ref())
            .filter(|_| body.is_finite())
            .map(|d| match d {
                Drive::Holonomic => body,
                _ => d.forward(&d.inverse(body)).unwrap_or(Twist::ZERO),
            });
        match twist {
            Some(t) => self.bodies[robot.index()].command = t,
            None => self.ignored_commands += 1,
        }
    }

    /// The body-frame twist a robot is currently commanded (zero until commanded, and for
    /// non-robots).
    pub fn command(&self, robot: EntityHandle) -> Twist {
        self.bodies[robot.index()].command
    }

    /// How many commands were ignored because they could not apply.
    pub fn ignored_commands(&self) -> u64 {
        self.ignored_commands
    }

    /// Advances physics by `dt` (any length; longer than [`MAX_SUBSTEP`] is split in equal
    /// sub-steps). A zero `dt` does nothing.
    pub fn step(&mut self, dt: Duration) {
        if dt.is_zero() {
            return;
        }
        let n = dt.as_nanos().div_ceil(MAX_SUBSTEP.as_nanos()).max(1);
        let h = dt.as_secs_f64() / n as f64;
        for _ in 0..n {
            self.substep(h);
        }
        self.time += dt;
    }

    fn substep(&mut self, h: f64) {
        let bodies = &mut self.physics.bodies;
        for &i in &self.robots {
            let b = &self.bodies[i];
            let rb = &mut bodies[b.handle];
            // Body → global with the heading's cosine and sine as rapier stores them.
            let (c, s) = (rb.rotation().re as f64, rb.rotation().im as f64);
            let t = b.command;
            let moving = t != Twist::ZERO;
            let v = Vector::new((c * t.vx - s * t.vy) as f32, (s * t.vx + c * t.vy) as f32);
            rb.set_linvel(v, moving);
            rb.set_angvel(t.omega as f32, moving);
        }
        // Rolling friction: the ball's speed drops by a·h, never below zero.
        let dv = (BALL_ROLLING_DECEL_M_S2 * h) as f32;
        for &i in &self.balls {
            let rb = &mut bodies[self.bodies[i].handle];
            let v = rb.linvel();
            let speed = v.length();
            if speed > 0.0 {
                rb.set_linvel(v * ((speed - dv).max(0.0) / speed), false);
            }
        }
        if self.free_flight && !self.contact_possible(h) {
            self.fly(h as f32);
            self.free_steps += 1;
        } else {
            self.physics.integration_parameters.dt = h as f32;
            self.physics.step();
            self.physics_steps += 1;
        }
    }

    /// True when some body could touch another or a wall within `h` seconds: the gap between
    /// them is less than what their speeds cover plus a margin above rapier's contact
    /// prediction distance.
    ///
    /// Pairs are found on a uniform grid whose cells are as wide as the largest possible
    /// contact distance, so only bodies in the same or adjacent cells are compared: the work
    /// grows with the number of bodies, not of pairs ([`World::pair_checks`] counts it). The
    /// cells are sorted rather than hashed, which needs no table sized by the field.
    fn contact_possible(&mut self, h: f64) -> bool {
        let bodies = &self.physics.bodies;
        let (hl, hw) = (self.field.0 / 2.0, self.field.1 / 2.0);
        let reach = &mut self.scratch;
        reach.clear();
        let mut widest = 0.0f64;
        for b in &self.bodies {
            let rb = &bodies[b.handle];
            let (p, v) = (rb.translation(), rb.linvel());
            let extent = b.radius_m + v.length() as f64 * h;
            let (x, y) = (p.x as f64, p.y as f64);
            let wall_reach = extent + FREE_FLIGHT_MARGIN_M;
            if x.abs() + wall_reach >= hl || y.abs() + wall_reach >= hw {
                return true;
            }
            widest = widest.max(extent);
            reach.push((x, y, extent));
        }
        let cell = 2.0 * widest + FREE_FLIGHT_MARGIN_M;
        // Every body is inside the walls (checked above), so the cell indices are small.
        let key = |v: f64| ((v + hl.max(hw)) / cell).floor() as i64;
        let cells = &mut self.cells;
        cells.clear();
        cells.extend(
            reach
                .iter()
                .enumerate()
                .map(|(i, r)| ((key(r.1), key(r.0)), i as u32)),
        );
        cells.sort_unstable();
        let close = |a: &(f64, f64, f64), b: &(f64, f64, f64)| {
            let (dx, dy, e) = (a.0 - b.0, a.1 - b.1, a.2 + b.2 + FREE_FLIGHT_MARGIN_M);
            dx * dx + dy * dy < e * e
        };
        let mut checks = 0u64;
        let mut found = false;
        'bodies: for (i, &((row, col), a)) in cells.iter().enumerate() {
            let a = &reach[a as usize];
            // The rest of this cell and the next one along the row follow in sorted order.
            for &((r, c), b) in &cells[i + 1..] {
                if r != row || c > col + 1 {
                    break;
                }
                checks += 1;
                if close(a, &reach[b as usize]) {
                    found = true;
                    break 'bodies;
                }
            }
            // The three cells of the next row.
            let start = cells.partition_point(|&(k, _)| k < (row + 1, col - 1));
            for &((r, c), b) in &cells[start..] {
                if r != row + 1 || c > col + 1 {
                    break;
                }
                checks += 1;
                if close(a, &reach[b as usize]) {
                    found = true;
                    break 'bodies;
                }
            }
        }
        self.pair_checks += checks;
        found
    }

    /// Moves every body by its velocity for `h` seconds without rapier, integrating as rapier
    /// does for a free body: the pose along the velocity, then damping v/(1 + h·c).
    fn fly(&mut self, h: f32) {
        for b in &self.bodies {
            let rb = &mut self.physics.bodies[b.handle];
            if rb.is_sleeping() {
                continue;
            }
            let (v, w) = (rb.linvel(), rb.angvel());
            if v == Vector::ZERO && w == 0.0 {
                continue;
            }
            let pose = *rb.position();
            let next = Pose2::from_parts(
                pose.translation + v * h,
                Rotation::new(w * h) * pose.rotation,
            );
            rb.set_position(next, false);
            let (ld, ad) = (rb.linear_damping(), rb.angular_damping());
            rb.set_linvel(v * (1.0 / (1.0 + h * ld)), false);
            rb.set_angvel(w * (1.0 / (1.0 + h * ad)), false);
        }
    }

    /// Lets the world skip rapier for steps in which no contact is possible (the default).
    /// Turning it off runs rapier at every step: for comparing the two paths.
    pub fn set_free_flight(&mut self, enabled: bool) {
        self.free_flight = enabled;
    }

    /// How many (sub-)steps ran rapier, and how many moved bodies in free flight.
    pub fn step_counts(&self) -> (u64, u64) {
        (self.physics_steps, self.free_steps)
    }

    /// How many body-to-body distance tests the free-flight check has made so far: on a
    /// spread swarm a small multiple of the bodies per step, never their pairs.
    pub fn pair_checks(&self) -> u64 {
        self.pair_checks
    }

    /// Simulated time: the sum of every `dt` stepped.
    pub fn time(&self) -> Duration {
        self.time
    }

    /// Ground-truth pose of an entity.
    pub fn pose(&self, entity: EntityHandle) -> Pose {
        let rb = &self.physics.bodies[self.bodies[entity.index()].handle];
        let t = rb.translation();
        Pose::new(t.x as f64, t.y as f64, rb.rotation().angle() as f64)
    }

    /// Ground-truth twist of an entity, in the global frame.
    pub fn twist(&self, entity: EntityHandle) -> Twist {
        let rb = &self.physics.bodies[self.bodies[entity.index()].handle];
        let v = rb.linvel();
        Twist::new(v.x as f64, v.y as f64, rb.angvel() as f64)
    }

    /// Body radius of an entity, metres.
    pub fn radius(&self, entity: EntityHandle) -> f64 {
        self.bodies[entity.index()].radius_m
    }

    /// What kind of body an entity is.
    pub fn kind(&self, entity: EntityHandle) -> BodyKind {
        self.bodies[entity.index()].kind
    }

    /// Field length (X) and width (Y), metres.
    pub fn field(&self) -> (f64, f64) {
        self.field
    }

    /// Moves an entity to a pose, at rest (tests, resets). A robot keeps its command.
    pub fn set_pose(&mut self, entity: EntityHandle, pose: Pose) {
        let rb = &mut self.physics.bodies[self.bodies[entity.index()].handle];
        rb.set_translation(Vector::new(pose.x as f32, pose.y as f32), true);
        rb.set_rotation(Rotation::new(pose.theta as f32), true);
        rb.set_linvel(Vector::ZERO, true);
        rb.set_angvel(0.0, true);
    }

    /// Moves an entity by hand ([`set_pose`](World::set_pose)) and counts it, so that a track
    /// can start a new segment there instead of drawing the jump as motion.
    pub fn teleport(&mut self, entity: EntityHandle, pose: Pose) {
        self.set_pose(entity, pose);
        if let Some(n) = self.teleports.get_mut(entity.index()) {
            *n += 1;
        }
    }

    /// How often an entity was [`teleport`](World::teleport)ed.
    pub fn teleports(&self, entity: EntityHandle) -> u64 {
        self.teleports.get(entity.index()).copied().unwrap_or(0)
    }

    /// Sets an entity's global-frame velocity (a kick, a throw). A robot's own command
    /// overrides it at the next step.
    pub fn set_twist(&mut self, entity: EntityHandle, twist: Twist) {
        if !twist.is_finite() {
            return;
        }
        let rb = &mut self.physics.bodies[self.bodies[entity.index()].handle];
        rb.set_linvel(Vector::new(twist.vx as f32, twist.vy as f32), true);
        rb.set_angvel(twist.omega as f32, true);
    }
}

/// Solver settings for small, fast-stepped scenes: contacts here are few and simple (discs and
/// walls), so two solver iterations are plenty and cost less than the default four. One is too
/// few: robots crowding each other against a wall then sink into it.
fn integration_parameters() -> IntegrationParameters {
    IntegrationParameters {
        num_solver_iterations: 2,
        ..IntegrationParameters::default()
    }
}

/// Four fixed cuboids whose inner faces are at ±length/2 and ±width/2.
fn add_walls(physics: &mut PhysicsWorld, length: f64, width: f64) {
    let (hl, hw, t) = (length / 2.0, width / 2.0, WALL_HALF_THICKNESS_M);
    let walls = [
        (hl + t, 0.0, t, hw + 2.0 * t),
        (-hl - t, 0.0, t, hw + 2.0 * t),
        (0.0, hw + t, hl + 2.0 * t, t),
        (0.0, -hw - t, hl + 2.0 * t, t),
    ];
    for (x, y, hx, hy) in walls {
        physics.colliders.insert(
            ColliderBuilder::cuboid(hx as f32, hy as f32)
                .translation(Vector::new(x as f32, y as f32))
                .friction(0.2)
                .restitution(0.0),
        );
    }
}

fn add_body(
    physics: &mut PhysicsWorld,
    kind: BodyKind,
    pose: Pose,
    radius: f64,
) -> RigidBodyHandle {
    let body = RigidBodyBuilder::dynamic()
        .translation(Vector::new(pose.x as f32, pose.y as f32))
        .rotation(pose.theta as f32);
    let collider = ColliderBuilder::ball(radius as f32);
    let (body, collider) = match kind {
        BodyKind::Robot => (body, collider.mass(ROBOT_MASS_KG as f32).friction(0.2)),
        BodyKind::Ball => (
            body.linear_damping(BALL_LINEAR_DAMPING as f32)
                .lock_rotations(),
            collider
                .mass(BALL_MASS_KG as f32)
                .friction(0.1)
                .restitution(BALL_RESTITUTION as f32)
                .restitution_combine_rule(CoefficientCombineRule::Max),
        ),
        BodyKind::Obstacle => (
            body.linear_damping(OBSTACLE_DAMPING as f32)
                .angular_damping(OBSTACLE_DAMPING as f32),
            collider.mass(OBSTACLE_MASS_KG as f32).friction(0.5),
        ),
    };
    physics.insert(body, collider).0
}

/// Start poses: the given ones, and for every `None` the free spot nearest the field's centre
/// on a grid of [`SPOT_PITCH_M`] spacing, or closer if the field needs it (nearest first, ties row by row from −Y,
/// then along +X), that overlaps neither a given pose nor an earlier spot. Deterministic. If the
/// field is full, the remaining entities start at the centre, overlapping.
pub fn default_spots(given: &[Option<Pose>], radii: &[f64], length: f64, width: f64) -> Vec<Pose> {
    let biggest = given
        .iter()
        .zip(radii)
        .filter(|(p, _)| p.is_none())
        .map(|(_, r)| *r)
        .fold(0.0, f64::max);
    // Roomy spacing when the field has cells enough for everyone, the tightest otherwise.
    let cells_at = |pitch: f64| {
        let columns = ((length / pitch).floor() as usize).max(1);
        let rows = ((width / pitch).floor() as usize).max(1);
        (pitch, columns, rows)
    };
    let tight = 2.0 * biggest + SPOT_GAP_M;
    let (pitch, columns, rows) = match cells_at(tight.max(SPOT_PITCH_M)) {
        roomy @ (_, c, r) if c * r >= given.len() => roomy,
        _ => cells_at(tight),
    };
    let (x0, y0) = (
        -((columns - 1) as f64) * pitch / 2.0,
        -((rows - 1) as f64) * pitch / 2.0,
    );
    // Nearest the centre first, measured in exact grid units (twice the offset from the
    // centre cell), so that equally near cells keep their row-by-row order.
    let mut grid: Vec<(usize, usize)> = (0..rows)
        .flat_map(|r| (0..columns).map(move |c| (r, c)))
        .collect();
    grid.sort_by_key(|&(r, c)| {
        let (dx, dy) = ((2 * c).abs_diff(columns - 1), (2 * r).abs_diff(rows - 1));
        dx * dx + dy * dy
    });
    let cells: Vec<Pose> = grid
        .into_iter()
        .map(|(r, c)| Pose::new(x0 + c as f64 * pitch, y0 + r as f64 * pitch, 0.0))
        .collect();
    let mut taken = Taken::new(
        radii.iter().copied().fold(0.0, f64::max),
        given
            .iter()
            .zip(radii)
            .filter_map(|(p, r)| p.map(|p| (p, *r))),
    );
    let mut next = 0usize;
    let mut out = Vec::with_capacity(given.len());
    for (pose, radius) in given.iter().zip(radii) {
        if let Some(p) = pose {
            out.push(Pose::new(p.x, p.y, wrap_angle(p.theta)));
            continue;
        }
        let mut spot = Pose::new(0.0, 0.0, 0.0);
        while next < cells.len() {
            let cand = cells[next];
            next += 1;
            if taken.free(cand, *radius) {
                spot = cand;
                break;
            }
        }
        taken.push(spot, *radius);
        out.push(spot);
    }
    out
}

/// The bodies already placed, on a grid of cells as wide as the largest clearance two of them
/// need, so that testing a spot looks at its own and the eight neighbouring cells instead of
/// every body: laying out thousands of robots stays linear.
struct Taken {
    cell_m: f64,
    cells: std::collections::HashMap<(i64, i64), Vec<(Pose, f64)>>,
}

impl Taken {
    fn new(biggest_radius: f64, placed: impl Iterator<Item = (Pose, f64)>) -> Taken {
        let cell_m = (2.0 * biggest_radius + SPOT_GAP_M).max(1e-3);
        let mut t = Taken {
            cell_m,
            cells: std::collections::HashMap::new(),
        };
        for (p, r) in placed {
            t.push(p, r);
        }
        t
    }

    fn key(&self, p: Pose) -> (i64, i64) {
        // Saturating casts: a pose far off the field lands in an edge cell, still compared.
        (
            (p.x / self.cell_m).floor() as i64,
            (p.y / self.cell_m).floor() as i64,
        )
    }

    fn push(&mut self, p: Pose, radius: f64) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push((p, radius));
    }

    /// Whether a body of `radius` at `cand` keeps its gap from every placed one.
    fn free(&self, cand: Pose, radius: f64) -> bool {
        let (cx, cy) = self.key(cand);
        (-1..=1).all(|dy| {
            (-1..=1).all(|dx| {
                let k = (cx.saturating_add(dx), cy.saturating_add(dy));
                self.cells.get(&k).is_none_or(|v| {
                    v.iter().all(|(p, pr)| {
                        p.position().distance(cand.position()) >= pr + radius + SPOT_GAP_M
                    })
                })
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn near(p: Pose, x: f64, y: f64) -> bool {
        (p.x - x).abs() < 1e-12 && (p.y - y).abs() < 1e-12 && p.theta == 0.0
    }

    #[test]
    fn default_spots_start_near_the_centre_and_well_apart() {
        // Radius 0.1 → pitch 0.6 m; a 3 × 3 field has a 5 × 5 grid at −1.2, −0.6, 0, 0.6, 1.2.
        // The centre is taken by the placed body; the four cells 0.6 m away come row by row.
        let given = [None, Some(Pose::new(0.0, 0.0, 7.0)), None, None];
        let spots = default_spots(&given, &[0.1; 4], 3.0, 3.0);
        assert!(near(spots[0], 0.0, -0.6), "{:?}", spots[0]);
        assert!((spots[1].theta - (7.0 - 2.0 * std::f64::consts::PI)).abs() < 1e-12);
        assert!(near(spots[2], -0.6, 0.0), "{:?}", spots[2]);
        assert!(near(spots[3], 0.6, 0.0), "{:?}", spots[3]);
    }

    #[test]
    fn a_full_field_falls_back_to_the_centre() {
        // Pitch 0.65 m: a 0.7 m field has one spot, the centre; the second body has none left
        // and starts at the centre too.
        let spots = default_spots(&[None, None], &[0.3; 2], 0.7, 0.7);
        assert!(near(spots[0], 0.0, 0.0));
        assert_eq!(spots[1], Pose::new(0.0, 0.0, 0.0));
    }
}
