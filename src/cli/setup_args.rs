//! The `--robot/--config` options of the commands that run the simulator
//! (`experiment`, `soak`).

use std::path::PathBuf;

use whole_body_servo::sim::experiment::{ExperimentError, ExperimentSetup};

/// The robot and controller parameters a simulator command runs.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct SetupArgs {
    /// Robot config (URDF, chain, start configurations, collision settings).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))]
    pub robot: PathBuf,
    /// Controller parameter file.
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"))]
    pub config: PathBuf,
}

impl SetupArgs {
    /// Loads the robot and the parameters (errors name the file).
    pub fn load(&self) -> Result<ExperimentSetup, ExperimentError> {
        ExperimentSetup::load(&self.robot, &self.config)
    }
}
