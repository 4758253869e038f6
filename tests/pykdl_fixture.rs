//! Our FK and Jacobian of MBot's controller chain against reference values from
//! PyKDL (the original Python controller's library), stored in
//! `tests/fixtures/pykdl_mbot.json` by `tests/pykdl/gen_mbot_fixture.py`
//! (`scripts/check-pykdl-fixture.sh` checks that the file is what PyKDL gives).

mod kinematics_support;

use kinematics_support::{MBOT_BASE, max_abs_diff};
use serde::Deserialize;
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics, compute_jacobian};
use whole_body_servo::model::RobotConfig;

const TOLERANCE: f64 = 1e-12;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Fixture {
    #[allow(dead_code)] // informative
    generator: String,
    urdf: String,
    root: String,
    tip: String,
    joints: Vec<String>,
    samples: Vec<Sample>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Sample {
    label: String,
    q: Vec<f64>,
    position: [f64; 3],
    /// Row-major.
    rotation: [[f64; 3]; 3],
    /// 6 rows of n values.
    jacobian: [Vec<f64>; 6],
}

fn fixture() -> Fixture {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/pykdl_mbot.json"
    );
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn fk_and_jacobian_match_pykdl() {
    let fixture = fixture();
    assert_eq!(
        (
            fixture.urdf.as_str(),
            fixture.root.as_str(),
            fixture.tip.as_str()
        ),
        (MBOT_BASE.urdf, MBOT_BASE.root, MBOT_BASE.tip)
    );
    let chain = MBOT_BASE.chain();
    assert_eq!(fixture.joints, chain.joint_names().collect::<Vec<_>>());
    assert!(
        fixture.samples.len() >= 50,
        "{} samples",
        fixture.samples.len()
    );
    let mut ws = ChainWorkspace::new(&chain);
    let (mut dp, mut dr, mut dj) = (0.0_f64, 0.0_f64, 0.0_f64);
    for s in &fixture.samples {
        let pose = compute_forward_kinematics(&chain, &mut ws, &s.q).unwrap();
        let sample_dp = max_abs_diff(pose.translation.vector.iter(), &s.position);
        let sample_dr = (0..3)
            .flat_map(|r| (0..3).map(move |c| (r, c)))
            .map(|(r, c)| (pose.rotation.matrix()[(r, c)] - s.rotation[r][c]).abs())
            .fold(0.0, f64::max);
        let (_, jacobian) = compute_jacobian(&chain, &mut ws, &s.q).unwrap();
        let mut sample_dj = 0.0_f64;
        for (r, row) in s.jacobian.iter().enumerate() {
            assert_eq!(row.len(), chain.dof(), "{}: Jacobian row {r}", s.label);
            for (c, &v) in row.iter().enumerate() {
                sample_dj = sample_dj.max((jacobian[(r, c)] - v).abs());
            }
        }
        assert!(
            sample_dp <= TOLERANCE && sample_dr <= TOLERANCE && sample_dj <= TOLERANCE,
            "{}: position {sample_dp:e} m, rotation {sample_dr:e}, Jacobian {sample_dj:e} exceed {TOLERANCE:e}",
            s.label
        );
        dp = dp.max(sample_dp);
        dr = dr.max(sample_dr);
        dj = dj.max(sample_dj);
    }
    eprintln!("pykdl: max |Δp| = {dp:.3e} m, max |ΔR| = {dr:.3e}, max |ΔJ| = {dj:.3e}");
}

#[test]
fn fixture_holds_the_named_configurations() {
    // The zero, candle and pregrasp samples are the ones the experiments start from.
    let fixture = fixture();
    let config =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = config.load_chain().unwrap();
    let find = |label: &str| {
        fixture
            .samples
            .iter()
            .find(|s| s.label == label)
            .unwrap_or_else(|| panic!("no sample '{label}'"))
    };
    assert!(find("zero").q.iter().all(|&v| v == 0.0));
    for name in ["candle", "pregrasp"] {
        assert_eq!(
            find(name).q,
            config.configuration(name, &chain).unwrap(),
            "{name}"
        );
    }
    // Design reference: at q = 0 the end effector is at (0.03878, 0.93911, 0.62790).
    let zero = find("zero").position;
    assert!(
        max_abs_diff(&zero, &[0.03878, 0.93911, 0.62790]) < 1e-5,
        "{zero:?}"
    );
}
