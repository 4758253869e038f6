//! A differential base: ḃy stays exactly 0 and the goals are still reached.
#![allow(clippy::needless_range_loop)] // index loops over joints read like the maths

mod common;
use common::*;
use nalgebra::{Isometry3, Translation3};
use whole_body_servo::control::{ControlParams, Controller, Mode};
use whole_body_servo::model::BaseKind;

#[test]
fn differential_base_never_moves_sideways() {
    let (chain, cfg) = mbot();
    let mut p = mbot_params(&chain, Mode::ArmBase);
    p.base_kind = BaseKind::Differential;
    p.base_velocity_weights = ControlParams::DIFFERENTIAL_BASE_WEIGHTS;
    let mut ctl = Controller::new(chain.clone(), p).unwrap();
    assert_eq!(ctl.decision_dof(), 9);
    assert_eq!(ctl.extended_jacobian().ncols(), 9);
    let q0 = cfg.configuration("pregrasp", &chain).unwrap();
    let rot = fk(&chain, &q0).rotation;
    let mut moved = 0.0f64;
    for (x, y) in [(1.1, 0.0), (1.2, 0.3), (0.9, 0.2)] {
        let goal = Isometry3::from_parts(Translation3::new(x, y, 0.5), rot);
        let run = run_closed_loop(&mut ctl, &q0, &goal, 2400, |_, out| {
            assert_eq!(out.base_velocity[1], 0.0);
            moved = moved
                .max(out.base_velocity[0].abs())
                .max(out.base_velocity[2].abs());
        });
        assert!(run.reached, "({x}, {y}): {:?}", run.last);
    }
    assert!(moved > 0.05);
}

/// A goal beside or behind a differential base: it cannot drive sideways, so the
/// whole-body plan turns it in place and drives (before, the plan could only drive
/// straight ahead and the run stalled with the arm stretched sideways).
#[test]
fn a_differential_base_turns_to_reach_a_goal_beside_or_behind_it() {
    use nalgebra::{Isometry3, Translation3};
    use whole_body_servo::control::Mode;
    use whole_body_servo::model::BaseKind;
    for (x, y) in [(0.1, -1.5), (-1.2, 0.4)] {
        let (chain, cfg) = common::mbot();
        let mut p = common::mbot_params(&chain, Mode::ArmBase);
        p.base_kind = BaseKind::Differential;
        let mut ctl = whole_body_servo::control::Controller::new(chain.clone(), p).unwrap();
        let q0 = cfg.configuration("pregrasp", &chain).unwrap();
        let rot = common::fk(&chain, &q0).rotation;
        let world_goal = Isometry3::from_parts(Translation3::new(x, y, 0.5), rot);
        let run = common::run_closed_loop(&mut ctl, &q0, &world_goal, 2400, |_, _| {});
        let (p_err, r_err) = common::true_error(&chain, &run.q, &run.base, &world_goal);
        assert!(
            run.reached,
            "goal ({x}, {y}): {p_err:.3} m, {r_err:.3} rad off after {} ticks, base {:?}",
            run.ticks, run.base
        );
    }
}
