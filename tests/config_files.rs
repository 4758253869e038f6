//! The shipped parameter files load, and the paper-cost variant differs from the
//! default in `posture_mode` only.

use whole_body_servo::control::{ControlConfig, PostureMode};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config");

fn settings(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .collect()
}

#[test]
fn paper_cost_config_is_the_default_with_a_fixed_posture() {
    let main = std::fs::read_to_string(format!("{DIR}/mbot.yaml")).unwrap();
    let paper = std::fs::read_to_string(format!("{DIR}/mbot_paper_cost.yaml")).unwrap();
    let (a, b) = (settings(&main), settings(&paper));
    assert_eq!(a.len(), b.len());
    let differing: Vec<_> = a.iter().zip(&b).filter(|(x, y)| x != y).collect();
    assert_eq!(differing.len(), 1, "{differing:?}");
    assert!(
        differing[0].0.starts_with("posture_mode: ik")
            && differing[0].1.starts_with("posture_mode: fixed")
    );
    for (file, mode) in [
        ("mbot.yaml", PostureMode::Ik),
        ("mbot_paper_cost.yaml", PostureMode::Fixed),
    ] {
        let cfg = ControlConfig::from_yaml_file(format!("{DIR}/{file}")).unwrap();
        let (_, chain) = cfg.load_chain().unwrap();
        assert_eq!(cfg.params(&chain).unwrap().posture_mode, mode, "{file}");
    }
}

/// The ROS node strips its own keys before the controller's loader sees the private
/// namespace; every one of them (but the shared `urdf_file`) must be one the loader
/// also accepts in a shared file, or a YAML with node keys fails offline.
#[cfg(feature = "ros")]
#[test]
fn node_keys_are_accepted_by_the_controller_loader() {
    use whole_body_servo::control::OTHER_LAYER_KEYS;
    use whole_body_servo::servo::settings::NODE_KEYS;
    for key in NODE_KEYS.iter().filter(|k| **k != "urdf_file") {
        assert!(
            OTHER_LAYER_KEYS.contains(key),
            "node key {key} missing from OTHER_LAYER_KEYS"
        );
    }
}

/// Every shipped scene (`config/scenes/*.yaml`, loaded by `mbot.launch scene:=…` into
/// the node and by `sim.launch scene:=…` into the simulated world) is valid for both.
#[cfg(feature = "ros")]
#[test]
fn shipped_scenes_load_into_the_node_and_the_simulator() {
    use whole_body_servo::ros::sim_node::SimSettings;
    use whole_body_servo::servo::NodeSettings;
    let mut names = Vec::new();
    for entry in std::fs::read_dir(format!("{DIR}/scenes")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let value: serde_norway::Value = serde_norway::from_str(&text).unwrap();
        let (settings, _) = NodeSettings::from_private_params(&value)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let sim =
            SimSettings::from_yaml(&value).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(settings.static_obstacles, sim.static_obstacles);
        names.extend(settings.static_obstacles.iter().map(|o| o.name.clone()));
    }
    assert!(names.contains(&"table".to_owned()), "{names:?}");
}
