//! Shared by the simulator tests (`mod sim_support;`): the repository's MBot set-up, a
//! scenario or one of its trials by name, and what "the ideal simulator" means here.

#![allow(dead_code)]

use whole_body_servo::sim::experiment::{
    ExperimentSetup, RunOptions, ScenarioOutcome, run_experiment, select_scenarios, trial_spec,
};
use whole_body_servo::sim::scenario::{Scenario, all_scenarios};
use whole_body_servo::sim::{EeSource, Faults, TrialSpec};

pub const ROBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml");
pub const CONFIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml");

/// The robot and controller set-up of `experiment` (`robots/mbot.yaml`, `config/mbot.yaml`).
pub fn setup() -> ExperimentSetup {
    ExperimentSetup::load(ROBOT, CONFIG).unwrap()
}

/// The default table's scenario `name`.
pub fn scenario(name: &str) -> Scenario {
    select_scenarios(all_scenarios(), &[name.to_owned()])
        .unwrap()
        .remove(0)
}

/// Trial `index` of scenario `name` with master seed `seed`, as `experiment` runs it.
pub fn spec(setup: &ExperimentSetup, name: &str, seed: u64, index: usize) -> TrialSpec {
    let options = RunOptions {
        trials: None,
        seed,
        traced_trials: 0,
    };
    trial_spec(setup, &scenario(name), index, &options).unwrap()
}

/// The default table's scenarios `names` run as `experiment --seed seed` does, with
/// `trials` trials each (`None`: each scenario's own count), untraced.
pub fn run_rows(names: &[&str], trials: Option<usize>, seed: u64) -> Vec<ScenarioOutcome> {
    let names: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    let scenarios = select_scenarios(all_scenarios(), &names).unwrap();
    let options = RunOptions {
        trials,
        seed,
        traced_trials: 0,
    };
    run_experiment(&setup(), &scenarios, &options, &|| {}).unwrap()
}

/// The ideal simulator, for a scenario's or a trial's three settings: the goal exact on
/// tf at every tick, no joint or calibration faults (`faults`), the end effector from
/// FK (`ee_source`), the head aimed by the operator rather than the node (`gaze`).
pub fn idealise(faults: &mut Faults, ee_source: &mut EeSource, gaze: &mut bool) {
    *faults = Faults::default();
    *ee_source = EeSource::Fk;
    *gaze = false;
}
