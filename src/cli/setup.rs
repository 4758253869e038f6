//! `whole_body_servo setup`: from a URDF to `DIR/robot.yaml` and `DIR/controller.yaml`
//! (see [`whole_body_servo::setup`]), with a summary of what the controller sees.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use whole_body_servo::model::{BaseKind, CollisionModel, CollisionOptions, RobotModel};
use whole_body_servo::setup::files::SetupFiles;
use whole_body_servo::setup::home::find_home;
use whole_body_servo::setup::inspect::{RobotSummary, guess_base};
use whole_body_servo::setup::self_collision::{
    DEFAULT_NEVER_MARGIN, PairSampling, SamplingOptions,
};

use super::UsageError;

/// The controller's default `collision_safety_distance` (m): the home pose keeps it,
/// and pairs closer than it almost always are not checked.
const SAFETY_DISTANCE: f64 = 0.02;

/// `--base`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum BaseArg {
    /// A fixed base: the arm alone moves.
    None,
    /// Holonomic (mecanum, omni wheels): x, y and yaw.
    Omnidirectional,
    /// Differential drive: x and yaw.
    Differential,
}

impl From<BaseArg> for BaseKind {
    fn from(b: BaseArg) -> Self {
        match b {
            BaseArg::None => BaseKind::None,
            BaseArg::Omnidirectional => BaseKind::Omnidirectional,
            BaseArg::Differential => BaseKind::Differential,
        }
    }
}

/// Arguments of `setup`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// URDF file of the robot.
    #[arg(long)]
    urdf: PathBuf,
    /// The end effector: the chain's tip link.
    #[arg(long)]
    tip: String,
    /// The base frame: the chain's root link (default: the URDF's root link).
    #[arg(long)]
    root: Option<String>,
    /// How the base moves (default: guessed from the URDF's wheel joints, marked for review).
    #[arg(long, value_enum)]
    base: Option<BaseArg>,
    /// The robot's name in the files (default: the URDF's).
    #[arg(long)]
    name: Option<String>,
    /// Folder to write robot.yaml and controller.yaml into (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Random configurations sampled for the self-collision matrix.
    #[arg(long, default_value_t = 10_000)]
    samples: usize,
    /// Seed of the samples.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Pairs never closer than this (m) in any sample are not checked.
    #[arg(long, default_value_t = DEFAULT_NEVER_MARGIN)]
    margin: f64,
    /// Overwrite files that exist.
    #[arg(long)]
    force: bool,
}

/// Exit 0 with the files written.
pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    let text = std::fs::read_to_string(&args.urdf)
        .map_err(|e| UsageError(format!("cannot read {}: {e}", args.urdf.display())))?;
    let in_file = |e: whole_body_servo::model::ModelError| {
        UsageError(format!("{}: {e}", args.urdf.display()))
    };
    let model = RobotModel::from_urdf_str(&text).map_err(in_file)?;
    let root = match &args.root {
        Some(root) => root.clone(),
        None => model.root_link().map(str::to_owned).map_err(in_file)?,
    };
    let chain = model
        .chain(&root, &args.tip)
        .map_err(|e| UsageError(format!("{}: --root/--tip: {e}", args.urdf.display())))?;
    let base = args.base.map_or_else(|| guess_base(&model), BaseKind::from);
    // Every pair measured: built without disabled pairs.
    let collision =
        CollisionModel::new(&model, &chain, &CollisionOptions::default()).map_err(in_file)?;
    let summary = RobotSummary::new(&model, &chain, base, Some(&collision));
    print!("{summary}");

    let options = SamplingOptions {
        samples: args.samples,
        seed: args.seed,
        margin: args.margin,
        safety_distance: SAFETY_DISTANCE,
    };
    eprintln!(
        "sampling {} configurations for the self-collision matrix ({} pairs)…",
        args.samples,
        collision.self_collision_pairs().len()
    );
    let sampling =
        PairSampling::new(&model, &collision, &options).map_err(|e| UsageError(e.to_string()))?;
    let always = sampling.always_in_collision();
    let home = find_home(&sampling, &chain, &always, SAFETY_DISTANCE, args.seed)?;
    let matrix = sampling.matrix(&home.q)?;

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let name = args.name.clone().unwrap_or_else(|| model.name().to_owned());
    // Inside a ROS package on ROS_PACKAGE_PATH: its package:// URI, which moves with the
    // package; else a path from the output folder.
    let urdf = whole_body_servo::model::resource_uri::package_uri_of(
        &args.urdf,
        std::env::var("ROS_PACKAGE_PATH").ok().as_deref(),
    )
    .unwrap_or_else(|| relative_to(&args.urdf, &args.out));
    let command = format!(
        "whole_body_servo setup --urdf {} --tip {} --root {root} --base {}{} --out {}",
        args.urdf.display(),
        args.tip,
        base.as_str(),
        args.name
            .as_ref()
            .map(|n| format!(" --name {n}"))
            .unwrap_or_default(),
        args.out.display()
    );
    let files = SetupFiles {
        name: &name,
        urdf: &urdf,
        summary: &summary,
        base_given: args.base.is_some(),
        home: &home,
        matrix: &matrix,
        command: &command,
    };
    let robot_path = args.out.join("robot.yaml");
    let controller_path = args.out.join("controller.yaml");
    for path in [&robot_path, &controller_path] {
        if path.exists() && !args.force {
            return Err(UsageError(format!(
                "{} exists (pass --force to overwrite it)",
                path.display()
            ))
            .into());
        }
    }
    std::fs::write(&robot_path, files.robot_yaml())
        .with_context(|| format!("writing {}", robot_path.display()))?;
    std::fs::write(&controller_path, files.controller_yaml())
        .with_context(|| format!("writing {}", controller_path.display()))?;
    println!("{}", files.report());
    println!(
        "wrote {} and {}: review the lines marked REVIEW, then run\n  \
         whole_body_servo check --config {} --robot-config {}",
        robot_path.display(),
        controller_path.display(),
        controller_path.display(),
        robot_path.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `path` as seen from folder `dir`: relative when both are relative or both absolute
/// (`../robots/x.urdf`), else absolute.
fn relative_to(path: &Path, dir: &Path) -> String {
    let (Ok(path_abs), Ok(dir_abs)) = (std::path::absolute(path), std::path::absolute(dir)) else {
        return path.display().to_string();
    };
    let p: Vec<_> = path_abs.components().collect();
    let d: Vec<_> = dir_abs.components().collect();
    let common = p.iter().zip(&d).take_while(|(a, b)| a == b).count();
    if common <= 1 {
        return path_abs.display().to_string();
    }
    let mut rel = PathBuf::new();
    for _ in common..d.len() {
        rel.push("..");
    }
    for c in &p[common..] {
        rel.push(c);
    }
    rel.display().to_string()
}
