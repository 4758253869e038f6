//! `whole_body_servo parity` (feature `kdl`): FK and Jacobians against orocos KDL
//! on seeded random configurations of one chain.

use std::process::ExitCode;

use anyhow::{Context, bail};
use kdl_shim::KdlChain;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::kinematics::{ChainWorkspace, compute_jacobian};
use whole_body_servo::model::{Chain, LimitRegion, fill_random_configuration};

use super::UsageError;
use super::chain_args::ChainArgs;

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
    #[command(flatten)]
    chain: ChainArgs,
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
    let text = args.chain.read_urdf()?;
    let chain = args.chain.load_chain(&text)?;
    let mut kdl = KdlChain::from_urdf_str(&text, &args.chain.root, &args.chain.tip)
        .map_err(|e| UsageError(format!("{}: {e}", args.chain.urdf.display())))?;
    let ours: Vec<&str> = chain.joint_names().collect();
    if kdl.joint_names() != ours.as_slice() {
        bail!(
            "KDL and whole_body_servo disagree on the movable joints of {} → {}: KDL {:?}, ours {:?}",
            args.chain.root,
            args.chain.tip,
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
            "chain": args.chain.describe(),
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
        println!("chain {}", args.chain.describe());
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
        let region = if k < samples / 2 {
            LimitRegion::Inside
        } else {
            LimitRegion::Outside
        };
        fill_random_configuration(chain, region, &mut rng, &mut q);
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
