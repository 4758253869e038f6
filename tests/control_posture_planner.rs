//! The IK posture planner (`posture_mode: ik`) in the ideal closed loop: a stall
//! triggers an IK plan; with `ik_move_base` the plan may move the base too, which
//! gets the robot out of the arm_base local minima the arm alone cannot leave.

mod common;
use common::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use whole_body_servo::control::{Controller, Mode, PostureMode};
use whole_body_servo::model::BaseKind;

/// A low goal 0.9 m ahead (from the base-front experiment, seed 1): from pregrasp the
/// base stops where the arm cannot reach down to it.
fn low_front_goal() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.902_016_219, 0.012_137_665, 0.378_798_369),
        UnitQuaternion::from_euler_angles(-2.280_758_565, -1.541_582_320, 2.617_552_199),
    )
}

/// What a closed-loop run from pregrasp toward `goal` did.
struct Observed {
    reached: bool,
    seconds: f64,
    /// Ticks that followed an IK plan (posture weight = `ik_posture_weight`).
    planned_ticks: usize,
    /// Whether the base moved on a tick that followed an IK plan.
    base_moved_while_planned: bool,
    failures: usize,
}

fn run(
    base: BaseKind,
    posture_mode: PostureMode,
    move_base: bool,
    goal: &Isometry3<f64>,
) -> Observed {
    let (chain, cfg) = mbot();
    let mut p = mbot_params(&chain, Mode::ArmBase);
    p.base_kind = base;
    p.posture_mode = posture_mode;
    p.ik_move_base = move_base;
    let ik_weight = p.ik_posture_weight;
    let q0 = cfg.configuration("pregrasp", &chain).unwrap();
    let mut ctl = Controller::new(chain, p).unwrap();
    let ticks = (40.0 * ctl.params().rate) as usize;
    let (mut planned_ticks, mut base_moved_while_planned) = (0, false);
    // The ideal loop of `run_closed_loop`, reading the posture weight of each tick.
    let r = run_closed_loop_observed(&mut ctl, &q0, goal, ticks, |ctl, _, out| {
        if ctl.posture_target().1 == ik_weight {
            planned_ticks += 1;
            base_moved_while_planned |= out.base_velocity.iter().any(|v| v.abs() > 1e-4);
        }
    });
    Observed {
        reached: r.reached,
        seconds: r.ticks as f64 * ctl.params().dt(),
        planned_ticks,
        base_moved_while_planned,
        failures: r.failures,
    }
}

#[test]
fn a_whole_body_plan_leaves_the_local_minimum_an_arm_plan_cannot() {
    let goal = low_front_goal();
    let arm_only = run(BaseKind::Omnidirectional, PostureMode::Ik, false, &goal);
    assert!(
        !arm_only.reached && !arm_only.base_moved_while_planned,
        "without ik_move_base the base must wait and the goal stay out of reach"
    );
    let whole = run(BaseKind::Omnidirectional, PostureMode::Ik, true, &goal);
    assert!(
        whole.reached,
        "whole-body plan did not reach the goal in 40 s"
    );
    assert!(whole.planned_ticks > 0 && whole.base_moved_while_planned);
    assert_eq!(whole.failures, 0);
    println!(
        "reached in {:.1} s, {} ticks on the plan",
        whole.seconds, whole.planned_ticks
    );
    // The fixed posture term alone stays in the minimum too.
    assert!(!run(BaseKind::Omnidirectional, PostureMode::Fixed, true, &goal).reached);
}

#[test]
fn a_differential_base_plans_straight_ahead_and_reaches_a_far_low_goal() {
    // Straight ahead and low: the tracking term stops the base short of it; a
    // differential base gets there by a plan that drives straight forward.
    let goal = Isometry3::from_parts(
        Translation3::new(1.4, 0.19, 0.40),
        UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0),
    );
    let diff = run(BaseKind::Differential, PostureMode::Ik, true, &goal);
    let arm_only = run(BaseKind::Differential, PostureMode::Ik, false, &goal);
    assert!(
        !arm_only.reached,
        "expected a local minimum without ik_move_base"
    );
    assert!(diff.planned_ticks > 0 && diff.base_moved_while_planned);
    assert!(diff.reached, "differential base did not reach in 40 s");
    assert_eq!(diff.failures, 0);
}
