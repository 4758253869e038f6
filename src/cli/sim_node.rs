//! `whole_body_servo sim`: the kinematic simulator as a ROS 1 node (see `ros::sim_node`).

use std::process::ExitCode;

use anyhow::anyhow;
use clap::Parser;

use super::UsageError;

/// Arguments (besides ROS's `name:=value` ones, which rosrust reads).
#[derive(Debug, Parser)]
pub(crate) struct Args {
    /// Node name unless `__name:=` is given.
    #[arg(long, default_value = "whole_body_servo_sim")]
    default_name: String,
}

pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    match whole_body_servo::ros::sim_node::run(&args.default_name) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) if e.is_configuration_error() => Err(UsageError(e.to_string()).into()),
        Err(e) => Err(anyhow!("{e}")),
    }
}
