//! Shared helpers of the controller tests: the MBot model, an ideal kinematic
//! closed loop, and reachable goals from FK of random configurations.
#![allow(dead_code)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, RngExt};
use whole_body_servo::control::{ControlParams, Controller, Mode, TickOutput};
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
use whole_body_servo::model::{BaseKind, Chain, RobotConfig};
pub use whole_body_servo::sim::BasePose;

pub fn mbot() -> (Chain, RobotConfig) {
    let cfg = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))
        .expect("robot config");
    let (_, chain) = cfg.load_chain().expect("chain");
    (chain, cfg)
}

/// The defaults of `config/mbot.yaml` for `mode`.
pub fn mbot_params(chain: &Chain, mode: Mode) -> ControlParams {
    let mut p = ControlParams::from_yaml_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"),
        chain,
    )
    .expect("config/mbot.yaml");
    p.mode = mode;
    // The tests share a loaded 2-core machine: the per-tick time limit is a real-time
    // guard (a preempted solve gives a zero command), raised here so that preemption
    // does not count as a controller failure.
    p.solver_time_limit = 1.0;
    p.validate(chain).expect("valid");
    p
}

pub fn controller(mode: Mode) -> (Controller, RobotConfig) {
    let (chain, cfg) = mbot();
    let p = mbot_params(&chain, mode);
    (Controller::new(chain, p).expect("controller"), cfg)
}

pub fn default_controller(mode: Mode, base: BaseKind) -> (Controller, RobotConfig) {
    let (chain, cfg) = mbot();
    let mut p = ControlParams::default_for(&chain, mode, base);
    p.solver_time_limit = 1.0;
    (Controller::new(chain, p).expect("controller"), cfg)
}

pub fn fk(chain: &Chain, q: &[f64]) -> Isometry3<f64> {
    let mut ws = ChainWorkspace::new(chain);
    let pose = compute_forward_kinematics(chain, &mut ws, q).expect("fk");
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector),
        UnitQuaternion::from_rotation_matrix(&pose.rotation),
    )
}

/// `q0` with every joint moved `share` of the way to the middle of its range (0 for
/// a continuous joint): a reachable configuration away from the limit zones.
pub fn toward_middle(chain: &Chain, q0: &[f64], share: f64) -> Vec<f64> {
    q0.iter()
        .zip(chain.position_limits())
        .map(|(q, l)| q + share * (l.middle_or_zero() - q))
        .collect()
}

/// One closed-loop run: ideal joints (`q += q̇Δt`, clamped to the limits) and base.
pub struct Run {
    pub q: Vec<f64>,
    pub base: BasePose,
    pub ticks: usize,
    pub reached: bool,
    pub max_base_speed: f64,
    pub last: TickOutput,
    pub failures: usize,
}

/// The true pose error of the simulated state: the end effector by FK of `q` and the
/// goal re-expressed in the base frame at `base` (m, rad) — independent of the
/// controller's own figures.
pub fn true_error(
    chain: &Chain,
    q: &[f64],
    base: &BasePose,
    world_goal: &Isometry3<f64>,
) -> (f64, f64) {
    let goal = base.odom_t_base().inverse() * world_goal;
    let ee = fk(chain, q);
    (
        (goal.translation.vector - ee.translation.vector).norm(),
        ee.rotation.angle_to(&goal.rotation),
    )
}

/// Runs until the true pose error is within the controller's tolerances (or
/// `max_ticks`), the goal fixed in the world
/// (`world_goal`, the base starting at the world origin) and re-expressed in the
/// moving base frame each tick.
pub fn run_closed_loop(
    ctl: &mut Controller,
    q0: &[f64],
    world_goal: &Isometry3<f64>,
    max_ticks: usize,
    mut each: impl FnMut(&[f64], &TickOutput),
) -> Run {
    run_closed_loop_observed(ctl, q0, world_goal, max_ticks, |_, q, out| each(q, out))
}

/// [`run_closed_loop`], the observer also seeing the controller after each tick.
pub fn run_closed_loop_observed(
    ctl: &mut Controller,
    q0: &[f64],
    world_goal: &Isometry3<f64>,
    max_ticks: usize,
    mut each: impl FnMut(&Controller, &[f64], &TickOutput),
) -> Run {
    let dt = ctl.params().dt();
    let limits = ctl.chain().position_limits();
    let mut q = q0.to_vec();
    let mut base = BasePose::default();
    let mut max_base_speed: f64 = 0.0;
    let mut failures = 0;
    // The simulated robot starts at rest (the controller may have run before).
    ctl.reset_motion();
    let (p_tol, r_tol) = (
        ctl.params().position_tolerance,
        ctl.params().orientation_tolerance,
    );
    for tick in 0..max_ticks {
        let goal = base.odom_t_base().inverse() * world_goal;
        ctl.tick(&q, &goal, None);
        let out = ctl.output();
        each(ctl, &q, out);
        if !out.status.is_ok() {
            failures += 1;
        }
        let (p_err, r_err) = true_error(ctl.chain(), &q, &base, world_goal);
        if p_err <= p_tol && r_err <= r_tol {
            return Run {
                q,
                base,
                ticks: tick,
                reached: true,
                max_base_speed,
                last: out.clone(),
                failures,
            };
        }
        for (i, qi) in q.iter_mut().enumerate() {
            *qi = (*qi + out.joint_velocities[i] * dt).clamp(limits[i].lower, limits[i].upper);
        }
        let bv = out.base_velocity;
        max_base_speed = max_base_speed.max(bv[0].hypot(bv[1])).max(bv[2].abs());
        base.integrate(bv, dt);
    }
    let last = ctl.output().clone();
    Run {
        q,
        base,
        ticks: max_ticks,
        reached: false,
        max_base_speed,
        last,
        failures,
    }
}

