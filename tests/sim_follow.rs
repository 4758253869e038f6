//! The moving-object rows (`real-follow-*`): the object's motion, the node's follow
//! mode in a trial (reach, then keep servoing for the follow time) and the following
//! error in the summary.

mod sim_support;

use sim_support::{CONFIG, ROBOT, idealise, scenario};
use whole_body_servo::sim::experiment::{ExperimentSetup, RunOptions, run_experiment, trial_spec};
use whole_body_servo::sim::scenario::{FOLLOW_TIME, Scenario};

/// `name` on the ideal simulator ([`idealise`]).
fn ideal(name: &str) -> Scenario {
    let mut s = scenario(name);
    idealise(&mut s.faults, &mut s.ee_source, &mut s.gaze);
    s
}

fn options(trials: usize) -> RunOptions {
    RunOptions {
        trials: Some(trials),
        seed: 3,
        traced_trials: 0,
    }
}

#[test]
fn the_object_slides_across_in_front_at_the_rows_speed() {
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    let mut sides = [0, 0];
    for (name, speed) in [
        ("real-follow-2", 0.02),
        ("real-follow-5", 0.05),
        ("real-follow-10", 0.10),
    ] {
        let s = scenario(name);
        assert_eq!(s.object_speed, speed);
        assert_eq!(s.follow_time, Some(FOLLOW_TIME));
        for i in 0..20 {
            let spec = trial_spec(&setup, &s, i, &options(20)).unwrap();
            let v = spec.goal_velocity;
            assert!((v.norm() - speed).abs() < 1e-12, "{name} {i}: {v}");
            assert_eq!(v.z, 0.0, "horizontal");
            // Within 30° of the base's ±y axis.
            let off_axis = (v.x.abs() / v.norm()).asin().to_degrees();
            assert!(off_axis <= 30.0 + 1e-9, "{name} {i}: {off_axis}° off ±y");
            sides[usize::from(v.y > 0.0)] += 1;
            assert_eq!(spec.follow_time, Some(FOLLOW_TIME));
        }
    }
    assert!(sides[0] > 10 && sides[1] > 10, "both ways: {sides:?}");
    // A still row's object does not move.
    let still = trial_spec(&setup, &scenario("real-base-front"), 0, &options(1)).unwrap();
    assert_eq!(still.goal_velocity.norm(), 0.0);
    assert_eq!(still.follow_time, None);
}

#[test]
fn an_exactly_seen_moving_object_is_reached_and_followed_closely() {
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    let dt = 1.0 / setup.params.rate;
    let follow = ideal("real-follow-5");
    let mut stop_at_goal = follow.clone();
    stop_at_goal.follow_time = None;
    let out = run_experiment(&setup, &[follow, stop_at_goal], &options(4), &|| {}).unwrap();
    let (followed, stopped) = (&out[0], &out[1]);
    let follow_ticks = (FOLLOW_TIME / dt).round() as usize;
    for (r, s) in followed.results.iter().zip(&stopped.results) {
        assert!(r.success && s.success, "{r:?}\n{s:?}");
        // The follow mode outlives the reach by the follow time, every tick measured.
        assert_eq!(r.following_errors.len(), follow_ticks, "{r:?}");
        assert!(
            (r.time - s.time - FOLLOW_TIME).abs() <= 2.0 * dt,
            "followed until {} s, reached at {} s",
            r.time,
            s.time
        );
        assert!(s.following_errors.is_empty());
        // The arm stays on the moving goal, within the reach tolerance and well inside
        // it on average (the object moves 5 cm/s, 2.5 mm per tick). Regression: with the
        // goal's motion taken for a stall, the IK posture planner pulled the arm toward
        // plans made for where the object had been — 27 cm away in trial 2.
        let max = r.following_errors.iter().copied().fold(0.0, f64::max);

        assert!(max <= followed.scenario.position_tolerance, "max {max} m");
    }
    let e = followed.summary.following_error_m.expect("following error");
    assert_eq!(e.ticks, 4 * follow_ticks);
    assert!(
        e.rms > 0.0 && e.rms <= e.p95.max(e.rms) && e.p95 <= e.max,
        "{e:?}"
    );
    assert!(e.rms < 0.015, "RMS following error {} m", e.rms);
    assert!(stopped.summary.following_error_m.is_none());
}

#[test]
fn the_summary_reports_the_following_error_of_every_followed_tick() {
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    let out = run_experiment(&setup, &[scenario("real-follow-2")], &options(4), &|| {}).unwrap();
    let o = &out[0];
    let all: Vec<f64> = o
        .results
        .iter()
        .flat_map(|r| r.following_errors.iter().copied())
        .collect();
    let e = o
        .summary
        .following_error_m
        .expect("a trial reached its object");
    assert_eq!(e.ticks, all.len());
    let rms = (all.iter().map(|x| x * x).sum::<f64>() / all.len() as f64).sqrt();
    assert!((e.rms - rms).abs() < 1e-12);
    assert_eq!(e.max, all.iter().copied().fold(0.0, f64::max));
    assert_eq!(o.summary.object_speed_m_s, 0.02);
    // In the JSON.
    let json = serde_json::to_value(&o.summary).unwrap();
    assert_eq!(json["following_error_m"]["ticks"], all.len());
}
