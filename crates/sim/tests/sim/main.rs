//! The simulator's integration tests, one binary organised by feature.

mod common;
mod session;
mod vision;
mod world;
