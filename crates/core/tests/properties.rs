//! Property tests for the laws the control math must keep whatever the robot or the field:
//! kinematics round-trips for full-rank robots, limits that bound a twist without turning it,
//! and the batched field evaluation that a tick uses agreeing with the plain one.
//!
//! Each property runs 256 random cases; the inputs are small, so the whole file takes well
//! under a second.

use std::f64::consts::PI;

use easyrobots_core::fields::FieldBatch;
use easyrobots_core::kinematics::{Differential, Drive, Omni, Wheel};
use easyrobots_core::model::{Dot, EntityHandle, Field, Limits, Window};
use easyrobots_core::{Twist, Vec2};
use proptest::prelude::*;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 256,
        ..ProptestConfig::default()
    }
}

/// asin(0.2): roller angles in [ASIN_02, π − ASIN_02] (either sign) keep |sin α| ≥ 0.2.
const ASIN_02: f64 = 0.201_357_920_790_330_8;

fn wheel() -> impl Strategy<Value = Wheel> {
    (
        -PI..PI,
        -PI..PI,
        ASIN_02..(PI - ASIN_02),
        any::<bool>(),
        0.02..0.3f64,
        0.01..0.1f64,
    )
        .prop_map(|(gamma, beta, alpha, negative, d_m, radius_m)| Wheel {
            gamma,
            beta,
            alpha: if negative { -alpha } else { alpha },
            d_m,
            radius_m,
        })
}

fn wheels() -> impl Strategy<Value = Vec<Wheel>> {
    prop::collection::vec(wheel(), 3..=6)
}

fn twist() -> impl Strategy<Value = Twist> {
    (-5.0..5.0f64, -5.0..5.0f64, -10.0..10.0f64).prop_map(|(vx, vy, w)| Twist::new(vx, vy, w))
}

fn max_abs(t: Twist) -> f64 {
    t.vx.abs().max(t.vy.abs()).max(t.omega.abs())
}

fn differential() -> impl Strategy<Value = Differential> {
    (0.02..0.3f64, 0.01..0.1f64).prop_map(|(track_radius_m, wheel_radius_m)| Differential {
        track_radius_m,
        wheel_radius_m,
    })
}

/// Any kind of drive; an omni wheel set that `Omni::new` refuses becomes holonomic, which the
/// limit properties must hold for as well.
fn drive() -> impl Strategy<Value = Drive> {
    prop_oneof![
        wheels().prop_map(|w| Omni::new(w).map_or(Drive::Holonomic, Drive::Omni)),
        differential().prop_map(Drive::Differential),
        Just(Drive::Holonomic),
    ]
}

