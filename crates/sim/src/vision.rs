//! Simulated vision.
/// Simulated vision.
pub struct Vision;
