//! EasyRobots: control teams of mobile robots — omnidirectional ones first — from one
//! application file.
//!
//! This crate is the umbrella: it re-exports the parts and holds what the `easyrobots` command
//! needs around them — the run [`trace`], the trajectory [`plot`], the printed [`report`]s and
//! the simulator as an SSL-Vision server ([`vision_out`], `sim --vision-out`).
//! The parts:
//!
//! - [`core`]: the model, geometry, kinematics, potential fields, waypoint tours, the behaviour
//!   trait — pure, no I/O;
//! - [`config`]: the application file loader and its diagnostics;
//! - [`runtime`]: the controller facade, behaviour runners, safety, events and the driver loop;
//! - [`io`]: the vision wire formats, the network receivers, the SSL-Vision sender and the
//!   wall-clock plant;
//! - [`sim`]: the built-in simulator and the [`session`] that runs an application in it.
#![deny(missing_docs)]

pub use easyrobots_config as config;
pub use easyrobots_core as core;
pub use easyrobots_io as io;
pub use easyrobots_runtime as runtime;
pub use easyrobots_sim as sim;
pub use easyrobots_user as user;

pub mod plot;
pub mod report;
pub mod trace;
pub mod vision_out;

/// The simulated session, which lives in the simulator's crate (kept here for old paths).
pub use easyrobots_sim::session;
