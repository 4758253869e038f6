//! The simulator's head camera is placed from the whole URDF tree: its named head joints
//! aimed, every other joint on the way (TIAGo's torso lift, a joint of the controlled
//! chain) where the robot has it — not "the first movable joint is the pan joint", which
//! on such a robot turns the torso. The trial publishes the head where the camera turned
//! it, and the node places the head's collision bodies there.

mod collision_support;
mod sim_support;

use nalgebra::{Point3, Vector3};
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
use whole_body_servo::sim::experiment::ExperimentSetup;
use whole_body_servo::sim::{Camera, CameraJoints, SimError, run_trial_observed};

const TIAGO_CAMERA: &str = "xtion_rgb_optical_frame";

#[test]
fn tiagos_camera_rides_the_torso_lift_and_its_head_joints_aim_it() {
    let (model, chain) = collision_support::tiago();
    let camera_chain = model.chain("base_footprint", TIAGO_CAMERA).unwrap();
    let on_the_way: Vec<_> = camera_chain.joint_names().collect();
    assert_eq!(
        on_the_way,
        ["torso_lift_joint", "head_1_joint", "head_2_joint"]
    );
    let head = ["head_1_joint".to_owned(), "head_2_joint".to_owned()];
    let mut camera = Camera::new(camera_chain.clone(), &head).unwrap();
    let heads: Vec<_> = camera.head_joint_states().map(|(n, _)| n).collect();
    assert_eq!(heads, head);
    // The torso lift is the controlled chain's first joint: the camera reads it there.
    let joints = CameraJoints::new(&camera, &chain, &[]);
    let mut q = vec![0.0; chain.dof()];
    q[0] = 0.3;
    joints.apply(&mut camera, &q, &[]);
    let target = Vector3::new(1.2, -0.4, 0.5);
    camera.aim_at(&target);
    let aimed: Vec<f64> = camera.head_joint_states().map(|(_, v)| v).collect();
    // The camera where FK of the URDF puts it, at the torso's height and the head's aim.
    let mut ws = ChainWorkspace::new(&camera_chain);
    let expected =
        *compute_forward_kinematics(&camera_chain, &mut ws, &[0.3, aimed[0], aimed[1]]).unwrap();
    let base_t_camera = camera.base_t_camera();
    assert!(
        (base_t_camera.translation.vector - expected.translation.vector).norm() < 1e-12,
        "{base_t_camera} vs {expected}"
    );
    // Looking at the target: it lies on the optical axis (z).
    let p = base_t_camera.inverse_transform_point(&Point3::from(target));
    assert!(
        p.z > 0.5 && p.x.atan2(p.z).abs() < 1e-4 && p.y.atan2(p.z).abs() < 1e-4,
        "{p}"
    );
    // The torso moves the camera with it.
    q[0] = 0.0;
    joints.apply(&mut camera, &q, &[]);
    let lowered = camera.base_t_camera();
    assert!(
        (base_t_camera.translation.z - lowered.translation.z - 0.3).abs() < 1e-12,
        "{} vs {}",
        base_t_camera.translation.z,
        lowered.translation.z
    );

    // A head joint not on the way to the camera is an error naming the joints there.
    let err = Camera::new(camera_chain, &["arm_1_joint".to_owned()]).unwrap_err();
    assert!(matches!(err, SimError::HeadJoint { .. }));
    let msg = err.to_string();
    assert!(
        msg.contains("'arm_1_joint'")
            && msg.contains("torso_lift_joint, head_1_joint, head_2_joint"),
        "{msg}"
    );
}

/// `robots/mbot.yaml` with its URDF path made absolute and `edit` applied, written into
/// `dir` (the path returned).
fn edited_mbot_config(
    dir: &std::path::Path,
    edit: impl Fn(String) -> String,
) -> std::path::PathBuf {
    let robot = std::fs::read_to_string(sim_support::ROBOT)
        .unwrap()
        .replace(
            "urdf: mbot.urdf",
            &format!("urdf: {}/robots/mbot.urdf", env!("CARGO_MANIFEST_DIR")),
        );
    let path = dir.join("robot.yaml");
    std::fs::write(&path, edit(robot)).unwrap();
    path
}

#[test]
fn a_camera_frame_the_urdf_lacks_is_an_error_naming_the_closest_link() {
    let dir = tempfile::tempdir().unwrap();
    let path = edited_mbot_config(dir.path(), |r| {
        r.replace(
            "camera_frame: head_camera_optical_frame",
            "camera_frame: head_camera_optcal_frame",
        )
    });
    let err = ExperimentSetup::load(&path, sim_support::CONFIG).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("'head_camera_optcal_frame'")
            && msg.contains("did you mean 'head_camera_optical_frame'"),
        "{msg}"
    );
}

#[test]
fn the_trial_publishes_the_head_where_the_camera_turned_it() {
    let setup = sim_support::setup();
    let model = setup.collision_model().unwrap();
    let pan = model
        .passive_joints()
        .iter()
        .position(|j| j.name() == "head_pan_joint")
        .unwrap();
    // A real-robot-like side row: the goal at the robot's left, the head turned to it.
    let spec = sim_support::spec(&setup, "real-base-side", 1, 0);
    assert!(spec.faults.perception.is_some());
    let mut seen: Vec<f64> = Vec::new();
    run_trial_observed(
        &setup.chain,
        setup.camera.as_ref(),
        Some(model),
        &spec,
        &mut |ctl| seen.push(ctl.passive_positions()[pan]),
    )
    .unwrap();
    let turned = seen.iter().fold(0.0_f64, |m, p| m.max(p.abs()));
    assert!(turned > 0.5, "the head turned at most {turned} rad");
}

#[test]
fn a_named_configuration_may_list_passive_joints() {
    let dir = tempfile::tempdir().unwrap();
    let path = edited_mbot_config(dir.path(), |r| {
        r.replace("  candle:\n", "  candle:\n    head_pan_joint: 0.4\n")
            .replace("  low:\n", "  low:\n    head_pan_joint: 2.0\n")
            .replace("  pregrasp:\n", "  pregrasp:\n    head_pann_joint: 0.1\n")
    });
    let config = whole_body_servo::model::RobotConfig::from_file(&path).unwrap();
    let (model, chain) = config.load_chain().unwrap();
    let collision = whole_body_servo::model::CollisionModel::new(
        &model,
        &chain,
        &config.collision_options().unwrap(),
    )
    .unwrap();
    // The chain's part as before; the passive part listed, or each joint's default.
    assert_eq!(config.configuration("candle", &chain).unwrap().len(), 7);
    assert_eq!(
        config.passive_configuration("candle", &collision).unwrap(),
        [0.4]
    );
    assert_eq!(
        config
            .passive_configuration("pregrasp_low", &collision)
            .unwrap(),
        [0.0]
    );
    // Outside the limits (±π/2), or not a joint of the URDF: errors naming it.
    let msg = config
        .passive_configuration("low", &collision)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("'head_pan_joint'") && msg.contains("limits"),
        "{msg}"
    );
    let msg = config
        .configuration("pregrasp", &chain)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("'head_pann_joint'"), "{msg}");
}
