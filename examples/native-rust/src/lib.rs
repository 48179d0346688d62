//! A behaviour written in Rust, in a crate of its own: implement
//! [`BehaviourLogic`], register it under a name
//! with [`Registry::register_native`](easyrobots::runtime::registry::Registry::register_native),
//! and an application file names it with `<strategy xsi:type="RustStrategy" name="…">`.
//!
//! [`Orbit`] drives each controlled robot round the first referenced entity at a fixed
//! radius: along the tangent at `speed`, plus a pull towards the circle proportional to the
//! distance from it.

use std::sync::Arc;
use std::time::Duration;

use easyrobots::core::behaviour::{BehaviourError, BehaviourLogic, Commands, Tick};
use easyrobots::core::model::{Application, Behaviour, EntityHandle};
use easyrobots::core::Twist;
use easyrobots::runtime::registry::Registry;
use easyrobots::sim::Session;
use easyrobots::user::offload::{offloader, Timing};

/// Circles a robot round an entity.
pub struct Orbit {
    /// What to circle.
    pub centre: EntityHandle,
    /// At this distance, metres.
    pub radius: f64,
    /// Along the circle at this speed, m/s (counter-clockwise).
    pub speed: f64,
    /// Towards the circle at this many m/s per metre off it.
    pub gain: f64,
}

impl BehaviourLogic for Orbit {
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        let Some(c) = tick.world.position(self.centre) else {
            // Nothing to circle yet: the robots are commanded zero (left out).
            return Ok(());
        };
        for &robot in tick.controlled {
            let Some(p) = tick.world.position(robot) else {
                continue;
            };
            let (dx, dy) = (p.x - c.x, p.y - c.y);
            let d = dx.hypot(dy).max(1e-6);
            let (ux, uy) = (dx / d, dy / d);
            let pull = (self.radius - d) * self.gain;
            out.push((
                robot,
                Twist::new(
                    -uy * self.speed + ux * pull,
                    ux * self.speed + uy * pull,
                    0.0,
                ),
            ));
        }
        Ok(())
    }
}

/// Builds an [`Orbit`] for a `<strategy xsi:type="RustStrategy" name="orbit">`: round its
/// first `<referencedEntity>` at 0.5 m and 0.6 m/s.
pub fn orbit(spec: &Behaviour, _: &Application) -> Result<Box<dyn BehaviourLogic>, String> {
    let centre = *spec
        .referenced
        .first()
        .ok_or_else(|| format!("{:?} needs a <referencedEntity> to orbit", spec.id))?;
    Ok(Box::new(Orbit {
        centre,
        radius: 0.5,
        speed: 0.6,
        gain: 2.0,
    }))
}

/// The built-in kinds and this crate's `orbit`, user code run as in a simulation.
pub fn registry() -> Registry {
    let mut r = Registry::builtin();
    r.set_offloader(offloader(Timing::SIMULATED));
    r.register_native("orbit", orbit);
    r
}

/// Simulates `app` for `duration` with this crate's behaviours registered, every behaviour
/// active; returns the session, its robots stopped, to look at.
pub fn simulate(app: Application, duration: Duration) -> Result<Session, String> {
    let mut session = start(app)?;
    session.run_until(duration, |_| {});
    session.halt();
    Ok(session)
}

/// A session of `app` with this crate's behaviours registered and every behaviour active.
pub fn start(app: Application) -> Result<Session, String> {
    let mut session = Session::new(app, None);
    session.runtime_mut().set_registry(Arc::new(registry()));
    let ids: Vec<String> = session
        .runtime()
        .app()
        .behaviours
        .iter()
        .map(|(_, b)| b.id.clone())
        .collect();
    for id in ids {
        session.activate(&id).map_err(|e| e.to_string())?;
    }
    Ok(session)
}
