//! `whole_body_servo dynamixel`: the ROS node of the Dynamixel velocity driver (see
//! `whole_body_servo::ros::dynamixel_node` for topics, parameters and safety).

use std::path::PathBuf;
use std::process::ExitCode;

use whole_body_servo::ros::dynamixel_node;

use super::UsageError;

/// Arguments of `dynamixel` (besides ROS's `name:=value` ones, which rosrust reads:
/// `__name:=…`, `_port:=…`, remappings).
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Joint table (YAML); without it the `~config` parameter, else
    /// `config/cyton_gamma_1500_dynamixel.yaml`. `~port` and `~baud_rate` override the
    /// table's.
    #[arg(long)]
    config: Option<PathBuf>,
}

pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    match dynamixel_node::run(args.config) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) if e.is_bad_input() => Err(UsageError(e.to_string()).into()),
        Err(e) => Err(anyhow::anyhow!("{e}")),
    }
}
