//! `whole_body_servo parity` (feature `kdl`): FK and Jacobians against orocos KDL.
//! (Being written on the `kdl` branch.)

use std::process::ExitCode;

/// Arguments of `parity`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {}

pub(crate) fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("parity is not implemented yet")
}
