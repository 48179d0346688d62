//! World physics a user would check: kinematics show as motion, walls hold, the ball rolls.

use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Duration;

use easyrobots_core::kinematics::Drive;
use easyrobots_core::model::EntityHandle;
use easyrobots_core::{Pose, Twist};

use crate::common::{differential, run, seed_omni, Scene, DT};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn holonomic_robot_moves_along_its_heading() {
    let mut s = Scene::new();
    let east = s.robot("east", Drive::Holonomic, Some(Pose::new(-2.0, 0.0, 0.0)));
    let north = s.robot(
        "north",
        Drive::Holonomic,
        Some(Pose::new(2.0, -1.0, FRAC_PI_2)),
    );
    let mut w = s.world();
    w.command_twist(east, Twist::new(1.0, 0.0, 0.0));
    w.command_twist(north, Twist::new(1.0, 0.0, 0.0));
    run(&mut w, DT, 100);
    assert_eq!(w.time(), Duration::from_secs(1));
    let (e, n) = (w.pose(east), w.pose(north));
    // 1 m/s for 1 s along +X, then along +Y for the robot facing +Y.
    assert!(close(e.x, -1.0, 1e-3) && close(e.y, 0.0, 1e-3), "{e:?}");
    assert!(close(n.x, 2.0, 1e-3) && close(n.y, 0.0, 1e-3), "{n:?}");
    assert!(close(n.theta, FRAC_PI_2, 1e-4));
}

#[test]
fn varying_steps_add_up() {
    let mut s = Scene::new();
    let r = s.robot("r", Drive::Holonomic, Some(Pose::new(0.0, 0.0, 0.0)));
    let mut w = s.world();
    w.command_twist(r, Twist::new(0.5, 0.0, 0.0));
    for ms in [1, 3, 7, 10, 16, 33, 50, 80] {
        w.step(Duration::from_millis(ms));
    }
    // 200 ms in all (the 50 and 80 ms steps are split into sub-steps) at 0.5 m/s.
    assert_eq!(w.time(), Duration::from_millis(200));
    assert!(close(w.pose(r).x, 0.1, 1e-4), "{:?}", w.pose(r));
}

#[test]
fn omni_wheels_for_plus_x_drive_plus_x() {
    let mut s = Scene::new();
    let r = s.robot("omni", seed_omni(0.0), Some(Pose::new(0.0, 0.0, 0.0)));
    let mut w = s.world();
    // φ̇ = (vx sin β − vy cos β − d ω)/r: for (1, 0, 0), [0, sin(2π/3)/0.032, sin(4π/3)/0.032].
    w.command_wheels(r, &[0.0, 27.0633, -27.0633]);
    w.step(DT);
    let t = w.twist(r);
    assert!(close(t.vx, 1.0, 1e-4) && close(t.vy, 0.0, 1e-4) && close(t.omega, 0.0, 1e-4));
    run(&mut w, DT, 99);
    let p = w.pose(r);
    assert!(close(p.x, 1.0, 1e-3) && close(p.y, 0.0, 1e-3) && close(p.theta, 0.0, 1e-4));
}

#[test]
fn omni_equal_wheels_spin_in_place() {
    let mut s = Scene::new();
    let r = s.robot("omni", seed_omni(0.0), Some(Pose::new(1.0, 1.0, 0.0)));
    let mut w = s.world();
    // A pure +1 rad/s turns every wheel at −d/r = −0.05/0.032 = −1.5625 rad/s.
    w.command_wheels(r, &[-1.5625; 3]);
    run(&mut w, DT, 100);
    let p = w.pose(r);
    assert!(close(p.x, 1.0, 1e-4) && close(p.y, 1.0, 1e-4), "{p:?}");
    assert!(close(p.theta, 1.0, 1e-3), "{p:?}");
}

