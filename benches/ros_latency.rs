//! Latency from a `/joint_states` message to the commands it produced, over loopback,
//! on a private roscore, at 100 Hz. This program publishes `/joint_states` (stamped at
//! send) and the goal on `/tf_static`, subscribes to all eight command topics
//! (`cmd_vel` and the seven `<joint>_velocity_controller/command`, as the robot's
//! controllers do), and records when the first and the last command of each tick
//! arrive. Three runs, in one process so they compare as ratios on the same machine:
//!
//! 0. **Transport floor**: this program re-run as a rosrust node that only republishes
//!    zeros on the eight topics (under `/echo`) for each `/joint_states`: what rosrust's
//!    threads and loopback TCP cost with no controller at all.
//! 1. `whole_body_servo node` (bench profile, `~trigger: joint_states`, autostart), no
//!    `~diagnostics` subscriber (the deployed case).
//! 2. The same node with `~diagnostics` subscribed (as when recording for replay), which
//!    also gives the node's own tick time (kinematics + the solver: `solver: dense`, the
//!    default; `_solver:=clarabel` on the node for the reference).
//!
//! Prints p50 / p90 / p99 / max of each run.
//!
//! `cargo bench --bench ros_latency` (a plain program: the figure is a distribution over
//! a real ROS transport, not a criterion statistic).

#[path = "../tests/support/ros_harness.rs"]
#[allow(dead_code)]
mod ros_harness;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ros_harness::Roscore;
use whole_body_servo::msgs::{diagnostic_msgs, geometry_msgs, sensor_msgs, std_msgs, tf2_msgs};

const SAMPLES: usize = 3000;
const WARM_UP: usize = 200;
/// The argument that makes this program the transport-floor echo node.
const ECHO_NODE: &str = "--echo-node";

fn joint_names() -> Vec<String> {
    (0..7).map(|i| format!("left_arm_joint{i}")).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--list") {
        return;
    }
    if args.iter().any(|a| a == ECHO_NODE) {
        echo_node();
        return;
    }
    let core = Roscore::start();
    // rosrust reads ROS_MASTER_URI at init: point it at the private master.
    // SAFETY: single-threaded here; rosrust has not started yet.
    unsafe {
        std::env::set_var("ROS_MASTER_URI", core.master_uri());
        std::env::set_var("ROS_IP", "127.0.0.1");
    }
    rosrust::try_init("wbs_latency_bench").expect("init rosrust");
    let names = joint_names();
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
    let joints = rosrust::publish::<sensor_msgs::JointState>("/joint_states", 10).unwrap();
    let bench = Bench {
        joints,
        names,
        q: q.to_vec(),
    };

    // 0. The transport floor.
    let mut echo = core.command(std::env::current_exe().expect("path of this program"));
    echo.args([ECHO_NODE, "__name:=latency_echo", "__ns:=/echo"]);
    let mut echo = core.spawn("echo", echo);
    let floor = {
        let topics = CommandTopics::subscribe("/echo", &bench.names);
        topics.wait_for_reply(&bench, "echo node", || echo.output());
        bench.run(&topics.ticks)
    };
    echo.stop();
    report("transport floor (rosrust echo node)", &floor);

    // 1. The node, nobody listening to ~diagnostics.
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
    let topics = CommandTopics::subscribe("", &bench.names);
    topics.wait_for_reply(&bench, "node", || node.output());
    let plain = bench.run(&topics.ticks);
    report("whole_body_servo node", &plain);

    // 2. ~diagnostics recorded: the node builds and sends it after each tick's commands.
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
    let deadline = Instant::now() + Duration::from_secs(30);
    while tick_times.lock().unwrap().is_empty() {
        assert!(
            Instant::now() < deadline,
            "no diagnostics:\n{}",
            node.output()
        );
        bench.send();
        std::thread::sleep(Duration::from_millis(10));
    }
    let recorded = bench.run(&topics.ticks);
    report("whole_body_servo node, ~diagnostics subscribed", &recorded);
    let mut tick = tick_times.lock().unwrap().clone();
    tick.sort_by(f64::total_cmp);
    println!(
        "  its controller tick (kinematics + solver): p50 {:.3} ms, p99 {:.3} ms",
        percentile(&tick, 0.5),
        percentile(&tick, 0.99)
    );
    let ratio = |a: &Run, b: &Run, p: f64| percentile(&a.last, p) / percentile(&b.last, p);
    println!(
        "node / transport floor: p50 {:.2}x, p99 {:.2}x",
        ratio(&plain, &floor, 0.5),
        ratio(&plain, &floor, 0.99)
    );
}

/// The transport-floor node: for each `/joint_states`, zeros on the eight command
/// topics (relative names, so under this node's namespace), in the node's order.
fn echo_node() {
    rosrust::init("latency_echo");
    let twist = rosrust::publish::<geometry_msgs::Twist>("cmd_vel", 1).unwrap();
    let per_joint: Vec<_> = joint_names()
        .iter()
        .map(|j| {
            rosrust::publish::<std_msgs::Float64>(&format!("{j}_velocity_controller/command"), 1)
                .unwrap()
        })
        .collect();
    let _joint_states =
        rosrust::subscribe("/joint_states", 20, move |_: sensor_msgs::JointState| {
            let _ = twist.send(geometry_msgs::Twist::default());
            for p in &per_joint {
                let _ = p.send(std_msgs::Float64 { data: 0.0 });
            }
        })
        .unwrap();
    rosrust::spin();
}

