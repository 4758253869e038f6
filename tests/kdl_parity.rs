//! Rust FK and Jacobians against orocos KDL (through `kdl_shim`) on MBot and
//! public robot models: ≤ 1e-12 everywhere, inside and outside the joint limits.
#![cfg(feature = "kdl")]

mod kinematics_support;

use kdl_shim::{KdlChain, KdlError};
use kinematics_support::{
    ChainCase, MBOT_ARM, MBOT_BASE, OBLIQUE, PANDA, PR2, UR5, configurations, max_abs_diff,
};
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics, compute_jacobian};

const TOLERANCE: f64 = 1e-12;
const SAMPLES: usize = 1000;

/// Largest differences (position m, rotation entries, Jacobian entries) over the samples.
fn parity(case: &ChainCase, seed: u64) -> (f64, f64, f64) {
    let chain = case.chain();
    let mut kdl = KdlChain::from_urdf_str(&case.urdf_text(), case.root, case.tip)
        .unwrap_or_else(|e| panic!("{}: {e}", case.name));
    assert_eq!(
        kdl.joint_names(),
        chain.joint_names().collect::<Vec<_>>(),
        "{}: joint order",
        case.name
    );
    let mut ws = ChainWorkspace::new(&chain);
    let mut kdl_jac = vec![0.0; 6 * chain.dof()];
    let (mut dp, mut dr, mut dj) = (0.0_f64, 0.0_f64, 0.0_f64);
    for q in configurations(&chain, SAMPLES, seed) {
        let pose = kdl.forward_kinematics(&q).unwrap();
        let fk = compute_forward_kinematics(&chain, &mut ws, &q).unwrap();
        dp = dp.max(max_abs_diff(fk.translation.vector.iter(), &pose.position));
        for (r, row) in pose.rotation.iter().enumerate() {
            for (c, &v) in row.iter().enumerate() {
                dr = dr.max((fk.rotation.matrix()[(r, c)] - v).abs());
            }
        }
        kdl.jacobian_into(&q, &mut kdl_jac).unwrap();
        let (pose_j, jac) = compute_jacobian(&chain, &mut ws, &q).unwrap();
        // Column-major on both sides.
        dj = dj.max(max_abs_diff(jac.as_slice(), &kdl_jac));
        dp = dp.max(max_abs_diff(
            pose_j.translation.vector.iter(),
            &pose.position,
        ));
    }
    (dp, dr, dj)
}

fn assert_parity(case: &ChainCase, seed: u64) {
    let (dp, dr, dj) = parity(case, seed);
    eprintln!(
        "{}: max |Δp| = {dp:.3e} m, max |ΔR| = {dr:.3e}, max |ΔJ| = {dj:.3e}",
        case.name
    );
    assert!(
        dp <= TOLERANCE && dr <= TOLERANCE && dj <= TOLERANCE,
        "{}: FK position {dp:e}, rotation {dr:e}, Jacobian {dj:e} exceed {TOLERANCE:e}",
        case.name
    );
}

#[test]
fn mbot_arm_matches_kdl() {
    assert_parity(&MBOT_ARM, 1);
}

#[test]
fn mbot_base_to_end_effector_matches_kdl() {
    assert_parity(&MBOT_BASE, 2);
}

#[test]
fn ur5_matches_kdl() {
    assert_parity(&UR5, 3);
}

#[test]
fn panda_matches_kdl() {
    assert_parity(&PANDA, 4);
}

#[test]
fn pr2_arm_with_prismatic_torso_matches_kdl() {
    assert_parity(&PR2, 5);
}

#[test]
fn oblique_axes_and_rotated_origins_match_kdl() {
    assert_parity(&OBLIQUE, 6);
}

#[test]
fn configurations_leave_the_limits_in_the_second_half() {
    // The parity tests above rely on this split.
    let chain = MBOT_BASE.chain();
    let limits = chain.position_limits();
    let qs = configurations(&chain, 10, 9);
    let inside = |q: &Vec<f64>| q.iter().zip(&limits).all(|(&v, l)| l.contains(v));
    assert!(qs[..5].iter().all(inside));
    assert!(
        qs[5..]
            .iter()
            .all(|q| q.iter().zip(&limits).all(|(&v, l)| !l.contains(v)))
    );
}

#[test]
fn unknown_link_is_an_error() {
    let urdf = MBOT_BASE.urdf_text();
    match KdlChain::from_urdf_str(&urdf, "base_link", "no_such_link") {
        Err(KdlError::UnknownLink { link, .. }) => assert_eq!(link, "no_such_link"),
        other => panic!("expected UnknownLink, got {other:?}"),
    }
    match KdlChain::from_urdf_str(&urdf, "no_such_root", "left_arm_virtual_endeffector") {
        Err(KdlError::UnknownLink { link, .. }) => assert_eq!(link, "no_such_root"),
        other => panic!("expected UnknownLink, got {other:?}"),
    }
}

#[test]
fn malformed_urdf_is_an_error() {
    for bad in [
        "",
        "<robot name='r'><link name='a'/>",
        "<robot name='r'><joint name='j' type='revolute'><parent link='a'/><child link='b'/></joint></robot>",
        "not xml at all",
    ] {
        let err = KdlChain::from_urdf_str(bad, "a", "b").unwrap_err();
        assert!(matches!(err, KdlError::Parse { .. }), "{bad:?}: {err:?}");
        assert!(err.to_string().contains("kdl_parser"), "{err}");
    }
}

#[test]
fn wrong_sizes_are_errors() {
    let mut kdl =
        KdlChain::from_urdf_str(&MBOT_BASE.urdf_text(), MBOT_BASE.root, MBOT_BASE.tip).unwrap();
    assert!(matches!(
        kdl.forward_kinematics(&[0.0; 6]),
        Err(KdlError::SizeMismatch {
            given: 6,
            required: 7,
            ..
        })
    ));
    let mut small = [0.0; 41];
    assert!(matches!(
        kdl.jacobian_into(&[0.0; 7], &mut small),
        Err(KdlError::SizeMismatch {
            given: 41,
            required: 42,
            ..
        })
    ));
    let file_err = KdlChain::from_urdf_file("/nonexistent/robot.urdf", "a", "b").unwrap_err();
    assert!(matches!(file_err, KdlError::Io { .. }), "{file_err:?}");
}
