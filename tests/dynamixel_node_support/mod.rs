//! Shared parts of the Dynamixel node tests: the emulated servo bus as a process
//! (`whole_body_servo dynamixel-emulator`, driven through its stdin commands), a joint
//! table for it, and the messages a `tests/scripts/record_topics.py` peer recorded.
#![allow(dead_code)]

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use crate::support::ros_harness::{Peer, Roscore};

/// The binary under test.
pub const BINARY: &str = env!("CARGO_BIN_EXE_whole_body_servo");

/// The shipped joint table (MBot's Cyton Gamma 1500, protocol 1.0 MX servos).
pub fn shipped_table() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("config/cyton_gamma_1500_dynamixel.yaml")
}

/// The shipped table with a reply timeout of 0.1 s instead of 0.02 s (the emulator's
/// thread shares 2 loaded cores with the node; a real servo answers within 1 ms), written
/// to `dir`. The port stays `/dev/ttyUSB0`: tests set `_port:=`.
pub fn test_table(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(shipped_table()).expect("shipped joint table");
    assert!(text.contains("reply_timeout: 0.02"), "table layout changed");
    let path = dir.join("cyton_test.yaml");
    std::fs::write(
        &path,
        text.replace("reply_timeout: 0.02", "reply_timeout: 0.1"),
    )
    .expect("write the test table");
    path
}

/// `dynamixel-emulator` in a child process: its stdin is our command pipe, its stdout
/// lines arrive through a reader thread. Stopped on drop (stdin closed, then SIGKILL by
/// PID after 10 s).
pub struct Emulator {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
    /// The pty symlink the driver opens.
    pub link: PathBuf,
}

/// What `state <id>` reports of one emulated servo.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoState {
    /// Servo angle, rad from the centre tick (= joint angle for the shipped table).
    pub angle: f64,
    /// Velocity its registers command, rad/s.
    pub velocity: f64,
    /// Torque on.
    pub torque: bool,
}

impl Emulator {
    /// Starts the emulator for `table` with its pty at `link`; waits for `ready`.
    pub fn start(table: &Path, link: &Path) -> Emulator {
        let mut child = Command::new(BINARY)
            .args(["dynamixel-emulator", "--config"])
            .arg(table)
            .arg("--link")
            .arg(link)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start dynamixel-emulator");
        let stdout = child.stdout.take().expect("emulator stdout");
        let (sender, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if sender.send(line).is_err() {
                    break;
                }
            }
        });
        let stdin = child.stdin.take();
        let mut emulator = Emulator {
            child,
            stdin,
            lines,
            link: link.to_path_buf(),
        };
        let ready = emulator.next_line(Duration::from_secs(30));
        assert_eq!(ready, format!("ready {}", link.display()));
        emulator
    }

    fn next_line(&mut self, timeout: Duration) -> String {
        self.lines
            .recv_timeout(timeout)
            .unwrap_or_else(|e| panic!("no line from the emulator within {timeout:?}: {e}"))
    }

    /// Sends one command line; returns the answer after `ok ` (panics on `error`).
    pub fn command(&mut self, line: &str) -> String {
        let stdin = self.stdin.as_mut().expect("emulator stdin open");
        writeln!(stdin, "{line}").expect("write to the emulator");
        stdin.flush().expect("flush the emulator's stdin");
        let answer = self.next_line(Duration::from_secs(10));
        answer
            .strip_prefix("ok ")
            .unwrap_or_else(|| panic!("emulator refused {line:?}: {answer}"))
            .to_owned()
    }

    /// The state of servo `id`.
    pub fn state(&mut self, id: u8) -> ServoState {
        let answer = self.command(&format!("state {id}"));
        let words: Vec<&str> = answer.split_whitespace().collect();
        assert_eq!(words.len(), 5, "{answer}");
        ServoState {
            angle: words[2].parse().expect("angle"),
            velocity: words[3].parse().expect("velocity"),
            torque: words[4] == "1",
        }
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        drop(self.stdin.take()); // end of input: the emulator exits and removes the link
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One JointState message as recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedJointState {
    /// Wall time it was received, s.
    pub received: f64,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions, rad.
    pub position: Vec<f64>,
    /// Velocities, rad/s.
    pub velocity: Vec<f64>,
    /// Efforts, N·m.
    pub effort: Vec<f64>,
}

impl RecordedJointState {
    /// Position of joint `name`.
    pub fn position_of(&self, name: &str) -> f64 {
        let i = self
            .name
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("{name} not in {self:?}"));
        self.position[i]
    }

    /// Velocity of joint `name`.
    pub fn velocity_of(&self, name: &str) -> f64 {
        let i = self
            .name
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("{name} not in {self:?}"));
        self.velocity[i]
    }
}

/// A `record_topics.py` peer.
pub struct Recorder {
    peer: Peer,
}

