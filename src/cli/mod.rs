//! Subcommands of the `whole_body_servo` binary. Each lives in its own file;
//! this file only declares them and maps errors to exit codes
//! (0 ok, 1 failure or check failed, 2 bad arguments / bad input).

mod chain_args;
mod check;
#[cfg(feature = "ros")]
mod dynamixel;
mod dynamixel_emulator;
mod experiment;
mod kinematics;
#[cfg(feature = "ros")]
mod node;
#[cfg(feature = "kdl")]
mod parity;
mod q_arg;
#[cfg(feature = "ros")]
mod replay;
mod setup;
mod setup_args;
#[cfg(feature = "ros")]
mod sim_node;
mod soak;
mod step;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Real-time whole-body (arm + base) Cartesian velocity controller.
#[derive(Debug, Parser)]
#[command(name = "whole_body_servo", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the paper's experiments on the kinematic simulator: table, JSON, plots.
    Experiment(experiment::Args),
    /// Forward kinematics and Jacobian of a chain at one configuration, as JSON.
    Kinematics(kinematics::Args),
    /// ROS node: Dynamixel servo velocity driver (per-joint commands in, joint_states out).
    #[cfg(feature = "ros")]
    Dynamixel(dynamixel::Args),
    /// Emulated Dynamixel servos of a joint table behind a pty (for tests).
    #[command(hide = true)]
    DynamixelEmulator(dynamixel_emulator::Args),
    /// Compare FK and Jacobians against orocos KDL on random configurations.
    #[cfg(feature = "kdl")]
    Parity(parity::Args),
    /// One whole-body controller tick for a goal in the base frame, as JSON.
    Step(step::Args),
    /// A long seeded closed-loop run on the simulator, counting limit, bound and
    /// acceleration violations, non-finite commands and solver failures (JSON).
    Soak(soak::Args),
    /// Set a robot up from its URDF: writes DIR/robot.yaml and DIR/controller.yaml
    /// (chain, base, home, sampled self-collision matrix), with what to review marked.
    Setup(setup::Args),
    /// Validate a controller parameter file and a robot config against their URDF,
    /// listing every problem at once.
    Check(check::Args),
    /// The controller as a ROS 1 node (ROS arguments `__name:=`, `a:=b`, `_p:=v` accepted).
    #[cfg(feature = "ros")]
    Node(node::Args),
    /// The kinematic simulator as a ROS 1 node (stands in for MBot's Gazebo set-up).
    #[cfg(feature = "ros")]
    Sim(sim_node::Args),
    /// Replay a recorded bag through the node's logic offline: CSV, JSON, comparison.
    #[cfg(feature = "ros")]
    Replay(replay::Args),
}

/// An error that is the user's input: reported with exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct UsageError(pub String);

/// Whether `subcommand` runs a ROS node (whose arguments rosrust filters).
#[cfg(feature = "ros")]
fn is_ros_node_command(subcommand: Option<&str>) -> bool {
    matches!(subcommand, Some("node" | "sim" | "dynamixel"))
}

pub(crate) fn main() -> ExitCode {
    // ROS arguments (`__name:=x`, `topic:=other`, `_param:=value`) are rosrust's, for
    // the ROS node subcommands only: the others see every argument as given.
    #[cfg(feature = "ros")]
    let cli = if is_ros_node_command(std::env::args().nth(1).as_deref()) {
        Cli::parse_from(rosrust::args())
    } else {
        Cli::parse()
    };
    #[cfg(not(feature = "ros"))]
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Experiment(args) => experiment::run(args),
        Command::Kinematics(args) => kinematics::run(args),
        #[cfg(feature = "ros")]
        Command::Dynamixel(args) => dynamixel::run(args),
        Command::DynamixelEmulator(args) => dynamixel_emulator::run(args),
        #[cfg(feature = "kdl")]
        Command::Parity(args) => parity::run(args),
        Command::Step(args) => step::run(args),
        Command::Soak(args) => soak::run(args),
        Command::Setup(args) => setup::run(args),
        Command::Check(args) => check::run(args),
        #[cfg(feature = "ros")]
        Command::Node(args) => node::run(args),
        #[cfg(feature = "ros")]
        Command::Sim(args) => sim_node::run(args),
        #[cfg(feature = "ros")]
        Command::Replay(args) => replay::run(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            if err.chain().any(|e| e.is::<UsageError>()) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
