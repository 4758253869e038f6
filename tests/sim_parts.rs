//! The simulator's parts: base integration, clamping and backlash, goal sampling,
//! IK reachability, line-of-sight geometry and the detector timeline.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{ControlParams, Mode};
use whole_body_servo::kinematics::{
    ChainWorkspace, IkSettings, IkSolver, compute_forward_kinematics,
};
use whole_body_servo::model::{BaseKind, PositionLimits, RobotConfig};
use whole_body_servo::servo::goal_filter::GoalFilterKind;
use whole_body_servo::sim::camera::{in_field_of_view, line_of_sight_blocked, segment_distance};
use whole_body_servo::sim::faults::{Occlusion, PerceptionFaults};
use whole_body_servo::sim::goal_sampling::{GoalBox, OrientationRule, uniform_rotation};
use whole_body_servo::sim::marker_tracker::MarkerTracker;
use whole_body_servo::sim::{
    BasePose, EeSource, Faults, SimError, SimRobot, SuccessJudge, TrialSpec, pose_distance,
    run_trial, wrap_angle,
};

fn mbot() -> (RobotConfig, whole_body_servo::model::Chain) {
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    (cfg, chain)
}

#[test]
fn base_integration_is_exact_for_a_constant_twist() {
    // One big step equals many small ones (the arc is integrated exactly).
    let twist = [0.4, -0.2, 0.9];
    let mut one = BasePose {
        x: 0.3,
        y: -0.1,
        theta: 2.5,
    };
    let mut many = one;
    one.integrate(twist, 2.0);
    for _ in 0..20000 {
        many.integrate(twist, 1e-4);
    }
    assert!(
        (one.x - many.x).abs() < 1e-6 && (one.y - many.y).abs() < 1e-6,
        "{one:?} {many:?}"
    );
    assert!(wrap_angle(one.theta - many.theta).abs() < 1e-9);
    // A full turn in place comes back.
    let mut spin = BasePose::default();
    spin.integrate([0.0, 0.0, std::f64::consts::TAU], 1.0);
    assert!(spin.x.abs() < 1e-12 && spin.y.abs() < 1e-12 && wrap_angle(spin.theta).abs() < 1e-9);
    // Pure forward motion along the heading.
    let mut fwd = BasePose {
        x: 0.0,
        y: 0.0,
        theta: std::f64::consts::FRAC_PI_2,
    };
    fwd.integrate([1.0, 0.0, 0.0], 0.5);
    assert!(fwd.x.abs() < 1e-12 && (fwd.y - 0.5).abs() < 1e-12);
}

#[test]
fn joints_are_clamped_and_bad_commands_ignored() {
    let limits = vec![
        PositionLimits {
            lower: -1.0,
            upper: 1.0
        };
        2
    ];
    let mut r = SimRobot::new(limits, BaseKind::Differential, &[0.9, 5.0], 0.0).unwrap();
    assert_eq!(r.joint_positions(), &[0.9, 1.0]);
    r.apply(&[1.0, f64::NAN], [1.0, 1.0, f64::INFINITY], 1.0);
    assert_eq!(r.joint_positions(), &[1.0, 1.0]);
    assert_eq!(r.joint_at_limit(1e-9), Some(0));
    // Differential base: the lateral command is not executed.
    let b = r.base();
    assert!((b.x - 1.0).abs() < 1e-12 && b.y == 0.0 && b.theta == 0.0);
}

#[test]
fn backlash_delays_the_output_after_a_reversal() {
    let limits = vec![PositionLimits {
        lower: -3.0,
        upper: 3.0,
    }];
    let mut r = SimRobot::new(limits, BaseKind::None, &[0.0], 0.02).unwrap();
    r.apply(&[1.0], [0.0; 3], 0.1); // motor 0.1, output lags by half the band
    assert!((r.encoder_positions()[0] - 0.1).abs() < 1e-12);
    assert!((r.joint_positions()[0] - 0.09).abs() < 1e-12);
    r.apply(&[-0.1], [0.0; 3], 0.1); // reversal by 0.01 < band: output stays
    assert!((r.joint_positions()[0] - 0.09).abs() < 1e-12);
    r.apply(&[-1.0], [0.0; 3], 0.1);
    assert!((r.joint_positions()[0] - (-0.01 + 0.01)).abs() < 1e-12);
}

