//! EasyRobots' pure core: the application model, plane geometry, wheel kinematics, potential
//! fields, waypoint tours and the behaviour trait.
//!
//! Nothing here does I/O or reads the wall clock: time is passed in, as a [`Duration`] since
//! the start of a run, by whoever drives the code (the runtime on hardware, the simulator in
//! simulation, a test). That is what lets the same application run on robots and, faster than
//! real time and deterministically, in simulation.
//!
//! [`Duration`]: std::time::Duration
#![deny(missing_docs)]

pub mod behaviour;
pub mod fields;
pub mod geometry;
pub mod kinematics;
pub mod model;
pub mod text;
pub mod waypoints;

pub use geometry::{Pose, Twist, Vec2};
