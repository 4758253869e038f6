//! `whole_body_servo soak`: a long seeded closed-loop run of the controller on the
//! simulator, counting what must never happen (see [`whole_body_servo::sim::soak`]).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use whole_body_servo::control::Mode;
use whole_body_servo::sim::soak::{SoakOptions, soak};

use super::UsageError;
use super::setup_args::SetupArgs;

/// `--mode`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum ModeArg {
    /// The arm alone.
    Arm,
    /// Arm and base.
    ArmBase,
}

/// Arguments of `soak`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Closed-loop ticks in all.
    #[arg(long, default_value_t = 1_000_000)]
    ticks: u64,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Controller mode.
    #[arg(long, value_enum, default_value = "arm-base")]
    mode: ModeArg,
    /// Ticks per episode (a fresh start, goal and controller).
    #[arg(long, default_value_t = 600)]
    episode_ticks: u64,
    /// Write the report as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    #[command(flatten)]
    setup: SetupArgs,
}

/// Exit 0 when nothing that must never happen happened, 1 otherwise.
pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.ticks == 0 || args.episode_ticks == 0 {
        return Err(UsageError("--ticks and --episode-ticks must be > 0".into()).into());
    }
    let setup = args.setup.load().map_err(|e| UsageError(e.to_string()))?;
    let options = SoakOptions {
        ticks: args.ticks,
        seed: args.seed,
        mode: match args.mode {
            ModeArg::Arm => Mode::Arm,
            ModeArg::ArmBase => Mode::ArmBase,
        },
        episode_ticks: args.episode_ticks,
    };
    let bar = ProgressBar::new(args.ticks);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} ticks ({per_sec})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let report = soak(&setup, &options, &|n| bar.inc(n)).map_err(|e| UsageError(e.to_string()))?;
    bar.finish_and_clear();
    let text = serde_json::to_string_pretty(&report)?;
    println!("{text}");
    if let Some(path) = &args.json {
        std::fs::write(path, format!("{text}\n"))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let clean = report.limit_violations == 0
        && report.non_finite_commands == 0
        && report.bound_violations == 0
        && report.acceleration_violations == 0
        && report.solver_failures == 0;
    Ok(if clean {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
