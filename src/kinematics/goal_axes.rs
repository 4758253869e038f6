//! [`GoalAxes`]: which components of a goal pose are tracked, for arms that cannot
//! reach every pose (a 5-DoF arm tracks a position and a pointing direction).
//!
//! Position axes are the base (chain root) frame's `x, y, z`; rotation axes `rx, ry,
//! rz` are about the GOAL frame's own axes, so `[x, y, z, rx, ry]` leaves the rotation
//! about the tool's z axis free. The constrained orientation error is:
//!
//! * all three rotation axes: the rotation vector `log(R_g R_cᵀ)` (base frame), as
//!   for a full pose;
//! * two of them (axis `a` free): the smallest rotation that turns the tool's `a` axis
//!   onto the goal's (`θ = ∠(R_c e_a, R_g e_a)` about `R_c e_a × R_g e_a`), written in
//!   the goal frame: its `a` component is 0, so it leaves the rotation about `a` free.
//!   (The log of the whole rotation would not do: with a large rotation about the free
//!   axis its other components turn by up to 90° against the tilt that has to be
//!   corrected, and the tracking would circle instead of converging.)
//! * one of them (axis `b`): the twist of `R_g R_cᵀ` about the goal's `b` axis (the
//!   swing–twist decomposition), written in the goal frame;
//! * none: zero.
//!
//! So that a tracking step acts on the same components, the angular rows of a
//! Jacobian are rotated into the goal frame with the error when one or two rotation
//! axes are constrained ([`GoalAxes::express_jacobian`]).

use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The six components of a goal pose a controller or an IK tracks:
/// `[x, y, z, rx, ry, rz]` (see the module docs for the frames). Default all six.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "Vec<String>", into = "Vec<String>")]
pub struct GoalAxes([bool; 6]);

/// The names of the six components, in order.
pub const AXIS_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

impl Default for GoalAxes {
    fn default() -> Self {
        Self::ALL
    }
}

impl TryFrom<Vec<String>> for GoalAxes {
    type Error = String;
    fn try_from(names: Vec<String>) -> Result<Self, String> {
        Self::from_names(names.iter().map(String::as_str))
    }
}

impl From<GoalAxes> for Vec<String> {
    fn from(axes: GoalAxes) -> Self {
        axes.names().map(str::to_owned).collect()
    }
}

/// A constrained pose error: see [`GoalAxes::pose_error`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisError {
    /// `[p_g − p_c (base frame, m); rotation vector θ·axis (rad)]` with the free
    /// components 0; the rotation part about the goal frame's axes when
    /// [`GoalAxes::angular_in_goal_frame`], else about the base frame's.
    pub error: [f64; 6],
    /// The norm of the constrained position components (m).
    pub position: f64,
    /// The constrained rotation angle (rad, in `[0, π]`).
    pub angle: f64,
}

impl GoalAxes {
    /// All six components (a full pose).
    pub const ALL: Self = Self([true; 6]);

