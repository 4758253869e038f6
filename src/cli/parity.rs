//! `whole_body_servo parity` (feature `kdl`): FK and Jacobians against orocos KDL
//! on seeded random configurations of one chain.

use std::f64::consts::PI;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use kdl_shim::KdlChain;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::kinematics::{ChainWorkspace, compute_jacobian};
use whole_body_servo::model::{Chain, RobotModel};

use super::UsageError;

/// What `parity --help` shows after the options.
const AFTER_HELP: &str = "\
Builds the chain ROOT -> TIP twice, with this crate's URDF code and with
kdl_parser + orocos KDL, and evaluates FK (ChainFkSolverPos_recursive) and the
Jacobian (ChainJntToJacSolver) at N configurations: the first half uniformly
inside the joint limits, the second half with every joint outside them (by up
to half the range beyond either limit; continuous joints in [-pi, pi], then
[-2pi, 2pi]).

Output: one `key value` line each for chain, joints, samples, seed,
max_position_diff_m, max_rotation_diff, max_jacobian_diff, tolerance and
result (PASS or FAIL); with --json one JSON object with the same keys.

Exit code: 0 when the three maxima are within the tolerance, 1 when one
exceeds it, 2 for a bad URDF file, an unknown link or a bad argument.";

/// Arguments of `parity` (see [`AFTER_HELP`]).
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub(crate) struct Args {
    /// URDF file of the robot.
    #[arg(long)]
    urdf: PathBuf,
    /// Root link of the chain (the frame results are compared in).
    #[arg(long)]
    root: String,
    /// Tip link of the chain.
    #[arg(long)]
    tip: String,
    /// Number of random configurations (half inside, half outside the limits).
    #[arg(long, default_value_t = 1000)]
    samples: usize,
    /// Seed of the random configurations (ChaCha8).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Largest allowed absolute difference (m for positions; unitless for
    /// rotation-matrix entries; m/rad and rad/rad for Jacobian entries).
    #[arg(long, default_value = "1e-12")]
    tolerance: f64,
    /// Print one JSON object instead of `key value` lines.
    #[arg(long)]
    json: bool,
}

/// Largest differences found.
#[derive(Debug, Default)]
struct Maxima {
    position: f64,
    rotation: f64,
    jacobian: f64,
}

pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.samples == 0 {
        bail!(UsageError("--samples must be at least 1".into()));
    }
    if args.tolerance.is_nan() || args.tolerance < 0.0 {
        bail!(UsageError(format!(
            "--tolerance must be a non-negative number, got {}",
            args.tolerance
        )));
    }
    let text = std::fs::read_to_string(&args.urdf)
        .map_err(|e| UsageError(format!("cannot read {}: {e}", args.urdf.display())))?;
    let model = RobotModel::from_urdf_str(&text)
        .map_err(|e| UsageError(format!("{}: {e}", args.urdf.display())))?;
    let chain = model
        .chain(&args.root, &args.tip)
        .map_err(|e| UsageError(format!("{}: {e}", args.urdf.display())))?;
    let mut kdl = KdlChain::from_urdf_str(&text, &args.root, &args.tip)
        .map_err(|e| UsageError(format!("{}: {e}", args.urdf.display())))?;
    let ours: Vec<&str> = chain.joint_names().collect();
    if kdl.joint_names() != ours.as_slice() {
        bail!(
            "KDL and whole_body_servo disagree on the movable joints of {} → {}: KDL {:?}, ours {:?}",
            args.root,
            args.tip,
            kdl.joint_names(),
            ours
        );
    }

    let maxima = compare(&chain, &mut kdl, args.samples, args.seed)?;
    let pass = maxima.position <= args.tolerance
        && maxima.rotation <= args.tolerance
        && maxima.jacobian <= args.tolerance;
    let result = if pass { "PASS" } else { "FAIL" };
    if args.json {
        let out = serde_json::json!({
            "chain": format!("{} -> {}", args.root, args.tip),
            "joints": ours,
            "samples": args.samples,
            "seed": args.seed,
            "max_position_diff_m": maxima.position,
            "max_rotation_diff": maxima.rotation,
            "max_jacobian_diff": maxima.jacobian,
            "tolerance": args.tolerance,
            "result": result,
        });
        println!("{out}");
    } else {
        println!("chain {} -> {}", args.root, args.tip);
        println!("joints {}", ours.join(","));
        println!("samples {}", args.samples);
        println!("seed {}", args.seed);
        println!("max_position_diff_m {:e}", maxima.position);
        println!("max_rotation_diff {:e}", maxima.rotation);
        println!("max_jacobian_diff {:e}", maxima.jacobian);
        println!("tolerance {:e}", args.tolerance);
        println!("result {result}");
    }
    Ok(if pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn compare(chain: &Chain, kdl: &mut KdlChain, samples: usize, seed: u64) -> anyhow::Result<Maxima> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut ws = ChainWorkspace::new(chain);
    let mut q = vec![0.0; chain.dof()];
    let mut kdl_jacobian = vec![0.0; 6 * chain.dof()];
    let mut maxima = Maxima::default();
    for k in 0..samples {
        fill_configuration(chain, &mut rng, k < samples / 2, &mut q);
        let kdl_pose = kdl
            .forward_kinematics(&q)
            .context("KDL forward kinematics")?;
        kdl.jacobian_into(&q, &mut kdl_jacobian)
            .context("KDL Jacobian")?;
        let (pose, jacobian) = compute_jacobian(chain, &mut ws, &q).context("Rust Jacobian")?;
        for r in 0..3 {
            maxima.position = maxima
                .position
                .max((pose.translation.vector[r] - kdl_pose.position[r]).abs());
            for c in 0..3 {
                maxima.rotation = maxima
                    .rotation
                    .max((pose.rotation.matrix()[(r, c)] - kdl_pose.rotation[r][c]).abs());
            }
        }
        // Both column-major, 6 × dof.
        for (a, b) in jacobian.as_slice().iter().zip(&kdl_jacobian) {
            maxima.jacobian = maxima.jacobian.max((a - b).abs());
        }
    }
    Ok(maxima)
}

/// One configuration: uniform inside the limits, or every joint outside them
/// by up to half the range (continuous joints: [−π, π] or [−2π, 2π]).
fn fill_configuration(chain: &Chain, rng: &mut ChaCha8Rng, inside: bool, q: &mut [f64]) {
    for (qi, joint) in q.iter_mut().zip(chain.joints()) {
        *qi = match joint.position_limits() {
            None => {
                let bound = if inside { PI } else { 2.0 * PI };
                rng.random_range(-bound..=bound)
            }
            Some(l) if inside => rng.random_range(l.lower..=l.upper),
            Some(l) => {
                let band = 0.5 * (l.upper - l.lower);
                let offset = rng.random_range(1e-9..=band.max(1e-9));
                if rng.random_bool(0.5) {
                    l.lower - offset
                } else {
                    l.upper + offset
                }
            }
        };
    }
}
