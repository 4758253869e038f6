//! No hidden size cap: a chain of 20 joints (20 decision variables in arm mode) runs
//! every stage of the tick, the acceleration conflict between two collision rows
//! included (`DamperRows::yield_at_conflict`, which scratch arrays of 16 entries once
//! skipped for larger programs). Judged on the command against the acceleration box and
//! on the integrated sphere's gaps to the walls.

mod long_chain_support;

use long_chain_support::{ACCELERATION, GAP, SPEED, controller, gaps};
use nalgebra::{Isometry3, Translation3};
use whole_body_servo::control::SolverKind;

/// A goal beyond the corner: tracking drives the sphere on into it.
fn goal() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(1.0, 0.0, long_chain_support::HEIGHT),
        Default::default(),
    )
}

#[test]
fn two_rows_that_conflict_inside_the_acceleration_box_yield_on_a_twenty_variable_program() {
    for solver in [SolverKind::Dense, SolverKind::Clarabel] {
        let (chain, mut ctl) = controller(solver);
        assert_eq!(ctl.decision_dof(), 20);
        let q = vec![0.0; chain.dof()];
        let dt = ctl.params().dt();
        let out = ctl.tick(&q, &goal(), None).clone();
        assert!(out.status.is_ok(), "{solver:?}: {:?}", out.status);
        assert!(
            out.collision_rows >= 2,
            "{solver:?}: {} rows",
            out.collision_rows
        );
        // Each wall alone could be met within the box by steering sideways; both together
        // need x slower than the box allows (0.35 m/s at 1 m/s² from 0.4 m/s): the rows
        // yield to the command nearest the box, and the solution needs no relaxation.
        let (vx, vy) = (out.joint_velocities[0], out.joint_velocities[1]);
        let c = ACCELERATION * dt;
        assert!(
            (vx - SPEED).abs() <= c + 1e-9 && vy.abs() <= c + 1e-9,
            "{solver:?}: ({vx}, {vy}) outside the acceleration box"
        );
        assert_eq!(
            out.acceleration_relaxation, 0.0,
            "{solver:?}: the rows did not yield at the conflict"
        );
        assert!(!out.acceleration_conflict, "{solver:?}");
        assert!(
            out.collision_rows_yielded > out.collision_rows,
            "{solver:?}: {} rows yielded of {}: the conflict stage did not run",
            out.collision_rows_yielded,
            out.collision_rows
        );
        assert!(out.cost_terms.total.is_finite());
    }
}

#[test]
fn the_sphere_brakes_into_the_corner_within_the_limits_and_stops_clear_of_both_walls() {
    let (chain, mut ctl) = controller(SolverKind::Dense);
    let dt = ctl.params().dt();
    let d_safe = ctl.params().collision_safety_distance;
    let mut q = vec![0.0; chain.dof()];
    let mut prev = [SPEED, 0.0];
    let mut closest = GAP;
    for tick in 0..60 {
        let out = ctl.tick(&q, &goal(), None).clone();
        assert!(out.status.is_ok(), "tick {tick}: {:?}", out.status);
        assert!(!out.acceleration_conflict, "tick {tick}");
        let v = [out.joint_velocities[0], out.joint_velocities[1]];
        for k in 0..2 {
            assert!(
                (v[k] - prev[k]).abs() <= ACCELERATION * dt * (1.0 + 1e-6),
                "tick {tick}: joint {k} {} → {}",
                prev[k],
                v[k]
            );
        }
        prev = v;
        for (qi, vi) in q.iter_mut().zip(&out.joint_velocities) {
            *qi += vi * dt;
        }
        closest = gaps(&q).into_iter().fold(closest, f64::min);
    }
    // At rest at d_safe (within the solver's tolerance): the rows held both walls off.
    assert!(
        closest >= 0.99 * d_safe,
        "the sphere came {closest} m from a wall (d_safe {d_safe} m)"
    );
    assert!(prev[0].abs() < 1e-3, "still moving at {} m/s", prev[0]);
}