#[test]
fn goals_fall_in_their_box_and_orientations_follow_the_rule() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let b = GoalBox {
        x: [0.35, 0.6],
        y: [-0.4, 0.4],
        z: [0.3, 0.65],
    };
    for _ in 0..1000 {
        assert!(b.contains(&b.sample(&mut rng)));
    }
    // Uniform rotations: the rotated x axis averages to zero and covers both hemispheres.
    let n = 20000;
    let mean: Vector3<f64> = (0..n)
        .map(|_| uniform_rotation(&mut rng) * Vector3::x())
        .sum::<Vector3<f64>>()
        / n as f64;
    assert!(mean.norm() < 0.03, "{mean}");
    // Realistic: within 90° of yaw and 3° of pitch of the nominal, roll 0.
    let nominal = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.1);
    let rule = OrientationRule::paper_realistic(nominal);
    for _ in 0..1000 {
        let q = rule.sample(&mut rng);
        let (r, p, y) = (q * nominal.inverse()).euler_angles();
        assert!(
            r.abs() < 1e-9
                && p.abs() <= 3.0f64.to_radians() + 1e-9
                && y.abs() <= std::f64::consts::FRAC_PI_2 + 1e-9
        );
    }
    assert_eq!(OrientationRule::Fixed(nominal).sample(&mut rng), nominal);
}

#[test]
fn ik_finds_reachable_goals_and_rejects_unreachable_ones() {
    let (cfg, chain) = mbot();
    let start = cfg.configuration("candle", &chain).unwrap();
    let mut ik = IkSolver::new(&chain, IkSettings::default());
    let mut ws = ChainWorkspace::new(&chain);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let limits = chain.position_limits();
    let mut found = 0;
    for _ in 0..20 {
        let q: Vec<f64> = limits
            .iter()
            .map(|l| rng.random_range(l.lower..l.upper))
            .collect();
        let p = compute_forward_kinematics(&chain, &mut ws, &q).unwrap();
        let goal = Isometry3::from_parts(
            p.translation,
            UnitQuaternion::from_rotation_matrix(&p.rotation),
        );
        if let Some(sol) = ik.solve(&goal, &start, &mut rng) {
            found += 1;
            assert!(sol.iter().zip(&limits).all(|(q, l)| l.contains(*q)));
            let p = compute_forward_kinematics(&chain, &mut ws, &sol).unwrap();
            let reached = Isometry3::from_parts(
                p.translation,
                UnitQuaternion::from_rotation_matrix(&p.rotation),
            );
            let (dp, dr) = pose_distance(&goal, &reached);
            assert!(dp < 1e-3 && dr < 5e-3);
        }
    }
    assert!(
        found >= 18,
        "IK solved only {found}/20 poses that FK produced"
    );
    let far = Isometry3::from_parts(Translation3::new(2.0, 0.0, 0.5), UnitQuaternion::identity());
    assert!(ik.solve(&far, &start, &mut rng).is_none());
}

#[test]
fn segment_distance_matches_dense_sampling() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut v = || {
        Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
    };
    for _ in 0..200 {
        let (a, b, c, d) = (v(), v(), v(), v());
        let exact = segment_distance(&a, &b, &c, &d);
        let mut brute = f64::INFINITY;
        for i in 0..=200 {
            for j in 0..=200 {
                let p = a + (b - a) * (i as f64 / 200.0);
                let q = c + (d - c) * (j as f64 / 200.0);
                brute = brute.min((p - q).norm());
            }
        }
        assert!(
            exact <= brute + 1e-12 && brute - exact < 0.02,
            "{exact} vs {brute}"
        );
    }
    // Degenerate segments are points.
    let o = Vector3::zeros();
    assert!((segment_distance(&o, &o, &Vector3::x(), &Vector3::x()) - 1.0).abs() < 1e-12);
}

