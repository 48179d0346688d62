//! Hand-built applications for the simulator's tests and benchmarks (the XML loader is a
//! separate crate, so these build the model directly).
#![allow(dead_code)]

use std::f64::consts::PI;
use std::time::Duration;

use easyrobots_core::kinematics::{Differential, Drive, Omni, Wheel};
use easyrobots_core::model::{
    Application, Entity, EntityHandle, EntityKind, Limits, Place, Robot, Sensor, SensorHandle,
    SensorKind, Simulation, VisionNoise,
};
use easyrobots_core::Pose;

/// An application under construction with its `<simulation>` settings.
pub struct Scene {
    pub app: Application,
    pub sim: Simulation,
    /// The plain sensor every entity takes its position from, unless told otherwise.
    pub camera: SensorHandle,
}

impl Scene {
    /// An empty 9 × 6 field with one plain sensor "camera" of period 10 ms.
    pub fn new() -> Scene {
        let mut app = Application::default();
        let camera = app.sensors.insert(Sensor {
            id: "camera".into(),
            confidence: 1.0,
            period: Duration::from_millis(10),
            kind: SensorKind::Plain,
        });
        Scene {
            app,
            sim: Simulation::default(),
            camera,
        }
    }

    /// Adds a measuring sensor with this period.
    pub fn sensor(&mut self, id: &str, period: Duration) -> SensorHandle {
        self.app.sensors.insert(Sensor {
            id: id.into(),
            confidence: 1.0,
            period,
            kind: SensorKind::Plain,
        })
    }

    /// Changes a sensor's period.
    pub fn sensor_period(&mut self, sensor: SensorHandle, period: Duration) {
        self.app.sensors.get_mut(sensor).period = period;
    }

    /// Sets the simulated vision of a sensor.
    pub fn vision(&mut self, noise: VisionNoise) {
        self.sim.vision.push(noise);
    }

    fn place(&mut self, entity: EntityHandle, pose: Option<Pose>) {
        if let Some(pose) = pose {
            self.sim.places.push(Place::at(entity, pose));
        }
    }

    /// Adds a robot, placed at `pose` if given.
    pub fn robot(&mut self, id: &str, drive: Drive, pose: Option<Pose>) -> EntityHandle {
        let h = self.app.entities.insert(Entity {
            id: id.into(),
            sensor: self.camera,
            kind: EntityKind::Robot(Robot {
                drive,
                limits: Limits::default(),
                physical: None,
            }),
        });
        self.place(h, pose);
        h
    }

    /// Adds a non-robot entity (a ball if its id says so), placed at `pose` if given.
    pub fn object(&mut self, id: &str, pose: Option<Pose>) -> EntityHandle {
        let h = self.app.entities.insert(Entity {
            id: id.into(),
            sensor: self.camera,
            kind: EntityKind::Object { general: false },
        });
        self.place(h, pose);
        h
    }

    pub fn world(&self) -> easyrobots_sim::World {
        easyrobots_sim::World::new(&self.app, &self.sim)
    }

    /// Simulated vision for the scene, with `seed` as the simulation's seed.
    pub fn seeded_vision(&mut self, seed: u64) -> easyrobots_sim::Vision {
        self.sim.seed = seed;
        easyrobots_sim::Vision::new(&self.app, &self.sim)
    }
}

/// The seed's three-wheel omnidirectional robot: β = γ = 0, 2π/3, 4π/3, α = π/2, d = 0.05,
/// r = 0.032; `beta0_error` is added to the first wheel's β (a mis-declared wheel).
pub fn seed_omni(beta0_error: f64) -> Drive {
    let wheels = (0..3)
        .map(|i| {
            let angle = i as f64 * 2.0 * PI / 3.0;
            Wheel {
                gamma: angle,
                beta: angle + if i == 0 { beta0_error } else { 0.0 },
                alpha: PI / 2.0,
                d_m: 0.05,
                radius_m: 0.032,
            }
        })
        .collect();
    Drive::Omni(Omni::new(wheels).expect("full rank"))
}

/// A differential robot with wheels `track_radius` from the centre and wheel radius `r`.
pub fn differential(track_radius: f64, r: f64) -> Drive {
    Drive::Differential(Differential {
        track_radius_m: track_radius,
        wheel_radius_m: r,
    })
}

/// Steps a world `n` times by `dt`.
pub fn run(world: &mut easyrobots_sim::World, dt: Duration, n: usize) {
    for _ in 0..n {
        world.step(dt);
    }
}

pub const DT: Duration = Duration::from_millis(10);
