//! Latency from a `/joint_states` message to the commands it produced, over loopback,
//! on a private roscore: the node (`whole_body_servo node`, bench profile) runs with
//! `~trigger: joint_states` at 100 Hz; this program publishes `/joint_states` at
//! 100 Hz (stamped at send) and the goal on `/tf_static`, and records when the last
//! command of each tick (`left_arm_joint6_velocity_controller/command`, published after
//! `cmd_vel` and the other joints) arrives. Prints p50 / p90 / p99 / max.
//!
//! `cargo bench --bench ros_latency` (a plain program: the figure is a distribution over
//! a real ROS transport, not a criterion statistic).

#[path = "../tests/support/ros_harness.rs"]
#[allow(dead_code)]
mod ros_harness;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ros_harness::Roscore;
use whole_body_servo::ros::msgs::{
    diagnostic_msgs, geometry_msgs, sensor_msgs, std_msgs, tf2_msgs,
};

const SAMPLES: usize = 3000;
const WARM_UP: usize = 200;

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let core = Roscore::start();
    // SAFETY-free: the environment is set before rosrust reads it (single thread here).
    let manifest = env!("CARGO_MANIFEST_DIR");
    let mut node = core.command(env!("CARGO_BIN_EXE_whole_body_servo"));
    node.args([
        "node".to_owned(),
        format!("_urdf_file:={manifest}/robots/mbot.urdf"),
        "_trigger:=joint_states".to_owned(),
        "_rate:=100".to_owned(),
        "_autostart:=true".to_owned(),
    ]);
    let node = core.spawn("node", node);
    // rosrust reads ROS_MASTER_URI at init: point it at the private master.
    unsafe {
        std::env::set_var("ROS_MASTER_URI", core.master_uri());
        std::env::set_var("ROS_IP", "127.0.0.1");
    }
    rosrust::try_init("wbs_latency_bench").expect("init rosrust");
    let names: Vec<String> = (0..7).map(|i| format!("left_arm_joint{i}")).collect();
    let q = [0.3843, -1.5306, 1.5536, -1.359, 1.2844, 0.8519, -1.2076];
    let mut goal = rosrust::publish::<tf2_msgs::TFMessage>("/tf_static", 1).unwrap();
    goal.set_latching(true);
    goal.send(tf2_msgs::TFMessage {
        transforms: vec![geometry_msgs::TransformStamped {
            header: std_msgs::Header {
                frame_id: "base_link".into(),
                ..Default::default()
            },
            child_frame_id: "ar_marker_0".into(),
            transform: geometry_msgs::Transform {
                translation: geometry_msgs::Vector3 {
                    x: 0.6,
                    y: 0.1,
                    z: 0.75,
                },
                rotation: geometry_msgs::Quaternion {
                    x: 0.0,
                    y: -std::f64::consts::FRAC_1_SQRT_2,
                    z: 0.0,
                    w: std::f64::consts::FRAC_1_SQRT_2,
                },
            },
        }],
    })
    .unwrap();
    let sent_at = Arc::new(Mutex::new(None::<Instant>));
    let latencies = Arc::new(Mutex::new(Vec::<f64>::with_capacity(SAMPLES)));
    let _sub = {
        let (sent_at, latencies) = (Arc::clone(&sent_at), Arc::clone(&latencies));
        rosrust::subscribe(
            "/left_arm_joint6_velocity_controller/command",
            100,
            move |_: std_msgs::Float64| {
                if let Some(t) = sent_at.lock().unwrap().take() {
                    latencies.lock().unwrap().push(t.elapsed().as_secs_f64());
                }
            },
        )
        .unwrap()
    };
    // The node's own tick time (controller: kinematics + Clarabel), from ~diagnostics.
    let tick_times = Arc::new(Mutex::new(Vec::<f64>::new()));
    let _diag = {
        let tick_times = Arc::clone(&tick_times);
        rosrust::subscribe(
            "/whole_body_servo/diagnostics",
            100,
            move |m: diagnostic_msgs::DiagnosticArray| {
                let value = m
                    .status
                    .iter()
                    .flat_map(|s| &s.values)
                    .find(|kv| kv.key == "tick_time");
                if let Some(t) = value.and_then(|kv| kv.value.parse::<f64>().ok()) {
                    tick_times.lock().unwrap().push(t);
                }
            },
        )
        .unwrap()
    };
    let joints = rosrust::publish::<sensor_msgs::JointState>("/joint_states", 10).unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while joints.subscriber_count() == 0 || latencies.lock().unwrap().is_empty() {
        assert!(Instant::now() < deadline, "node not up:\n{}", node.output());
        *sent_at.lock().unwrap() = Some(Instant::now());
        send(&joints, &names, &q);
        std::thread::sleep(Duration::from_millis(10));
    }
    latencies.lock().unwrap().clear();
    let mut next = Instant::now();
    for _ in 0..SAMPLES + WARM_UP {
        next += Duration::from_millis(10);
        *sent_at.lock().unwrap() = Some(Instant::now());
        send(&joints, &names, &q);
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    std::thread::sleep(Duration::from_millis(100));
    let mut all = latencies.lock().unwrap().clone();
    let lost = (SAMPLES + WARM_UP).saturating_sub(all.len());
    let mut measured: Vec<f64> = all.drain(WARM_UP.min(all.len())..).collect();
    measured.sort_by(f64::total_cmp);
    let pct = |p: f64| measured[((measured.len() - 1) as f64 * p).round() as usize] * 1e3;
    println!(
        "joint_states -> commands latency over loopback at 100 Hz ({} ticks, {lost} without a reply): \
         p50 {:.3} ms, p90 {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        measured.len(),
        pct(0.5),
        pct(0.9),
        pct(0.99),
        pct(1.0)
    );
    let mut ticks = tick_times.lock().unwrap().clone();
    ticks.sort_by(f64::total_cmp);
    if !ticks.is_empty() {
        let p = |q: f64| ticks[((ticks.len() - 1) as f64 * q).round() as usize] * 1e3;
        println!(
            "of which the controller tick (kinematics + Clarabel): p50 {:.3} ms, p99 {:.3} ms",
            p(0.5),
            p(0.99)
        );
    }
}

fn send(p: &rosrust::Publisher<sensor_msgs::JointState>, names: &[String], q: &[f64]) {
    p.send(sensor_msgs::JointState {
        header: std_msgs::Header {
            stamp: rosrust::now(),
            ..Default::default()
        },
        name: names.to_vec(),
        position: q.to_vec(),
        ..Default::default()
    })
    .unwrap();
}