#[test]
fn misdeclared_wheel_shows_as_wrong_motion() {
    // The same spin speeds sent to a robot whose first wheel is declared with β0 = π: its
    // wheel 0 equation flips sign, φ̇0 = (vy + d ω)/r. Solving the three wheel equations by hand
    // (Jᵀ J = diag(3/2, 3/2, 3d²)/r²) gives body (0, −r·3.125·2/3, 1 − r·3.125/(3d))
    // = (0, −0.0667, 0.3333): it drifts sideways and turns at a third of the speed.
    let mut s = Scene::new();
    let good = s.robot("good", seed_omni(0.0), Some(Pose::new(-1.0, 0.0, 0.0)));
    let bad = s.robot("bad", seed_omni(PI), Some(Pose::new(1.0, 0.0, 0.0)));
    let mut w = s.world();
    w.command_wheels(good, &[-1.5625; 3]);
    w.command_wheels(bad, &[-1.5625; 3]);
    w.step(DT);
    let g = w.twist(good);
    let b = w.twist(bad).to_body(w.pose(bad).theta);
    assert!(close(g.vx, 0.0, 1e-4) && close(g.vy, 0.0, 1e-4) && close(g.omega, 1.0, 1e-4));
    assert!(close(b.vx, 0.0, 1e-3), "{b:?}");
    assert!(close(b.vy, -0.2 / 3.0, 1e-3), "{b:?}");
    assert!(close(b.omega, 1.0 / 3.0, 1e-3), "{b:?}");
    run(&mut w, DT, 99);
    assert!(
        w.pose(bad)
            .position()
            .distance(Pose::new(1.0, 0.0, 0.0).position())
            > 0.05
    );
    assert!(
        w.pose(good)
            .position()
            .distance(Pose::new(-1.0, 0.0, 0.0).position())
            < 1e-4
    );
}

#[test]
fn differential_equal_wheels_drive_straight() {
    let mut s = Scene::new();
    let r = s.robot(
        "diff",
        differential(0.1, 0.03),
        Some(Pose::new(0.0, 0.0, 0.0)),
    );
    let mut w = s.world();
    // v = r (φL + φR)/2 = 0.03 · 10 = 0.3 m/s.
    w.command_wheels(r, &[10.0, 10.0]);
    run(&mut w, DT, 100);
    let p = w.pose(r);
    assert!(close(p.x, 0.3, 1e-3) && close(p.y, 0.0, 1e-4) && close(p.theta, 0.0, 1e-4));
}

#[test]
fn differential_opposite_wheels_spin_in_place() {
    let mut s = Scene::new();
    let r = s.robot(
        "diff",
        differential(0.1, 0.03),
        Some(Pose::new(0.0, 0.0, 0.0)),
    );
    let mut w = s.world();
    // ω = r (φR − φL)/(2R) = 0.03 · 20 / 0.2 = 3 rad/s.
    w.command_wheels(r, &[-10.0, 10.0]);
    w.step(DT);
    assert!(close(w.twist(r).omega, 3.0, 1e-4));
    run(&mut w, DT, 99);
    let p = w.pose(r);
    assert!(close(p.x, 0.0, 1e-4) && close(p.y, 0.0, 1e-4), "{p:?}");
    assert!(close(p.theta, 3.0, 1e-3), "{p:?}");
}

#[test]
fn differential_cannot_be_twisted_sideways() {
    let mut s = Scene::new();
    let r = s.robot(
        "diff",
        differential(0.1, 0.03),
        Some(Pose::new(0.0, 0.0, 0.0)),
    );
    let mut w = s.world();
    w.command_twist(r, Twist::new(0.2, 0.5, 0.0));
    let c = w.command(r);
    assert!(close(c.vx, 0.2, 1e-9) && close(c.vy, 0.0, 1e-9));
}

