//! A solver whose data are updated each tick gives the same solution as one built fresh.
#![allow(clippy::needless_range_loop)] // index loops over joints read like the maths

mod common;
use common::*;
use nalgebra::{Isometry3, Translation3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{Controller, Mode};

/// Without equilibration an updated solver holds the data a fresh one would, and at a
/// tight tolerance both give the same velocities to 1e-6; with equilibration (the
/// default) the scaling of the first data is reused, so the two agree to the solver
/// tolerance (velocities along the nearly flat null-space direction, which only the
/// small damping fixes, to ~1e-2) and their costs to 1e-6 relative.
#[test]
fn updated_solver_matches_fresh_solver_along_a_trajectory() {
    for (mode, equilibrate, solver_tol, tol) in [
        (Mode::Arm, false, 1e-10, 1e-6),
        (Mode::ArmBase, false, 1e-10, 1e-6),
        (Mode::Arm, true, 1e-7, 2e-2),
        (Mode::ArmBase, true, 1e-7, 2e-2),
    ] {
        let (chain, cfg) = mbot();
        let mut reuse = mbot_params(&chain, mode);
        reuse.solver_equilibrate = equilibrate;
        reuse.solver_tolerance = solver_tol;
        reuse.solver_max_iter = 200;
        assert!(reuse.solver_reuse);
        let mut fresh = reuse.clone();
        fresh.solver_reuse = false;
        let mut a = Controller::new(chain.clone(), reuse).unwrap();
        let mut b = Controller::new(chain.clone(), fresh).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let q0 = cfg.configuration("pregrasp", &chain).unwrap();
        let dt = a.params().dt();
        let limits = chain.position_limits();
        for trial in 0..4 {
            let goal = if trial % 2 == 0 {
                reachable_goal(&chain, &mut rng, FRONT_BOX)
            } else {
                Isometry3::from_parts(Translation3::new(1.1, -0.3, 0.5), fk(&chain, &q0).rotation)
            };
            let mut q = if trial < 2 {
                q0.clone()
            } else {
                random_q(&chain, &mut rng, 0.02)
            };
            for _ in 0..60 {
                // The same previous command (the acceleration rows' reference) for both.
                let prev = a.previous_command().to_vec();
                assert!(b.set_previous_command(&prev));
                let oa = a.tick(&q, &goal, None).clone();
                let ob = b.tick(&q, &goal, None).clone();
                assert!(
                    oa.status.is_ok() && ob.status.is_ok(),
                    "{:?} {:?}",
                    oa.status,
                    ob.status
                );
                for (va, vb) in oa.joint_velocities.iter().zip(&ob.joint_velocities) {
                    assert!(
                        (va - vb).abs() < tol,
                        "{mode:?} equilibrate {equilibrate} trial {trial}: {va} vs {vb}, costs {} vs {}, it {} {}",
                        oa.cost_terms.total,
                        ob.cost_terms.total,
                        oa.iterations,
                        ob.iterations
                    );
                }
                for k in 0..3 {
                    assert!((oa.base_velocity[k] - ob.base_velocity[k]).abs() < tol);
                }
                assert!(
                    (oa.cost_terms.total - ob.cost_terms.total).abs()
                        <= 1e-10 + 1e-6 * ob.cost_terms.total.abs()
                );
                for (i, qi) in q.iter_mut().enumerate() {
                    *qi =
                        (*qi + oa.joint_velocities[i] * dt).clamp(limits[i].lower, limits[i].upper);
                }
            }
        }
    }
}
