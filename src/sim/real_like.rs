//! [`RealLikeConfig`]: the one file (`config/real_like.yaml`) that holds every
//! parameter of the real-robot-like model the experiment's `real-*` rows run through —
//! the marker detector (noise, rate, jitter, latency, drop-outs), the head camera
//! (field of view, range, pan limits), which parts of the robot hide the marker, the
//! joints (encoder noise, backlash), the calibration error, and how the rows compared
//! with the paper judge a reported success (the experimenters' eye). The file documents
//! each value with its unit (REP 103: m, rad, s) and the paper's evidence for it.
//!
//! Every key is required and unknown keys are refused, so a file says all of the
//! model; [`RealLikeConfig::validate`] checks each value's range and names the key.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::faults::{CalibrationFaults, CameraView, JointFaults, Occlusion, PerceptionFaults};
use super::trial::{Faults, SuccessJudge};

/// The repository's file, built in: what `experiment` uses without `--real-like-config`.
pub const DEFAULT_REAL_LIKE_YAML: &str = include_str!("../../config/real_like.yaml");

/// Why a real-like config cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RealLikeError {
    /// The file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not YAML of the expected shape (missing or unknown key, wrong type).
    #[error("{origin}: {reason}")]
    Yaml {
        /// The file, or `built-in` for [`DEFAULT_REAL_LIKE_YAML`] and strings.
        origin: String,
        /// The parser's message (it names the key and the line).
        reason: String,
    },
    /// A value out of its range.
    #[error("{origin}: {key}: {reason}")]
    Invalid {
        /// The file, or `built-in`.
        origin: String,
        /// The key, as `section.key`.
        key: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

/// Random drop-outs of the goal marker's detection (blur, glare, the marker's grazing
/// view): visible and hidden spells with exponential durations (s).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DropoutSection {
    /// Mean visible spell (s).
    pub mean_visible: f64,
    /// Mean hidden spell (s).
    pub mean_hidden: f64,
}

/// The marker detector (both the object marker and the end-effector marker).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DetectorSection {
    /// σ of the marker position noise per axis, camera frame (m).
    pub position_noise: f64,
    /// σ of the marker orientation noise per axis (rad).
    pub orientation_noise: f64,
    /// Detections per second (Hz), > 0.
    pub detection_rate: f64,
    /// Period jitter as a fraction in `[0, 1)`: the period is uniform in `(1 ± jitter)/rate`.
    pub rate_jitter: f64,
    /// Image-to-detection delay (s).
    pub latency: f64,
    /// Random drop-outs of the goal marker; `null`: none.
    pub dropout: Option<DropoutSection>,
}

/// The head camera.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    /// Full horizontal and vertical field of view (rad), each in `(0, π)`.
    pub field_of_view: [f64; 2],
    /// Largest camera-to-marker distance of a detection (m), > 0.
    pub max_range: f64,
    /// Pan joint limits `[lower, upper]` (rad); the URDF's still bound them.
    pub pan_limits: [f64; 2],
}

/// What hides the goal marker from the camera.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OcclusionSection {
    /// URDF links whose collision primitives hide a marker behind them.
    pub links: Vec<String>,
    /// Taken off every side of those collision primitives (m, ≥ 0): they are
    /// envelopes around the parts the camera sees.
    pub envelope_margin: f64,
    /// The last metres of the line of sight not tested (the surface the marker lies
    /// on), m, ≥ 0.
    pub marker_clearance: f64,
    /// Whether the arm (not the hand carrying it) can hide the end-effector marker.
    pub ee_marker_occluded: bool,
}

/// How the experimenters judged a reported success in the rows compared with the paper:
/// a calibration failure only when the true error exceeds a tolerance by more than they
/// could see ([`SuccessJudge::Observer`]).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverSection {
    /// The smallest position shift an observer sees (m, ≥ 0).
    pub position_resolution: f64,
    /// The smallest orientation shift an observer sees (rad, ≥ 0).
    pub orientation_resolution: f64,
}

