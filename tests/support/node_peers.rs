//! Peers and helpers for the controller node's roscore tests (`ros_node.rs`,
//! `ros_faults.rs`): `rostopic pub` joint states, a rospy goal on `/tf`, the rospy
//! recorder of everything the node publishes (`tests/scripts/node_*.py`), and readers
//! of its records.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde_json::Value;
use whole_body_servo::kinematics::{ChainWorkspace, compute_jacobian};
use whole_body_servo::model::{Chain, RobotConfig};

use super::ros_harness::{Peer, Roscore};

pub const TIMEOUT: Duration = Duration::from_secs(60);
pub const NODE: &str = env!("CARGO_BIN_EXE_whole_body_servo");

pub fn repo(path: &str) -> String {
    format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))
}

pub fn pregrasp() -> (Chain, Vec<f64>) {
    let cfg = RobotConfig::from_file(repo("robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    let q = cfg.configuration("pregrasp", &chain).unwrap();
    (chain, q)
}

/// The end effector at `q` (base frame).
pub fn ee_pose(chain: &Chain, q: &[f64]) -> Isometry3<f64> {
    let mut ws = ChainWorkspace::new(chain);
    let (p, _) = compute_jacobian(chain, &mut ws, q).unwrap();
    Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

/// `rostopic pub -r 50 -s /joint_states` with the chain's joints at `q`.
pub fn publish_joint_states(core: &Roscore, chain: &Chain, q: &[f64]) -> Peer {
    let names: Vec<&str> = chain.joint_names().collect();
    let message = format!(
        "{{header: {{stamp: now}}, name: [{}], position: [{}]}}",
        names.join(", "),
        q.iter().map(f64::to_string).collect::<Vec<_>>().join(", ")
    );
    let mut command = core.command("rostopic");
    command.args([
        "pub",
        "-r",
        "50",
        "-s",
        "/joint_states",
        "sensor_msgs/JointState",
    ]);
    command.arg(message);
    core.spawn("rostopic pub joint_states", command)
}

/// The goal marker `base_link -> ar_marker_0` on /tf at 20 Hz (rospy).
pub fn publish_goal(core: &Roscore, goal: &Isometry3<f64>) -> Peer {
    publish_goal_in(core, "base_link", goal)
}

/// The goal marker `parent -> ar_marker_0` on /tf at 20 Hz (rospy).
pub fn publish_goal_in(core: &Roscore, parent: &str, goal: &Isometry3<f64>) -> Peer {
    let t = goal.translation.vector;
    let r = goal.rotation.coords;
    let mut command = core.python(repo("tests/scripts/node_goal_tf.py"));
    command.args([parent, "ar_marker_0"]);
    command.args([t.x, t.y, t.z, r.x, r.y, r.z, r.w].map(|v| v.to_string()));
    let peer = core.spawn("goal tf", command);
    // Publishing before it returns: a node started next with `autostart` gives the goal
    // only its `goal_hold_timeout` (1 s) to appear, less than rospy's start-up takes on
    // a loaded machine.
    assert!(
        core.wait_for_publisher("/tf", "/wbs_goal_tf", TIMEOUT),
        "the goal tf peer does not publish /tf:\n{}",
        peer.output()
    );
    peer
}

pub fn recorder(core: &Roscore, node: &str, cmd_vel: &str, chain: &Chain) -> Peer {
    let mut command = core.python(repo("tests/scripts/node_recorder.py"));
    command.args([node, cmd_vel]);
    command.args(chain.joint_names());
    let peer = core.spawn("recorder", command);
    let deadline = Instant::now() + TIMEOUT;
    while !peer.stdout().contains("\"ready\"") {
        assert!(
            Instant::now() < deadline,
            "recorder not ready:\n{}",
            peer.output()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    peer
}

/// The test binary is a debug build: Clarabel there is ~10× slower than in release,
/// so the per-tick solver time limit (20 ms in config/mbot.yaml) is raised.
pub const DEBUG_SOLVER_TIME: &str = "_solver_time_limit:=0.5";

pub fn start_node(core: &Roscore, args: &[&str]) -> Peer {
    let urdf = format!("_urdf_file:={}", repo("robots/mbot.urdf"));
    let mut all = vec!["node", urdf.as_str(), DEBUG_SOLVER_TIME];
    all.extend_from_slice(args);
    core.spawn_node(NODE, all)
}

pub fn send_event(core: &Roscore, node: &str, event: &str) {
    core.publish_once(
        &format!("{node}/event_in"),
        "std_msgs/String",
        &format!("data: {event}"),
    );
}

pub fn records(peer: &Peer) -> Vec<Value> {
    peer.stdout()
        .lines()
        .filter_map(|line| serde_json::from_str(line).ok())
        .collect()
}

pub fn wait_for(
    peer: &Peer,
    what: &str,
    node: &Peer,
    found: impl Fn(&[Value]) -> bool,
) -> Vec<Value> {
    let deadline = Instant::now() + TIMEOUT;
    loop {
        let all = records(peer);
        if found(&all) {
            return all;
        }
        assert!(
            Instant::now() < deadline,
            "no {what}:\n{}\n{}",
            peer.output(),
            node.output()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

pub fn diag<'a>(r: &'a Value, key: &str) -> &'a str {
    r["values"][key].as_str().unwrap_or("")
}

pub fn is_diag(r: &Value) -> bool {
    r["topic"] == "diagnostics"
}

pub fn numbers(text: &str) -> Vec<f64> {
    text.split(',')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect()
}

pub fn secs(text: &str) -> f64 {
    text.parse().unwrap()
}

pub fn events(all: &[Value]) -> Vec<String> {
    all.iter()
        .filter(|r| r["topic"] == "event")
        .map(|r| r["data"].as_str().unwrap().to_owned())
        .collect()
}

pub fn wait_subscribed(core: &Roscore, node: &str, peer: &Peer) {
    assert!(
        core.wait_for_subscriber(&format!("{node}/event_in"), node, TIMEOUT),
        "node did not come up:\n{}",
        peer.output()
    );
}

/// The end-effector velocity (base frame) a tick's command produces: arm part
/// `J(q)·q̇` plus the base twist at the end effector.
pub fn ee_velocity(chain: &Chain, q: &[f64], qd: &[f64], base: &[f64]) -> Vector3<f64> {
    let mut ws = ChainWorkspace::new(chain);
    let (p, jac) = compute_jacobian(chain, &mut ws, q).unwrap();
    let mut v = Vector3::zeros();
    for (c, qdi) in qd.iter().enumerate() {
        v += Vector3::new(jac[(0, c)], jac[(1, c)], jac[(2, c)]) * *qdi;
    }
    let r = p.translation.vector;
    v + Vector3::new(base[0] - base[2] * r.y, base[1] + base[2] * r.x, 0.0)
}
