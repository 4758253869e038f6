//! `whole_body_servo replay BAG`: a recorded run through the node's logic offline (see
//! `bag::replay`); prints a summary, writes the per-tick CSV and the JSON summary.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, anyhow};
use clap::{Parser, ValueEnum};
use whole_body_servo::bag::{BagError, ReplayOptions, Summary, Timing, replay, write_csv};
use whole_body_servo::control::Mode;

use super::UsageError;

#[derive(Debug, Clone, Copy, ValueEnum)]
enum TimingArg {
    /// Exact when the bag has the node's diagnostics, else aligned.
    Auto,
    /// The recorded diagnostics' ticks and inputs.
    Exact,
    /// Ticks at `rate` on the bag clock, inputs by record time.
    Aligned,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ModeArg {
    /// Arm only (base still).
    Arm,
    /// Arm and base.
    ArmBase,
}

/// Arguments.
#[derive(Debug, Parser)]
pub(crate) struct Args {
    /// The bag (`rosbag record` of /joint_states, /tf, /tf_static, ~event_in, and
    /// ideally ~diagnostics and the command topics).
    bag: PathBuf,
    /// The node's YAML parameters (as the launch file loads them). Default: the
    /// parameters the live node ran with, when the bag recorded its latched
    /// `~parameters` topic, else config/mbot.yaml.
    #[arg(long)]
    config: Option<PathBuf>,
    /// URDF (default: the bag's /robot_description topic, else the config's
    /// urdf_file, else robots/mbot.urdf).
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// Robot config with the collision settings (default: the parameters'
    /// robot_config, or robots/<its file name> when that path is not here).
    #[arg(long)]
    robot_config: Option<PathBuf>,
    /// Overrides the config's controller mode.
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Overrides the config's goal_frame.
    #[arg(long)]
    goal_frame: Option<String>,
    /// Parameter override KEY=VALUE (YAML value), as a launch file sets them; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// How ticks are timed and fed.
    #[arg(long, value_enum, default_value = "auto")]
    timing: TimingArg,
    /// The live node's name (resolves ~diagnostics, ~event_in, ~goal_pose).
    #[arg(long, default_value = "/whole_body_servo")]
    node_name: String,
    /// The diagnostics topic (default: <node-name>/diagnostics).
    #[arg(long)]
    diagnostics_topic: Option<String>,
    /// Per-tick CSV output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// JSON summary output.
    #[arg(long)]
    json: Option<PathBuf>,
    /// A recorded command topic to compare with (/cmd_vel, /<joint>_velocity_controller/command, a group topic).
    #[arg(long)]
    compare_topic: Option<String>,
    /// Aligned timing: inputs recorded more than this many seconds from the others
    /// (a message at t = 0 under /use_sim_time before /clock came) are outliers: the
    /// ticks skip the gap; they are listed in the output and the JSON.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    max_input_gap: f64,
}

/// At most this many outliers are listed one by one.
const LISTED_OUTLIERS: usize = 5;

pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    let set = args
        .set
        .iter()
        .map(|kv| {
            kv.split_once('=')
                .map(|(k, v)| (k.trim().to_owned(), v.to_owned()))
                .ok_or_else(|| UsageError(format!("--set {kv}: expected KEY=VALUE")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let max_input_gap = Duration::try_from_secs_f64(args.max_input_gap)
        .ok()
        .filter(|d| !d.is_zero())
        .ok_or_else(|| {
            UsageError(format!(
                "--max-input-gap {}: expected a positive number of seconds",
                args.max_input_gap
            ))
        })?;
    let options = ReplayOptions {
        max_input_gap,
        set,
        config: args.config,
        default_config: Some(PathBuf::from("config/mbot.yaml")).filter(|p| p.exists()),
        urdf: args.urdf,
        robot_config: args.robot_config,
        mode: args.mode.map(|m| match m {
            ModeArg::Arm => Mode::Arm,
            ModeArg::ArmBase => Mode::ArmBase,
        }),
        goal_frame: args.goal_frame,
        timing: match args.timing {
            TimingArg::Auto => Timing::Auto,
            TimingArg::Exact => Timing::Exact,
            TimingArg::Aligned => Timing::Aligned,
        },
        node_name: args.node_name,
        diagnostics_topic: args.diagnostics_topic,
        compare_topic: args.compare_topic,
    };
    let result = replay(&args.bag, &options).map_err(|e| match e {
        e @ BagError::Config(_) => anyhow::Error::from(UsageError(e.to_string())),
        e => anyhow!("{e}"),
    })?;
    if let Some(path) = &args.out {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut out = std::io::BufWriter::new(file);
        write_csv(&result, &mut out)
            .and_then(|()| std::io::Write::flush(&mut out))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let summary = Summary::of(&result);
    if let Some(path) = &args.json {
        summary.write_json(path).map_err(|e| anyhow!("{e}"))?;
    }
    println!(
        "{}: {} replay, {} ticks over {:.2} s in {:.3} s ({:.0}x real time)",
        summary.bag,
        summary.timing,
        summary.ticks,
        summary.duration,
        summary.wall_time,
        summary.real_time_factor
    );
    println!("parameters: {}", summary.parameters);
    print_outliers(&summary);
    match summary.goal_reached_after {
        Some(t) => println!("goal reached after {t:.2} s"),
        None => println!("goal not reached"),
    }
    if let (Some(p), Some(o)) = (
        summary.final_position_error,
        summary.final_orientation_error,
    ) {
        println!("final pose error: {p:.4} m, {o:.4} rad");
    }
    println!(
        "max commands: joint {:.4} rad/s, base {:.4} m/s, {:.4} rad/s",
        summary.max_joint_velocity,
        summary.max_base_linear_velocity,
        summary.max_base_angular_velocity
    );
    if let Some(d) = summary.max_recorded_diff {
        println!(
            "vs the recorded diagnostics: max command difference {d:.3e}, {} mismatched ticks",
            summary.mismatched_ticks
        );
        if summary.time_limited_ticks > 0 {
            println!(
                "warning: {} live solves were cut by the wall-clock solver_time_limit: \
                 they need not replay exactly",
                summary.time_limited_ticks
            );
        }
    }
    if let Some(c) = &summary.comparison {
        println!(
            "vs {}: {} messages compared ({} unmatched), max difference {:.3e}, RMS {:.3e}",
            c.topic, c.matched, c.unmatched, c.max_abs_diff, c.rms_diff
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The inputs the aligned replay left out of its span, and what became of them.
fn print_outliers(summary: &Summary) {
    if summary.outliers.is_empty() {
        return;
    }
    let fed = summary.outliers.iter().filter(|o| o.fed).count();
    println!(
        "warning: {} input messages recorded far (more than --max-input-gap) from the \
         replayed span {:.3}–{:.3} s: the ticks skip the gap; {fed} recorded before it \
         were fed before the first tick, {} after it were not replayed",
        summary.outliers.len(),
        summary.start,
        summary.end,
        summary.outliers.len() - fed
    );
    for o in summary.outliers.iter().take(LISTED_OUTLIERS) {
        let what = if o.fed {
            "fed before the first tick"
        } else {
            "not replayed"
        };
        println!("  outlier: {} recorded at {} s ({what})", o.topic, o.time);
    }
    if summary.outliers.len() > LISTED_OUTLIERS {
        println!("  … and {} more", summary.outliers.len() - LISTED_OUTLIERS);
    }
}
