//! Acceleration limits, braking and singularity handling of the controller, judged on
//! the commands and the integrated state (not on the controller's own flags).

mod common;

use common::{BASE_FRONT_BOX, FRONT_BOX, mbot, mbot_params, random_in_box, reachable_goal};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{ControlParams, Controller, Mode};
use whole_body_servo::sim::BasePose;

/// Per-tick change allowed per decision variable `[arm…, base x, y, θ]` (`a·Δt`).
fn allowed(p: &ControlParams) -> Vec<f64> {
    let dt = p.dt();
    let mut v: Vec<f64> = p.joint_acceleration_limits.iter().map(|a| a * dt).collect();
    v.extend(p.base_acceleration_limits.iter().map(|a| a * dt));
    v
}

fn command(joints: &[f64], base: [f64; 3]) -> Vec<f64> {
    joints.iter().copied().chain(base).collect()
}

/// The largest |Δv|/(aΔt) between two commands.
fn ratio(prev: &[f64], cur: &[f64], allowed: &[f64]) -> f64 {
    prev.iter()
        .zip(cur)
        .zip(allowed)
        .map(|((p, c), a)| (c - p).abs() / a)
        .fold(0.0, f64::max)
}

#[test]
fn closed_loop_commands_stay_within_the_acceleration_limits() {
    let (chain, cfg) = mbot();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let limits = chain.position_limits();
    let mut worst: f64 = 0.0;
    let mut reached = 0;
    let trials = 12;
    for trial in 0..trials {
        let mode = if trial % 2 == 0 {
            Mode::Arm
        } else {
            Mode::ArmBase
        };
        let p = mbot_params(&chain, mode);
        let dt = p.dt();
        let allowed = allowed(&p);
        let mut ctl = Controller::new(chain.clone(), p).unwrap();
        let mut q = cfg.configuration("pregrasp", &chain).unwrap();
        let world_goal = if mode == Mode::Arm {
            reachable_goal(&chain, &mut rng, FRONT_BOX)
        } else {
            let t = random_in_box(&mut rng, BASE_FRONT_BOX);
            Isometry3::from_parts(Translation3::from(t), common::fk(&chain, &q).rotation)
        };
        let mut base = BasePose::default();
        let mut prev = vec![0.0; chain.dof() + 3];
        for _ in 0..600 {
            let goal = base.odom_t_base().inverse() * world_goal;
            let out = ctl.tick(&q, &goal, None).clone();
            assert!(out.status.is_ok(), "{:?}", out.status);
            // True end-effector error from the integrated state.
            let true_err =
                (common::fk(&chain, &q).translation.vector - goal.translation.vector).norm();
            if true_err <= 0.01 {
                reached += 1;
                break;
            }
            let cur = command(&out.joint_velocities, out.base_velocity);
            let r = ratio(&prev, &cur, &allowed);
            assert!(
                r <= 1.0 + 1e-9 || out.acceleration_conflict,
                "trial {trial}: |Δv|/(aΔt) = {r} without a reported conflict"
            );
            assert!(
                !out.acceleration_conflict,
                "trial {trial}: unexpected conflict"
            );
            worst = worst.max(r);
            prev = cur;
            for (i, qi) in q.iter_mut().enumerate() {
                *qi += out.joint_velocities[i] * dt;
                assert!(limits[i].contains(*qi), "joint {i} left its limits: {qi}");
            }
            base.integrate(out.base_velocity, dt);
        }
    }
    assert!(worst <= 1.0 + 1e-9, "worst ratio {worst}");
    assert!(
        reached >= trials - 1,
        "only {reached}/{trials} goals reached"
    );
}

