//! `whole_body_servo dynamixel-emulator` (hidden, for tests): emulated Dynamixel servos
//! for every joint of a joint table, on a pseudo-terminal reachable through a symlink,
//! moving in real time. Prints `ready <link>` once the link exists and runs until its
//! standard input reaches end of file (the harness closes the pipe), then removes the
//! link.

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use whole_body_servo::dynamixel::{DriverConfig, EmulatedBus};

use super::UsageError;

/// Arguments of `dynamixel-emulator`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Joint table (YAML) whose servos to emulate.
    #[arg(long)]
    config: PathBuf,
    /// Symlink to create for the pty (default: the table's `port`).
    #[arg(long)]
    link: Option<PathBuf>,
}

pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    let config = DriverConfig::from_file(&args.config).map_err(|e| UsageError(e.to_string()))?;
    let link = args.link.unwrap_or_else(|| PathBuf::from(&config.port));
    let bus = EmulatedBus::for_config(&config, &link)
        .with_context(|| format!("cannot create the emulated bus at {}", link.display()))?;
    bus.use_wall_clock();
    let mut out = std::io::stdout().lock();
    writeln!(out, "ready {}", link.display())?;
    out.flush()?;
    drop(out);
    let stdin = std::io::stdin();
    for line in stdin.lock().lines() {
        if line.is_err() {
            break;
        }
    }
    drop(bus);
    Ok(ExitCode::SUCCESS)
}
