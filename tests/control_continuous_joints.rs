//! Continuous joints (no limits, positions modulo a turn) in the controlled chain: PR2's
//! right arm (`base_footprint → r_gripper_tool_frame`: a prismatic torso, five
//! revolute joints, `r_forearm_roll_joint` and `r_wrist_roll_joint` continuous).
//! A start a whole turn away (the joints measured at ±2π + a) is the same robot as the
//! start at a: the controller must take it to the goal as closely, the same short way,
//! without unwinding the turn. Judged on the integrated joint positions and FK.

mod common;

use std::f64::consts::{PI, TAU};

use common::pr2;
use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{ControlParams, Controller, Mode, PostureMode};
use whole_body_servo::kinematics::{IkSettings, IkSolver};
use whole_body_servo::model::{BaseKind, Chain, JointKind, LimitRegion, fill_random_configuration};

fn continuous(chain: &Chain) -> Vec<usize> {
    chain
        .joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| j.kind() == JointKind::Continuous)
        .map(|(i, _)| i)
        .collect()
}

/// The goal configuration (inside every limit) and a start 0.3–0.5 rad away from it,
/// in [`common::PR2_JOINTS`]' order.
fn goal_and_start(chain: &Chain) -> (Vec<f64>, Vec<f64>) {
    assert_eq!(chain.dof(), 8);
    let goal = [0.15, -0.9, 0.3, -1.3, -1.2, 0.6, -0.8, 1.0];
    let start = [0.1, -0.5, 0.0, -1.0, -1.6, 1.0, -0.4, 0.5];
    (goal.to_vec(), start.to_vec())
}

/// Runs 600 ideal closed-loop ticks (`q += q̇Δt`, 30 s) from `start` toward `goal`;
/// returns the final positions.
fn run(chain: &Chain, params: &ControlParams, start: &[f64], goal: &Isometry3<f64>) -> Vec<f64> {
    let dt = params.dt();
    let mut ctl = Controller::new(chain.clone(), params.clone()).unwrap();
    let mut q = start.to_vec();
    for _ in 0..600 {
        let out = ctl.tick(&q, goal, None);
        assert!(out.status.is_ok(), "{:?}", out.status);
        for (qi, v) in q.iter_mut().zip(&out.joint_velocities) {
            *qi += v * dt;
        }
    }
    q
}

fn pose_errors(chain: &Chain, q: &[f64], goal: &Isometry3<f64>) -> (f64, f64) {
    let ee = common::fk(chain, q);
    (
        (ee.translation.vector - goal.translation.vector).norm(),
        ee.rotation.angle_to(&goal.rotation),
    )
}

#[test]
fn a_start_a_turn_away_reaches_the_goal_as_closely_and_the_same_short_way() {
    let chain = pr2();
    let cont = continuous(&chain);
    assert_eq!(cont, [5, 7]);
    let (q_goal, start) = goal_and_start(&chain);
    let goal = common::fk(&chain, &q_goal);
    for posture_mode in [PostureMode::Ik, PostureMode::Fixed] {
        let mut params = ControlParams::default_for(&chain, Mode::Arm, BaseKind::None);
        params.posture_mode = posture_mode;
        params.solver_time_limit = 1.0;
        // The start as measured within a turn, and a whole turn away either way.
        let q_near = run(&chain, &params, &start, &goal);
        let (p_near, r_near) = pose_errors(&chain, &q_near, &goal);
        assert!(
            p_near < 2e-3 && r_near < 1e-2,
            "{posture_mode:?}: within a turn the goal is reached ({p_near} m, {r_near} rad)"
        );
        for turns in [[1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]] {
            let mut shifted = start.clone();
            shifted[cont[0]] += turns[0] * TAU;
            shifted[cont[1]] += turns[1] * TAU;
            let q = run(&chain, &params, &shifted, &goal);
            let (p, r) = pose_errors(&chain, &q, &goal);
            assert!(
                p <= p_near + 1e-4 && r <= r_near + 1e-3,
                "{posture_mode:?} {turns:?}: {p} m, {r} rad against {p_near} m, {r_near} rad \
                 from the same start within a turn"
            );
            for (k, &i) in cont.iter().enumerate() {
                // The same motion as from within the turn: no turn unwound.
                let travel = q[i] - shifted[i];
                let travel_near = q_near[i] - start[i];
                assert!(
                    (travel - travel_near).abs() < 1e-3 && travel.abs() < PI,
                    "{posture_mode:?} {turns:?}: joint {i} moved {travel} rad (from within a \
                     turn: {travel_near}); turn {k}"
                );
            }
        }
    }
}

#[test]
fn a_joint_measured_beyond_a_turn_at_its_goal_is_not_pulled_round() {
    // At the goal already, the continuous joints measured a turn away (2π + a, −2π + b),
    // the fixed posture's target for the forearm roll at a: nothing pulls either round
    // by a turn; the arm moves (in the null space, toward the posture) exactly as from
    // within the turn.
    let chain = pr2();
    let cont = continuous(&chain);
    let (q_goal, _) = goal_and_start(&chain);
    let goal = common::fk(&chain, &q_goal);
    let mut params = ControlParams::default_for(&chain, Mode::Arm, BaseKind::None);
    params.posture_mode = PostureMode::Fixed;
    params.solver_time_limit = 1.0;
    params.posture[cont[0]] = q_goal[cont[0]];
    let mut start = q_goal.clone();
    start[cont[0]] += TAU;
    start[cont[1]] -= TAU;
    let q = run(&chain, &params, &start, &goal);
    let q_near = run(&chain, &params, &q_goal, &goal);
    for &i in &cont {
        let (travel, travel_near) = (q[i] - start[i], q_near[i] - q_goal[i]);
        assert!(
            (travel - travel_near).abs() < 1e-3 && travel.abs() < 0.5,
            "joint {i}: moved {travel} rad from {} (from within the turn: {travel_near})",
            start[i]
        );
    }
    let (p, r) = pose_errors(&chain, &q, &goal);
    assert!(p < 2e-3 && r < 1e-2, "{p} m, {r} rad");
}

#[test]
fn ik_wraps_continuous_joints_and_unwraps_toward_the_arm() {
    let chain = pr2();
    let cont = continuous(&chain);
    let (q_goal, _) = goal_and_start(&chain);
    let goal = common::fk(&chain, &q_goal);
    let mut ik = IkSolver::new(&chain, IkSettings::default());
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // A seed near the goal but measured two turns up: clamped to ±π it would start far
    // from the goal; wrapped it starts where the arm is.
    let mut seed = q_goal.clone();
    for &i in &cont {
        seed[i] += 2.0 * TAU + 0.05;
    }
    let attempt = ik.attempt(&goal, &seed, &mut rng);
    assert!(attempt.converged, "{attempt:?}");
    for &i in &cont {
        let s = ik.solution()[i];
        assert!((-PI..=PI).contains(&s), "joint {i}: {s}");
    }
    ik.unwrap_solution_toward(&seed);
    for &i in &cont {
        let s = ik.solution()[i];
        assert!(
            (s - seed[i]).abs() <= PI,
            "joint {i}: {s} vs seed {}",
            seed[i]
        );
        assert!((s - (q_goal[i] + 2.0 * TAU)).abs() < 0.05, "joint {i}: {s}");
    }
    // Random configurations inside the limits put continuous joints in [−π, π].
    let mut q = vec![0.0; chain.dof()];
    for _ in 0..200 {
        fill_random_configuration(&chain, LimitRegion::Inside, &mut rng, &mut q);
        for &i in &cont {
            assert!((-PI..=PI).contains(&q[i]), "{}", q[i]);
        }
    }
}
