//! The pose error: SO(3) log vs quaternion form, and which converges faster for large errors.

mod common;
use common::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use whole_body_servo::control::{Controller, Mode, OrientationErrorKind, pose_error};

#[test]
fn log_and_quaternion_errors_have_the_expected_size_and_direction() {
    let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
    let current = Isometry3::from_parts(
        Translation3::new(0.3, 0.1, 0.7),
        UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0),
    );
    for angle in [0.0, 1e-9, 0.3, 2.0, 3.1] {
        let rot = UnitQuaternion::from_scaled_axis(axis * angle);
        let goal = Isometry3::from_parts(Translation3::new(0.5, -0.1, 0.6), rot * current.rotation);
        let (e_log, a) = pose_error(&goal, &current, OrientationErrorKind::Log);
        let (e_q, a2) = pose_error(&goal, &current, OrientationErrorKind::Quaternion);
        assert!((a - angle).abs() < 1e-9 && (a2 - angle).abs() < 1e-9);
        assert!(
            (e_log[0] - 0.2).abs() < 1e-12
                && (e_log[1] + 0.2).abs() < 1e-12
                && (e_log[2] + 0.1).abs() < 1e-12
        );
        let w_log = Vector3::new(e_log[3], e_log[4], e_log[5]);
        let w_q = Vector3::new(e_q[3], e_q[4], e_q[5]);
        assert!(
            (w_log - axis * angle).norm() < 1e-9,
            "log at {angle}: {w_log:?}"
        );
        assert!(
            (w_q - axis * (2.0 * (angle / 2.0).sin())).norm() < 1e-9,
            "quaternion at {angle}"
        );
    }
    // The double cover: q and −q give the same error.
    let goal = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_scaled_axis(axis * 2.0),
    );
    let mut flipped = goal;
    flipped.rotation = UnitQuaternion::new_unchecked(-goal.rotation.into_inner());
    let id = Isometry3::identity();
    assert_eq!(
        pose_error(&goal, &id, OrientationErrorKind::Log).0,
        pose_error(&flipped, &id, OrientationErrorKind::Log).0
    );
}

#[test]
fn log_error_converges_faster_than_quaternion_error_for_a_large_rotation() {
    let (chain, cfg) = mbot();
    let q0 = cfg.configuration("pregrasp", &chain).unwrap();
    // Turn the wrist by 2.5 rad: a large, reachable orientation error.
    let mut q_goal = q0.clone();
    q_goal[6] += 2.5;
    let goal = fk(&chain, &q_goal);
    let mut after_one = Vec::new();
    for kind in [OrientationErrorKind::Log, OrientationErrorKind::Quaternion] {
        let mut p = mbot_params(&chain, Mode::Arm);
        p.orientation_error = kind;
        // No clamping and fast joints: compare the raw error forms (at MBot's 1 rad/s
        // the joints saturate and both move the same).
        p.max_angular_speed = 100.0;
        p.joint_velocity_min = vec![-100.0; 7];
        p.joint_velocity_max = vec![100.0; 7];
        // … and no acceleration limits or Cartesian ramp: one deadbeat tick.
        p.joint_acceleration_limits = vec![f64::INFINITY; 7];
        p.max_angular_acceleration = f64::INFINITY;
        let dt = p.dt();
        let mut ctl = Controller::new(chain.clone(), p).unwrap();
        let out = ctl.tick(&q0, &goal, None);
        assert!(out.status.is_ok());
        let q1: Vec<f64> = q0
            .iter()
            .zip(&out.joint_velocities)
            .map(|(q, v)| q + v * dt)
            .collect();
        let (_, angle) = pose_error(&goal, &fk(&chain, &q1), OrientationErrorKind::Log);
        after_one.push(angle);
        let run = run_closed_loop(&mut ctl, &q0, &goal, 2400, |_, _| {});
        assert!(run.reached, "{kind:?}");
    }
    println!(
        "rotation error after one tick: log {:.4} rad, quaternion {:.4} rad",
        after_one[0], after_one[1]
    );
    // 2 sin(1.25) = 1.90 of 2.5 rad: the quaternion form leaves about 0.6 rad.
    assert!(after_one[0] < 0.05, "log leaves {}", after_one[0]);
    assert!(after_one[1] > 0.4, "quaternion leaves {}", after_one[1]);
}
