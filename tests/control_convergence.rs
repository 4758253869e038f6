//! Closed-loop convergence with config/mbot.yaml's defaults: an ideal kinematic model
//! (q += q̇Δt clamped, base pose integrated, goal re-expressed in the moving base frame)
//! reaches random goals of the paper's volumes within 0.01 m / 0.05 rad.
#![allow(clippy::needless_range_loop)] // index loops over joints read like the maths

mod common;
use common::*;
use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::Mode;

/// 120 s of simulated time at the configured rate.
fn max_ticks(rate: f64) -> usize {
    (120.0 * rate) as usize
}

#[test]
fn arm_reaches_random_reachable_goals_in_front_and_side_boxes() {
    let (mut ctl, cfg) = controller(Mode::Arm);
    let chain = ctl.chain().clone();
    let ticks = max_ticks(ctl.params().rate);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let (mut reached, mut total) = (0, 0);
    for (b, start) in [
        (FRONT_BOX, "candle"),
        (SIDE_BOX, "candle"),
        (FRONT_BOX, "pregrasp"),
    ] {
        let q0 = cfg.configuration(start, &chain).unwrap();
        for _ in 0..8 {
            // Reachable by construction: FK of a random configuration inside the limits.
            let goal = reachable_goal(&chain, &mut rng, b);
            let run = run_closed_loop(&mut ctl, &q0, &goal, ticks, |_, out| {
                assert!(out.status.is_ok(), "{:?}", out.status);
                assert_eq!(out.base_velocity, [0.0; 3]);
            });
            total += 1;
            reached += usize::from(run.reached);
        }
    }
    println!("arm: {reached}/{total} random reachable goals (random orientations) reached");
    assert!(
        reached * 100 >= 95 * total,
        "only {reached}/{total} reached"
    );
}

#[test]
fn arm_and_base_reach_far_goals_with_realistic_orientations() {
    let (mut ctl, cfg) = controller(Mode::ArmBase);
    let chain = ctl.chain().clone();
    let ticks = max_ticks(ctl.params().rate);
    let nominal = fk(&chain, &cfg.configuration("pregrasp", &chain).unwrap()).rotation;
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    let (mut reached, mut total) = (0, 0);
    for (b, start) in [(BASE_FRONT_BOX, "pregrasp"), (BASE_SIDE_BOX, "candle")] {
        let q0 = cfg.configuration(start, &chain).unwrap();
        for _ in 0..8 {
            let p = random_in_box(&mut rng, b);
            let goal = Isometry3::from_parts(p.into(), realistic_orientation(&nominal, &mut rng));
            let run = run_closed_loop(&mut ctl, &q0, &goal, ticks, |_, out| {
                assert!(out.status.is_ok(), "{:?}", out.status);
            });
            assert!(run.max_base_speed > 0.01, "the base must move for {p:?}");
            total += 1;
            reached += usize::from(run.reached);
        }
    }
    println!("arm+base: {reached}/{total} far goals reached");
    assert!(
        reached * 100 >= 90 * total,
        "only {reached}/{total} reached"
    );
}
