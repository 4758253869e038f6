//! The heading barrier B(γ): |γ| (the goal's bearing from the base's heading) stays
//! below 180° on every tick, for an omnidirectional and a differential base, and for
//! an omnidirectional base it shrinks when the goal is behind or beside the robot. (A
//! differential base reaching a goal whose gripper orientation is fixed in the world
//! may end with the goal beside or behind it — e.g. driven past it and reaching back —
//! so for it the test checks the barrier's domain and that the goal is reached.)
#![allow(clippy::needless_range_loop)] // index loops over joints read like the maths

mod common;
use common::*;
use nalgebra::{Isometry3, Translation3};
use whole_body_servo::control::Mode;
use whole_body_servo::model::BaseKind;

#[test]
fn heading_to_the_goal_shrinks_when_goal_is_behind_or_beside() {
    for base in [BaseKind::Omnidirectional, BaseKind::Differential] {
        let (chain, cfg) = mbot();
        let mut p = mbot_params(&chain, Mode::ArmBase);
        p.base_kind = base;
        let mut ctl = whole_body_servo::control::Controller::new(chain.clone(), p).unwrap();
        let q0 = cfg.configuration("pregrasp", &chain).unwrap();
        let rot = fk(&chain, &q0).rotation;
        for (x, y) in [(-1.5, 0.3), (-1.2, -0.8), (0.1, -1.5), (0.2, 1.8)] {
            let world_goal = Isometry3::from_parts(Translation3::new(x, y, 0.5), rot);
            let gamma0 = y.atan2(x).to_degrees().abs();
            let mut gammas = Vec::new();
            let run = run_closed_loop(&mut ctl, &q0, &world_goal, 1200, |_, out| {
                gammas.push(out.heading_deg.abs())
            });
            let last = *gammas.last().unwrap();
            assert!(gammas[0] > 80.0 && (gammas[0] - gamma0.min(179.0)).abs() < 1e-6);
            let worst = gammas.iter().copied().fold(0.0, f64::max);
            assert!(
                worst < 180.0,
                "{base:?} goal ({x}, {y}): |γ| reached {worst}"
            );
            assert!(run.reached, "{base:?} goal ({x}, {y}) not reached");
            if base == BaseKind::Omnidirectional {
                assert!(
                    last < gammas[0] - 10.0,
                    "{base:?} goal ({x}, {y}): |γ| {} -> {last}",
                    gammas[0]
                );
            }
        }
    }
}
