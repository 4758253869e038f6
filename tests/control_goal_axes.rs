//! Goals on a subset of axes (`goal_axes`): a 5-DoF arm — UR5 with its last joint
//! fixed, so the tool cannot turn about its own z — tracks a position and a pointing
//! direction (`[x, y, z, rx, ry]`) to rest, while with all six axes the rotation about
//! z it cannot make keeps it from settling on the goal. Judged on FK of the integrated
//! joints: the tool's position and its z axis against the goal's.

mod common;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{ControlParams, Controller, Mode};
use whole_body_servo::kinematics::GoalAxes;
use whole_body_servo::model::{BaseKind, Chain, RobotModel};

/// UR5 with `wrist_3_joint` fixed: 5 DoF, `base_link → tool0` (tool0's z is the fixed
/// wrist's axis).
fn ur5_five_dof() -> Chain {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/models/ur5_robot.urdf"
    ))
    .unwrap();
    let five = text.replace(
        r#"<joint name="wrist_3_joint" type="revolute">"#,
        r#"<joint name="wrist_3_joint" type="fixed">"#,
    );
    assert_ne!(five, text);
    let chain = RobotModel::from_urdf_str(&five)
        .unwrap()
        .chain("base_link", "tool0")
        .unwrap();
    assert_eq!(chain.dof(), 5);
    chain
}

/// Position error (m) and angle between the tool's z axis and the goal's (rad).
fn pointing_error(chain: &Chain, q: &[f64], goal: &Isometry3<f64>) -> (f64, f64) {
    let ee = common::fk(chain, q);
    let (z, zg) = (ee.rotation * Vector3::z(), goal.rotation * Vector3::z());
    (
        (ee.translation.vector - goal.translation.vector).norm(),
        z.cross(&zg).norm().atan2(z.dot(&zg)),
    )
}

/// The figures of one closed-loop run.
struct Outcome {
    /// Final position and pointing errors (m, rad).
    error: (f64, f64),
    /// The largest position and pointing errors over the last second (m, rad).
    late_error: (f64, f64),
    /// The largest joint speed commanded over the last second (rad/s).
    late_speed: f64,
    /// Whether the controller's last tick was within its tolerances.
    within: bool,
}

fn run(
    chain: &Chain,
    axes: GoalAxes,
    posture_weight: f64,
    start: &[f64],
    goal: &Isometry3<f64>,
) -> Outcome {
    let mut params = ControlParams::default_for(chain, Mode::Arm, BaseKind::None);
    params.goal_axes = axes;
    params.posture_weight = posture_weight;
    params.solver_time_limit = 1.0;
    let dt = params.dt();
    let mut ctl = Controller::new(chain.clone(), params).unwrap();
    let mut q = start.to_vec();
    let ticks = 500;
    let late = ticks - 20;
    let (mut late_error, mut late_speed) = ((0.0_f64, 0.0_f64), 0.0_f64);
    let mut within = false;
    for k in 0..ticks {
        let out = ctl.tick(&q, goal, None);
        assert!(out.status.is_ok(), "{:?}", out.status);
        within = out.within_tolerance;
        if k >= late {
            let (p, r) = pointing_error(chain, &q, goal);
            late_error = (late_error.0.max(p), late_error.1.max(r));
            late_speed = out
                .joint_velocities
                .iter()
                .fold(late_speed, |m, v| m.max(v.abs()));
        }
        for (qi, v) in q.iter_mut().zip(&out.joint_velocities) {
            *qi += v * dt;
        }
    }
    Outcome {
        error: pointing_error(chain, &q, goal),
        late_error,
        late_speed,
        within,
    }
}

#[test]
fn a_five_dof_arm_reaches_position_and_pointing_goals_and_settles() {
    let chain = ur5_five_dof();
    let five = GoalAxes::from_names(["x", "y", "z", "rx", "ry"]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut six_failed = 0;
    let goals = 6;
    for trial in 0..goals {
        // A reachable position and pointing direction (FK of a configuration), turned
        // about the tool's own z axis, which this arm cannot turn about.
        let q_goal: Vec<f64> = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-2.0..-1.0),
            rng.random_range(1.0..2.0),
            rng.random_range(-2.0..-1.0),
            rng.random_range(-1.0..1.0),
        ]
        .to_vec();
        let spin = rng.random_range(0.5..2.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let goal =
            common::fk(&chain, &q_goal) * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spin);
        let start: Vec<f64> = q_goal
            .iter()
            .map(|q| q + rng.random_range(-0.4..0.4))
            .collect();
        let posture = ControlParams::default_for(&chain, Mode::Arm, BaseKind::None).posture_weight;
        // The default posture pull (posture_weight) has no null space to act in on a
        // non-redundant arm: it leaves 1–2 mm; without it the goal is met exactly.
        for (weight, position, pointing) in [(posture, 3e-3, 5e-3), (0.0, 1e-6, 1e-6)] {
            let o = run(&chain, five, weight, &start, &goal);
            assert!(
                o.error.0 < position && o.error.1 < pointing,
                "trial {trial}, posture weight {weight}: {:?} left (spin {spin} rad)",
                o.error
            );
            // At rest on the goal: neither the error nor the command moves any more.
            assert!(
                o.late_error.0 < position && o.late_error.1 < pointing && o.late_speed < 1e-6,
                "trial {trial}: late error {:?}, speed {} rad/s",
                o.late_error,
                o.late_speed
            );
            assert!(o.within, "trial {trial}: the controller's own judgement");
        }
        // All six axes: the spin it cannot undo is never within the tolerance, and the
        // arm stops centimetres from the position and pointing it could reach (its
        // error trades the position against the rotation about z).
        let six = run(&chain, GoalAxes::ALL, posture, &start, &goal);
        assert!(!six.within, "trial {trial}: six axes judged reached");
        six_failed += usize::from(six.error.0 > 0.03);
        eprintln!("trial {trial}: six axes {:?}", six.error);
    }
    assert_eq!(
        six_failed, goals,
        "six axes reached the position in some trials"
    );
}

#[test]
fn goal_axes_are_a_parameter_with_clear_errors() {
    let chain = ur5_five_dof();
    let p = ControlParams::from_yaml_str("goal_axes: [x, y, z, rx, ry]", &chain).unwrap();
    assert_eq!(
        p.goal_axes.names().collect::<Vec<_>>(),
        ["x", "y", "z", "rx", "ry"]
    );
    assert!(
        ControlParams::from_yaml_str("{}", &chain)
            .unwrap()
            .goal_axes
            .is_all()
    );
    let e = ControlParams::from_yaml_str("goal_axes: [x, y, z, rx, yaw]", &chain).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("goal_axes") && m.contains("'yaw'"), "{m}");
}
