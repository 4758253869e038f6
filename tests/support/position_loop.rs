//! The position outputs in a closed loop on a real roscore, through a launch file: a
//! rospy stand-in for a `JointTrajectoryController` (or `JointGroupPositionController`)
//! and the arm behind it, which lags (`tests/scripts/position_controller_standin.py`),
//! Debian's `robot_state_publisher` on its joint states, a rospy goal marker on `/tf`,
//! and a tf2 judge of the distance from the gripper to the goal
//! (`tests/scripts/frame_error.py`) — the robot's own forward kinematics, independent
//! of the node. Used by `ros_position_outputs.rs` (MBot through `mbot.launch`) and
//! `ros_launch.rs` (a UR5 through `servo.launch`).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use serde_json::Value;

use super::node_peers::{TIMEOUT, publish_goal_in, records, repo};
use super::ros_harness::{Peer, Roscore};

/// How long a run may take to `e_success` (debug binaries on a loaded machine).
pub const RUN_TIMEOUT: Duration = Duration::from_secs(120);

/// The stand-in arm's lag behind its controller's desired state (s).
pub const STANDIN_LAG: f64 = 0.1;

/// The folder of the public robot descriptions (`scripts/robot-data.sh`): the entry of
/// `ROS_PACKAGE_PATH` that holds `example-robot-data`, or `.cache/robot-data/share` of
/// this checkout. Panics with how to install it when neither has it.
#[must_use]
pub fn robot_data_share() -> PathBuf {
    let holds = |dir: &PathBuf| dir.join("example-robot-data/package.xml").is_file();
    let from_env = std::env::var_os("ROS_PACKAGE_PATH")
        .and_then(|paths| std::env::split_paths(&paths).find(holds));
    let dir = from_env.unwrap_or_else(|| PathBuf::from(repo(".cache/robot-data/share")));
    assert!(
        holds(&dir),
        "the public robot descriptions (package://example-robot-data, the UR5's meshes) \
         are neither on ROS_PACKAGE_PATH nor in {}: run scripts/robot-data.sh",
        dir.display()
    );
    dir
}

/// `ROS_PACKAGE_PATH` for roslaunch: this package and the robot descriptions.
#[must_use]
pub fn package_path() -> String {
    format!(
        "{}:{}",
        env!("CARGO_MANIFEST_DIR"),
        robot_data_share().display()
    )
}

/// The peers around the node.
pub struct PositionLoop {
    /// The stand-in controller and arm.
    pub standin: Peer,
    /// The tf2 judge.
    pub judge: Peer,
    _goal: Peer,
    rsp: Option<Peer>,
}

/// Waits until `peer` printed `{"topic": "ready"}`.
fn wait_ready(peer: &Peer) {
    let deadline = Instant::now() + TIMEOUT;
    while !peer.stdout().contains("\"ready\"") {
        assert!(Instant::now() < deadline, "not ready:\n{}", peer.output());
        std::thread::sleep(Duration::from_millis(50));
    }
}

impl PositionLoop {
    /// The goal marker `base → ar_marker_0` at `goal`, the stand-in (`mode` `trajectory`
    /// or `group`, commands on `topic`) with `joints` at their start positions and the
    /// URDF's limits, and the judge of `ee` against the goal in `base`. Call
    /// [`Self::start_robot_state_publisher`] once `/robot_description` is set.
    #[must_use]
    pub fn start(
        core: &Roscore,
        mode: &str,
        topic: &str,
        urdf: &str,
        joints: &[(String, f64)],
        (base, ee): (&str, &str),
        goal: &Isometry3<f64>,
    ) -> Self {
        let goal_peer = publish_goal_in(core, base, goal);
        let mut command = core.python(repo("tests/scripts/position_controller_standin.py"));
        command.args([mode, topic, urdf, &STANDIN_LAG.to_string()]);
        command.args(joints.iter().map(|(name, q)| format!("{name}={q}")));
        let standin = core.spawn("position controller stand-in", command);
        wait_ready(&standin);
        let mut command = core.python(repo("tests/scripts/frame_error.py"));
        command.args([base, ee, "ar_marker_0"]);
        let judge = core.spawn("frame error", command);
        wait_ready(&judge);
        Self {
            standin,
            judge,
            _goal: goal_peer,
            rsp: None,
        }
    }

    /// Debian's robot_state_publisher on the stand-in's `/joint_states` and
    /// `/robot_description` (set by the launch file).
    pub fn start_robot_state_publisher(&mut self, core: &Roscore) {
        let rsp = core.spawn(
            "robot_state_publisher",
            core.command("/usr/lib/robot_state_publisher/robot_state_publisher"),
        );
        assert!(
            core.wait_for_publisher("/tf_static", "/robot_state_publisher", TIMEOUT),
            "robot_state_publisher:\n{}",
            rsp.output()
        );
        self.rsp = Some(rsp);
    }

    /// The judge's latest error (m, rad), once it has one.
    #[must_use]
    pub fn error(&self) -> Option<(f64, f64)> {
        records(&self.judge)
            .iter()
            .rev()
            .find(|r| r["topic"] == "error")
            .map(|r| (r["p"].as_f64().unwrap(), r["r"].as_f64().unwrap()))
    }

    /// The stand-in's latest state line.
    #[must_use]
    pub fn state(&self) -> Value {
        records(&self.standin)
            .into_iter()
            .rev()
            .find(|r| r["topic"] == "state")
            .unwrap_or_else(|| panic!("no state:\n{}", self.standin.output()))
    }

    /// The commands the stand-in received.
    #[must_use]
    pub fn commands(&self) -> Vec<Value> {
        records(&self.standin)
            .into_iter()
            .filter(|r| r["topic"] == "command")
            .collect()
    }

    /// Waits `settle` and then checks the arm: within (`position`, `orientation`) of the
    /// goal by the judge, no limit exceeded, no message that broke the interface.
    /// Returns the judged error.
    pub fn assert_settled_at_goal(
        &self,
        settle: Duration,
        (position, orientation): (f64, f64),
    ) -> (f64, f64) {
        std::thread::sleep(settle);
        let error = self
            .error()
            .unwrap_or_else(|| panic!("no judged error:\n{}", self.judge.output()));
        let state = self.state();
        assert!(
            error.0 <= position && error.1 <= orientation,
            "the arm settled {error:?} (m, rad) from the goal; stand-in state {state}"
        );
        // null: no joint with position limits.
        let excess = state["excess"].as_f64().unwrap_or(f64::NEG_INFINITY);
        assert!(excess <= 0.0, "a joint {excess} beyond its limits: {state}");
        assert_eq!(state["bad"], serde_json::json!([]), "{state}");
        error
    }
}

/// Waits for `e_success` on the recorder `rec` (fails on `e_failure` or after
/// [`RUN_TIMEOUT`]); returns the records.
pub fn wait_for_success(rec: &Peer, node: &Peer) -> Vec<Value> {
    let deadline = Instant::now() + RUN_TIMEOUT;
    loop {
        let all = records(rec);
        let events: Vec<&Value> = all.iter().filter(|r| r["topic"] == "event").collect();
        assert!(
            events.iter().all(|r| r["data"] != "e_failure"),
            "e_failure:\n{}",
            node.output()
        );
        if events.iter().any(|r| r["data"] == "e_success") {
            return all;
        }
        assert!(
            Instant::now() < deadline,
            "no e_success:\n{}",
            node.output()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}
