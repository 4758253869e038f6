//! The rosrust adapter of `whole_body_servo sim`: the kinematic simulator on ROS in
//! place of MBot's Gazebo set-up. Subscribes `cmd_vel` (geometry_msgs/Twist) and
//! `<joint>_velocity_controller/command` (std_msgs/Float64) for each chain joint, and
//! `<pan joint>_position_controller/command` for the head (the controller's gaze; the
//! head holds the last command, without one the operator aims it at the object);
//! publishes `joint_states` (the arm and the head camera's pan joint), tf `odom →
//! base_link`, `odom` (nav_msgs/Odometry), and what the head camera sees: the object
//! marker (tf `head_camera_optical_frame → ar_marker_0`) and optionally the
//! end-effector marker (`→ ee_marker`), stamped with the image time, and `~true_error`
//! (the true end effector's distance to the object, m and rad). Real time on the
//! ROS clock; each step integrates the time since the previous one.

use std::sync::{Arc, Mutex};

use nalgebra::{Isometry3, Vector3};
use serde::Deserialize;

use super::world::{SimWorld, ViewLimits, WorldConfig};
use crate::model::{BaseKind, RobotConfig, RobotModel};
use crate::msgs::obstacle_markers::markers_from_obstacles;
use crate::msgs::tf::{isometry_from_pose_msg, transform_msg_from_isometry};
use crate::msgs::{geometry_msgs, nav_msgs, sensor_msgs, std_msgs, tf2_msgs, visualization_msgs};
use crate::ros::lock::lock;
use crate::ros::node::NodeError;
use crate::ros::params::private_params_as_yaml;
use crate::servo::Stamp;
use crate::servo::settings::{SettingsError, isometry_from_xyz_rpy};
use crate::sim::faults::{CalibrationFaults, Occlusion, PerceptionFaults};
use crate::sim::pose_distance;

