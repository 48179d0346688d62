//! Behaviour-tick and potential-field throughput (figures in docs/PERFORMANCE.md).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use easyrobots_core::behaviour::{
    BehaviourLogic, Commands, Observation, PotentialFields, Snapshot, Tick,
};
use easyrobots_core::fields::FieldBatch;
use easyrobots_core::kinematics::{Drive, Omni, Wheel};
use easyrobots_core::model::{Dot, EntityHandle, Field, Limits, Window};
use easyrobots_core::{Pose, Twist, Vec2};

/// A small deterministic generator, so the benchmark needs no RNG crate.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

fn window(rng: &mut Lcg) -> Window {
    let min = rng.range(0.0, 0.5);
    Window {
        min_width: min,
        max_width: min + rng.range(0.5, 3.0),
        pow_start: rng.range(-2.0, 2.0),
        pow_end: rng.range(-2.0, 2.0),
    }
}

/// `circles` circle fields, one uniform, the rest half-planes, `n` in all.
fn fields(n: usize, circles: usize, rng: &mut Lcg) -> Vec<Field> {
    (0..n)
        .map(|i| {
            let p =
                |rng: &mut Lcg| Dot::Static(Vec2::new(rng.range(-4.5, 4.5), rng.range(-3.0, 3.0)));
            if i < circles {
                Field::Circle {
                    center: p(rng),
                    window: window(rng),
                }
            } else if i == circles {
                Field::Uniform {
                    value: Vec2::new(0.1, -0.05),
                }
            } else {
                Field::SemiPlane {
                    p1: p(rng),
                    p2: p(rng),
                    angle: rng.range(-3.0, 3.0),
                    window: window(rng),
                }
            }
        })
        .collect()
}

fn three_wheel() -> Drive {
    let w = |g: f64| Wheel {
        gamma: g,
        beta: g,
        alpha: std::f64::consts::FRAC_PI_2,
        d_m: 0.08,
        radius_m: 0.03,
    };
    Drive::Omni(Omni::new(vec![w(0.0), w(2.094), w(4.189)]).unwrap())
}

fn tick_6x10(c: &mut Criterion) {
    let mut rng = Lcg(1);
    let robots: Vec<EntityHandle> = (0..6).map(EntityHandle::from_index).collect();
    let mut world = Snapshot::new(Duration::ZERO, 7);
    for &r in &robots {
        let pose = Pose::new(
            rng.range(-4.0, 4.0),
            rng.range(-2.5, 2.5),
            rng.range(-3.0, 3.0),
        );
        world.set(
            r,
            Some(Observation {
                pose,
                twist: Twist::ZERO,
                measured_at: Duration::ZERO,
            }),
        );
    }
    // Two fields follow the ball (entity 6), as a chasing behaviour's do: re-resolved each tick.
    let ball = EntityHandle::from_index(6);
    let pose = Pose::new(0.5, 0.5, 0.0);
    world.set(
        ball,
        Some(Observation {
            pose,
            twist: Twist::ZERO,
            measured_at: Duration::ZERO,
        }),
    );
    let mut fs = fields(10, 5, &mut rng);
    for f in fs.iter_mut().take(2) {
        if let Field::Circle { center, .. } = f {
            *center = Dot::Entity(ball);
        }
    }
    let mut behaviour = PotentialFields::new(fs);
    let drive = three_wheel();
    let limits = Limits {
        max_speed: Some(Twist::new(1.5, 1.5, 3.0)),
        max_wheel_rim_m_s: Some(2.0),
    };
    let mut out = Commands::new();
    c.bench_function(
        "tick: 6 robots x 10 fields, limits and wheel kinematics",
        |b| {
            b.iter(|| {
                out.clear();
                let tick = Tick {
                    world: &world,
                    period: Duration::from_millis(16),
                    controlled: &robots,
                };
                behaviour.tick(&tick, &mut out).unwrap();
                let mut sum = 0.0;
                for &(r, twist) in &out {
                    let heading = world.pose(r).unwrap().theta;
                    let cmd = drive.command(twist.to_body(heading), &limits);
                    sum += cmd.limited[0];
                }
                black_box(sum)
            })
        },
    );
}

fn fields_1000x100(c: &mut Criterion) {
    let mut rng = Lcg(2);
    let fs = fields(100, 50, &mut rng);
    let batch = FieldBatch::new(&fs, |d| match d {
        Dot::Static(p) => Some(*p),
        Dot::Entity(_) => None,
    });
    let xs: Vec<f64> = (0..1000).map(|_| rng.range(-4.5, 4.5)).collect();
    let ys: Vec<f64> = (0..1000).map(|_| rng.range(-3.0, 3.0)).collect();
    let (mut ox, mut oy) = (vec![0.0; 1000], vec![0.0; 1000]);
    c.bench_function("fields: 1000 robots x 100 fields", |b| {
        b.iter(|| {
            batch.eval(black_box(&xs), black_box(&ys), &mut ox, &mut oy);
            black_box(ox[0] + oy[999])
        })
    });
}

criterion_group!(benches, tick_6x10, fields_1000x100);
criterion_main!(benches);
