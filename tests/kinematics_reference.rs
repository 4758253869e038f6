//! FK against the reference values of DESIGN §4, the extended Jacobian against
//! finite differences of base motion, and the error paths of the kinematics API.

use nalgebra::{IsometryMatrix3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use whole_body_servo::kinematics::{
    ChainWorkspace, ExtendedJacobian, KinematicsError, compute_forward_kinematics, compute_jacobian,
};
use whole_body_servo::model::{BaseKind, RobotModel};

const MBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.urdf");
const EE: &str = "left_arm_virtual_endeffector";

fn close(a: &[f64], b: &[f64], tol: f64) {
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol, "{a:?} vs {b:?}");
    }
}

#[test]
fn mbot_matches_the_published_kdl_values() {
    let model = RobotModel::from_urdf_file(MBOT).unwrap();
    let arm = model.chain("left_arm_base_link", EE).unwrap();
    let mut ws = ChainWorkspace::new(&arm);
    let p = compute_forward_kinematics(&arm, &mut ws, &[0.0; 7]).unwrap();
    close(
        p.translation.vector.as_slice(),
        &[-0.0119, -0.0179, 0.83308],
        5e-5,
    );

    let body = model.chain("base_link", EE).unwrap();
    let mut ws = ChainWorkspace::new(&body);
    let p = *compute_forward_kinematics(&body, &mut ws, &[0.0; 7]).unwrap();
    close(
        p.translation.vector.as_slice(),
        &[0.03878, 0.93911, 0.62790],
        5e-6,
    );
    let q = UnitQuaternion::from_rotation_matrix(&p.rotation);
    let sign = q.w.signum(); // q and -q are the same rotation
    close(
        &[sign * q.i, sign * q.j, sign * q.k, sign * q.w],
        &[0.33832, 0.62036, -0.60322, 0.36989],
        5e-6,
    );
    let p =
        compute_forward_kinematics(&body, &mut ws, &[0.0, 0.6, 0.0, 1.2, 0.0, 0.6, 0.0]).unwrap();
    close(
        p.translation.vector.as_slice(),
        &[0.45015, 0.27118, 0.41104],
        5e-6,
    );
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let model = RobotModel::from_urdf_file(MBOT).unwrap();
    let chain = model.chain("base_link", EE).unwrap();
    let other = model.chain("left_arm_base_link", EE).unwrap();
    let mut ws = ChainWorkspace::new(&chain);
    assert_eq!(
        compute_forward_kinematics(&chain, &mut ws, &[0.0; 6]).unwrap_err(),
        KinematicsError::SizeMismatch {
            what: "joint positions",
            given: 6,
            required: 7
        }
    );
    let mut q = [0.0; 7];
    q[3] = f64::NAN;
    let e = compute_jacobian(&chain, &mut ws, &q).unwrap_err();
    assert!(e.to_string().contains("left_arm_joint3"), "{e}");
    q[3] = f64::INFINITY;
    assert!(compute_jacobian(&chain, &mut ws, &q).is_err());
    // A workspace made for another chain (even of the same size) is refused.
    assert!(matches!(
        compute_jacobian(&other, &mut ws, &[0.0; 7]),
        Err(KinematicsError::WorkspaceMismatch { .. })
    ));
    let mut ext = ExtendedJacobian::new(6, BaseKind::Omnidirectional);
    let (_, jac) = compute_jacobian(&chain, &mut ws, &[0.0; 7]).unwrap();
    assert!(ext.update(jac, &Vector3::zeros()).is_err());
}

#[test]
fn joint_offsets_shift_the_zero() {
    let model = RobotModel::from_urdf_file(MBOT).unwrap();
    let chain = model.chain("base_link", EE).unwrap();
    let offsets = [0.01, -0.02, 0.03, 0.0, 0.05, -0.01, 0.2];
    let shifted = chain.with_joint_offsets(&offsets).unwrap();
    let q = [0.3, -0.4, 0.5, 1.0, -0.2, 0.6, 0.1];
    let q_plus: Vec<f64> = q.iter().zip(&offsets).map(|(a, b)| a + b).collect();
    let mut ws = ChainWorkspace::new(&chain);
    let mut ws2 = ChainWorkspace::new(&shifted);
    let a = *compute_forward_kinematics(&chain, &mut ws, &q_plus).unwrap();
    let b = *compute_forward_kinematics(&shifted, &mut ws2, &q).unwrap();
    assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
    assert!((a.rotation.matrix() - b.rotation.matrix()).norm() < 1e-12);
    assert!(chain.with_joint_offsets(&[0.0; 3]).is_none());
}

/// The tip pose after the base moved by `(dx, dy, dθ)` in its own frame, seen from the old base frame.
fn moved(base_t_tip: &IsometryMatrix3<f64>, d: [f64; 3]) -> IsometryMatrix3<f64> {
    let motion = IsometryMatrix3::from_parts(
        Translation3::new(d[0], d[1], 0.0),
        Rotation3::from_axis_angle(&Vector3::z_axis(), d[2]),
    );
    motion * base_t_tip
}

#[test]
fn base_columns_are_the_tip_twist_per_unit_base_velocity() {
    let model = RobotModel::from_urdf_file(MBOT).unwrap();
    let chain = model.chain("base_link", EE).unwrap();
    let mut ws = ChainWorkspace::new(&chain);
    let q = [0.0, 0.6, 0.0, 1.2, 0.0, 0.6, 0.0];
    let (tip, jac) = compute_jacobian(&chain, &mut ws, &q).unwrap();
    let tip = *tip;
    for (base, cols) in [
        (BaseKind::Omnidirectional, vec![0, 1, 2]),
        (BaseKind::Differential, vec![0, 2]),
        (BaseKind::None, vec![]),
    ] {
        let mut ext = ExtendedJacobian::new(7, base);
        let m = ext.update(jac, &tip.translation.vector).unwrap().clone();
        assert_eq!(m.ncols(), 7 + cols.len());
        assert_eq!(m.columns(0, 7), jac.columns(0, 7));
        for (k, &axis) in cols.iter().enumerate() {
            let h = 1e-6;
            let mut d = [0.0; 3];
            d[axis] = h;
            let plus = moved(&tip, d);
            d[axis] = -h;
            let minus = moved(&tip, d);
            let lin = (plus.translation.vector - minus.translation.vector) / (2.0 * h);
            // Through a quaternion: the log of a near-identity rotation matrix loses digits in acos.
            let ang =
                UnitQuaternion::from_rotation_matrix(&(plus.rotation * minus.rotation.inverse()))
                    .scaled_axis()
                    / (2.0 * h);
            let fd = Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
            let col = m.column(7 + k);
            assert!(
                (col - fd).norm() < 1e-8,
                "{base:?} column {k}: {col} vs {fd}"
            );
        }
    }
}
