//! A wrong wheel declaration shows in simulation: the runtime computes wheel speeds from the
//! declared geometry, the simulator moves the robot by the forward kinematics of the true one.

use std::f64::consts::PI;

use easyrobots_core::geometry::wrap_angle;

use crate::chase::{chase_xml, run_chase, CORRECT_BETAS};

/// The flipped wheel: wheel 2 (β = γ = 2π/3) declared with β + π, as if its motor turned the
/// other way from what the runtime assumes.
const FLIPPED: usize = 1;

fn flipped_betas() -> [f64; 3] {
    let mut b = CORRECT_BETAS;
    b[FLIPPED] += PI;
    b
}

const START: (f64, f64, f64) = (-3.0, -2.0, 0.5);
const BALL: (f64, f64) = (2.0, 1.5);

/// `Session::new` builds the runtime and the simulated World from one file, so a wrong
/// declaration would also be the simulated robot, whose forward kinematics would undo the
/// runtime's inverse and drive perfectly. The test therefore builds the World from the true
/// (correct) file while the runtime runs the mis-declared one (Session's fields are public).
///
/// What a user sees, worked out by hand for the three-wheel robot (α = π/2, β = γ, so wheel i
/// turns at φ̇ᵢ = (tᵢ·v − dω)/r with tᵢ = (sin βᵢ, −cos βᵢ)): the runtime commands body twists
/// (vx, vy, 0) — the fields never ask for rotation — and the true robot makes
/// M·v = J⁻¹·diag(1, −1, 1)·J·v. The twist that turns only wheel k is J⁻¹eₖ =
/// r·((2/3) sin βₖ, −(2/3) cos βₖ, −1/(3d)), so the robot picks up a rotation
/// ω = (2/(3d))·(tₖ·v): it turns although told not to. With x = θ + βₖ − φ (φ the direction of
/// travel), dx/dt = (2|v|/(3d))·sin x, whose stable rest is x = π: the robot turns until the
/// flipped wheel's drive direction is square to the travel, where that wheel is idle and its
/// sign no longer matters. Travelling towards the ball (φ = atan2(3.5, 5) = 0.611 rad) with
/// wheel 2 flipped it must end at θ = φ − 2π/3 + π = 1.658 rad, having started at 0.5: a turn
/// of 1.16 rad, while the correctly declared robot keeps θ = 0.5. While it turns, its motion
/// is not the commanded one, so it leaves the straight line to the ball.
///
/// Found while writing this test: because of that self-aligning turn the robot still ends next
/// to the ball (potential fields are closed-loop, and a constant travel direction lets the
/// robot find the orientation that hides the wrong wheel). So the wrong declaration shows as
/// an unwanted turn to the predicted heading and a detour, not as a miss.
#[test]
fn a_wheel_declared_the_wrong_way_round_turns_the_robot_and_bends_its_path() {
    let correct = chase_xml(START, BALL, CORRECT_BETAS);
    let wrong = chase_xml(START, BALL, flipped_betas());

    let good = run_chase(&correct, Some(&correct), 15.0);
    assert!(
        good.final_distance < 0.2,
        "correct declaration ended {:.3} m from the ball",
        good.final_distance
    );
    assert!(
        good.max_deviation < 0.05,
        "correct path deviated {:.3} m",
        good.max_deviation
    );
    assert!(
        good.max_turn < 0.01,
        "correct robot turned {:.3} rad",
        good.max_turn
    );

    let bad = run_chase(&wrong, Some(&correct), 15.0);
    let phi = 3.5f64.atan2(5.0);
    let predicted = wrap_angle(phi - CORRECT_BETAS[FLIPPED] + PI);
    assert!((predicted - 1.658).abs() < 1e-3);
    assert!(
        wrap_angle(bad.final_heading - predicted).abs() < 0.08,
        "with wheel 2 flipped the robot ended at θ = {:.3}, predicted {predicted:.3}",
        bad.final_heading
    );
    assert!(
        bad.max_turn > 1.0,
        "with wheel 2 flipped the robot turned only {:.3} rad",
        bad.max_turn
    );
    assert!(
        bad.max_deviation > 0.08,
        "with wheel 2 flipped the path deviated only {:.3} m from the straight line",
        bad.max_deviation
    );
    assert!(bad.worst_excursion <= 0.005, "crossed a wall");

    // The contrast that makes the separation necessary: a simulator built from the wrong
    // declaration hides the error, since its forward kinematics undoes the same inverse.
    let hidden = run_chase(&wrong, None, 15.0);
    assert!(hidden.final_distance < 0.2);
    assert!(hidden.max_turn < 0.01 && hidden.max_deviation < 0.05);
}

/// The same, for each of the three wheels: flipping wheel k always ends at its own predicted
/// heading φ − βₖ + π, never at the correct robot's 0.5 rad.
#[test]
fn whichever_wheel_is_flipped_the_robot_turns_to_idle_it() {
    let correct = chase_xml(START, BALL, CORRECT_BETAS);
    let phi = 3.5f64.atan2(5.0);
    for k in 0..3 {
        let mut betas = CORRECT_BETAS;
        betas[k] += PI;
        let run = run_chase(&chase_xml(START, BALL, betas), Some(&correct), 15.0);
        let predicted = wrap_angle(phi - CORRECT_BETAS[k] + PI);
        assert!(
            wrap_angle(run.final_heading - predicted).abs() < 0.08,
            "wheel {} flipped: ended at θ = {:.3}, predicted {predicted:.3}",
            k + 1,
            run.final_heading
        );
        assert!(wrap_angle(run.final_heading - run.start_heading).abs() > 0.9);
    }
}