#[test]
fn robot_driven_into_a_wall_stops_at_it() {
    let mut s = Scene::new();
    // Walls of the default 9 × 6 field at x = ±4.5, y = ±3.
    let slow = s.robot("slow", Drive::Holonomic, Some(Pose::new(4.0, 0.0, 0.0)));
    let fast = s.robot("fast", Drive::Holonomic, Some(Pose::new(0.0, -2.0, 0.0)));
    let corner = s.robot("corner", Drive::Holonomic, Some(Pose::new(-4.0, 2.5, 0.0)));
    let mut w = s.world();
    w.command_twist(slow, Twist::new(1.0, 0.0, 0.0));
    // 5 m/s towards −Y with a heading of 0: body −Y is global −Y.
    w.command_twist(fast, Twist::new(0.0, -5.0, 0.0));
    w.command_twist(corner, Twist::new(-2.0, 2.0, 0.0));
    for step in 0..200 {
        // Mixed step lengths, including long ones, must not let a robot through.
        w.step(Duration::from_millis([10, 20, 33][step % 3]));
        let tol = 0.005;
        let r = 0.09;
        for h in [slow, fast, corner] {
            let p = w.pose(h);
            assert!(
                p.x.abs() <= 4.5 - r + tol && p.y.abs() <= 3.0 - r + tol,
                "{h:?} at {p:?}"
            );
        }
    }
    // They got there.
    assert!(w.pose(slow).x > 4.5 - 0.09 - 0.01);
    assert!(w.pose(fast).y < -3.0 + 0.09 + 0.01);
    let c = w.pose(corner);
    assert!(c.x < -4.5 + 0.1 && c.y > 3.0 - 0.1, "{c:?}");
}

#[test]
fn robot_pushes_the_ball() {
    let mut s = Scene::new();
    let r = s.robot("r", Drive::Holonomic, Some(Pose::new(0.0, 0.0, 0.0)));
    let ball = s.object("Ball", Some(Pose::new(0.3, 0.0, 0.0)));
    let mut w = s.world();
    assert_eq!(w.radius(ball), 0.0215);
    w.command_twist(r, Twist::new(0.5, 0.0, 0.0));
    run(&mut w, DT, 200);
    // After 2 s at 0.5 m/s the robot is at x = 1; the ball was hit at x ≈ 0.19 and is ahead.
    let (rp, bp) = (w.pose(r), w.pose(ball));
    assert!(close(rp.x, 1.0, 0.01), "{rp:?}");
    assert!(
        bp.x >= rp.x + 0.09 + 0.0215 - 0.005,
        "ball {bp:?} robot {rp:?}"
    );
}

#[test]
fn a_rolling_ball_slows_and_stops() {
    let mut s = Scene::new();
    let ball = s.object("ball", Some(Pose::new(-2.0, 0.0, 0.0)));
    let mut w = s.world();
    w.set_twist(ball, Twist::new(1.0, 0.0, 0.0));
    run(&mut w, DT, 100);
    let v1 = w.twist(ball).vx;
    // Deceleration is between the rolling 0.3 m/s² and 0.3 + 0.2·v ≤ 0.5 m/s².
    assert!(v1 > 0.5 && v1 < 0.71, "after 1 s: {v1}");
    // Stopped before 1/0.3 = 3.33 s; travelled between 1/(2·0.5) = 1 m and 1/(2·0.3) = 1.67 m.
    run(&mut w, DT, 240);
    let stopped = w.pose(ball);
    assert_eq!(w.twist(ball).vx, 0.0);
    let d = stopped.x + 2.0;
    assert!(d > 1.0 && d < 1.67, "travelled {d}");
    run(&mut w, DT, 100);
    assert_eq!(w.pose(ball).x, stopped.x);
}

#[test]
fn ball_bounces_off_a_wall() {
    let mut s = Scene::new();
    let ball = s.object("ball", Some(Pose::new(4.0, 0.0, 0.0)));
    let mut w = s.world();
    w.set_twist(ball, Twist::new(2.0, 0.0, 0.0));
    run(&mut w, DT, 50);
    // It reached the wall at 4.5 − 0.0215 within 0.25 s and came back with restitution 0.6.
    let v = w.twist(ball).vx;
    assert!(v < -0.5 && v > -2.0, "{v}");
    assert!(w.pose(ball).x < 4.5 - 0.0215);
}

#[test]
fn obstacles_are_pushed_only_slowly() {
    let mut s = Scene::new();
    let r = s.robot("r", Drive::Holonomic, Some(Pose::new(0.0, 0.0, 0.0)));
    let box_ = s.object("crate", Some(Pose::new(0.3, 0.0, 0.0)));
    let mut w = s.world();
    assert_eq!(w.radius(box_), 0.1);
    w.command_twist(r, Twist::new(1.0, 0.0, 0.0));
    run(&mut w, DT, 100);
    // The robot would be at x = 1 in free space; pushing 20 kg against damping holds it back.
    let (rp, bp) = (w.pose(r), w.pose(box_));
    assert!(rp.x < 0.8, "{rp:?}");
    assert!(bp.x > 0.3 + 0.05, "{bp:?}");
}