/// The whole real-robot-like model (see the module documentation).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RealLikeConfig {
    /// The marker detector.
    pub detector: DetectorSection,
    /// The head camera.
    pub camera: CameraSection,
    /// What hides the marker.
    pub occlusion: OcclusionSection,
    /// Encoder noise and backlash of the arm joints.
    pub joints: JointFaults,
    /// Calibration error magnitudes, drawn per trial.
    pub calibration: CalibrationFaults,
    /// How the rows compared with the paper judge a reported success.
    pub observer: ObserverSection,
}

impl RealLikeConfig {
    /// The repository's file ([`DEFAULT_REAL_LIKE_YAML`]).
    ///
    /// # Panics
    /// Never for the repository's file, which a unit test parses and validates.
    #[must_use]
    pub fn repo_default() -> Self {
        Self::from_yaml_str(DEFAULT_REAL_LIKE_YAML, "built-in")
            .unwrap_or_else(|e| panic!("config/real_like.yaml is invalid: {e}"))
    }

    /// Reads and validates a file.
    ///
    /// # Errors
    /// [`RealLikeError`] naming the file and the key.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, RealLikeError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| RealLikeError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_yaml_str(&text, &path.display().to_string())
    }

    /// Parses and validates YAML text; `origin` names it in errors.
    ///
    /// # Errors
    /// [`RealLikeError::Yaml`] or [`RealLikeError::Invalid`].
    pub fn from_yaml_str(text: &str, origin: &str) -> Result<Self, RealLikeError> {
        let cfg: Self = serde_norway::from_str(text).map_err(|e| RealLikeError::Yaml {
            origin: origin.to_owned(),
            reason: e.to_string(),
        })?;
        cfg.validate()
            .map_err(|(key, reason)| RealLikeError::Invalid {
                origin: origin.to_owned(),
                key,
                reason,
            })?;
        Ok(cfg)
    }

    /// Checks every value's range: `Err((key, reason))` for the first bad one.
    ///
    /// # Errors
    /// The key (`section.key`) and what is wrong.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let d = &self.detector;
        let c = &self.camera;
        let nonneg = [
            ("detector.position_noise", d.position_noise),
            ("detector.orientation_noise", d.orientation_noise),
            ("detector.latency", d.latency),
            (
                "occlusion.marker_clearance",
                self.occlusion.marker_clearance,
            ),
            ("occlusion.envelope_margin", self.occlusion.envelope_margin),
            ("joints.encoder_noise", self.joints.encoder_noise),
            ("joints.backlash", self.joints.backlash),
            ("calibration.joint_offset", self.calibration.joint_offset),
            (
                "calibration.camera_position",
                self.calibration.camera_position,
            ),
            (
                "calibration.camera_orientation",
                self.calibration.camera_orientation,
            ),
            (
                "observer.position_resolution",
                self.observer.position_resolution,
            ),
            (
                "observer.orientation_resolution",
                self.observer.orientation_resolution,
            ),
        ];
        for (key, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err((key, format!("{v} must be finite and ≥ 0")));
            }
        }
        let positive = [
            ("detector.detection_rate", d.detection_rate),
            ("camera.max_range", c.max_range),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err((key, format!("{v} must be finite and > 0")));
            }
        }
        if !(0.0..1.0).contains(&d.rate_jitter) {
            return Err((
                "detector.rate_jitter",
                format!("{} must be in [0, 1)", d.rate_jitter),
            ));
        }
        if let Some(o) = d.dropout {
            for (key, v) in [
                ("detector.dropout.mean_visible", o.mean_visible),
                ("detector.dropout.mean_hidden", o.mean_hidden),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err((key, format!("{v} must be finite and > 0")));
                }
            }
        }
        if !c
            .field_of_view
            .iter()
            .all(|a| a.is_finite() && *a > 0.0 && *a < std::f64::consts::PI)
        {
            return Err((
                "camera.field_of_view",
                format!("{:?}: each angle must be in (0, π) rad", c.field_of_view),
            ));
        }
        let [lower, upper] = c.pan_limits;
        let pi = std::f64::consts::PI;
        if !(lower.is_finite() && upper.is_finite() && -pi <= lower && lower < upper && upper <= pi)
        {
            return Err((
                "camera.pan_limits",
                format!("{:?}: need −π ≤ lower < upper ≤ π (rad)", c.pan_limits),
            ));
        }
        if let Some(l) = self.occlusion.links.iter().find(|l| l.trim().is_empty()) {
            return Err(("occlusion.links", format!("'{l}' is not a link name")));
        }
        Ok(())
    }

    /// The judge of the rows compared with the paper (the observer of
    /// [`ObserverSection`]).
    #[must_use]
    pub fn observer_judge(&self) -> SuccessJudge {
        SuccessJudge::Observer {
            position_resolution: self.observer.position_resolution,
            orientation_resolution: self.observer.orientation_resolution,
        }
    }

    /// The simulator's faults of this model.
    #[must_use]
    pub fn faults(&self) -> Faults {
        let d = &self.detector;
        Faults {
            perception: Some(PerceptionFaults {
                position_noise: d.position_noise,
                orientation_noise: d.orientation_noise,
                detection_rate: d.detection_rate,
                rate_jitter: d.rate_jitter,
                latency: d.latency,
                occlusion: d.dropout.map_or(Occlusion::None, |o| Occlusion::Dropout {
                    mean_visible: o.mean_visible,
                    mean_hidden: o.mean_hidden,
                }),
                field_of_view: Some(self.camera.field_of_view),
            }),
            view: CameraView {
                max_range: self.camera.max_range,
                pan_limits: Some(self.camera.pan_limits),
                occluding_links: self.occlusion.links.clone(),
                occluder_margin: self.occlusion.envelope_margin,
                marker_clearance: self.occlusion.marker_clearance,
                occlude_ee_marker: self.occlusion.ee_marker_occluded,
            },
            joints: self.joints,
            calibration: self.calibration,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_repository_file_is_valid_and_complete() {
        let cfg = RealLikeConfig::from_yaml_str(DEFAULT_REAL_LIKE_YAML, "built-in").unwrap();
        let f = cfg.faults();
        let p = f.perception.unwrap();
        assert!(p.detection_rate > 0.0 && p.field_of_view.is_some());
        assert!(!f.view.occluding_links.is_empty());
        assert_eq!(RealLikeConfig::repo_default(), cfg);
    }

    fn rejected(edit: impl Fn(&mut serde_norway::Value)) -> String {
        let mut v: serde_norway::Value = serde_norway::from_str(DEFAULT_REAL_LIKE_YAML).unwrap();
        edit(&mut v);
        let text = serde_norway::to_string(&v).unwrap();
        RealLikeConfig::from_yaml_str(&text, "test.yaml")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn bad_values_missing_and_unknown_keys_are_errors_naming_the_key() {
        use serde_norway::Value;
        let err = rejected(|v| v["detector"]["latency"] = Value::from(-0.1));
        assert!(
            err.contains("test.yaml") && err.contains("detector.latency"),
            "{err}"
        );
        let err = rejected(|v| {
            v["camera"]["pan_limits"] = serde_norway::from_str("[1.0, -1.0]").unwrap()
        });
        assert!(err.contains("camera.pan_limits"), "{err}");
        let err = rejected(|v| {
            v["camera"]["field_of_view"] = serde_norway::from_str("[4.0, 1.0]").unwrap()
        });
        assert!(err.contains("camera.field_of_view"), "{err}");
        let err = rejected(|v| v["observer"]["position_resolution"] = Value::from(f64::NAN));
        assert!(err.contains("observer.position_resolution"), "{err}");
        let err = rejected(|v| {
            v["observer"]["orientation_resolution"] = Value::from(-0.01);
        });
        assert!(err.contains("observer.orientation_resolution"), "{err}");
        let err = rejected(|v| v["detector"]["rate_jitter"] = Value::from(1.0));
        assert!(err.contains("detector.rate_jitter"), "{err}");
        let err = rejected(|v| {
            v["detector"].as_mapping_mut().unwrap().remove("latency");
        });
        assert!(err.contains("latency"), "{err}");
        let err = rejected(|v| {
            v["camera"]
                .as_mapping_mut()
                .unwrap()
                .insert(Value::from("fov"), Value::from(1.0));
        });
        assert!(err.contains("fov"), "{err}");
        assert!(matches!(
            RealLikeConfig::from_file("/nonexistent/real_like.yaml"),
            Err(RealLikeError::Io { .. })
        ));
    }
}
