//! Whole-body IK (arm joints + planar base displacement): solutions reach the goal
//! through FK composed with the base pose, stay in the joint limits, use only the
//! base motions allowed, and unreachable goals are rejected.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::kinematics::{
    BaseMotion, ChainWorkspace, IkSettings, IkSolver, WholeBodyIk, compute_forward_kinematics,
    planar_pose,
};
use whole_body_servo::model::{Chain, RobotConfig};
use whole_body_servo::sim::pose_distance;

fn mbot() -> (RobotConfig, Chain) {
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    (cfg, chain)
}

fn tip(chain: &Chain, ws: &mut ChainWorkspace, q: &[f64]) -> Isometry3<f64> {
    let p = compute_forward_kinematics(chain, ws, q).unwrap();
    Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

/// Goals that FK puts at a random configuration, seen from a base moved by up to
/// ±1.5 m and ±π: reachable by the whole body, mostly not by the arm alone.
fn displaced_goals(chain: &Chain, rng: &mut ChaCha8Rng, count: usize) -> Vec<Isometry3<f64>> {
    let mut ws = ChainWorkspace::new(chain);
    let limits = chain.position_limits();
    (0..count)
        .map(|_| {
            let q: Vec<f64> = limits
                .iter()
                .map(|l| rng.random_range(l.lower..l.upper))
                .collect();
            let base = planar_pose([
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(-3.1..3.1),
            ]);
            base * tip(chain, &mut ws, &q)
        })
        .collect()
}

#[test]
fn planar_solutions_reach_displaced_goals_within_the_limits() {
    let (cfg, chain) = mbot();
    let start = cfg.configuration("pregrasp", &chain).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let goals = displaced_goals(&chain, &mut rng, 20);
    let mut ik = WholeBodyIk::new(&chain, IkSettings::default(), BaseMotion::Planar);
    let mut arm_only = IkSolver::new(&chain, IkSettings::default());
    let mut ws = ChainWorkspace::new(&chain);
    let limits = chain.position_limits();
    let (mut found, mut arm_found) = (0, 0);
    for goal in &goals {
        if arm_only.solve(goal, &start, &mut rng).is_some() {
            arm_found += 1;
        }
        let Some(sol) = ik.solve(goal, &start, &mut rng) else {
            continue;
        };
        found += 1;
        assert!(sol.q.iter().zip(&limits).all(|(q, l)| l.contains(*q)));
        let reached = sol.base_pose() * tip(&chain, &mut ws, &sol.q);
        let (dp, dr) = pose_distance(goal, &reached);
        assert!(dp < 1e-3 && dr < 5e-3, "{dp} m, {dr} rad");
    }
    assert!(found >= 18, "whole-body IK solved {found}/20");
    assert!(
        arm_found < found,
        "the goals should need the base: arm alone {arm_found}, whole body {found}"
    );
}

#[test]
fn a_differential_base_only_drives_straight_ahead() {
    let (cfg, chain) = mbot();
    let start = cfg.configuration("pregrasp", &chain).unwrap();
    let mut ws = ChainWorkspace::new(&chain);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut ik = WholeBodyIk::new(&chain, IkSettings::default(), BaseMotion::Forward);
    // The pregrasp pose moved 1.2 m ahead and 0.8 m back: straight-line reachable.
    let here = tip(&chain, &mut ws, &start);
    for dx in [1.2, -0.8] {
        let goal =
            Isometry3::from_parts(Translation3::new(dx, 0.0, 0.0), UnitQuaternion::identity())
                * here;
        let sol = ik
            .solve(&goal, &start, &mut rng)
            .expect("straight-line goal");
        assert_eq!((sol.base[1], sol.base[2]), (0.0, 0.0));
        assert!((sol.base[0] - dx).abs() < 0.5, "{:?}", sol.base);
        let reached = sol.base_pose() * tip(&chain, &mut ws, &sol.q);
        let (dp, dr) = pose_distance(&goal, &reached);
        assert!(dp < 1e-3 && dr < 5e-3, "{dp} m, {dr} rad");
    }
}

#[test]
fn goals_out_of_any_reach_are_rejected() {
    let (cfg, chain) = mbot();
    let start = cfg.configuration("candle", &chain).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let settings = IkSettings {
        starts: 4,
        ..IkSettings::default()
    };
    // 3 m above the floor: no base motion in the plane brings it within the arm's reach.
    let high = Isometry3::translation(1.0, 0.5, 3.0);
    let mut planar = WholeBodyIk::new(&chain, settings, BaseMotion::Planar);
    assert!(planar.solve(&high, &start, &mut rng).is_none());
    // Beside the base, 2 m to the left: a differential base cannot drive sideways.
    let mut ws = ChainWorkspace::new(&chain);
    let beside = Isometry3::from_parts(
        Translation3::from(Vector3::new(0.0, 2.0, 0.0)),
        UnitQuaternion::identity(),
    ) * tip(&chain, &mut ws, &start);
    let mut forward = WholeBodyIk::new(&chain, settings, BaseMotion::Forward);
    assert!(forward.solve(&beside, &start, &mut rng).is_none());
    assert!(planar.solve(&beside, &start, &mut rng).is_some());
}

#[test]
fn non_finite_goals_give_no_solution() {
    let (cfg, chain) = mbot();
    let start = cfg.configuration("candle", &chain).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut ik = WholeBodyIk::new(&chain, IkSettings::default(), BaseMotion::Planar);
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.5);
    assert!(ik.solve(&nan, &start, &mut rng).is_none());
}