/// The simulator's private parameters (units SI; poses `[x, y, z, roll, pitch, yaw]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSettings {
    /// Robot model file; empty: `/robot_description`.
    pub urdf_file: String,
    /// Base frame (chain root).
    pub base_frame: String,
    /// End-effector frame (chain tip).
    pub ee_frame: String,
    /// Odometry frame.
    pub odom_frame: String,
    /// Base kinematics.
    pub base_kind: BaseKind,
    /// Simulation steps per second (Hz).
    pub rate: f64,
    /// Start joint positions, chain order (rad); empty: `start_configuration` or zeros.
    pub start_positions: Vec<f64>,
    /// A named configuration of `robot_config` (e.g. `pregrasp`).
    pub start_configuration: String,
    /// Robot config file with the named configurations (`robots/mbot.yaml`).
    pub robot_config: String,
    /// Joints the URDF does not have, published at 0 on `joint_states` as well (every
    /// movable URDF joint is published anyway, at its simulated position).
    pub extra_joints: Vec<String>,
    /// The joints that aim the head camera (movable joints between `base_frame` and
    /// `camera_frame`; the first turns toward the object): each follows
    /// `<joint>_position_controller/command` once commanded, the operator's aim before.
    /// Every other joint on the way to the camera (a torso lift) is where the simulator
    /// has it. Empty: a fixed camera.
    pub head_joints: Vec<String>,
    /// Commands older than this are zero (s), as MBot's base controller.
    pub command_timeout: f64,
    /// The head camera's (optical) frame in the URDF: the markers are published in it.
    pub camera_frame: String,
    /// Full horizontal and vertical field of view of the camera (rad); empty: unlimited.
    pub camera_fov: Vec<f64>,
    /// Largest camera-to-marker distance at which a marker is detected (m); 0: unlimited.
    pub camera_range: f64,
    /// Capsule radius of the arm links hiding a marker behind them (m); 0: no occlusion.
    pub occlusion_radius: f64,
    /// Arm parts within this distance of a marker do not hide it (m).
    pub occlusion_clearance: f64,
    /// The object marker's tf frame.
    pub marker_frame: String,
    /// Parent of the marker tf: empty = `camera_frame`, or the odom or base frame.
    pub marker_parent: String,
    /// Object pose in odom at start.
    pub object_pose: [f64; 6],
    /// Object velocity in odom (m/s).
    pub object_velocity: [f64; 3],
    /// Publish the end-effector marker (`ee_marker_frame`, in `camera_frame`).
    pub ee_marker: bool,
    /// The end-effector marker's tf frame.
    pub ee_marker_frame: String,
    /// The end effector in the marker frame (`marker_T_ee`), as the controller's.
    pub ee_marker_offset: [f64; 6],
    /// Marker detections per second; 0: every step.
    pub marker_rate: f64,
    /// Marker latency (s).
    pub marker_latency: f64,
    /// σ of the marker position noise (m, camera frame).
    pub marker_position_noise: f64,
    /// σ of the marker orientation noise (rad).
    pub marker_orientation_noise: f64,
    /// `[mean visible, mean hidden]` spells (s) of random marker drop-outs; empty: none.
    pub marker_dropout: Vec<f64>,
    /// σ of the true arm's joint zero offsets from the model (rad).
    pub calibration_joint_offset: f64,
    /// σ of the true camera mount's position error per axis (m).
    pub calibration_camera_position: f64,
    /// σ of the true camera mount's orientation error per axis (rad).
    pub calibration_camera_orientation: f64,
    /// Seed of the perception noise and the calibration draw.
    pub seed: u64,
    /// Scene obstacles of the simulated world, each fixed in `odom_frame` (the world)
    /// or `base_frame` (riding on the base); same form as the controller's
    /// `static_obstacles`. Published as a complete scene on `obstacles_topic` and
    /// checked against the robot's true geometry every step (`~clearance`).
    pub static_obstacles: Vec<crate::model::ObstacleSpec>,
    /// Where the scene is published (`visualization_msgs/MarkerArray`, latched, once a
    /// second): by default the controller's `~obstacles` input; empty: not published
    /// (the controller then does not know the scene: a test of its absence).
    pub obstacles_topic: String,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            urdf_file: String::new(),
            base_frame: "base_link".into(),
            ee_frame: "left_arm_virtual_endeffector".into(),
            odom_frame: "odom".into(),
            base_kind: BaseKind::Omnidirectional,
            rate: 100.0,
            start_positions: Vec::new(),
            start_configuration: String::new(),
            robot_config: String::new(),
            extra_joints: Vec::new(),
            head_joints: vec!["head_pan_joint".into()],
            command_timeout: 0.25,
            camera_frame: "head_camera_optical_frame".into(),
            camera_fov: Vec::new(),
            camera_range: 0.0,
            occlusion_radius: 0.0,
            occlusion_clearance: 0.1,
            marker_frame: "ar_marker_0".into(),
            marker_parent: String::new(),
            object_pose: [0.6, 0.1, 0.75, 0.0, -std::f64::consts::FRAC_PI_2, 0.0],
            object_velocity: [0.0; 3],
            ee_marker: false,
            ee_marker_frame: "ee_marker".into(),
            ee_marker_offset: [0.0; 6],
            marker_rate: 0.0,
            marker_latency: 0.0,
            marker_position_noise: 0.0,
            marker_orientation_noise: 0.0,
            marker_dropout: Vec::new(),
            calibration_joint_offset: 0.0,
            calibration_camera_position: 0.0,
            calibration_camera_orientation: 0.0,
            seed: 0,
            static_obstacles: Vec::new(),
            obstacles_topic: "/whole_body_servo/obstacles".into(),
        }
    }
}

