//! `whole_body_servo`: the command-line front end (kinematics checks, parity
//! against KDL, single controller ticks, experiments, ROS nodes).

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::main()
}
