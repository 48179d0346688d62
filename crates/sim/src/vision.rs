//! Simulated vision (stub).
use std::time::Duration;

use easyrobots_core::model::{Application, Measurement, Simulation};

use crate::World;

/// Simulated vision.
pub struct Vision;

impl Vision {
    /// Stub.
    pub fn new(_app: &Application, _settings: &Simulation, _seed: u64) -> Vision {
        Vision
    }
    /// Stub.
    pub fn poll(&mut self, _world: &World, _now: Duration, _out: &mut Vec<Measurement>) {}
}