impl SimSettings {
    /// Parses and validates the private parameters.
    ///
    /// # Errors
    /// [`SettingsError::Invalid`] naming the key.
    pub fn from_yaml(value: &serde_norway::Value) -> Result<Self, SettingsError> {
        let invalid = |key: &str, reason: String| SettingsError::Invalid {
            key: key.into(),
            reason,
        };
        let s: SimSettings =
            serde_norway::from_value(value.clone()).map_err(|e| invalid("(sim)", e.to_string()))?;
        if !(s.rate.is_finite() && s.rate > 0.0) {
            return Err(invalid("rate", format!("{} Hz must be > 0", s.rate)));
        }
        if !(s.command_timeout.is_finite() && s.command_timeout > 0.0) {
            return Err(invalid(
                "command_timeout",
                format!("{} s must be > 0", s.command_timeout),
            ));
        }
        for (key, v) in [
            ("marker_rate", s.marker_rate),
            ("marker_latency", s.marker_latency),
            ("marker_position_noise", s.marker_position_noise),
            ("marker_orientation_noise", s.marker_orientation_noise),
            ("camera_range", s.camera_range),
            ("occlusion_radius", s.occlusion_radius),
            ("occlusion_clearance", s.occlusion_clearance),
            ("calibration_joint_offset", s.calibration_joint_offset),
            ("calibration_camera_position", s.calibration_camera_position),
            (
                "calibration_camera_orientation",
                s.calibration_camera_orientation,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(key, format!("{v} must be a finite number ≥ 0")));
            }
        }
        if !(s.marker_dropout.is_empty()
            || s.marker_dropout.len() == 2
                && s.marker_dropout.iter().all(|v| v.is_finite() && *v > 0.0))
        {
            return Err(invalid(
                "marker_dropout",
                "must be [] or [mean_visible > 0, mean_hidden > 0] (s)".into(),
            ));
        }
        if !(s.camera_fov.is_empty()
            || s.camera_fov.len() == 2
                && s.camera_fov
                    .iter()
                    .all(|v| v.is_finite() && *v > 0.0 && *v < std::f64::consts::PI))
        {
            return Err(invalid(
                "camera_fov",
                "must be [] or [horizontal, vertical] full angles in (0, π) rad".into(),
            ));
        }
        if s.camera_frame.is_empty() {
            return Err(invalid("camera_frame", "must name a frame".into()));
        }
        if !(s.marker_parent.is_empty()
            || s.marker_parent == s.camera_frame
            || s.marker_parent == s.odom_frame
            || s.marker_parent == s.base_frame)
        {
            return Err(invalid(
                "marker_parent",
                format!(
                    "'{}' must be empty (the camera frame '{}'), the odom frame '{}' or the \
                     base frame '{}'",
                    s.marker_parent, s.camera_frame, s.odom_frame, s.base_frame
                ),
            ));
        }
        if !s
            .object_pose
            .iter()
            .chain(&s.object_velocity)
            .all(|v| v.is_finite())
        {
            return Err(invalid("object_pose", "values must be finite".into()));
        }
        if !s.ee_marker_offset.iter().all(|v| v.is_finite()) {
            return Err(invalid("ee_marker_offset", "values must be finite".into()));
        }
        for o in &s.static_obstacles {
            o.validate()
                .map_err(|e| invalid("static_obstacles", e.to_string()))?;
            let frame = o.frame.trim_start_matches('/');
            if frame != s.odom_frame && frame != s.base_frame {
                return Err(invalid(
                    "static_obstacles",
                    format!(
                        "obstacle '{}': frame '{}' must be the odom frame '{}' or the base \
                         frame '{}'",
                        o.name, o.frame, s.odom_frame, s.base_frame
                    ),
                ));
            }
        }
        Ok(s)
    }

    /// The world's perception, view and calibration set-up from these parameters.
    fn world_config(&self, start: Vec<f64>) -> WorldConfig {
        let occlusion = match self.marker_dropout.as_slice() {
            [v, h] => Occlusion::Dropout {
                mean_visible: *v,
                mean_hidden: *h,
            },
            _ => Occlusion::None,
        };
        WorldConfig {
            base_kind: self.base_kind,
            start,
            object: isometry_from_xyz_rpy(&self.object_pose),
            object_velocity: Vector3::from(self.object_velocity),
            command_timeout: self.command_timeout,
            perception: PerceptionFaults {
                position_noise: self.marker_position_noise,
                orientation_noise: self.marker_orientation_noise,
                detection_rate: self.marker_rate,
                rate_jitter: 0.0,
                latency: self.marker_latency,
                occlusion,
                field_of_view: None,
            },
            view: ViewLimits {
                field_of_view: match self.camera_fov.as_slice() {
                    [h, v] => Some([*h, *v]),
                    _ => None,
                },
                max_range: if self.camera_range > 0.0 {
                    self.camera_range
                } else {
                    f64::INFINITY
                },
                occlusion_radius: self.occlusion_radius,
            },
            occlusion_clearance: self.occlusion_clearance,
            ee_marker: self
                .ee_marker
                .then(|| isometry_from_xyz_rpy(&self.ee_marker_offset)),
            calibration: CalibrationFaults {
                joint_offset: self.calibration_joint_offset,
                camera_position: self.calibration_camera_position,
                camera_orientation: self.calibration_camera_orientation,
            },
            seed: self.seed,
        }
    }
}

