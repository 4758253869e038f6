//! Smoke tests on a real roscore (Debian `ros-core`) with real rostopic / rospy peers.
//!
//! Each test starts its own roscore on a free port. The rosrust side of a test runs in a
//! child process (this test binary re-run with only that test, see
//! `support::ros_harness`), because `rosrust::init` is once per process.
#![cfg(feature = "ros")]

mod support;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use support::ros_harness::{Roscore, first_echoed_message, is_test_child, process_alive};
use whole_body_servo::msgs::{geometry_msgs, sensor_msgs, tf2_msgs};
use whole_body_servo::ros::params::private_params_as_yaml;
use whole_body_servo::servo::Stamp;
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::tf::TfBuffer;

const TIMEOUT: Duration = Duration::from_secs(60);

fn script(name: &str) -> String {
    format!("{}/tests/scripts/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn now() -> Stamp {
    Stamp::from_ros(rosrust::now())
}

/// Child side: publish a Twist on `cmd_vel` (remapped by the parent) at 10 Hz until
/// SIGINT (rosrust's handler makes `is_ok()` false) or the deadline.
fn talker_node() {
    rosrust::init("wbs_talker_default_name");
    let publisher = rosrust::publish::<geometry_msgs::Twist>("cmd_vel", 10).unwrap();
    let deadline = Instant::now() + TIMEOUT;
    let message = geometry_msgs::Twist {
        linear: geometry_msgs::Vector3 {
            x: 0.25,
            y: -0.5,
            z: 0.0,
        },
        angular: geometry_msgs::Vector3 {
            x: 0.0,
            y: 0.0,
            z: 1.125,
        },
    };
    while rosrust::is_ok() {
        assert!(Instant::now() < deadline, "not stopped by SIGINT in time");
        publisher.send(message.clone()).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    // After SIGINT publishers still work: a node can command zero before it exits
    // (give the sending threads a moment before the process ends).
    for _ in 0..3 {
        publisher.send(geometry_msgs::Twist::default()).unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
}

#[test]
fn rosrust_publisher_reaches_rostopic_echo() {
    if is_test_child("rosrust_publisher_reaches_rostopic_echo") {
        return talker_node();
    }
    let core = Roscore::start();
    let mut echo = core.command("rostopic");
    echo.args(["echo", "-n", "1", "/wbs/cmd_vel"]);
    let echo = core.spawn("rostopic echo", echo);
    let mut recorder = core.command("rostopic");
    recorder.args(["echo", "/wbs/cmd_vel"]);
    let mut recorder = core.spawn("rostopic echo (all)", recorder);
    // Remapping and node name reach rosrust::init through the child's arguments.
    let mut talker = core.spawn_test_child(
        "rosrust_publisher_reaches_rostopic_echo",
        &["cmd_vel:=/wbs/cmd_vel", "__name:=wbs_talker"],
    );
    assert!(
        core.wait_for_publisher("/wbs/cmd_vel", "/wbs_talker", TIMEOUT),
        "talker not registered as /wbs_talker on /wbs/cmd_vel:\n{}",
        talker.output()
    );
    let echoed = echo.wait_finished(TIMEOUT);
    echoed.assert_success("rostopic echo -n 1");
    let twist = first_echoed_message(&echoed.stdout);
    assert_eq!(twist["linear"]["x"].as_f64(), Some(0.25), "{twist:?}");
    assert_eq!(twist["linear"]["y"].as_f64(), Some(-0.5), "{twist:?}");
    assert_eq!(twist["angular"]["z"].as_f64(), Some(1.125), "{twist:?}");
    // SIGINT is a clean shutdown for a rosrust node: the child's loop ends, exit 0.
    let deadline = Instant::now() + TIMEOUT;
    while !recorder.stdout().contains("x: 0.25") {
        assert!(
            Instant::now() < deadline,
            "recorder got nothing:\n{}",
            recorder.output()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let ended = talker.stop();
    assert_eq!(ended, "exit status: 0", "{}", talker.output());
    assert!(
        talker.stdout().contains("test result: ok. 1 passed"),
        "the talker child ran no test:\n{}",
        talker.output()
    );
    // The last message the recorder saw is the zero command sent after SIGINT.
    recorder.stop();
    let all = recorder.stdout();
    let last = all
        .split("---")
        .map(str::trim)
        .filter(|doc| !doc.is_empty())
        .last()
        .unwrap_or_else(|| panic!("recorder got nothing:\n{}", recorder.output()));
    let twist: serde_norway::Value = serde_norway::from_str(last).unwrap();
    assert_eq!(twist["linear"]["x"].as_f64(), Some(0.0), "{last}");
    assert_eq!(twist["angular"]["z"].as_f64(), Some(0.0), "{last}");
}

/// Child side: merge /joint_states from rostopic pub (arm joints) and a rospy node
/// (head joint) until all three joints are known, fresh and right.
fn joint_state_listener() {
    rosrust::init("wbs_joint_listener");
    let cache = Arc::new(Mutex::new(JointStateCache::new()));
    let errors = Arc::new(Mutex::new(Vec::new()));
    let _subscriber = {
        let (cache, errors) = (Arc::clone(&cache), Arc::clone(&errors));
        rosrust::subscribe("/joint_states", 10, move |msg: sensor_msgs::JointState| {
            if let Err(e) = cache.lock().unwrap().update_from_msg(&msg, now()) {
                errors.lock().unwrap().push(e.to_string());
            }
        })
        .unwrap()
    };
    let names = ["left_arm_joint0", "head_pan_joint", "left_arm_joint1"];
    let deadline = Instant::now() + TIMEOUT;
    loop {
        let result = cache
            .lock()
            .unwrap()
            .positions_for(&names, now(), Duration::from_secs(2));
        match result {
            Ok(q) => {
                assert_eq!(q, vec![0.1, 0.3, -0.2]);
                break;
            }
            Err(e) => assert!(Instant::now() < deadline, "still {e}"),
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        errors.lock().unwrap().is_empty(),
        "{:?}",
        errors.lock().unwrap()
    );
}

#[test]
fn rostopic_and_rospy_publishers_reach_rosrust_subscriber() {
    if is_test_child("rostopic_and_rospy_publishers_reach_rosrust_subscriber") {
        return joint_state_listener();
    }
    let core = Roscore::start();
    let listener = core.spawn_test_child(
        "rostopic_and_rospy_publishers_reach_rosrust_subscriber",
        &[],
    );
    let mut arm = core.command("rostopic");
    arm.args([
        "pub",
        "-r",
        "10",
        "-s", // substitute header.stamp = now
        "/joint_states",
        "sensor_msgs/JointState",
        "{header: {stamp: now}, name: [left_arm_joint1, left_arm_joint0], position: [-0.2, 0.1]}",
    ]);
    let _arm = core.spawn("rostopic pub", arm);
    let _head = core.spawn(
        "publish_joint_states.py",
        core.python(script("publish_joint_states.py")),
    );
    listener
        .wait_finished(TIMEOUT)
        .assert_test_child_passed("rosrust joint_states listener");
}

/// Child side: fill a TfBuffer from /tf and /tf_static (rospy publisher) until
/// odom -> camera (dynamic + latched static) can be looked up.
fn tf_listener() {
    rosrust::init("wbs_tf_listener");
    let buffer = Arc::new(Mutex::new(TfBuffer::default()));
    // A panic in rosrust's callback thread would be lost: the errors are checked here.
    let rejected = Arc::new(Mutex::new(Vec::new()));
    let _subscribers = [("/tf", false), ("/tf_static", true)].map(|(topic, is_static)| {
        let (buffer, rejected) = (Arc::clone(&buffer), Arc::clone(&rejected));
        rosrust::subscribe(topic, 100, move |msg: tf2_msgs::TFMessage| {
            let errors = buffer.lock().unwrap().insert_tf_message(&msg, is_static);
            rejected
                .lock()
                .unwrap()
                .extend(errors.into_iter().map(|e| e.to_string()));
        })
        .unwrap()
    });
    let deadline = Instant::now() + TIMEOUT;
    let found = loop {
        match buffer
            .lock()
            .unwrap()
            .lookup_stamped("odom", "camera", Stamp::ZERO)
        {
            Ok(found) => break found,
            Err(e) => assert!(Instant::now() < deadline, "still {e}"),
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    // odom_T_base = (1 + 0.01k, 2, 0) yaw 0.5; base_T_camera = (0.1, 0, 1.2) yaw -0.25.
    let t = found.target_t_source.translation.vector;
    let k = ((t.x - 0.1 * 0.5_f64.cos() - 1.0) / 0.01).round();
    assert!(k >= 0.0, "{t}");
    let expected_x = 1.0 + 0.01 * k + 0.1 * 0.5_f64.cos();
    let expected_y = 2.0 + 0.1 * 0.5_f64.sin();
    assert!((t.x - expected_x).abs() < 1e-9, "{t}");
    assert!((t.y - expected_y).abs() < 1e-9, "{t}");
    assert!((t.z - 1.2).abs() < 1e-9, "{t}");
    let (_, _, yaw) = found.target_t_source.rotation.euler_angles();
    assert!((yaw - 0.25).abs() < 1e-9, "yaw {yaw}");
    assert!(
        !found.stamp.is_zero(),
        "time-0 lookup reports the data's stamp"
    );
    // Recent, and not from the future (a future stamp has no age: checked apart).
    let t = now();
    match t.checked_since(found.stamp) {
        Some(age) => assert!(
            age < Duration::from_secs(5),
            "stamp {} is {age:?} old",
            found.stamp
        ),
        None => assert!(
            found.stamp.checked_since(t).unwrap_or_default() < Duration::from_millis(100),
            "stamp {} is in the future of {t}",
            found.stamp
        ),
    }
    let rejected = rejected.lock().unwrap();
    assert!(rejected.is_empty(), "transforms rejected: {rejected:?}");
}

#[test]
fn rospy_tf_reaches_tf_buffer() {
    if is_test_child("rospy_tf_reaches_tf_buffer") {
        return tf_listener();
    }
    let core = Roscore::start();
    // Publisher first: the static transform is sent once, before the listener exists,
    // so it only arrives through latching.
    let _publisher = core.spawn("publish_tf.py", core.python(script("publish_tf.py")));
    assert!(
        core.wait_for_publisher("/tf_static", "/wbs_tf_publisher", TIMEOUT),
        "publish_tf.py did not come up"
    );
    core.spawn_test_child("rospy_tf_reaches_tf_buffer", &[])
        .wait_finished(TIMEOUT)
        .assert_test_child_passed("rosrust tf listener");
}

/// Child side: private parameters from `_rate:=50` (rosrust sets them at init) and
/// from rosparam (set by the parent) arrive as one YAML mapping; `__ns:=` and
/// `__name:=` place the node; `rosrust::args()` drops every `:=` argument (what a CLI
/// parser must see).
fn params_node() {
    rosrust::init("wbs_params_default");
    assert_eq!(rosrust::name(), "/robot/wbs_params");
    let args = rosrust::args();
    assert!(args.iter().all(|a| !a.contains(":=")), "{args:?}");
    assert!(args.iter().any(|a| a == "--exact"), "{args:?}");
    let params = private_params_as_yaml().unwrap();
    let expected: serde_norway::Value = serde_norway::from_str(
        "{rate: 50, frame: base_link, weights: {arm: 1.0, base: 2.5}, joints: [a, b]}",
    )
    .unwrap();
    assert_eq!(params, expected);
}

#[test]
fn private_params_arrive_as_yaml() {
    if is_test_child("private_params_arrive_as_yaml") {
        return params_node();
    }
    let core = Roscore::start();
    let mut set = core.command("rosparam");
    set.args([
        "set",
        "/robot/wbs_params",
        "{frame: base_link, weights: {arm: 1.0, base: 2.5}, joints: [a, b]}",
    ]);
    core.run(set, TIMEOUT).assert_success("rosparam set");
    core.spawn_test_child(
        "private_params_arrive_as_yaml",
        &["__ns:=/robot", "__name:=wbs_params", "_rate:=50"],
    )
    .wait_finished(TIMEOUT)
    .assert_test_child_passed("rosrust params node");
}

#[test]
fn roscore_and_peers_are_stopped_even_when_the_test_panics() {
    let pids = Arc::new(Mutex::new(Vec::new()));
    let recorded = Arc::clone(&pids);
    let outcome = std::panic::catch_unwind(move || {
        let core = Roscore::start();
        let echo = core.spawn_node("/usr/bin/rostopic", ["echo", "/never_published"]);
        let mut all = core.process_tree();
        all.push(i32::try_from(echo.pid().unwrap()).unwrap());
        assert!(
            all.len() >= 4,
            "roscore, rosmaster, rosout, rostopic: {all:?}"
        );
        assert!(all.iter().all(|&pid| process_alive(pid)));
        *recorded.lock().unwrap() = all;
        panic!("test body fails");
    });
    assert!(outcome.is_err());
    let pids = pids.lock().unwrap();
    assert!(!pids.is_empty());
    let alive: Vec<i32> = pids
        .iter()
        .copied()
        .filter(|&pid| process_alive(pid))
        .collect();
    assert!(alive.is_empty(), "still running after the panic: {alive:?}");
}