/// The `/joint_states` publisher and what it sends.
struct Bench {
    joints: rosrust::Publisher<sensor_msgs::JointState>,
    names: Vec<String>,
    q: Vec<f64>,
}

impl Bench {
    fn send(&self) {
        self.joints
            .send(sensor_msgs::JointState {
                header: std_msgs::Header {
                    stamp: rosrust::now(),
                    ..Default::default()
                },
                name: self.names.clone(),
                position: self.q.clone(),
                ..Default::default()
            })
            .unwrap();
    }

    /// `WARM_UP + SAMPLES` messages at 100 Hz; the latencies after the warm-up.
    fn run(&self, ticks: &Mutex<TickArrivals>) -> Run {
        {
            let mut t = ticks.lock().unwrap();
            t.first.clear();
            t.last.clear();
        }
        let mut next = Instant::now();
        for _ in 0..SAMPLES + WARM_UP {
            next += Duration::from_millis(10);
            ticks.lock().unwrap().start();
            self.send();
            if let Some(wait) = next.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        std::thread::sleep(Duration::from_millis(100));
        let mut t = ticks.lock().unwrap();
        let lost = (SAMPLES + WARM_UP).saturating_sub(t.last.len());
        let measured = |all: &mut Vec<f64>| {
            let mut m: Vec<f64> = all.drain(WARM_UP.min(all.len())..).collect();
            m.sort_by(f64::total_cmp);
            m
        };
        Run {
            first: measured(&mut t.first),
            last: measured(&mut t.last),
            lost,
        }
    }
}

/// Subscriptions to the eight command topics under a namespace.
struct CommandTopics {
    ticks: Arc<Mutex<TickArrivals>>,
    _subscribers: Vec<rosrust::Subscriber>,
}

impl CommandTopics {
    fn subscribe(namespace: &str, names: &[String]) -> Self {
        let ticks = Arc::new(Mutex::new(TickArrivals::default()));
        let topics = 1 + names.len();
        let mut subscribers = Vec::with_capacity(topics);
        let twist_ticks = Arc::clone(&ticks);
        subscribers.push(
            rosrust::subscribe(
                &format!("{namespace}/cmd_vel"),
                100,
                move |_: geometry_msgs::Twist| twist_ticks.lock().unwrap().arrived(topics),
            )
            .unwrap(),
        );
        for j in names {
            let ticks = Arc::clone(&ticks);
            subscribers.push(
                rosrust::subscribe(
                    &format!("{namespace}/{j}_velocity_controller/command"),
                    100,
                    move |_: std_msgs::Float64| ticks.lock().unwrap().arrived(topics),
                )
                .unwrap(),
            );
        }
        Self {
            ticks,
            _subscribers: subscribers,
        }
    }

    /// Sends `/joint_states` until a tick's eight commands all came back.
    fn wait_for_reply(&self, bench: &Bench, what: &str, output: impl Fn() -> String) {
        let deadline = Instant::now() + Duration::from_secs(60);
        while self.ticks.lock().unwrap().last.is_empty() {
            assert!(Instant::now() < deadline, "{what} not up:\n{}", output());
            self.ticks.lock().unwrap().start();
            bench.send();
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// Arrival times of the commands of the tick in flight.
#[derive(Default)]
struct TickArrivals {
    sent_at: Option<Instant>,
    arrived: usize,
    /// Seconds from the joint_states send to the first / last command of each tick.
    first: Vec<f64>,
    last: Vec<f64>,
}

impl TickArrivals {
    fn start(&mut self) {
        self.sent_at = Some(Instant::now());
        self.arrived = 0;
    }

    fn arrived(&mut self, topics: usize) {
        if let Some(sent) = self.sent_at {
            self.arrived += 1;
            if self.arrived == 1 {
                self.first.push(sent.elapsed().as_secs_f64());
            }
            if self.arrived == topics {
                self.last.push(sent.elapsed().as_secs_f64());
                self.sent_at = None;
            }
        }
    }
}

/// Latencies of one run.
struct Run {
    first: Vec<f64>,
    last: Vec<f64>,
    /// Ticks whose eight commands did not all arrive before the next message.
    lost: usize,
}

/// The `p`-quantile of sorted seconds, in milliseconds.
fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize] * 1e3
}

fn report(label: &str, run: &Run) {
    let (l, f) = (&run.last, &run.first);
    println!(
        "{label}: joint_states -> all 8 commands ({} ticks, {} without a full reply): \
         p50 {:.3} ms, p90 {:.3} ms, p99 {:.3} ms, max {:.3} ms; first command p50 {:.3} ms, \
         p99 {:.3} ms",
        l.len(),
        run.lost,
        percentile(l, 0.5),
        percentile(l, 0.9),
        percentile(l, 0.99),
        percentile(l, 1.0),
        percentile(f, 0.5),
        percentile(f, 0.99),
    );
}
