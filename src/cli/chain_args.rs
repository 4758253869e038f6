//! The `--urdf/--root/--tip` options shared by the commands that work on one chain.

use std::path::PathBuf;

use whole_body_servo::model::{Chain, RobotModel};

use super::UsageError;

/// Which chain of which URDF a command works on.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct ChainArgs {
    /// URDF file of the robot.
    #[arg(long)]
    pub urdf: PathBuf,
    /// Root link: the frame poses and Jacobians are expressed in.
    #[arg(long)]
    pub root: String,
    /// Tip link (end effector).
    #[arg(long)]
    pub tip: String,
}

impl ChainArgs {
    /// Reads the URDF text; an unreadable file is a usage error naming it.
    pub fn read_urdf(&self) -> Result<String, UsageError> {
        std::fs::read_to_string(&self.urdf)
            .map_err(|e| UsageError(format!("cannot read {}: {e}", self.urdf.display())))
    }

    /// Parses `text` (the URDF's contents) and extracts the chain; errors name the file.
    pub fn load_chain(&self, text: &str) -> Result<Chain, UsageError> {
        let in_file = |e: whole_body_servo::model::ModelError| {
            UsageError(format!("{}: {e}", self.urdf.display()))
        };
        RobotModel::from_urdf_str(text)
            .map_err(in_file)?
            .chain(&self.root, &self.tip)
            .map_err(in_file)
    }

    /// `root -> tip`, for messages.
    pub fn describe(&self) -> String {
        format!("{} -> {}", self.root, self.tip)
    }
}