    /// The axes named (`x`, `y`, `z`, `rx`, `ry`, `rz`, in any order, each once; at
    /// least one).
    ///
    /// # Errors
    /// A message naming the unknown or repeated name.
    pub fn from_names<'a>(names: impl IntoIterator<Item = &'a str>) -> Result<Self, String> {
        let mut axes = [false; 6];
        for name in names {
            let Some(k) = AXIS_NAMES.iter().position(|a| *a == name) else {
                return Err(format!(
                    "unknown axis '{name}'{} (axes: x, y, z, rx, ry, rz)",
                    crate::model::closest_name::did_you_mean(name, AXIS_NAMES)
                ));
            };
            if axes[k] {
                return Err(format!("axis '{name}' is named twice"));
            }
            axes[k] = true;
        }
        if !axes.contains(&true) {
            return Err("no axis given (at least one of x, y, z, rx, ry, rz)".into());
        }
        Ok(Self(axes))
    }

    /// The names of the constrained axes, in `[x, y, z, rx, ry, rz]` order.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        AXIS_NAMES
            .iter()
            .zip(self.0)
            .filter(|(_, on)| *on)
            .map(|(n, _)| *n)
    }

    /// Whether every component is constrained (a full pose).
    pub fn is_all(&self) -> bool {
        self.0 == [true; 6]
    }

    /// Whether component `k` (0..6, `[x, y, z, rx, ry, rz]`) is constrained.
    pub fn constrains(&self, k: usize) -> bool {
        self.0.get(k).copied().unwrap_or(false)
    }

    /// 1 for a constrained component, 0 for a free one (weights of the tracking term).
    pub fn mask(&self) -> [f64; 6] {
        self.0.map(f64::from)
    }

    /// Whether the rotation part of [`Self::pose_error`] is about the goal frame's axes:
    /// one or two rotation axes constrained.
    pub fn angular_in_goal_frame(&self) -> bool {
        let n = self.0[3..].iter().filter(|on| **on).count();
        n == 1 || n == 2
    }

    /// The constrained pose error of `current` against `goal` (both in the base frame).
    pub fn pose_error(&self, goal: &Isometry3<f64>, current: &Isometry3<f64>) -> AxisError {
        let dp = goal.translation.vector - current.translation.vector;
        let mut error = [0.0; 6];
        let mut position = 0.0;
        for k in 0..3 {
            if self.0[k] {
                error[k] = dp[k];
                position += dp[k] * dp[k];
            }
        }
        let (rotation, angle) = self.rotation_error(&goal.rotation, &current.rotation);
        error[3..].copy_from_slice(rotation.as_slice());
        AxisError {
            error,
            position: position.sqrt(),
            angle,
        }
    }

    /// The constrained position distance (m) and rotation angle (rad) between `goal`
    /// and `current` (a success judgement on the constrained axes). With every axis
    /// constrained: `‖p_g − p_c‖` and the angle between the orientations.
    pub fn distance(&self, goal: &Isometry3<f64>, current: &Isometry3<f64>) -> (f64, f64) {
        if self.is_all() {
            return (
                (goal.translation.vector - current.translation.vector).norm(),
                goal.rotation.angle_to(&current.rotation),
            );
        }
        let e = self.pose_error(goal, current);
        (e.position, e.angle)
    }

    /// The constrained rotation vector (see the module docs) and its angle (rad).
    fn rotation_error(
        &self,
        goal: &UnitQuaternion<f64>,
        current: &UnitQuaternion<f64>,
    ) -> (Vector3<f64>, f64) {
        let on = [self.0[3], self.0[4], self.0[5]];
        match on.iter().filter(|c| **c).count() {
            0 => (Vector3::zeros(), 0.0),
            3 => {
                let w = (goal * current.inverse()).scaled_axis();
                (w, w.norm())
            }
            2 => {
                // Swing: turn the tool's free axis onto the goal's.
                let a = on.iter().position(|c| !c).unwrap_or(2);
                let axis_c = current * Vector3::ith(a, 1.0);
                let axis_g = goal * Vector3::ith(a, 1.0);
                let cross = axis_c.cross(&axis_g);
                let (s, c) = (cross.norm(), axis_c.dot(&axis_g));
                let theta = s.atan2(c);
                let w = if s > 1e-12 {
                    cross * (theta / s)
                } else if c > 0.0 {
                    cross
                } else {
                    // Opposite: any axis at right angles turns it over.
                    (goal * Vector3::ith((a + 1) % 3, 1.0)) * theta
                };
                (goal.inverse() * w, theta)
            }
            _ => {
                // Twist of R_g R_cᵀ about the goal's constrained axis.
                let b = on.iter().position(|c| *c).unwrap_or(2);
                let q = goal * current.inverse();
                let (mut w, mut v) = (q.w, q.imag());
                if w < 0.0 {
                    w = -w;
                    v = -v;
                }
                let axis_g = goal * Vector3::ith(b, 1.0);
                let phi = 2.0 * v.dot(&axis_g).atan2(w);
                (Vector3::ith(b, phi), phi.abs())
            }
        }
    }

    /// Expresses the angular rows of `jacobian` (6 × k, base frame, `[linear;
    /// angular]`) about the goal frame's axes when [`Self::angular_in_goal_frame`] (so
    /// that it maps velocities onto [`Self::pose_error`]'s components); with
    /// `zero_free`, also zeroes the rows of the free components.
    pub fn express_jacobian(
        &self,
        goal: &Isometry3<f64>,
        jacobian: &mut nalgebra::Matrix6xX<f64>,
        zero_free: bool,
    ) {
        if self.angular_in_goal_frame() {
            let rt: Matrix3<f64> = Rotation3::from(goal.rotation).inverse().into_inner();
            for mut col in jacobian.column_iter_mut() {
                let w = rt * Vector3::new(col[3], col[4], col[5]);
                col[3] = w.x;
                col[4] = w.y;
                col[5] = w.z;
            }
        }
        if zero_free {
            for k in 0..6 {
                if !self.0[k] {
                    jacobian.row_mut(k).fill(0.0);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
        Isometry3::from_parts(
            Vector3::from(xyz).into(),
            UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
        )
    }

    #[test]
    fn names_round_trip_and_bad_names_are_errors() {
        let axes = GoalAxes::from_names(["x", "y", "z", "rx", "ry"]).unwrap();
        assert_eq!(
            axes.names().collect::<Vec<_>>(),
            ["x", "y", "z", "rx", "ry"]
        );
        assert!(axes.angular_in_goal_frame() && !axes.is_all());
        assert!(GoalAxes::ALL.is_all() && !GoalAxes::ALL.angular_in_goal_frame());
        let e = GoalAxes::from_names(["x", "r_z"]).unwrap_err();
        assert!(
            e.contains("'r_z'") && e.contains("did you mean 'rz'"),
            "{e}"
        );
        assert!(
            GoalAxes::from_names(["x", "x"])
                .unwrap_err()
                .contains("twice")
        );
        assert!(GoalAxes::from_names([]).is_err());
    }

    #[test]
    fn a_free_rotation_about_the_tool_axis_is_no_error() {
        let five = GoalAxes::from_names(["x", "y", "z", "rx", "ry"]).unwrap();
        let goal = pose([0.4, 0.1, 0.5], [0.3, -0.2, 1.0]);
        for spin in [0.5, 2.0, PI - 1e-9, -3.0] {
            // The same position and tool z axis, turned about it.
            let current = goal * UnitQuaternion::from_euler_angles(0.0, 0.0, spin);
            let e = five.pose_error(&goal, &current);
            assert!(e.angle < 1e-9 && e.position < 1e-12, "{spin}: {e:?}");
            let (p, r) = five.distance(&goal, &current);
            assert!(p < 1e-12 && r < 1e-9);
            assert!(GoalAxes::ALL.distance(&goal, &current).1 > 0.4);
        }
    }

    #[test]
    fn the_swing_error_is_the_tilt_of_the_tool_axis_whatever_the_spin() {
        let five = GoalAxes::from_names(["x", "y", "z", "rx", "ry"]).unwrap();
        let goal = pose([0.0; 3], [0.0; 3]);
        for spin in [0.0, 1.5, 3.0] {
            // Tilted by 0.2 rad about the goal's x axis, and spun about its own z.
            let current = pose([0.0; 3], [-0.2, 0.0, 0.0])
                * UnitQuaternion::from_euler_angles(0.0, 0.0, spin);
            let e = five.pose_error(&goal, &current);
            assert!((e.angle - 0.2).abs() < 1e-12, "{e:?}");
            // The correction is about the goal's x axis, not turned by the spin.
            assert!(
                (e.error[3] - 0.2).abs() < 1e-12 && e.error[4].abs() < 1e-12,
                "{e:?}"
            );
            assert_eq!(e.error[5], 0.0);
        }
        // Upside down: a half turn about an axis at right angles.
        let flipped = pose([0.0; 3], [PI, 0.0, 0.0]);
        let e = five.pose_error(&goal, &flipped);
        assert!((e.angle - PI).abs() < 1e-12);
        assert!(((e.error[3].powi(2) + e.error[4].powi(2)).sqrt() - PI).abs() < 1e-12);
    }

    #[test]
    fn one_rotation_axis_tracks_the_twist_about_it() {
        let yaw = GoalAxes::from_names(["x", "y", "z", "rz"]).unwrap();
        let goal = pose([0.0; 3], [0.0, 0.0, 0.5]);
        let current = pose([0.0; 3], [0.0, 0.0, 0.2]);
        let e = yaw.pose_error(&goal, &current);
        assert!((e.error[5] - 0.3).abs() < 1e-12 && (e.angle - 0.3).abs() < 1e-12);
        let position_only = GoalAxes::from_names(["x", "y", "z"]).unwrap();
        let e = position_only.pose_error(&goal, &pose([0.1, 0.0, 0.0], [1.0, 2.0, 3.0]));
        assert_eq!(e.error, [-0.1, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(e.angle, 0.0);
    }

    #[test]
    fn the_jacobian_is_rotated_into_the_goal_frame() {
        let five = GoalAxes::from_names(["x", "y", "z", "rx", "ry"]).unwrap();
        let goal = pose([0.0; 3], [0.0, 0.0, PI / 2.0]);
        let mut j = nalgebra::Matrix6xX::<f64>::zeros(1);
        j[(3, 0)] = 1.0; // turning about the base's x = about the goal's −y
        j[(0, 0)] = 2.0;
        five.express_jacobian(&goal, &mut j, true);
        assert!((j[(4, 0)] + 1.0).abs() < 1e-12 && j[(3, 0)].abs() < 1e-12);
        assert_eq!(j[(0, 0)], 2.0);
        assert_eq!(j[(5, 0)], 0.0);
    }
}