/// A random configuration strictly inside the limits (`shrink` of the range kept off each end).
pub fn random_q(chain: &Chain, rng: &mut impl Rng, shrink: f64) -> Vec<f64> {
    chain
        .position_limits()
        .iter()
        .map(|l| {
            let m = shrink * (l.upper - l.lower);
            rng.random_range((l.lower + m)..(l.upper - m))
        })
        .collect()
}

pub fn in_box(p: &Vector3<f64>, b: [[f64; 2]; 3]) -> bool {
    (0..3).all(|k| p[k] >= b[k][0] && p[k] <= b[k][1])
}

/// A reachable goal in box `b`: FK of a random configuration inside the limits.
pub fn reachable_goal(chain: &Chain, rng: &mut impl Rng, b: [[f64; 2]; 3]) -> Isometry3<f64> {
    loop {
        let q = random_q(chain, rng, 0.05);
        let g = fk(chain, &q);
        if in_box(&g.translation.vector, b) {
            return g;
        }
    }
}

/// "Realistic" orientation: the pregrasp orientation turned by yaw ±90° about the base z
/// and pitch ±3°.
pub fn realistic_orientation(
    nominal: &UnitQuaternion<f64>,
    rng: &mut impl Rng,
) -> UnitQuaternion<f64> {
    let yaw: f64 = rng.random_range(-90f64..90.0).to_radians();
    let pitch: f64 = rng.random_range(-3f64..3.0).to_radians();
    UnitQuaternion::from_euler_angles(0.0, pitch, yaw) * nominal
}

pub const FRONT_BOX: [[f64; 2]; 3] = [[0.35, 0.60], [-0.4, 0.4], [0.30, 0.65]];
pub const SIDE_BOX: [[f64; 2]; 3] = [[-0.4, 0.4], [0.45, 0.80], [0.35, 0.75]];
pub const BASE_FRONT_BOX: [[f64; 2]; 3] = [[0.8, 1.3], [-0.5, 0.5], [0.35, 0.60]];
pub const BASE_SIDE_BOX: [[f64; 2]; 3] = [[-1.0, 1.0], [1.0, 1.5], [0.35, 0.70]];

pub fn random_in_box(rng: &mut impl Rng, b: [[f64; 2]; 3]) -> Vector3<f64> {
    Vector3::new(
        rng.random_range(b[0][0]..b[0][1]),
        rng.random_range(b[1][0]..b[1][1]),
        rng.random_range(b[2][0]..b[2][1]),
    )
}

/// `config/mbot.yaml` as a new user would copy it to another robot: its `urdf_file`,
/// `base_frame`, `ee_frame` (and `base_kind`) replaced, every other line as shipped, and
/// the `extra` lines replacing the keys they name.
pub fn mbot_config_for(urdf: &str, base_frame: &str, ee_frame: &str, extra: &[&str]) -> String {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"))
        .expect("config/mbot.yaml");
    let key_of = |line: &str| line.split(':').next().unwrap_or_default().trim().to_owned();
    let replaced: Vec<String> = extra.iter().map(|l| key_of(l)).collect();
    let mut out: Vec<String> = text
        .lines()
        .filter(|l| !replaced.contains(&key_of(l)))
        .map(|line| match key_of(line).as_str() {
            "urdf_file" => format!("urdf_file: {urdf}"),
            "base_frame" => format!("base_frame: {base_frame}"),
            "ee_frame" => format!("ee_frame: {ee_frame}"),
            _ => line.to_owned(),
        })
        .collect();
    out.extend(extra.iter().map(|l| (*l).to_owned()));
    out.join("\n")
}

/// The path of a test robot model (`tests/models/<file>`).
pub fn test_model(file: &str) -> String {
    format!("{}/tests/models/{file}", env!("CARGO_MANIFEST_DIR"))
}

/// PR2's right-arm chain joints, `base_footprint → r_gripper_tool_frame` (a prismatic
/// torso, five revolute joints, the forearm and wrist rolls continuous).
pub const PR2_JOINTS: [&str; 8] = [
    "torso_lift_joint",
    "r_shoulder_pan_joint",
    "r_shoulder_lift_joint",
    "r_upper_arm_roll_joint",
    "r_elbow_flex_joint",
    "r_forearm_roll_joint",
    "r_wrist_flex_joint",
    "r_wrist_roll_joint",
];

/// PR2's right arm, `base_footprint → r_gripper_tool_frame` (joints [`PR2_JOINTS`]).
pub fn pr2() -> Chain {
    let chain = whole_body_servo::model::RobotModel::from_urdf_file(test_model("pr2.urdf"))
        .expect("tests/models/pr2.urdf")
        .chain("base_footprint", "r_gripper_tool_frame")
        .expect("PR2's right arm");
    assert_eq!(chain.joint_names().collect::<Vec<_>>(), PR2_JOINTS);
    chain
}
