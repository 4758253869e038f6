//! Bad inputs to a tick give an error status and a zero command, never NaN or a panic.
#![allow(clippy::needless_range_loop)] // index loops over joints read like the maths

mod common;
use common::*;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use whole_body_servo::control::{Mode, TickInput, TickStatus};
use whole_body_servo::model::BaseKind;

fn assert_zero(out: &whole_body_servo::control::TickOutput) {
    assert!(
        out.joint_velocities.iter().all(|v| *v == 0.0),
        "{:?}",
        out.joint_velocities
    );
    assert_eq!(out.base_velocity, [0.0; 3]);
    assert!(!out.status.is_ok());
}

#[test]
fn nan_and_wrong_length_inputs_give_zero_command() {
    for mode in [Mode::Arm, Mode::ArmBase] {
        let (mut ctl, cfg) = controller(mode);
        let q = cfg.configuration("pregrasp", ctl.chain()).unwrap();
        let goal = Isometry3::from_parts(Translation3::new(0.9, 0.1, 0.5), Default::default());
        // A good tick first, so a non-zero command exists to be overwritten.
        assert!(ctl.tick(&q, &goal, None).status.is_ok());
        assert!(ctl.output().joint_velocities.iter().any(|v| *v != 0.0));

        let mut bad_q = q.clone();
        bad_q[3] = f64::NAN;
        let out = ctl.tick(&bad_q, &goal, None);
        assert_eq!(
            out.status,
            TickStatus::NonFiniteInput {
                input: TickInput::JointPositions
            }
        );
        assert_zero(out);

        bad_q[3] = f64::INFINITY;
        assert_zero(ctl.tick(&bad_q, &goal, None));

        let out = ctl.tick(&q[..6], &goal, None);
        assert_eq!(
            out.status,
            TickStatus::WrongInputLength {
                input: TickInput::JointPositions,
                given: 6,
                required: 7
            }
        );
        assert_zero(out);
        let long = [q.clone(), vec![0.0]].concat();
        assert_zero(ctl.tick(&long, &goal, None));

        let nan_goal =
            Isometry3::from_parts(Translation3::new(f64::NAN, 0.0, 0.5), Default::default());
        let out = ctl.tick(&q, &nan_goal, None);
        assert_eq!(
            out.status,
            TickStatus::NonFiniteInput {
                input: TickInput::Goal
            }
        );
        assert_zero(out);

        let nan_rot = Isometry3::from_parts(
            Translation3::new(0.5, 0.0, 0.5),
            UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)),
        );
        assert_zero(ctl.tick(&q, &nan_rot, None));
        let non_unit = Isometry3::from_parts(
            Translation3::new(0.5, 0.0, 0.5),
            UnitQuaternion::new_unchecked(Quaternion::new(2.0, 0.0, 0.0, 0.0)),
        );
        assert_zero(ctl.tick(&q, &non_unit, None));

        let out = ctl.tick(&q, &goal, Some(&nan_goal));
        assert_eq!(
            out.status,
            TickStatus::NonFiniteInput {
                input: TickInput::EndEffector
            }
        );
        assert_zero(out);

        // And it recovers on the next good tick.
        assert!(ctl.tick(&q, &goal, None).status.is_ok());
    }
}

#[test]
fn unreachable_and_extreme_goals_give_bounded_finite_commands() {
    for (mode, base) in [
        (Mode::Arm, BaseKind::None),
        (Mode::ArmBase, BaseKind::Omnidirectional),
        (Mode::ArmBase, BaseKind::Differential),
    ] {
        let (mut ctl, cfg) = default_controller(mode, base);
        let q = cfg.configuration("candle", ctl.chain()).unwrap();
        for goal in [
            Translation3::new(1e6, -1e6, 1e6),
            Translation3::new(0.0, 0.0, 0.0),
            Translation3::new(-5.0, 0.0, 0.3),
            Translation3::new(0.0, 0.0, 3.0),
        ] {
            let g = Isometry3::from_parts(goal, UnitQuaternion::from_euler_angles(3.0, -1.0, 2.0));
            let out = ctl.tick(&q, &g, None).clone();
            assert!(out.status.is_ok(), "{mode:?} {goal:?}: {:?}", out.status);
            let bounds = ctl.velocity_bounds();
            for (v, (lo, hi)) in out.joint_velocities.iter().zip(&bounds) {
                assert!(v.is_finite() && *v >= *lo && *v <= *hi);
            }
            assert!(out.base_velocity.iter().all(|v| v.is_finite()));
            let p = ctl.params();
            for k in 0..3 {
                assert!(out.base_velocity[k] >= p.base_velocity_min[k] - 1e-12);
                assert!(out.base_velocity[k] <= p.base_velocity_max[k] + 1e-12);
            }
        }
    }
}

#[test]
fn a_tick_before_any_good_input_reports_not_run_state_then_error() {
    let (mut ctl, _) = controller(Mode::ArmBase);
    assert_eq!(ctl.output().status, TickStatus::NotRun);
    assert_zero(ctl.tick(&[], &Isometry3::identity(), None));
}

#[test]
fn solver_failures_give_zero_command_and_their_status() {
    let (chain, cfg) = mbot();
    let q = cfg.configuration("pregrasp", &chain).unwrap();
    let goal = Isometry3::from_parts(Translation3::new(0.9, 0.1, 0.5), Default::default());
    for (max_iter, time_limit, expected) in [
        (1, 1.0, TickStatus::IterationLimit),
        (200, 1e-9, TickStatus::TimeLimit),
    ] {
        let mut p = mbot_params(&chain, Mode::ArmBase);
        p.solver_max_iter = max_iter;
        p.solver_time_limit = time_limit;
        let mut ctl = whole_body_servo::control::Controller::new(chain.clone(), p).unwrap();
        let out = ctl.tick(&q, &goal, None);
        assert_eq!(out.status, expected);
        assert_zero(out);
        assert!(out.pose_error.iter().all(|e| e.is_finite()));
    }
}
