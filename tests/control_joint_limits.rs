//! The joint-limit barrier: joints never leave their limits in long closed loops started
//! near the limits, velocity bounds are never exceeded, and a joint already outside its
//! limits (bad encoder) is driven back without solver failure.
#![allow(clippy::needless_range_loop)] // index loops over joints read like the maths

mod common;
use common::*;
use nalgebra::{Isometry3, Translation3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::Mode;

#[test]
fn joints_stay_inside_limits_and_bounds_hold_over_thousands_of_ticks() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for mode in [Mode::Arm, Mode::ArmBase] {
        let (mut ctl, _) = controller(mode);
        let chain = ctl.chain().clone();
        let limits = chain.position_limits();
        let dt = ctl.params().dt();
        let p = ctl.params().clone();
        let mut ticks = 0;
        for _ in 0..6 {
            // Start within 0.02 rad of a limit on every joint.
            let mut q: Vec<f64> = limits
                .iter()
                .map(|l| {
                    if rng.random_bool(0.5) {
                        l.lower + rng.random_range(0.0..0.02)
                    } else {
                        l.upper - rng.random_range(0.0..0.02)
                    }
                })
                .collect();
            // Goals that pull towards (and past) the limits: FK of configurations beyond them.
            let q_far: Vec<f64> = q
                .iter()
                .zip(&limits)
                .map(|(qi, l)| {
                    if *qi < 0.5 * (l.lower + l.upper) {
                        l.lower - 0.3
                    } else {
                        l.upper + 0.3
                    }
                })
                .collect();
            let goal = fk(&chain, &q_far);
            for _ in 0..500 {
                let out = ctl.tick(&q, &goal, None);
                assert!(
                    out.status.is_ok(),
                    "{:?} after {} iterations, {:?}; q {q:?}",
                    out.status,
                    out.iterations,
                    out.tick_time
                );
                for i in 0..chain.dof() {
                    let v = out.joint_velocities[i];
                    assert!(
                        v >= p.joint_velocity_min[i] && v <= p.joint_velocity_max[i],
                        "joint {i} velocity {v}"
                    );
                    let next = q[i] + v * dt; // no clamping: the command itself keeps inside
                    assert!(
                        next > limits[i].lower && next < limits[i].upper,
                        "joint {i} leaves its limits: {next}"
                    );
                    q[i] = next;
                }
                for k in 0..3 {
                    assert!(
                        out.base_velocity[k] >= p.base_velocity_min[k]
                            && out.base_velocity[k] <= p.base_velocity_max[k]
                    );
                }
                ticks += 1;
            }
        }
        assert_eq!(ticks, 3000);
    }
}

#[test]
fn a_joint_outside_its_limits_is_driven_back() {
    let (mut ctl, cfg) = controller(Mode::Arm);
    let chain = ctl.chain().clone();
    let limits = chain.position_limits();
    let dt = ctl.params().dt();
    let mut q = cfg.configuration("pregrasp", &chain).unwrap();
    let goal = fk(&chain, &q);
    // Bad encoder: joint 1 reads 0.05 rad below its lower limit, joint 4 0.2 above its upper one.
    q[1] = limits[1].lower - 0.05;
    q[4] = limits[4].upper + 0.2;
    let mut moved_back = false;
    for _ in 0..200 {
        let out = ctl.tick(&q, &goal, None);
        assert!(out.status.is_ok(), "{:?}", out.status);
        if q[1] < limits[1].lower {
            assert!(out.joint_velocities[1] >= 0.0);
        }
        if q[4] > limits[4].upper {
            assert!(out.joint_velocities[4] <= 0.0);
        }
        for (qi, v) in q.iter_mut().zip(&out.joint_velocities) {
            *qi += v * dt;
        }
        if limits[1].contains(q[1]) && limits[4].contains(q[4]) {
            moved_back = true;
            break;
        }
    }
    assert!(moved_back, "joints not back inside: {q:?}");
}

#[test]
fn goal_far_outside_the_feasible_set_keeps_command_bounded() {
    let (mut ctl, cfg) = controller(Mode::Arm);
    let chain = ctl.chain().clone();
    let q0 = cfg.configuration("candle", &chain).unwrap();
    let goal = Isometry3::from_parts(Translation3::new(0.0, -0.2, 0.1), Default::default()); // inside the robot
    let limits = chain.position_limits();
    let dt = ctl.params().dt();
    let run = run_closed_loop(&mut ctl, &q0, &goal, 600, |q, out| {
        assert!(out.status.is_ok());
        for (i, qi) in q.iter().enumerate() {
            // The loop clamps the state to the limits: judge the command before that.
            let next = qi + out.joint_velocities[i] * dt;
            assert!(
                limits[i].contains(next),
                "joint {i} commanded to {next}, outside its limits"
            );
            assert!(out.joint_velocities[i].abs() <= 1.0);
        }
    });
    assert_eq!(run.failures, 0);
}