#[test]
fn an_uncommanded_robot_stands_still() {
    let mut s = Scene::new();
    let r = s.robot("r", seed_omni(0.0), Some(Pose::new(0.5, 0.5, 1.0)));
    let mut w = s.world();
    run(&mut w, DT, 100);
    assert_eq!(w.pose(r).x, 0.5f32 as f64);
    assert_eq!(w.pose(r).y, 0.5f32 as f64);
    assert_eq!(w.twist(r), Twist::ZERO);
}

#[test]
fn wrong_wheel_count_is_ignored_and_counted() {
    let mut s = Scene::new();
    let omni = s.robot("omni", seed_omni(0.0), Some(Pose::new(0.0, 0.0, 0.0)));
    let holo = s.robot("holo", Drive::Holonomic, Some(Pose::new(1.0, 0.0, 0.0)));
    let ball = s.object("ball", Some(Pose::new(-1.0, 0.0, 0.0)));
    let mut w = s.world();
    w.command_wheels(omni, &[1.0, 2.0]);
    w.command_wheels(omni, &[1.0, 2.0, 3.0, 4.0]);
    w.command_wheels(omni, &[f64::NAN, 0.0, 0.0]);
    w.command_wheels(holo, &[1.0, 1.0, 1.0]);
    w.command_wheels(ball, &[1.0, 1.0, 1.0]);
    w.command_twist(ball, Twist::new(1.0, 0.0, 0.0));
    assert_eq!(w.ignored_commands(), 6);
    run(&mut w, DT, 10);
    assert_eq!(w.twist(omni), Twist::ZERO);
    assert_eq!(w.twist(holo), Twist::ZERO);
}

#[test]
fn unplaced_entities_start_apart_inside_the_field() {
    let mut s = Scene::new();
    let mut all = Vec::new();
    for i in 0..8 {
        all.push(s.robot(&format!("r{i}"), Drive::Holonomic, None));
    }
    all.push(s.object("ball", None));
    all.push(s.object("post", None));
    // A 2 × 1 field, and a placed robot right where the first grid spot would be.
    s.sim.field_length = 2.0;
    s.sim.field_width = 1.0;
    all.push(s.robot(
        "placed",
        Drive::Holonomic,
        Some(Pose::new(-0.85, -0.35, 0.0)),
    ));
    let w = s.world();
    for (i, &a) in all.iter().enumerate() {
        let pa = w.pose(a);
        assert!(pa.x.abs() + w.radius(a) <= 1.0 && pa.y.abs() + w.radius(a) <= 0.5);
        for &b in &all[i + 1..] {
            let gap = pa.position().distance(w.pose(b).position()) - w.radius(a) - w.radius(b);
            assert!(gap > 0.0, "{a:?} and {b:?} overlap by {}", -gap);
        }
    }
}

#[test]
fn same_inputs_give_bit_identical_runs() {
    let trace = || {
        let mut s = Scene::new();
        let robots: Vec<_> = (0..6)
            .map(|i| s.robot(&format!("r{i}"), seed_omni(0.0), None))
            .collect();
        let ball = s.object("ball", Some(Pose::new(0.0, 0.0, 0.0)));
        let mut w = s.world();
        let mut out = Vec::new();
        for k in 0..500 {
            for (i, &r) in robots.iter().enumerate() {
                // Everyone drives at the ball, turning, so they collide with it and each other.
                let p = w.pose(r);
                let to = Twist::new(-p.x, -p.y, 0.3 * i as f64).to_body(p.theta);
                let wheels = s.app.entities[r].robot().unwrap().drive.inverse(to);
                w.command_wheels(r, &wheels);
            }
            w.step(Duration::from_micros(9_000 + 500 * (k % 4)));
            out.extend(robots.iter().chain([&ball]).map(|&h| w.pose(h).to_array()));
        }
        out
    };
    let (a, b) = (trace(), trace());
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.map(f64::to_bits) == y.map(f64::to_bits)));
}

