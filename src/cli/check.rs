//! `whole_body_servo check`: validates a controller parameter file and a robot config
//! against their URDF, lists every problem at once, and prints what `setup` prints.

use std::path::PathBuf;
use std::process::ExitCode;

use whole_body_servo::control::{ControlConfig, Problem};
use whole_body_servo::model::{
    CollisionModel, CollisionOptions, JointKind, RobotConfig, RobotModel,
};
use whole_body_servo::servo::NodeSettings;
use whole_body_servo::servo::settings::NODE_KEYS;
use whole_body_servo::setup::inspect::RobotSummary;

/// Arguments of `check`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Controller parameter file (the node's private parameters).
    #[arg(long)]
    config: PathBuf,
    /// Robot config (URDF, chain, base, configurations, collision settings).
    #[arg(long)]
    robot_config: PathBuf,
}

/// Exit 0 when nothing is wrong, 1 listing every problem found.
pub(crate) fn run(args: Args) -> anyhow::Result<ExitCode> {
    let problems = check(&args);
    if problems.is_empty() {
        println!(
            "ok: {} and {}",
            args.config.display(),
            args.robot_config.display()
        );
        Ok(ExitCode::SUCCESS)
    } else {
        println!("{} problem(s):", problems.len());
        for p in &problems {
            println!("  - {p}");
        }
        Ok(ExitCode::from(1))
    }
}

/// Every problem of the two files, each a sentence naming the file and the key
/// (warnings printed, not counted).
fn check(args: &Args) -> Vec<String> {
    let mut problems = Vec::new();
    let mut warnings = Vec::new();
    let robot_file = args.robot_config.display().to_string();
    let config_file = args.config.display().to_string();

    // The controller file: node settings and controller keys, split as the node does;
    // the controller's keys keep every problem (`ControlConfig::check`).
    let node = match std::fs::read_to_string(&args.config)
        .map_err(|e| e.to_string())
        .and_then(|t| serde_norway::from_str::<serde_norway::Value>(&t).map_err(|e| e.to_string()))
    {
        Ok(serde_norway::Value::Mapping(map)) => {
            let (mut node, mut control) =
                (serde_norway::Mapping::new(), serde_norway::Mapping::new());
            for (k, v) in map {
                if k.as_str().is_some_and(|k| NODE_KEYS.contains(&k)) {
                    node.insert(k, v);
                } else {
                    control.insert(k, v);
                }
            }
            let settings = NodeSettings::from_private_params(&serde_norway::Value::Mapping(node))
                .map(|(s, _)| s)
                .map_err(|e| problems.push(format!("{config_file}: {e}")))
                .ok();
            let control = serde_norway::to_string(&serde_norway::Value::Mapping(control))
                .map_err(|e| e.to_string())
                .and_then(|text| ControlConfig::read_yaml_str(&text).map_err(|e| e.to_string()));
            match control {
                Ok(config) => settings.map(|s| (s, config)),
                Err(e) => {
                    problems.push(format!("{config_file}: {e}"));
                    None
                }
            }
        }
        Ok(_) => {
            problems.push(format!(
                "{config_file}: not a mapping of parameter names to values"
            ));
            None
        }
        Err(e) => {
            problems.push(format!("{config_file}: {e}"));
            None
        }
    };

    let robot = match RobotConfig::from_file(&args.robot_config) {
        Ok(r) => r,
        Err(e) => {
            problems.push(e.to_string());
            return problems;
        }
    };
    let model = match RobotModel::from_urdf_file(&robot.urdf) {
        Ok(m) => m,
        Err(e) => {
            problems.push(format!("{robot_file}: urdf {}: {e}", robot.urdf.display()));
            return problems;
        }
    };
    let chain = match model.chain(&robot.base_link, &robot.tip_link) {
        Ok(c) => Some(c),
        Err(e) => {
            problems.push(format!("{robot_file}: base_link/tip_link: {e}"));
            None
        }
    };

    // Names the robot config uses.
    if let Some(link) = robot.camera_frame.as_deref().filter(|l| !model.has_link(l)) {
        problems.push(format!(
            "{robot_file}: camera_frame: no link '{link}' in {}",
            robot.urdf.display()
        ));
    }
    for joint in &robot.head_joints {
        match model.movable_joints().find(|(name, _)| name == joint) {
            None => problems.push(format!(
                "{robot_file}: head_joints: no movable joint '{joint}' in {}",
                robot.urdf.display()
            )),
            Some((_, JointKind::Prismatic)) => problems.push(format!(
                "{robot_file}: head_joints: '{joint}' is prismatic; a head joint turns the camera"
            )),
            Some(_) => {}
        }
    }
    for (i, p) in robot.disabled_collision_pairs.iter().enumerate() {
        for link in &p.links {
            if !model.has_link(link) {
                problems.push(format!(
                    "{robot_file}: disabled_collision_pairs[{i}]: no link '{link}'"
                ));
            }
        }
    }
    let Some(chain) = chain else {
        return problems;
    };
    for name in robot.configurations.keys() {
        if let Err(e) = robot.configuration(name, &chain) {
            problems.push(e.to_string());
        }
    }
    let collision = match robot
        .collision_options()
        .and_then(|o| CollisionModel::new(&model, &chain, &o))
    {
        Ok(c) => Some(c),
        Err(e) => {
            // An unknown link of a disabled pair is listed above already.
            if !matches!(
                e,
                whole_body_servo::model::ModelError::UnknownCollisionLink { .. }
            ) {
                problems.push(format!("{robot_file}: collision geometry: {e}"));
            }
            CollisionModel::new(&model, &chain, &CollisionOptions::default()).ok()
        }
    };

    if let Some((settings, config)) = &node {
        for (key, given, expected) in [
            ("base_frame", config.base_frame(), robot.base_link.as_str()),
            ("ee_frame", config.ee_frame(), robot.tip_link.as_str()),
        ] {
            if given != expected {
                problems.push(format!(
                    "{config_file}: {key} '{given}' is not the robot config's ('{expected}', {robot_file})"
                ));
            }
        }
        let (params, found) = config.resolve(&chain);
        for p in found {
            match p {
                Problem::Error(e) => problems.push(format!("{config_file}: {e}")),
                Problem::Warning(w) => warnings.push(format!("{config_file}: {w}")),
            }
        }
        // On the parameters as far as they could be read (bad keys at their defaults).
        if let Err(e) = params.check_robot_base(robot.base, &args.robot_config) {
            problems.push(format!("{config_file}: {e}"));
        }
        if settings.gaze.enabled || !settings.gaze.head_joints.is_empty() {
            for joint in &settings.gaze.head_joints {
                if !model.movable_joint_names().any(|n| n == joint) && settings.gaze.enabled {
                    problems.push(format!(
                        "{config_file}: head_joints: no movable joint '{joint}' in {}",
                        robot.urdf.display()
                    ));
                }
            }
        }
    }

    let summary = RobotSummary::new(&model, &chain, robot.base, collision.as_ref());
    print!("{summary}");
    for w in &warnings {
        println!("warning: {w}");
    }
    problems
}