fn floats(value: &serde_json::Value, key: &str) -> Vec<f64> {
    value[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} missing in {value}"))
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect()
}

impl Recorder {
    /// Starts the recorder as node `/wbs_recorder` on `topics` (`topic:JointState` or
    /// `topic:String`) and waits until it subscribes to all of them.
    pub fn start(core: &Roscore, topics: &[&str]) -> Recorder {
        let script = format!(
            "{}/tests/scripts/record_topics.py",
            env!("CARGO_MANIFEST_DIR")
        );
        let mut command = core.python(script);
        command.args(topics).arg("__name:=wbs_recorder");
        let peer = core.spawn("record_topics", command);
        for spec in topics {
            let topic = spec.rsplit_once(':').expect("topic:type").0;
            assert!(
                core.wait_for_subscriber(topic, "/wbs_recorder", Duration::from_secs(60)),
                "recorder did not subscribe to {topic}:\n{}",
                peer.output()
            );
        }
        Recorder { peer }
    }

    fn messages(&self, topic: &str) -> Vec<serde_json::Value> {
        self.peer
            .stdout()
            .lines()
            .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
            .filter(|value| value["topic"] == topic)
            .collect()
    }

    /// The JointState messages received on `topic` so far.
    pub fn joint_states(&self, topic: &str) -> Vec<RecordedJointState> {
        self.messages(topic)
            .iter()
            .map(|value| RecordedJointState {
                received: value["received"].as_f64().expect("received"),
                name: value["name"]
                    .as_array()
                    .expect("name")
                    .iter()
                    .map(|n| n.as_str().expect("name").to_owned())
                    .collect(),
                position: floats(value, "position"),
                velocity: floats(value, "velocity"),
                effort: floats(value, "effort"),
            })
            .collect()
    }

    /// The String messages received on `topic` so far.
    pub fn strings(&self, topic: &str) -> Vec<String> {
        self.messages(topic)
            .iter()
            .map(|value| value["data"].as_str().expect("data").to_owned())
            .collect()
    }

    /// Waits until `condition` holds for the JointState messages of `topic`; returns
    /// them. Panics (with everything recorded) after `timeout`.
    pub fn wait_joint_states(
        &self,
        topic: &str,
        timeout: Duration,
        what: &str,
        condition: impl Fn(&[RecordedJointState]) -> bool,
    ) -> Vec<RecordedJointState> {
        let deadline = Instant::now() + timeout;
        loop {
            let states = self.joint_states(topic);
            if condition(&states) {
                return states;
            }
            assert!(
                Instant::now() < deadline,
                "{what}: not seen within {timeout:?}; last: {:?}",
                states.last()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits until a String on `topic` contains `needle`; returns it.
    pub fn wait_string(&self, topic: &str, needle: &str, timeout: Duration) -> String {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(line) = self.strings(topic).into_iter().find(|s| s.contains(needle)) {
                return line;
            }
            assert!(
                Instant::now() < deadline,
                "no {topic} message containing {needle:?} within {timeout:?}; got {:?}",
                self.strings(topic)
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Number of JointState messages on `topic` so far.
    pub fn count(&self, topic: &str) -> usize {
        self.messages(topic).len()
    }
}

/// Current wall time, s (the recorder's `received` clock).
pub fn wall_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .expect("clock after 1970")
        .as_secs_f64()
}

/// Starts the driver node (`whole_body_servo dynamixel`) with `args` (e.g.
/// `--config`, `_port:=…`) and waits until it subscribes to every joint's command topic
/// of the shipped table.
pub fn start_driver(core: &Roscore, args: &[&str]) -> Peer {
    let mut all = vec!["dynamixel"];
    all.extend_from_slice(args);
    let node = core.spawn_node(BINARY, all);
    for joint in 0..7 {
        let topic = format!("/left_arm_joint{joint}_velocity_controller/command");
        assert!(
            core.wait_for_subscriber(&topic, "/dynamixel", Duration::from_secs(60)),
            "driver did not subscribe to {topic}:\n{}",
            node.output()
        );
    }
    node
}

/// `rostopic pub -r RATE /<joint>_velocity_controller/command std_msgs/Float64 "data: V"`
/// in the background.
pub fn publish_velocity(core: &Roscore, joint: &str, velocity: f64, rate: u32) -> Peer {
    // YAML spells NaN `.nan` (`NaN` would be a string).
    let value = if velocity.is_nan() {
        ".nan".to_owned()
    } else {
        velocity.to_string()
    };
    let mut command = core.command("rostopic");
    command.args([
        "pub".to_owned(),
        "-r".to_owned(),
        rate.to_string(),
        format!("/{joint}_velocity_controller/command"),
        "std_msgs/Float64".to_owned(),
        format!("data: {value}"),
    ]);
    core.spawn(&format!("rostopic pub {joint}"), command)
}
