//! Per-joint parameters as written in a parameter file: a list in chain order, a map
//! by joint name (joints not named keep their default), or — for some keys — one
//! number for every joint.
//!
//! ```yaml
//! joint_velocity_max: [1.0, 1.0, 0.5]                     # chain order, every joint
//! joint_acceleration_limits: {arm_1_joint: 1.5, torso_lift_joint: 0.05}
//! joint_braking_margin: 0.008                             # every joint
//! ```

use serde_norway::Value;

use super::ControlError;
use crate::model::Chain;
use crate::model::closest_name::{did_you_mean, name_list};

/// A per-joint parameter's value as written.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum PerJoint {
    /// One value per entry, in chain order.
    List(Vec<f64>),
    /// Values by joint name, in the file's order.
    Map(Vec<(String, f64)>),
    /// One value (for every joint the key applies to).
    Scalar(f64),
}

/// A number of a parameter file: YAML integers and floats, `.inf` and `.nan` included
/// (the rules of each key judge them).
fn number(key: &str, v: &Value) -> Result<f64, ControlError> {
    match v {
        Value::Number(n) => n.as_f64().ok_or_else(|| {
            ControlError::invalid(key, format!("{n} is not a number this loader can read"))
        }),
        other => Err(ControlError::invalid(
            key,
            format!("{} is not a number", super::param_file::yaml_text(other)),
        )),
    }
}

impl PerJoint {
    /// Reads `value` of parameter `key`: a sequence of numbers, a mapping of joint
    /// names to numbers, or (when `scalar` allows it) a number.
    pub(crate) fn from_value(key: &str, value: &Value, scalar: bool) -> Result<Self, ControlError> {
        match value {
            Value::Sequence(items) => items
                .iter()
                .enumerate()
                .map(|(i, v)| number(&format!("{key}[{i}]"), v))
                .collect::<Result<_, _>>()
                .map(Self::List),
            Value::Mapping(map) => map
                .iter()
                .map(|(k, v)| {
                    let Some(name) = k.as_str() else {
                        return Err(ControlError::invalid(
                            key,
                            format!(
                                "the key {} is not a joint name",
                                super::param_file::yaml_text(k)
                            ),
                        ));
                    };
                    Ok((name.to_owned(), number(&format!("{key}.{name}"), v)?))
                })
                .collect::<Result<_, _>>()
                .map(Self::Map),
            Value::Number(_) if scalar => number(key, value).map(Self::Scalar),
            other => Err(ControlError::invalid(
                key,
                format!(
                    "{} is not {}a list in chain order or a map by joint name",
                    super::param_file::yaml_text(other),
                    if scalar { "a number, " } else { "" }
                ),
            )),
        }
    }

    /// Writes the values over `out` (one entry per chain joint, chain order): a list
    /// must have one value per joint, a map's joints must be in the chain (the others
    /// keep their entries), a scalar goes to every joint.
    pub(crate) fn apply(
        &self,
        key: &str,
        chain: &Chain,
        out: &mut [f64],
    ) -> Result<(), ControlError> {
        match self {
            Self::List(values) => {
                if values.len() != chain.dof() {
                    return Err(ControlError::WrongLength {
                        name: key.to_owned(),
                        given: values.len(),
                        required: chain.dof(),
                        what: format!(
                            "one per joint in chain order: {}; or a map by joint name",
                            chain.joint_names().collect::<Vec<_>>().join(", ")
                        ),
                    });
                }
                out.copy_from_slice(values);
            }
            Self::Map(entries) => {
                for (name, v) in entries {
                    out[joint_index(key, chain, name)?] = *v;
                }
            }
            Self::Scalar(v) => out.iter_mut().for_each(|o| *o = *v),
        }
        Ok(())
    }
}

/// The chain index of joint `name` named by parameter `key`.
///
/// # Errors
/// [`ControlError::UnknownJoint`] listing the chain's joints and the closest name.
pub(crate) fn joint_index(key: &str, chain: &Chain, name: &str) -> Result<usize, ControlError> {
    chain
        .joint_index(name)
        .ok_or_else(|| unknown_joint(key, chain, name))
}

/// The error for a joint `name` that parameter `key` names but `chain` does not have.
pub(crate) fn unknown_joint(key: &str, chain: &Chain, name: &str) -> ControlError {
    ControlError::UnknownJoint {
        parameter: key.to_owned(),
        joint: name.to_owned(),
        hint: did_you_mean(name, chain.joint_names()),
        chain: format!(
            "the chain {} → {}; its joints:{}",
            chain.root(),
            chain.tip(),
            name_list(chain.joint_names())
        ),
    }
}