#[test]
fn a_joint_rushing_at_its_limit_brakes_and_the_limit_wins() {
    let (chain, _) = mbot();
    let p = mbot_params(&chain, Mode::Arm);
    let dt = p.dt();
    let a = p.joint_acceleration_limits[1];
    let limits = chain.position_limits();
    let mut ctl = Controller::new(chain.clone(), p).unwrap();
    // Joint 1 moving up at full speed 0.05 rad from its upper limit: it cannot brake
    // within the acceleration limit (it needs v²/2a = 0.25 rad), so the limit wins.
    let mut q = vec![0.0, limits[1].upper - 0.05, 0.0, 0.5, 0.0, 0.5, 0.0];
    let mut prev = vec![0.0; ctl.decision_dof()];
    prev[1] = 1.0;
    assert!(ctl.set_previous_command(&prev));
    // A goal far above: tracking pulls joint 1 on toward its limit.
    let goal = Isometry3::from_parts(Translation3::new(0.0, 0.3, 1.6), UnitQuaternion::identity());
    let mut conflicts = 0;
    let mut last_v: f64 = 1.0;
    let mut braking = true;
    for _ in 0..40 {
        let out = ctl.tick(&q, &goal, None).clone();
        assert!(out.status.is_ok());
        let v = out.joint_velocities[1];
        conflicts += usize::from(out.acceleration_conflict);
        // While braking, it only slows down; it never leaves its limits.
        braking &= v > 0.05;
        if braking {
            assert!(v < last_v, "{v} after {last_v}");
        }
        for (i, qi) in q.iter_mut().enumerate() {
            *qi += out.joint_velocities[i] * dt;
        }
        assert!(
            q[1] <= limits[1].upper,
            "joint 1 passed its limit: {}",
            q[1]
        );
        last_v = v;
    }
    assert!(conflicts > 0, "the braking conflict was not reported");
    // Far from a limit, a fast joint decelerates by exactly aΔt per tick at most.
    let mut ctl = Controller::new(chain.clone(), mbot_params(&chain, Mode::Arm)).unwrap();
    let q = vec![0.0, 0.0, 0.0, 0.5, 0.0, 0.5, 0.0];
    let mut prev = vec![0.0; ctl.decision_dof()];
    prev[0] = 1.0;
    ctl.set_previous_command(&prev);
    let here = common::fk(&chain, &q);
    let out = ctl.tick(&q, &here, None).clone();
    assert!((out.joint_velocities[0] - (1.0 - a * dt)).abs() < 1e-6);
    assert!(!out.acceleration_conflict);
}

#[test]
fn tick_stop_ramps_down_within_the_limits_and_comes_to_rest() {
    let (chain, cfg) = mbot();
    let p = mbot_params(&chain, Mode::ArmBase);
    let allowed = allowed(&p);
    let dt = p.dt();
    let mut ctl = Controller::new(chain.clone(), p).unwrap();
    let mut q = cfg.configuration("pregrasp", &chain).unwrap();
    // Moving: joints at ±0.6 rad/s, base at 0.8 m/s forward and 0.5 rad/s turning.
    let start = [0.6, -0.6, 0.6, -0.6, 0.3, 0.2, -0.4, 0.8, 0.0, 0.5];
    ctl.set_previous_command(&start);
    let mut prev = start.to_vec();
    let mut ticks = 0;
    loop {
        let out = ctl.tick_stop(&q).clone();
        assert!(out.status.is_ok(), "{:?}", out.status);
        let cur = command(&out.joint_velocities, out.base_velocity);
        let r = ratio(&prev, &cur, &allowed);
        assert!(
            r <= 1.0 + 1e-9,
            "tick {ticks}: ratio {r}, {prev:?} → {cur:?} (conflict {})",
            out.acceleration_conflict
        );
        // Monotone: no component speeds up or reverses while braking.
        for (p, c) in prev.iter().zip(&cur) {
            assert!(c.abs() <= p.abs() + 1e-9 && c * p >= -1e-12);
        }
        for (i, qi) in q.iter_mut().enumerate() {
            *qi += out.joint_velocities[i] * dt;
        }
        prev = cur;
        ticks += 1;
        if out.at_rest {
            break;
        }
        assert!(ticks < 100, "not at rest after 100 ticks");
    }
    // The slowest axis: the base yaw 0.5 rad/s at 1.0 rad/s² → 0.5 s = 10 ticks (+1 final).
    assert!((10..=12).contains(&ticks), "{ticks} ticks to rest");
}