#[test]
fn line_of_sight_and_field_of_view() {
    let eye = Vector3::new(0.0, 0.0, 1.0);
    let target = Vector3::new(1.0, 0.0, 0.0);
    let across = [Vector3::new(0.5, -0.5, 0.5), Vector3::new(0.5, 0.5, 0.5)];
    assert!(line_of_sight_blocked(&eye, &target, &across, 0.02, 0.0));
    let beside = [Vector3::new(0.5, 0.2, 0.5), Vector3::new(0.5, 0.5, 0.5)];
    assert!(!line_of_sight_blocked(&eye, &target, &beside, 0.02, 0.0));
    // Optical frame: z forward.
    let fov = Some([1.0, 0.8]);
    assert!(in_field_of_view(&Vector3::new(0.1, 0.1, 1.0), fov));
    assert!(!in_field_of_view(&Vector3::new(0.0, 0.0, -1.0), fov));
    assert!(!in_field_of_view(&Vector3::new(0.6, 0.0, 1.0), fov));
    assert!(in_field_of_view(&Vector3::new(0.0, 0.0, -1.0), None));
}

#[test]
fn detector_timeline_has_rate_latency_and_dropouts() {
    let faults = PerceptionFaults {
        detection_rate: 10.0,
        latency: 0.25,
        ..Default::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut tr: MarkerTracker = MarkerTracker::new(faults);
    let dt = 0.01;
    let mut detections = 0;
    for k in 0..100 {
        let t = k as f64 * dt;
        if tr.due(t, &mut rng) {
            detections += 1;
            tr.record(t, Isometry3::translation(t, 0.0, 0.0));
        }
        if let Some(d) = tr.latest(t) {
            assert!(t - d.stamp >= 0.25 - 1e-9, "delivered early at {t}: {d:?}");
            assert_eq!(d.pose.translation.x, d.stamp);
        } else {
            assert!(t < 0.25 + 1e-9);
        }
    }
    assert_eq!(detections, 10);

    let dropout = PerceptionFaults {
        occlusion: Occlusion::Dropout {
            mean_visible: 1.0,
            mean_hidden: 0.5,
        },
        ..Default::default()
    };
    let mut tr: MarkerTracker = MarkerTracker::new(dropout);
    let visible = (0..100_000)
        .filter(|k| tr.dropout_allows(*k as f64 * 0.01, &mut rng))
        .count();
    let share = visible as f64 / 100_000.0;
    assert!((share - 2.0 / 3.0).abs() < 0.05, "visible share {share}");
}

#[test]
fn a_start_configuration_that_does_not_fit_the_chain_is_an_error() {
    // Regression: a short start made `SimRobot` index past it (a panic in
    // `run_trial`); it is now an error naming the lengths, and so is a NaN start.
    let (cfg, chain) = mbot();
    let start = cfg.configuration("candle", &chain).unwrap();
    let spec = |start: Vec<f64>| TrialSpec {
        start,
        passive_start: Vec::new(),
        goal: Isometry3::translation(0.5, 0.0, 0.8),
        goal_velocity: Vector3::zeros(),
        params: ControlParams::default_for(&chain, Mode::Arm, BaseKind::None),
        faults: Faults::default(),
        ee_source: EeSource::Fk,
        goal_hold_timeout: 1.0,
        success_hold_time: 0.3,
        success_at_rest: true,
        goal_filter: GoalFilterKind::Latest,
        gaze: false,
        follow_time: None,
        seed: 1,
        record_trace: false,
        obstacles: Vec::new(),
        judge: SuccessJudge::Truth,
    };
    let short = start[..2].to_vec();
    let e = run_trial(&chain, None, &spec(short)).unwrap_err();
    assert_eq!(
        e,
        SimError::StartLength {
            given: 2,
            required: chain.dof()
        }
    );
    assert!(e.to_string().contains("2 joint positions given"), "{e}");
    let mut nan = start.clone();
    nan[3] = f64::NAN;
    let e = run_trial(&chain, None, &spec(nan)).unwrap_err();
    assert!(
        e.to_string().contains("joint 3") && e.to_string().contains("NaN"),
        "{e}"
    );
    // The fitting start runs.
    let r = run_trial(&chain, None, &spec(start)).unwrap();
    assert!(r.ticks > 0, "{r:?}");
    // `SimRobot` itself, including limits `f64::clamp` would panic on.
    let limits = vec![PositionLimits {
        lower: 1.0,
        upper: -1.0,
    }];
    let e = SimRobot::new(limits, BaseKind::None, &[0.0], 0.0).unwrap_err();
    assert!(matches!(e, SimError::InvalidLimits { index: 0, .. }), "{e}");
}
