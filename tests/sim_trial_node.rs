//! The experiment trials run the node's logic (`servo::NodeCore`), not a copy of it:
//! the goal hold counts the age of the newest *image* (the node's `age ≤ hold`), so a
//! detector latency beyond the hold loses every goal — the trials' former copy allowed
//! `hold + latency` and reached these goals — and the run waits `hold` from `e_start`
//! for the first detection.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use whole_body_servo::control::{ControlParams, Mode};
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
use whole_body_servo::model::{BaseKind, Chain, RobotConfig};
use whole_body_servo::servo::goal_filter::GoalFilterKind;
use whole_body_servo::sim::faults::PerceptionFaults;
use whole_body_servo::sim::{
    Camera, EeSource, FailureCause, Faults, SuccessJudge, TrialResult, TrialSpec, pose_distance,
    run_trial,
};

struct Setup {
    chain: Chain,
    camera: Camera,
    start: Vec<f64>,
    goal: Isometry3<f64>,
}

/// MBot's arm at pregrasp and a reachable goal near it (FK of a nearby posture).
fn setup() -> Setup {
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (model, chain) = cfg.load_chain().unwrap();
    let camera = model
        .chain("base_link", "head_camera_optical_frame")
        .unwrap();
    let camera = Camera::new(camera, &cfg.head_joints).unwrap();
    let start = cfg.configuration("pregrasp", &chain).unwrap();
    let near: Vec<f64> = start
        .iter()
        .enumerate()
        .map(|(i, q)| q + if i % 2 == 0 { 0.15 } else { -0.1 })
        .collect();
    let mut ws = ChainWorkspace::new(&chain);
    let p = compute_forward_kinematics(&chain, &mut ws, &near).unwrap();
    let goal = Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    );
    Setup {
        chain,
        camera,
        start,
        goal,
    }
}

fn trial(s: &Setup, latency: Option<f64>, hold: f64) -> TrialResult {
    let spec = TrialSpec {
        start: s.start.clone(),
        passive_start: Vec::new(),
        goal: s.goal,
        goal_velocity: Vector3::zeros(),
        params: ControlParams::default_for(&s.chain, Mode::Arm, BaseKind::None),
        faults: Faults {
            // An exact detector at every tick, late by `latency`.
            perception: latency.map(|latency| PerceptionFaults {
                latency,
                ..PerceptionFaults::default()
            }),
            ..Faults::default()
        },
        ee_source: EeSource::Fk,
        goal_hold_timeout: hold,
        success_hold_time: 0.3,
        success_at_rest: true,
        goal_filter: GoalFilterKind::Latest,
        gaze: false,
        follow_time: None,
        seed: 7,
        record_trace: false,
        obstacles: Vec::new(),
        judge: SuccessJudge::Truth,
    };
    run_trial(&s.chain, Some(&s.camera), &spec).unwrap()
}

#[test]
fn the_goal_is_held_while_its_image_is_at_most_the_hold_old() {
    let s = setup();
    let dt = 1.0 / ControlParams::default_for(&s.chain, Mode::Arm, BaseKind::None).rate;
    // Exact goal on tf, and a detector late by less than the hold: reached.
    for latency in [None, Some(0.2)] {
        let r = trial(&s, latency, 0.3);
        assert!(r.success, "latency {latency:?}: {r:?}");
        let (p, o) = (r.final_position_error, r.final_orientation_error);
        assert!(p <= 0.01 && o <= 0.05, "{p} m, {o} rad");
    }
    // Late by more than the hold: every image is too old when it arrives, the node
    // never takes the goal and gives up `hold` after the start, without moving.
    let r = trial(&s, Some(0.35), 0.3);
    assert_eq!(r.failure, Some(FailureCause::LostGoal), "{r:?}");
    assert!(!r.success);
    assert!(
        (r.time - 0.3).abs() <= 2.0 * dt,
        "gave up at {} s, not after the 0.3 s hold",
        r.time
    );
    let (p0, _) = pose_distance(&s.goal, &{
        let mut ws = ChainWorkspace::new(&s.chain);
        let p = compute_forward_kinematics(&s.chain, &mut ws, &s.start).unwrap();
        Isometry3::from_parts(
            p.translation,
            UnitQuaternion::from_rotation_matrix(&p.rotation),
        )
    });
    assert!(
        (r.final_position_error - p0).abs() < 1e-9,
        "the arm moved: {} m from the goal, {p0} m at the start",
        r.final_position_error
    );
    // A longer hold accepts the same late images.
    assert!(trial(&s, Some(0.35), 0.5).success);
}