fn limits() -> impl Strategy<Value = Limits> {
    (
        prop::option::of((0.01..3.0f64, 0.01..3.0f64, 0.01..6.0f64)),
        prop::option::of(0.01..3.0f64),
    )
        .prop_map(|(max_speed, rim)| Limits {
            max_speed: max_speed.map(|(vx, vy, w)| Twist::new(vx, vy, w)),
            max_wheel_rim_m_s: rim,
        })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn omni_forward_undoes_inverse(wheels in wheels(), t in twist()) {
        let omni = Omni::new(wheels);
        prop_assume!(omni.is_ok());
        let omni = omni.unwrap();
        let back = omni.forward(&omni.inverse(t));
        let tol = 1e-9 * max_abs(t).max(1.0);
        prop_assert!(
            max_abs(Twist::new(back.vx - t.vx, back.vy - t.vy, back.omega - t.omega)) < tol,
            "{t:?} came back as {back:?}"
        );
    }

    #[test]
    fn differential_forward_undoes_inverse(
        d in differential(),
        v in -5.0..5.0f64,
        omega in -10.0..10.0f64,
    ) {
        let t = Twist::new(v, 0.0, omega);
        let back = d.forward(&d.inverse(t));
        let tol = 1e-9 * max_abs(t).max(1.0);
        prop_assert!((back.vx - v).abs() < tol && back.vy == 0.0 && (back.omega - omega).abs() < tol,
            "{t:?} came back as {back:?}");
    }

    #[test]
    fn limits_never_exceed_and_never_turn_a_twist(
        drive in drive(),
        limits in limits(),
        requested in twist(),
    ) {
        let c = drive.command(requested, &limits);
        prop_assert!(c.scale > 0.0 && c.scale <= 1.0, "scale {}", c.scale);
        if let Some(max) = limits.max_speed {
            for (v, m) in [(c.body.vx, max.vx), (c.body.vy, max.vy), (c.body.omega, max.omega)] {
                prop_assert!(v.abs() <= m * (1.0 + 1e-12), "{:?} over {max:?}", c.body);
            }
        }
        let radii = drive.wheel_radii();
        prop_assert_eq!(c.limited.len(), radii.len());
        if let Some(rim) = limits.max_wheel_rim_m_s {
            for (w, r) in c.limited.iter().zip(&radii) {
                prop_assert!((w * r).abs() <= rim * (1.0 + 1e-12), "rim {} over {rim}", w * r);
            }
        }
        // One factor for everything: the wheels and the body twist are the unlimited ones
        // scaled, so the direction of motion is the one the drive could make unlimited.
        for (l, w) in c.limited.iter().zip(&c.wheels) {
            prop_assert!((l - w * c.scale).abs() <= 1e-12 * w.abs().max(1.0));
        }
        let achievable = drive.achievable(requested);
        let expected = achievable.scaled(c.scale);
        let tol = 1e-12 * max_abs(achievable).max(1.0);
        prop_assert!(
            max_abs(Twist::new(
                c.body.vx - expected.vx,
                c.body.vy - expected.vy,
                c.body.omega - expected.omega
            )) <= tol,
            "{:?} is not {} × {achievable:?}", c.body, c.scale
        );
        if !matches!(drive, Drive::Differential(_)) {
            prop_assert_eq!(achievable, requested);
        }
    }

    #[test]
    fn batch_agrees_with_summing_value_at(
        fields in prop::collection::vec(field(), 0..12),
        points in prop::collection::vec((-6.0..6.0f64, -4.0..4.0f64), 1..40),
    ) {
        let batch = FieldBatch::new(&fields, resolve);
        let xs: Vec<f64> = points.iter().map(|p| p.0).collect();
        let ys: Vec<f64> = points.iter().map(|p| p.1).collect();
        let (mut ox, mut oy) = (vec![0.0; xs.len()], vec![0.0; xs.len()]);
        batch.eval(&xs, &ys, &mut ox, &mut oy);
        for (i, &(x, y)) in points.iter().enumerate() {
            let p = Vec2::new(x, y);
            let mut expected = Vec2::ZERO;
            for f in &fields {
                expected += f.value_at(p, resolve);
            }
            prop_assert!(
                (ox[i] - expected.x).abs() < 1e-9 && (oy[i] - expected.y).abs() < 1e-9,
                "at {p:?}: batch ({}, {}), value_at {expected:?}", ox[i], oy[i]
            );
            let one = batch.eval_one(p);
            prop_assert!((one.x - ox[i]).abs() < 1e-12 && (one.y - oy[i]).abs() < 1e-12);
        }
    }
}

/// Entities 0–3 are somewhere on the field; 4 and up have no position yet.
fn resolve(d: &Dot) -> Option<Vec2> {
    match d {
        Dot::Static(p) => Some(*p),
        Dot::Entity(h) if h.index() < 4 => {
            let i = h.index() as f64;
            Some(Vec2::new(-3.0 + 1.7 * i, 2.0 - 1.1 * i))
        }
        Dot::Entity(_) => None,
    }
}

fn dot() -> impl Strategy<Value = Dot> {
    prop_oneof![
        4 => (-5.0..5.0f64, -3.5..3.5f64).prop_map(|(x, y)| Dot::Static(Vec2::new(x, y))),
        1 => (0..6usize).prop_map(|i| Dot::Entity(EntityHandle::from_index(i))),
    ]
}

fn window() -> impl Strategy<Value = Window> {
    (
        0.0..2.0f64,
        prop_oneof![1 => Just(0.0), 5 => 0.0..4.0f64],
        -3.0..3.0f64,
        -3.0..3.0f64,
    )
        .prop_map(|(min, span, start, end)| Window {
            min_width: min,
            max_width: min + span,
            pow_start: start,
            pow_end: end,
        })
}

fn field() -> impl Strategy<Value = Field> {
    prop_oneof![
        3 => (dot(), window()).prop_map(|(center, window)| Field::Circle { center, window }),
        1 => (-1.0..1.0f64, -1.0..1.0f64)
            .prop_map(|(x, y)| Field::Uniform { value: Vec2::new(x, y) }),
        3 => (dot(), dot(), -PI..PI, window()).prop_map(|(p1, p2, angle, window)| {
            Field::SemiPlane { p1, p2, angle, window }
        }),
    ]
}
