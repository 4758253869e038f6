//! `IkSolver::begin_tracking`: an IK start that follows the pose error the way
//! resolved-rate tracking does (bounded task steps, a joint held at its limit leaving
//! the others to make up its share), used by the posture planner's look-ahead to find
//! where Cartesian tracking would take the arm.

mod common;
use common::*;
use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::kinematics::{IkProgress, IkSettings, IkSolver};

const STEP: f64 = 0.02;

fn settings() -> IkSettings {
    IkSettings {
        max_iterations: 200,
        ..IkSettings::default()
    }
}

/// The tip pose at `q` moved by `dq` (rad per joint).
fn pose_at(chain: &whole_body_servo::model::Chain, q: &[f64], dq: &[f64]) -> Isometry3<f64> {
    let moved: Vec<f64> = q.iter().zip(dq).map(|(a, b)| a + b).collect();
    fk(chain, &moved)
}

#[test]
fn each_iteration_moves_the_tip_by_about_the_step_and_the_start_converges_near_its_seed() {
    let (chain, cfg) = mbot();
    let q0 = cfg.configuration("pregrasp", &chain).unwrap();
    let dq = [0.6, 0.6, -0.6, 0.6, -0.6, -0.6, 0.4];
    let goal = pose_at(&chain, &q0, &dq);
    let distance = (goal.translation.vector - fk(&chain, &q0).translation.vector).norm();
    assert!(distance > 5.0 * STEP, "{distance} m");
    let mut rng = ChaCha8Rng::seed_from_u64(1);

    let mut ik = IkSolver::new(&chain, settings());
    ik.begin_tracking(&q0, STEP, &mut rng);
    let mut before = fk(&chain, &q0);
    let mut progress = IkProgress::Running;
    while progress == IkProgress::Running {
        (progress, _) = ik.resume(&goal, 1);
        let after = fk(&chain, ik.solution());
        let moved = (after.translation.vector - before.translation.vector).norm();
        // The linear step is at most STEP; the arm's curvature adds a little.
        assert!(
            moved <= 1.5 * STEP,
            "iteration {}: {moved} m",
            ik.iterations()
        );
        before = after;
    }
    assert_eq!(progress, IkProgress::Converged);
    assert!(
        ik.iterations() as f64 >= distance / STEP,
        "{} iterations for {distance} m",
        ik.iterations()
    );
    // Tracking from the seed ends at the solution next to it (the arm is redundant: not
    // exactly `dq`, but in its branch, where another branch is a radian or more away).
    let spread = ik
        .solution()
        .iter()
        .zip(q0.iter().zip(&dq))
        .fold(0.0_f64, |m, (a, (b, d))| m.max((a - b - d).abs()));
    assert!(
        spread < 0.3,
        "the solution next to the seed: {spread} rad off"
    );

    // A plain start's first iteration takes the whole Gauss–Newton step (up to the
    // joint step limit), far beyond STEP.
    let mut plain = IkSolver::new(&chain, settings());
    plain.begin(&q0, &mut rng);
    plain.resume(&goal, 1);
    let moved = (fk(&chain, plain.solution()).translation.vector
        - fk(&chain, &q0).translation.vector)
        .norm();
    assert!(moved > 2.0 * STEP, "a plain first step: {moved} m");
}

#[test]
fn a_joint_held_at_its_limit_leaves_the_others_to_reach_the_goal() {
    let (chain, cfg) = mbot();
    let limits = chain.position_limits();
    let mut q0 = cfg.configuration("pregrasp", &chain).unwrap();
    q0[0] = limits[0].upper;
    // A goal the other six joints reach with joint 0 where it is, and toward which
    // the unconstrained step would raise joint 0 beyond its limit.
    let goal = pose_at(&chain, &q0, &[0.0, 0.3, -0.3, 0.3, -0.3, -0.3, 0.2]);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut ik = IkSolver::new(&chain, settings());
    ik.begin_tracking(&q0, STEP, &mut rng);
    let (progress, _) = ik.resume(&goal, usize::MAX);
    assert_eq!(
        progress,
        IkProgress::Converged,
        "the other six joints reach it"
    );
    let q = ik.solution();
    assert_eq!(
        q[0], limits[0].upper,
        "joint 0 pushed against its limit and held"
    );
    for (k, (v, l)) in q.iter().zip(&limits).enumerate() {
        assert!(*v >= l.lower && *v <= l.upper, "joint {k}: {v}");
    }
    // With its column left out the others take its share at once: 15 iterations here
    // (clamping it after each step instead, as a plain start does, takes 40).
    assert!(ik.iterations() <= 20, "{} iterations", ik.iterations());
}