#[test]
fn a_goal_beyond_reach_settles_with_growing_damping() {
    let (chain, cfg) = mbot();
    let p = mbot_params(&chain, Mode::Arm);
    let dt = p.dt();
    let base_damping = p.damping;
    let mut ctl = Controller::new(chain.clone(), p).unwrap();
    let mut q = cfg.configuration("pregrasp", &chain).unwrap();
    // 2 m in front: the arm stretches toward it and ends up near a singularity.
    let goal = Isometry3::from_parts(
        Translation3::new(2.0, 0.1, 0.7),
        common::fk(&chain, &q).rotation,
    );
    let mut speeds = Vec::new();
    let mut sigma = Vec::new();
    for _ in 0..400 {
        let out = ctl.tick(&q, &goal, None).clone();
        assert!(out.status.is_ok());
        for (i, qi) in q.iter_mut().enumerate() {
            *qi += out.joint_velocities[i] * dt;
        }
        speeds.push(
            out.joint_velocities
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt(),
        );
        sigma.push((out.sigma_min, out.damping));
    }
    let (s_end, d_end) = *sigma.last().unwrap();
    assert!(
        s_end < 0.04,
        "σ_min {s_end}: the arm is not near a singularity"
    );
    assert!(d_end > base_damping, "damping did not grow: {d_end}");
    // Settled: the last second of commands is small and keeps shrinking.
    let tail = &speeds[speeds.len() - 20..];
    assert!(tail.iter().all(|s| *s < 0.05), "not settled: {tail:?}");
    // No chattering: the end effector does not swing (its position moves < 1 mm/tick).
    let mut ws = whole_body_servo::kinematics::ChainWorkspace::new(&chain);
    let p0 = whole_body_servo::kinematics::compute_forward_kinematics(&chain, &mut ws, &q)
        .unwrap()
        .translation
        .vector;
    let out = ctl.tick(&q, &goal, None).clone();
    let q1: Vec<f64> = q
        .iter()
        .zip(&out.joint_velocities)
        .map(|(q, v)| q + v * dt)
        .collect();
    let p1 = whole_body_servo::kinematics::compute_forward_kinematics(&chain, &mut ws, &q1)
        .unwrap()
        .translation
        .vector;
    assert!((p1 - p0).norm() < 1e-3);
}

#[test]
fn acceleration_parameters_are_validated() {
    let (chain, _) = mbot();
    let base = "urdf_file: robots/mbot.urdf\n";
    for (yaml, key) in [
        (
            "joint_acceleration_limits: [1, 1, 1, 1, 1, 1, -1]",
            "joint_acceleration_limits[6]",
        ),
        (
            "joint_acceleration_limits: [1, 1]",
            "joint_acceleration_limits",
        ),
        (
            "base_acceleration_limits: [2.5, 0.0, 1.0]",
            "base_acceleration_limits[1]",
        ),
        ("max_linear_acceleration: .nan", "max_linear_acceleration"),
        ("collision_damper_gain: 10.0", "collision_damper_gain"),
        (
            "collision_safety_distance: 0.3\ncollision_detection_distance: 0.2",
            "collision_detection_distance",
        ),
    ] {
        let err = ControlParams::from_yaml_str(&format!("{base}{yaml}\n"), &chain)
            .expect_err(yaml)
            .to_string();
        assert!(err.contains(key), "{yaml}: {err}");
    }
    // `.inf` switches a limit off.
    let p = ControlParams::from_yaml_str(
        &format!("{base}joint_acceleration_limits: [.inf, 2, 2, 2, 2, 2, 2]\n"),
        &chain,
    )
    .unwrap();
    assert_eq!(p.joint_acceleration_limits[0], f64::INFINITY);
}

