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

/// A source of time: a [`Duration`](std::time::Duration) since the start of a run.
///
/// The runtime reads time only through this trait: the wall clock for real robots, the
/// simulator's clock in simulation, a hand-moved clock in tests.
pub trait Clock: Send + Sync {
    /// The current time.
    fn now(&self) -> std::time::Duration;
}