#[test]
fn free_flight_moves_bodies_as_rapier_does() {
    // Bodies far from each other and from the walls: steps skip rapier. The same run with rapier
    // at every step must agree.
    let run_with = |free: bool| {
        let mut s = Scene::new();
        let a = s.robot("a", seed_omni(0.0), Some(Pose::new(-2.0, 0.0, 0.5)));
        let b = s.robot("b", differential(0.1, 0.03), Some(Pose::new(2.0, 0.0, 0.0)));
        let ball = s.object("ball", Some(Pose::new(0.0, -1.5, 0.0)));
        let post = s.object("post", Some(Pose::new(0.0, 1.5, 0.0)));
        let mut w = s.world();
        w.set_free_flight(free);
        w.command_wheels(a, &[1.0, 2.0, 3.0]);
        w.command_wheels(b, &[5.0, 6.0]);
        w.set_twist(ball, Twist::new(0.8, 0.3, 0.0));
        w.set_twist(post, Twist::new(0.5, 0.0, 1.0));
        run(&mut w, DT, 100);
        let poses: Vec<Pose> = [a, b, ball, post].iter().map(|&h| w.pose(h)).collect();
        (poses, w.step_counts())
    };
    let (fast, (rapier_steps, free_steps)) = run_with(true);
    let (slow, (all_steps, _)) = run_with(false);
    assert_eq!((rapier_steps, free_steps), (0, 100));
    assert_eq!(all_steps, 100);
    for (f, s) in fast.iter().zip(&slow) {
        // rapier also puts the slowing post to sleep a little before it has fully stopped.
        assert!(f.position().distance(s.position()) < 1e-4, "{f:?} vs {s:?}");
        // rapier linearises the rotation per step (≈ 2e-7 rad per step at 1.28 rad/s); free
        // flight composes exact rotations.
        assert!(close(f.theta, s.theta, 2e-4), "{f:?} vs {s:?}");
    }
}

#[test]
fn contacts_run_rapier() {
    let mut s = Scene::new();
    let r = s.robot("r", Drive::Holonomic, Some(Pose::new(0.0, 0.0, 0.0)));
    let ball = s.object("ball", Some(Pose::new(0.5, 0.0, 0.0)));
    let mut w = s.world();
    w.command_twist(r, Twist::new(1.0, 0.0, 0.0));
    run(&mut w, DT, 100);
    let (rapier_steps, free_steps) = w.step_counts();
    // Free until the robot gets within reach of the ball (0.5 − 0.1115 m at 1 m/s: about 38
    // steps), rapier while they are close, free again whenever the pushed ball runs ahead.
    assert!(
        free_steps >= 38 && rapier_steps >= 10,
        "{rapier_steps} {free_steps}"
    );
    // And the contact happened: the ball was pushed along +X.
    assert!(w.pose(ball).x > 0.6);
}

#[test]
fn a_body_declared_a_ball_rolls_from_its_start_velocity() {
    let mut s = Scene::new();
    let crate_ = s.object("crate", Some(Pose::new(0.0, 0.0, 0.0)));
    let kicked = s.object("puck", Some(Pose::new(0.0, 1.0, 0.0)));
    let place = s.sim.places.last_mut().unwrap();
    place.body = Some(easyrobots_core::model::BodyKind::Ball);
    place.twist = Twist::new(1.0, 0.0, 0.0);
    let mut w = s.world();
    assert_eq!(w.kind(crate_), easyrobots_sim::BodyKind::Obstacle);
    assert_eq!(w.kind(kicked), easyrobots_sim::BodyKind::Ball);
    w.step(Duration::from_millis(500));
    // Rolling at 1 m/s and slowing by at most 0.3 m/s² of rolling friction plus 0.2/s of drag:
    // between 1 − 0.5·t and 1 m/s over the half second, so 0.4375 ≤ x ≤ 0.5 m.
    let x = w.pose(kicked).x;
    assert!((0.4375..=0.5).contains(&x), "x = {x}");
    assert_eq!(w.pose(crate_).x, 0.0);
}