/// The end effector's pose at `q` (arm-only chain: base frame).
fn ee_pose(chain: &whole_body_servo::model::Chain, q: &[f64]) -> Isometry3<f64> {
    let mut ws = whole_body_servo::kinematics::ChainWorkspace::new(chain);
    let p = whole_body_servo::kinematics::compute_forward_kinematics(chain, &mut ws, q).unwrap();
    Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

#[test]
fn tick_stop_brakes_every_variable_together_so_a_null_space_motion_keeps_the_gripper_still() {
    let (chain, cfg) = mbot();
    let p = mbot_params(&chain, Mode::Arm);
    let (dt, a) = (p.dt(), p.joint_acceleration_limits.clone());
    let q0 = cfg.configuration("pregrasp", &chain).unwrap();
    // The Cyton arm's null-space direction at q0 (7 joints, 6-D task): the eigenvector
    // of JᵀJ with the smallest eigenvalue, at 0.5 rad/s on its fastest joint.
    let mut ws = whole_body_servo::kinematics::ChainWorkspace::new(&chain);
    let (_, j) = whole_body_servo::kinematics::compute_jacobian(&chain, &mut ws, &q0).unwrap();
    let eig = (j.transpose() * j).symmetric_eigen();
    let k = eig.eigenvalues.imin();
    let dir = eig.eigenvectors.column(k).into_owned();
    assert!(eig.eigenvalues[k] < 1e-12, "{}", eig.eigenvalues[k]);
    let v0: Vec<f64> = (&dir * (0.5 / dir.amax())).iter().copied().collect();

    // The controller's braking.
    let mut ctl = Controller::new(chain.clone(), p).unwrap();
    assert!(ctl.set_previous_command(&v0));
    let mut q = q0.clone();
    let mut prev = v0.clone();
    let mut ticks = 0;
    loop {
        let out = ctl.tick_stop(&q).clone();
        assert!(out.status.is_ok(), "{:?}", out.status);
        let v = &out.joint_velocities;
        // Every joint at the same share of where it started: s·v₀, s falling.
        let s = v.iter().zip(&v0).map(|(x, y)| x * y).sum::<f64>()
            / v0.iter().map(|y| y * y).sum::<f64>();
        let off = v
            .iter()
            .zip(&v0)
            .map(|(x, y)| (x - s * y).abs())
            .fold(0.0, f64::max);
        assert!(off <= 2e-3, "tick {ticks}: {v:?} is not {s} × {v0:?}");
        for (i, (x, pv)) in v.iter().zip(&prev).enumerate() {
            assert!(
                (x - pv).abs() <= a[i] * dt * (1.0 + 1e-9),
                "tick {ticks} joint {i}"
            );
        }
        for (qi, x) in q.iter_mut().zip(v) {
            *qi += x * dt;
        }
        prev.clone_from(v);
        ticks += 1;
        if out.at_rest {
            break;
        }
        assert!(ticks < 50, "not at rest after 50 ticks");
    }
    // 0.5 rad/s at 2 rad/s²: 0.25 s, 5 ticks (+1 at zero).
    assert!((5..=7).contains(&ticks), "{ticks} ticks to rest");
    let (start, rest) = (ee_pose(&chain, &q0), ee_pose(&chain, &q));
    let drift = (rest.translation.vector - start.translation.vector).norm();
    let turn = rest.rotation.angle_to(&start.rotation);

    // Each joint braking on its own at its limit (what a braking tick did before):
    // the slow joints stop first and stop cancelling the fast ones' motion.
    let mut qi = q0.clone();
    let mut v = v0.clone();
    while v.iter().any(|x| *x != 0.0) {
        for (i, x) in v.iter_mut().enumerate() {
            *x = x.signum() * (x.abs() - a[i] * dt).max(0.0);
            qi[i] += *x * dt;
        }
    }
    let alone = ee_pose(&chain, &qi);
    let drift_alone = (alone.translation.vector - start.translation.vector).norm();
    assert!(
        drift_alone > 3e-3,
        "the case is too easy: {drift_alone} m apart"
    );
    assert!(
        drift < 0.2 * drift_alone && drift < 1e-3 && turn < 5e-3,
        "gripper moved {drift} m, {turn} rad braking together ({drift_alone} m braking apart)"
    );
}
