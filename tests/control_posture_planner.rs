//! The IK posture planner (`posture_mode: ik`) in the ideal closed loop: a stall
//! triggers an IK plan; with `ik_move_base` the plan may move the base too, which
//! gets the robot out of the arm_base local minima the arm alone cannot leave.

mod common;
use common::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use whole_body_servo::control::{Controller, Mode, PostureMode};
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics, to_isometry};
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
    /// On the ticks that followed an IK plan: the farthest an arm joint moving toward its
    /// planned position would travel past it (rad) braking from its command at half its
    /// acceleration limit — 0 when every joint can stop at the plan — unless it already
    /// brakes as hard as the limit allows.
    plan_overrun: f64,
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
    let (dt, accel) = (
        ctl.params().dt(),
        ctl.params().joint_acceleration_limits.clone(),
    );
    let mut v_prev = vec![0.0_f64; q0.len()];
    let mut plan_overrun: f64 = 0.0;
    // The ideal loop of `run_closed_loop`, reading the posture weight of each tick.
    let r = run_closed_loop_observed(&mut ctl, &q0, goal, ticks, |ctl, q, out| {
        let (target, weight) = ctl.posture_target();
        if weight == ik_weight {
            planned_ticks += 1;
            base_moved_while_planned |= out.base_velocity.iter().any(|v| v.abs() > 1e-4);
            for (i, &v) in out.joint_velocities.iter().enumerate() {
                let left = target[i] - q[i];
                let braking_at_limit = v.abs() <= v_prev[i].abs() - accel[i] * dt + 1e-9;
                if v * left <= 0.0 || braking_at_limit {
                    continue;
                }
                // The discrete travel from |v|, slowing by (a/2)·Δt each tick.
                let (mut speed, mut travelled): (f64, f64) = (v.abs(), 0.0);
                while speed > 0.0 {
                    travelled += speed * dt;
                    speed -= 0.5 * accel[i] * dt;
                }
                plan_overrun = plan_overrun.max(travelled - left.abs());
            }
        }
        v_prev.copy_from_slice(&out.joint_velocities);
    });
    Observed {
        reached: r.reached,
        seconds: r.ticks as f64 * ctl.params().dt(),
        planned_ticks,
        base_moved_while_planned,
        plan_overrun,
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
    // Each joint arrives at the plan slow enough to stop there: when the plan is dropped
    // near it, the arm does not coast past it (at a fixed 0.75 rad/s it would need
    // 0.14 rad to stop at 2 rad/s²).
    assert!(
        whole.plan_overrun <= 1e-6,
        "a joint would overrun its plan by {:.4} rad",
        whole.plan_overrun
    );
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

/// The first tick (1-based) on which the planner searches, within `ticks` ticks of an
/// arm that does not move (arm mode, no look-ahead) toward a goal 0.3 m from pregrasp
/// that moves away at `speed` (m/s) along the base's −y axis (so the error never
/// falls); `None` if it never searches.
fn first_search_tick(speed: f64, ticks: usize) -> Option<usize> {
    let (chain, cfg) = mbot();
    let mut p = mbot_params(&chain, Mode::Arm);
    p.ik_look_ahead = false;
    let q = cfg.configuration("pregrasp", &chain).unwrap();
    let mut ws = ChainWorkspace::new(&chain);
    let tip = to_isometry(compute_forward_kinematics(&chain, &mut ws, &q).unwrap());
    let mut ctl = Controller::new(chain, p).unwrap();
    let dt = ctl.params().dt();
    (1..=ticks).find(|&k| {
        let goal = Isometry3::from_parts(
            Translation3::from(
                tip.translation.vector + Vector3::new(0.1, -0.25 - speed * k as f64 * dt, -0.13),
            ),
            tip.rotation,
        );
        let out = ctl.tick(&q, &goal, None);
        assert!(out.status.is_ok(), "tick {k}: {out:?}");
        out.ik_searching
    })
}

#[test]
fn an_early_search_waits_while_the_goal_drifts_away_at_a_steady_pace() {
    // Still: the search begins half an `ik_stall_time` (1 s at 20 Hz) into the stall,
    // on the 11th tick (the first tick sets the record the stall is counted from).
    assert_eq!(first_search_tick(0.0, 200), Some(11));
    // Creeping at 1 cm/s it would still be within `ik_replan_distance` (5 cm) of where
    // it was when the stall is confirmed: the early search is worth beginning.
    assert_eq!(first_search_tick(0.01, 200), Some(11));
    // Followed at 10 cm/s it moves on by 5 cm every 0.5 s, which restarts the stall's
    // count, before a stall can be confirmed: no search, early or not, ever runs.
    assert_eq!(first_search_tick(0.1, 200), None);
}
