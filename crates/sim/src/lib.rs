//! EasyRobots' built-in simulator (SPEC §9): the simulated world, vision and actuators, and the
//! session that drives the runtime with them.
//!
//! An application runs in simulation unchanged: its robots' wheel speeds go through
//! [`Actuators`] (the runtime's `WheelSink`) to a [`World`] instead of a physical controller,
//! and its measuring sensors are fed by [`Vision`] instead of a camera. [`Session`] owns the
//! runtime and these, and moves simulated time; [`World`] and [`Vision`] are also plain values
//! that a test or a benchmark can step by hand with time passed in. Nothing here reads the wall
//! clock, opens a file or spawns threads, so a run is deterministic: same application, same
//! commands, same seed → bit-identical poses and measurements.
//!
//! # Physical model
//!
//! The field is seen from above: no gravity; walls are fixed at ±fieldLength/2 and
//! ±fieldWidth/2. Every entity is a disc in rapier2d:
//!
//! - **Robots** (radius 0.09 m unless placed with a radius, 2.5 kg) have ideal motors: before
//!   each step their velocity is set to the forward kinematics of the wheel speeds last sent,
//!   turned to the global frame with the current heading. Contacts still act within the step,
//!   so a robot commanded into a wall stops at the wall and a robot pushes what it drives into.
//!   A robot never commanded holds still (as if braked) but can be shoved during a step.
//! - **Balls** (`<place body="ball">`; undeclared, an object whose id contains "ball", any
//!   case): 0.0215 m, 0.046 kg, a golf ball as in the RoboCup small-size league. Rolling
//!   friction is a constant deceleration of 0.3 m/s² plus a light 0.2/s drag, so a kicked ball
//!   stops after a finite distance; restitution 0.6 against walls and robots; rotation locked
//!   (a ball's heading means nothing).
//! - **Obstacles** (`body="obstacle"`, or other objects): 0.1 m unless placed with a radius,
//!   20 kg, damping 10/s, so robots can push them only slowly and they stop once released.
//!
//! Unplaced entities start at the free spots nearest the field's centre on a 0.6 m grid,
//! skipping spots that overlap placed bodies ([`world::default_spots`]).
//!
//! # Speed
//!
//! A step in which no body can reach another body or a wall (by its speed over the step plus a
//! 5 cm margin) skips rapier and moves every body itself, the way rapier integrates a free body
//! ("free flight"); only steps with possible contacts pay for rapier's pipeline. Robots cruising
//! apart thus cost well under a microsecond per step for a team, while a crowd pushing the ball
//! pays rapier's full price. [`World::step_counts`] tells how many steps took each path. The
//! test itself is linear in the bodies: they are sorted into a uniform grid as wide as the
//! largest contact distance, and only neighbouring cells are compared ([`World::pair_checks`]
//! counts the comparisons), so a swarm of 10,000 costs per robot what a team does.
//!
//! rapier2d works in `f32`; poses and twists are converted to `f64` at this crate's boundary.
#![deny(missing_docs)]

pub mod actuators;
pub mod session;
pub mod vision;
pub mod world;

pub use actuators::Actuators;
pub use session::{make_ideal, Session, MAX_STEP};
pub use vision::Vision;
pub use world::{BodyKind, World};
