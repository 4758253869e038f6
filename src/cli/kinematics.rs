//! `whole_body_servo kinematics`: FK + Jacobian of any URDF chain as one JSON object.

use std::process::ExitCode;

use anyhow::Context;
use nalgebra::UnitQuaternion;
use whole_body_servo::kinematics::{ChainWorkspace, compute_jacobian};

use super::chain_args::ChainArgs;
use super::q_arg::parse_exact;

/// Arguments of `kinematics`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    chain: ChainArgs,
    /// Joint positions in chain order (rad or m), comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    q: String,
}

pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    let chain = args.chain.load_chain(&args.chain.read_urdf()?)?;
    let q = parse_exact(
        "--q",
        &args.q,
        chain.dof(),
        &format!(
            "the chain {} ({} joints)",
            args.chain.describe(),
            chain.dof()
        ),
    )?;
    let mut ws = ChainWorkspace::new(&chain);
    let (pose, jac) = compute_jacobian(&chain, &mut ws, &q).context("kinematics")?;
    let quat = UnitQuaternion::from_rotation_matrix(&pose.rotation);
    let out = serde_json::json!({
        "joints": chain.joint_names().collect::<Vec<_>>(),
        "position": pose.translation.vector.as_slice(),
        "quaternion": [quat.i, quat.j, quat.k, quat.w],
        "jacobian": (0..6).map(|r| jac.row(r).iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>(),
    });
    println!("{out}");
    Ok(ExitCode::SUCCESS)
}