fn now() -> Stamp {
    Stamp::from_ros(rosrust::now())
}

fn ros_err(what: &str, e: impl std::fmt::Display) -> NodeError {
    NodeError::Ros(format!("{what}: {e}"))
}

fn stamped(
    parent: &str,
    child: &str,
    stamp: Stamp,
    pose: &Isometry3<f64>,
) -> geometry_msgs::TransformStamped {
    geometry_msgs::TransformStamped {
        header: std_msgs::Header {
            stamp: stamp.to_ros(),
            frame_id: parent.into(),
            ..Default::default()
        },
        child_frame_id: child.into(),
        transform: transform_msg_from_isometry(pose),
    }
}

/// Runs the simulator node until SIGINT/SIGTERM.
///
/// # Errors
/// [`NodeError`]: no master, bad parameters or model, ROS set-up.
pub fn run(default_name: &str) -> Result<(), NodeError> {
    rosrust::try_init(default_name).map_err(|e| NodeError::Init(e.to_string()))?;
    let s = SimSettings::from_yaml(&private_params_as_yaml()?)?;
    let model = if s.urdf_file.is_empty() {
        let text: String = rosrust::param("robot_description")
            .ok_or_else(|| NodeError::Model("bad name robot_description".into()))?
            .get()
            .map_err(|e| {
                NodeError::Model(format!("no ~urdf_file and no /robot_description: {e}"))
            })?;
        RobotModel::from_urdf_str(&text).map_err(|e| NodeError::Model(e.to_string()))?
    } else {
        RobotModel::from_urdf_file(&s.urdf_file)
            .map_err(|e| NodeError::Model(format!("{}: {e}", s.urdf_file)))?
    };
    let chain = model
        .chain(&s.base_frame, &s.ee_frame)
        .map_err(|e| NodeError::Model(e.to_string()))?;
    let start = if !s.start_positions.is_empty() {
        if s.start_positions.len() != chain.dof() {
            return Err(SettingsError::Invalid {
                key: "start_positions".into(),
                reason: format!(
                    "{} values for {} joints",
                    s.start_positions.len(),
                    chain.dof()
                ),
            }
            .into());
        }
        s.start_positions.clone()
    } else if !s.start_configuration.is_empty() {
        RobotConfig::from_file(&s.robot_config)
            .and_then(|c| c.configuration(&s.start_configuration, &chain))
            .map_err(|e| {
                NodeError::Model(format!(
                    "~start_configuration '{}' from ~robot_config '{}': {e}",
                    s.start_configuration, s.robot_config
                ))
            })?
    } else {
        vec![0.0; chain.dof()]
    };
    if !model.has_link(&s.camera_frame) {
        return Err(SettingsError::Invalid {
            key: "camera_frame".into(),
            reason: crate::sim::SimError::UnknownCameraFrame {
                frame: s.camera_frame.clone(),
                hint: model
                    .closest_link(&s.camera_frame)
                    .map(|c| format!(" (did you mean '{c}'?)"))
                    .unwrap_or_default(),
            }
            .to_string(),
        }
        .into());
    }
    let camera_chain = model.chain(&s.base_frame, &s.camera_frame).map_err(|e| {
        NodeError::Model(format!(
            "~camera_frame '{}' from ~base_frame '{}': {e}",
            s.camera_frame, s.base_frame
        ))
    })?;
    let camera = crate::sim::Camera::new(camera_chain, &s.head_joints).map_err(|e| {
        SettingsError::Invalid {
            key: "head_joints".into(),
            reason: e.to_string(),
        }
    })?;
    // Every movable URDF joint outside the chain, at 0 clamped into its limits (the
    // head's follow the camera).
    let other_joints: Vec<(String, f64)> = model
        .movable_joint_names()
        .filter(|n| chain.joint_index(n).is_none())
        .map(|n| {
            let q = model.joint_position_limits(n).map_or(0.0, |l| l.clamp(0.0));
            (n.to_owned(), q)
        })
        .collect();
    let world =
        SimWorld::new(&chain, camera, other_joints, &s.world_config(start)).map_err(|e| {
            SettingsError::Invalid {
                key: "start_positions".into(),
                reason: e.to_string(),
            }
        })?;
    let world = Arc::new(Mutex::new(world));
    let mut scene = SimScene::new(&model, &chain, &s)?;
    let started = now();
    let sim_time = move |stamp: Stamp| {
        stamp
            .checked_since(started)
            .unwrap_or_default()
            .as_secs_f64()
    };

    let joint_states = rosrust::publish::<sensor_msgs::JointState>("joint_states", 10)
        .map_err(|e| ros_err("joint_states", e))?;
    let tf_out =
        rosrust::publish::<tf2_msgs::TFMessage>("/tf", 100).map_err(|e| ros_err("/tf", e))?;
    let odom_out =
        rosrust::publish::<nav_msgs::Odometry>("odom", 10).map_err(|e| ros_err("odom", e))?;
    let true_error_out = rosrust::publish::<std_msgs::Float64MultiArray>("~true_error", 10)
        .map_err(|e| ros_err("~true_error", e))?;
    let clearance_out = rosrust::publish::<std_msgs::Float64>("~clearance", 10)
        .map_err(|e| ros_err("~clearance", e))?;
    let mut obstacles_out = match s.obstacles_topic.as_str() {
        "" => None,
        topic => {
            let mut p = rosrust::publish::<visualization_msgs::MarkerArray>(topic, 1)
                .map_err(|e| ros_err(topic, e))?;
            p.set_latching(true);
            Some(p)
        }
    };
    let mut last_scene_publish: Option<Stamp> = None;
    let _cmd_vel = {
        let world = Arc::clone(&world);
        rosrust::subscribe("cmd_vel", 10, move |m: geometry_msgs::Twist| {
            let t = sim_time(now());
            lock(&world).command_base([m.linear.x, m.linear.y, m.angular.z], t);
        })
        .map_err(|e| ros_err("cmd_vel", e))?
    };
    let _joint_commands = chain
        .joint_names()
        .enumerate()
        .map(|(i, name)| {
            let world = Arc::clone(&world);
            let topic = format!("{name}_velocity_controller/command");
            rosrust::subscribe(&topic, 10, move |m: std_msgs::Float64| {
                let t = sim_time(now());
                lock(&world).command_joint(i, m.data, t);
            })
            .map_err(|e| ros_err(&topic, e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    // The head's position controllers: the controller node's gaze (`gaze_enabled`)
    // commands the head joints here; without commands the operator aims the head.
    let head_joints: Vec<String> = lock(&world).head_joints().map(str::to_owned).collect();
    let _head_commands = head_joints
        .into_iter()
        .map(|joint| {
            let world = Arc::clone(&world);
            let topic = crate::servo::gaze::position_command_topic(&joint);
            rosrust::subscribe(&topic, 10, move |m: std_msgs::Float64| {
                lock(&world).command_head(&joint, m.data);
            })
            .map_err(|e| ros_err(&topic, e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let _object = {
        let world = Arc::clone(&world);
        let (odom, base) = (s.odom_frame.clone(), s.base_frame.clone());
        rosrust::subscribe("~object_pose", 10, move |m: geometry_msgs::PoseStamped| {
            let frame = m.header.frame_id.trim_start_matches('/');
            let Ok(pose) = isometry_from_pose_msg(&m.pose, frame, "object_pose") else {
                rosrust::ros_warn!("~object_pose: not a valid pose");
                return;
            };
            let mut w = lock(&world);
            let odom_t_object = if frame.is_empty() || frame == odom {
                pose
            } else if frame == base {
                w.base().odom_t_base() * pose
            } else {
                rosrust::ros_warn!("~object_pose: frame '{frame}' must be '{odom}' or '{base}'");
                return;
            };
            w.set_object(odom_t_object, Vector3::zeros());
        })
        .map_err(|e| ros_err("~object_pose", e))?
    };
    let mut names: Vec<String> = chain.joint_names().map(str::to_owned).collect();
    names.extend(lock(&world).other_joint_states().map(|(n, _)| n.to_owned()));
    let extra: Vec<String> = s
        .extra_joints
        .iter()
        .filter(|n| !names.contains(n))
        .cloned()
        .collect();
    names.extend(extra);
    let marker_parent = if s.marker_parent.is_empty() {
        s.camera_frame.clone()
    } else {
        s.marker_parent.clone()
    };
    rosrust::ros_info!(
        "sim: {} joints, object '{}' at {:?} in '{}', published in '{}'{}",
        chain.dof(),
        s.marker_frame,
        s.object_pose,
        s.odom_frame,
        marker_parent,
        if s.ee_marker {
            format!(", end-effector marker '{}'", s.ee_marker_frame)
        } else {
            String::new()
        }
    );

    let rate = rosrust::rate(s.rate);
    let mut last = sim_time(now());
    while rosrust::is_ok() {
        let stamp = now();
        let t = sim_time(stamp);
        let (positions, base, base_t_camera, seen, true_error) = {
            let mut w = lock(&world);
            w.step(t, (t - last).max(0.0));
            let seen = w.perceive(t);
            let mut positions = w.joint_positions().to_vec();
            positions.extend(w.other_joint_states().map(|(_, q)| q));
            let odom_t_ee = w.base().odom_t_base() * w.true_end_effector();
            let true_error = pose_distance(&odom_t_ee, &w.object());
            (
                positions,
                w.base(),
                w.base_t_camera_model(),
                seen,
                true_error,
            )
        };
        let _ = true_error_out.send(std_msgs::Float64MultiArray {
            data: vec![true_error.0, true_error.1],
            ..Default::default()
        });
        let passive = &positions[chain.dof()..];
        if let Some(clearance) =
            scene.clearance(&positions[..chain.dof()], passive, &base.odom_t_base())
        {
            let _ = clearance_out.send(std_msgs::Float64 { data: clearance });
        }
        if let Some(p) = &mut obstacles_out {
            let due = last_scene_publish
                .and_then(|at| stamp.checked_since(at))
                .is_none_or(|age| age >= std::time::Duration::from_secs(1));
            if due {
                let _ = p.send(scene.markers(stamp));
                last_scene_publish = Some(stamp);
            }
        }
        last = t;
        let mut positions = positions;
        positions.resize(names.len(), 0.0);
        let _ = joint_states.send(sensor_msgs::JointState {
            header: std_msgs::Header {
                stamp: stamp.to_ros(),
                ..Default::default()
            },
            name: names.clone(),
            position: positions,
            ..Default::default()
        });
        let odom_t_base = base.odom_t_base();
        let mut transforms = vec![stamped(&s.odom_frame, &s.base_frame, stamp, &odom_t_base)];
        // The image time as a stamp: exactly this step's stamp when there is no latency.
        let image_stamp = |image_time: f64| {
            if (image_time - t).abs() < 1e-9 {
                stamp
            } else {
                started.saturating_add(crate::servo::saturating_duration(image_time))
            }
        };
        if let Some((image_time, camera_t_marker)) = seen.object {
            // From the camera frame to the parent: the camera pose at image time is not
            // kept, so a non-camera parent uses the current one (exact without latency).
            let pose = if marker_parent == s.camera_frame {
                camera_t_marker
            } else if marker_parent == s.base_frame {
                base_t_camera * camera_t_marker
            } else {
                odom_t_base * base_t_camera * camera_t_marker
            };
            transforms.push(stamped(
                &marker_parent,
                &s.marker_frame,
                image_stamp(image_time),
                &pose,
            ));
        }
        if let Some((image_time, camera_t_marker)) = seen.ee_marker {
            transforms.push(stamped(
                &s.camera_frame,
                &s.ee_marker_frame,
                image_stamp(image_time),
                &camera_t_marker,
            ));
        }
        let _ = tf_out.send(tf2_msgs::TFMessage { transforms });
        let t_msg = transform_msg_from_isometry(&odom_t_base);
        let _ = odom_out.send(nav_msgs::Odometry {
            header: std_msgs::Header {
                stamp: stamp.to_ros(),
                frame_id: s.odom_frame.clone(),
                ..Default::default()
            },
            child_frame_id: s.base_frame.clone(),
            pose: geometry_msgs::PoseWithCovariance {
                pose: geometry_msgs::Pose {
                    position: geometry_msgs::Point {
                        x: t_msg.translation.x,
                        y: t_msg.translation.y,
                        z: 0.0,
                    },
                    orientation: t_msg.rotation,
                },
                ..Default::default()
            },
            ..Default::default()
        });
        rate.sleep();
    }
    Ok(())
}

/// The simulated world's obstacles and the robot's true geometry: the clearance the
/// controller is judged by.
struct SimScene {
    /// `(spec, shape, frame_T_obstacle, fixed in the world?)`.
    entries: Vec<(crate::model::ObstacleSpec, bool)>,
    obstacles: Vec<crate::model::Obstacle>,
    collision: Option<(
        crate::model::CollisionModel,
        crate::kinematics::CollisionWorkspace,
    )>,
    /// Whether self-collision pairs count (only with a robot config's disabled pairs).
    self_pairs: bool,
    /// Where each passive joint of the model is among the published other joints.
    passive_index: Vec<Option<usize>>,
    passive_q: Vec<f64>,
    contact_reported: bool,
}

impl SimScene {
    fn new(
        model: &RobotModel,
        chain: &crate::model::Chain,
        s: &SimSettings,
    ) -> Result<Self, NodeError> {
        let options = if s.robot_config.is_empty() {
            crate::model::CollisionOptions::default()
        } else {
            RobotConfig::from_file(&s.robot_config)
                .and_then(|c| c.collision_options())
                .map_err(|e| NodeError::Model(format!("~robot_config '{}': {e}", s.robot_config)))?
        };
        // The truth: meshes as their exact triangles.
        let collision = crate::model::CollisionModel::new(model, chain, &options)
            .and_then(|c| c.with_exact_meshes())
            .map_err(|e| NodeError::Model(format!("collision geometry: {e}")))?;
        // Each passive joint's place among the published other joints.
        let others: Vec<&str> = model
            .movable_joint_names()
            .filter(|n| chain.joint_index(n).is_none())
            .collect();
        let passive_index: Vec<Option<usize>> = collision
            .passive_joints()
            .iter()
            .map(|j| others.iter().position(|n| *n == j.name()))
            .collect();
        let collision = (!collision.bodies().is_empty()).then(|| {
            let ws = crate::kinematics::CollisionWorkspace::new(
                &collision,
                s.base_kind,
                s.static_obstacles.len(),
            );
            (collision, ws)
        });
        let entries: Vec<_> = s
            .static_obstacles
            .iter()
            .map(|o| (o.clone(), o.frame.trim_start_matches('/') == s.odom_frame))
            .collect();
        let obstacles = entries
            .iter()
            .map(|(o, _)| o.to_obstacle(&nalgebra::IsometryMatrix3::identity()))
            .collect::<Result<_, _>>()
            .map_err(|e| NodeError::Model(e.to_string()))?;
        Ok(Self {
            entries,
            obstacles,
            passive_q: vec![0.0; passive_index.len()],
            passive_index,
            collision,
            self_pairs: !s.robot_config.is_empty(),
            contact_reported: false,
        })
    }

    /// The smallest true distance (m) between the robot's bodies (meshes exact) and the
    /// obstacles (and between its own bodies, with a robot config) at `q`, with the
    /// other movable joints at `others` (the published order); `None` without
    /// collision geometry. Warns once per contact spell.
    fn clearance(
        &mut self,
        q: &[f64],
        others: &[f64],
        odom_t_base: &Isometry3<f64>,
    ) -> Option<f64> {
        let (model, ws) = self.collision.as_mut()?;
        for (slot, index) in self.passive_q.iter_mut().zip(&self.passive_index) {
            *slot = index.and_then(|i| others.get(i).copied()).unwrap_or(0.0);
        }
        let _ = ws.set_passive_positions(model, &self.passive_q);
        let base_t_odom = odom_t_base.inverse();
        let base_t_odom = nalgebra::IsometryMatrix3::from_parts(
            base_t_odom.translation,
            base_t_odom.rotation.to_rotation_matrix(),
        );
        for ((spec, in_world), o) in self.entries.iter().zip(&mut self.obstacles) {
            let placed = if *in_world {
                spec.to_obstacle(&base_t_odom)
            } else {
                spec.to_obstacle(&nalgebra::IsometryMatrix3::identity())
            };
            if let Ok(placed) = placed {
                let _ = o.set_pose(*placed.pose());
            }
        }
        ws.compute_clearance(model, q, &self.obstacles).ok()?;
        let closest = ws
            .proximities()
            .iter()
            .filter(|p| {
                self.self_pairs || matches!(p.pair, crate::kinematics::PairKind::Obstacle { .. })
            })
            .min_by(|a, b| a.distance.total_cmp(&b.distance));
        let d = closest.map_or(f64::INFINITY, |p| p.distance);
        if d <= 0.0 && !self.contact_reported {
            rosrust::ros_warn!(
                "sim: contact ({:.4} m) between the robot and {:?}",
                d,
                closest.map(|p| p.pair)
            );
        }
        self.contact_reported = d <= 0.0;
        Some(d)
    }

    /// The obstacles as a complete scene in their own frames.
    fn markers(&self, stamp: Stamp) -> visualization_msgs::MarkerArray {
        let mut array = visualization_msgs::MarkerArray::default();
        let mut first = true;
        for ((spec, _), o) in self.entries.iter().zip(&self.obstacles) {
            let Ok((shape, frame_t_obstacle)) = spec.resolve() else {
                continue;
            };
            let Ok(local) = crate::model::Obstacle::new(o.name(), shape, frame_t_obstacle) else {
                continue;
            };
            let mut one =
                markers_from_obstacles(&[local], &spec.frame, "sim_obstacles", stamp, None);
            if !first {
                one.markers.remove(0);
            }
            first = false;
            for (m, id) in one.markers.iter_mut().zip(array.markers.len()..) {
                if m.action == i32::from(visualization_msgs::Marker::ADD) {
                    m.id = i32::try_from(id).unwrap_or(i32::MAX);
                }
            }
            array.markers.extend(one.markers);
        }
        if array.markers.is_empty() {
            // An empty scene still clears what a previous run published.
            array.markers.push(visualization_msgs::Marker {
                ns: "sim_obstacles".into(),
                action: i32::from(visualization_msgs::Marker::DELETEALL),
                ..Default::default()
            });
        }
        array
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SimSettings, SettingsError> {
        SimSettings::from_yaml(&serde_norway::from_str(text).unwrap())
    }

    fn rejected_key(text: &str) -> String {
        match parse(text) {
            Err(SettingsError::Invalid { key, .. }) => key,
            other => panic!("{text}: {other:?}"),
        }
    }

    #[test]
    fn defaults_are_ideal_perception_from_the_head_camera() {
        let s = parse("{}").unwrap();
        assert_eq!(s.camera_frame, "head_camera_optical_frame");
        let c = s.world_config(vec![]);
        assert_eq!(c.perception, PerceptionFaults::default());
        assert_eq!(c.view, ViewLimits::default());
        assert_eq!(c.calibration, CalibrationFaults::default());
        assert!(c.ee_marker.is_none());
    }

    #[test]
    fn camera_parameters_are_read_and_checked() {
        let s = parse(
            "{camera_fov: [1.0, 0.8], camera_range: 2.5, occlusion_radius: 0.04, \
             ee_marker: true, ee_marker_offset: [0, 0, 0.05, 0, 0, 0], marker_dropout: [2, 0.5]}",
        )
        .unwrap();
        let c = s.world_config(vec![]);
        assert_eq!(c.view.field_of_view, Some([1.0, 0.8]));
        assert_eq!(c.view.max_range, 2.5);
        assert_eq!(c.view.occlusion_radius, 0.04);
        assert_eq!(
            c.ee_marker.map(|m| m.translation.vector.z),
            Some(0.05),
            "marker_T_ee"
        );
        assert_eq!(
            c.perception.occlusion,
            Occlusion::Dropout {
                mean_visible: 2.0,
                mean_hidden: 0.5
            }
        );
        assert_eq!(rejected_key("{camera_fov: [1.0]}"), "camera_fov");
        assert_eq!(rejected_key("{camera_fov: [4.0, 1.0]}"), "camera_fov");
        assert_eq!(rejected_key("{camera_range: -1.0}"), "camera_range");
        assert_eq!(rejected_key("{occlusion_radius: .nan}"), "occlusion_radius");
        assert_eq!(
            rejected_key("{calibration_joint_offset: -0.1}"),
            "calibration_joint_offset"
        );
        assert_eq!(rejected_key("{marker_parent: map}"), "marker_parent");
        assert_eq!(rejected_key("{camera_frame: ''}"), "camera_frame");
        assert_eq!(
            rejected_key("{ee_marker_offset: [0, 0, .inf, 0, 0, 0]}"),
            "ee_marker_offset"
        );
        assert_eq!(rejected_key("{camera_fovv: []}"), "(sim)");
    }
}