/// A square grid of `side × side` holonomic robots `pitch` metres apart, centred on a field
/// with 2 m to spare on every side, each commanded at 0.1 m/s along +X.
fn moving_grid(side: usize, pitch: f64) -> (easyrobots_sim::World, Vec<EntityHandle>) {
    let mut s = Scene::new();
    let half = (side - 1) as f64 * pitch / 2.0;
    let robots: Vec<_> = (0..side * side)
        .map(|i| {
            let (r, c) = (i / side, i % side);
            let pose = Pose::new(c as f64 * pitch - half, r as f64 * pitch - half, 0.0);
            s.robot(&format!("r{i}"), Drive::Holonomic, Some(pose))
        })
        .collect();
    s.sim.field_length = 2.0 * half + 4.0;
    s.sim.field_width = 2.0 * half + 4.0;
    let mut w = s.world();
    for &r in &robots {
        w.command_twist(r, Twist::new(0.1, 0.0, 0.0));
    }
    (w, robots)
}

#[test]
fn the_free_flight_check_grows_with_the_bodies_not_with_their_pairs() {
    // Robots 0.3 m apart: closer than two grid cells (2 × (0.09 + 0.001) + 0.025 = 0.207 m),
    // so neighbours are compared, yet never within reach, so every step is free flight. A
    // check over every pair would make n(n − 1)/2 tests a step: 2.8 M at 2,401 robots.
    let per_body_step = |side: usize| {
        let (mut w, robots) = moving_grid(side, 0.3);
        run(&mut w, DT, 20);
        assert_eq!(w.step_counts(), (0, 20), "{side}²: all free flight");
        w.pair_checks() as f64 / (20.0 * robots.len() as f64)
    };
    let sizes = [10, 20, 49];
    let costs: Vec<f64> = sizes.iter().map(|&s| per_body_step(s)).collect();
    // Each body meets at most its four forward neighbours (right, and three above, of which
    // the diagonal ones are 0.42 m away and fall in the grid's reach only sometimes).
    for (&s, &c) in sizes.iter().zip(&costs) {
        assert!(c > 0.5 && c <= 4.0, "{s}²: {c} tests per body-step");
    }
    // Linear: the per-body cost at 2,401 robots is within 25 % of that at 100 (fewer of the
    // big grid's robots sit on an edge, with fewer neighbours); pairwise would be 24× as much.
    assert!(costs[2] <= 1.25 * costs[0], "{costs:?}");
}

#[test]
fn the_grid_check_finds_every_contact_the_pairwise_one_would() {
    // Two robots of a spread grid, moved to touch anywhere on the field: the step that
    // follows must run rapier, wherever the pair lies relative to the grid's cells.
    for k in 0..40 {
        let (mut w, robots) = moving_grid(12, 0.5);
        let a = robots[(k * 37) % robots.len()];
        let b = robots[(k * 53 + 11) % robots.len()];
        if a == b {
            continue;
        }
        let p = w.pose(a);
        let angle = k as f64 * 0.7;
        // 0.2 m apart: the discs' gap is 0.02 m, inside the 0.025 m margin.
        w.set_pose(
            b,
            Pose::new(p.x + 0.2 * angle.cos(), p.y + 0.2 * angle.sin(), 0.0),
        );
        w.step(DT);
        assert_eq!(w.step_counts(), (1, 0), "pair {k}: {a:?} near {b:?}");
    }
}

#[test]
fn thousands_of_unplaced_robots_start_apart() {
    let mut s = Scene::new();
    let robots: Vec<_> = (0..2500)
        .map(|i| s.robot(&format!("r{i}"), Drive::Holonomic, None))
        .collect();
    s.sim.field_length = 32.0;
    s.sim.field_width = 32.0;
    let w = s.world();
    // Pitch 0.6 m: a 53 × 53 grid has room for all, so centres are 0.6 m apart or more
    // (less rapier's f32 rounding).
    let mut xy: Vec<(f64, f64)> = robots.iter().map(|&r| (w.pose(r).x, w.pose(r).y)).collect();
    xy.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    xy.dedup();
    assert_eq!(xy.len(), 2500, "two robots share a spot");
    for (i, a) in xy.iter().enumerate() {
        for b in &xy[i + 1..] {
            if b.0 - a.0 > 0.6 {
                break;
            }
            assert!((a.0 - b.0).hypot(a.1 - b.1) >= 0.6 - 1e-5, "{a:?} {b:?}");
        }
    }
}
