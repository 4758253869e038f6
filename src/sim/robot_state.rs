//! The simulated robot: joint positions and the base pose in an odometry frame,
//! integrated from ideal velocity commands (what the paper's Gazebo set-up assumed).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::error::SimError;
use crate::model::{BaseKind, PositionLimits};

/// Planar pose of the base in the odometry frame: `x`, `y` (m), `theta` (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct BasePose {
    /// Forward position in odom (m).
    pub x: f64,
    /// Left position in odom (m).
    pub y: f64,
    /// Heading about z (rad).
    pub theta: f64,
}

impl BasePose {
    /// `odom_T_base` as a 3-D transform.
    pub fn odom_t_base(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.theta),
        )
    }

    /// Moves the base for `dt` seconds at the body-frame twist `(vx, vy, wz)`
    /// (m/s, rad/s), integrated exactly (constant twist: an arc).
    pub fn integrate(&mut self, [vx, vy, wz]: [f64; 3], dt: f64) {
        let dtheta = wz * dt;
        // Displacement in the start body frame of a constant twist.
        let (dx, dy) = if dtheta.abs() < 1e-9 {
            (vx * dt, vy * dt)
        } else {
            let (s, c) = dtheta.sin_cos();
            let (a, b) = (s / wz, (1.0 - c) / wz);
            (a * vx - b * vy, b * vx + a * vy)
        };
        let (s, c) = self.theta.sin_cos();
        self.x += c * dx - s * dy;
        self.y += s * dx + c * dy;
        self.theta = wrap_angle(self.theta + dtheta);
    }
}

pub use crate::model::wrap_angle;

/// Joint positions and base pose of the simulated robot.
///
/// Velocities are applied ideally for one step and joint positions are clamped
/// to the limits, as a position-limited velocity controller would. With
/// `backlash > 0` the joint output lags the motor by up to half the dead band
/// on a direction change; encoders read the motor side.
#[derive(Debug, Clone)]
pub struct SimRobot {
    limits: Vec<PositionLimits>,
    base_kind: BaseKind,
    backlash: f64,
    motor: Vec<f64>,
    output: Vec<f64>,
    base: BasePose,
    /// Joints outside the chain (a head, fingers): held where set.
    passive_names: Vec<String>,
    passive: Vec<f64>,
}

impl SimRobot {
    /// A robot at joint positions `q` (one per limit, chain order; clamped into the
    /// limits) and the odom origin.
    ///
    /// # Errors
    /// [`SimError::StartLength`] when `q` has another length than `limits`,
    /// [`SimError::NonFiniteStart`] for a NaN or infinite position,
    /// [`SimError::InvalidLimits`] for NaN limits or `lower > upper`.
    ///
    /// ```
    /// use whole_body_servo::model::{BaseKind, PositionLimits};
    /// use whole_body_servo::sim::{SimError, SimRobot};
    /// let limits = vec![PositionLimits { lower: -1.0, upper: 1.0 }; 2];
    /// let e = SimRobot::new(limits, BaseKind::None, &[0.0], 0.0).unwrap_err();
    /// assert_eq!(e, SimError::StartLength { given: 1, required: 2 });
    /// ```
    pub fn new(
        limits: Vec<PositionLimits>,
        base_kind: BaseKind,
        q: &[f64],
        backlash: f64,
    ) -> Result<Self, SimError> {
        if q.len() != limits.len() {
            return Err(SimError::StartLength {
                given: q.len(),
                required: limits.len(),
            });
        }
        if let Some((index, &value)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SimError::NonFiniteStart { index, value });
        }
        // `f64::clamp` panics on such limits.
        if let Some((index, l)) = limits
            .iter()
            .enumerate()
            .find(|(_, l)| l.lower.partial_cmp(&l.upper).is_none_or(|o| o.is_gt()))
        {
            return Err(SimError::InvalidLimits {
                index,
                lower: l.lower,
                upper: l.upper,
            });
        }
        let q: Vec<f64> = q.iter().zip(&limits).map(|(q, l)| l.clamp(*q)).collect();
        Ok(Self {
            limits,
            base_kind,
            backlash: backlash.max(0.0),
            motor: q.clone(),
            output: q,
            base: BasePose::default(),
            passive_names: Vec::new(),
            passive: Vec::new(),
        })
    }

    /// The robot with joints outside the chain (rad or m): `names` held at `positions`
    /// (no command moves them; [`Self::set_passive_position`] does, as a head turned by
    /// its own controller), published with the chain's on `joint_states`.
    ///
    /// # Errors
    /// [`SimError::StartLength`] when the lengths differ, [`SimError::NonFiniteStart`]
    /// for a NaN or infinite position (its index counted after the chain's).
    pub fn with_passive_joints(
        mut self,
        names: Vec<String>,
        positions: Vec<f64>,
    ) -> Result<Self, SimError> {
        if names.len() != positions.len() {
            return Err(SimError::StartLength {
                given: positions.len(),
                required: names.len(),
            });
        }
        if let Some((i, &value)) = positions.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SimError::NonFiniteStart {
                index: self.limits.len() + i,
                value,
            });
        }
        self.passive_names = names;
        self.passive = positions;
        Ok(self)
    }

    /// The joints outside the chain ([`Self::with_passive_joints`]).
    pub fn passive_joint_names(&self) -> &[String] {
        &self.passive_names
    }

    /// Their positions (rad or m), in that order.
    pub fn passive_positions(&self) -> &[f64] {
        &self.passive
    }

    /// Moves the passive joint `name` to `q` (rad or m); `false` for another name or a
    /// non-finite value (nothing changes).
    pub fn set_passive_position(&mut self, name: &str, q: f64) -> bool {
        match self.passive_names.iter().position(|n| n == name) {
            Some(i) if q.is_finite() => {
                self.passive[i] = q;
                true
            }
            _ => false,
        }
    }

    /// Applies joint velocities (rad/s, chain order) and a base twist for `dt` s.
    /// Non-finite commands are treated as zero (a driver would reject them).
    pub fn apply(&mut self, joint_velocities: &[f64], base_velocity: [f64; 3], dt: f64) {
        let half = 0.5 * self.backlash;
        for (i, l) in self.limits.iter().enumerate() {
            let v = joint_velocities
                .get(i)
                .copied()
                .filter(|v| v.is_finite())
                .unwrap_or(0.0);
            self.motor[i] = l.clamp(self.motor[i] + v * dt);
            let gap = self.motor[i] - self.output[i];
            if gap > half {
                self.output[i] = self.motor[i] - half;
            } else if gap < -half {
                self.output[i] = self.motor[i] + half;
            }
        }
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let [vx, vy, wz] = base_velocity.map(finite);
        match self.base_kind {
            BaseKind::None => {}
            BaseKind::Omnidirectional => self.base.integrate([vx, vy, wz], dt),
            BaseKind::Differential => self.base.integrate([vx, 0.0, wz], dt),
        }
    }

    /// The joints' true (output side) positions (rad).
    pub fn joint_positions(&self) -> &[f64] {
        &self.output
    }

    /// What the encoders read (motor side, before noise), rad.
    pub fn encoder_positions(&self) -> &[f64] {
        &self.motor
    }

    /// The base pose in odom.
    pub fn base(&self) -> BasePose {
        self.base
    }

    /// Index of a joint within `margin` of a position limit, if any.
    pub fn joint_at_limit(&self, margin: f64) -> Option<usize> {
        self.output
            .iter()
            .zip(&self.limits)
            .position(|(q, l)| *q <= l.lower + margin || *q >= l.upper - margin)
    }
}
