//! Joint limits: position and velocity from the URDF, acceleration and jerk
//! from the URDF 1.2 `<limit acceleration= jerk=>` attributes (they need
//! `<robot version="1.2">`), a sidecar YAML, or
//! documented defaults.
//!
//! The sidecar (`<name>.limits.yaml` beside the URDF) has the form
//! `joints: { panda_joint1: { acceleration: 15.0, jerk: 7500.0 } }`.
//! Without any source, acceleration defaults to [`DEFAULT_ACCELERATION_PER_VELOCITY`]
//! × the velocity limit and jerk to [`DEFAULT_JERK_PER_ACCELERATION`] × that.

use super::error::RobotError;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Default acceleration limit per unit of velocity limit (1/s): reaching full
/// speed takes 0.2 s.
pub const DEFAULT_ACCELERATION_PER_VELOCITY: f64 = 5.0;
/// Default jerk limit per unit of acceleration limit (1/s).
pub const DEFAULT_JERK_PER_ACCELERATION: f64 = 500.0;

/// The limits of one joint, SI units (rad or m).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct JointLimits {
    pub lower: f64,
    pub upper: f64,
    /// rad/s or m/s.
    pub velocity: f64,
    /// rad/s² or m/s².
    pub acceleration: f64,
    /// rad/s³ or m/s³.
    pub jerk: f64,
}

impl JointLimits {
    /// Whether `value` is within [lower, upper] with tolerance `tol`.
    pub fn contains(&self, value: f64, tol: f64) -> bool {
        value >= self.lower - tol && value <= self.upper + tol
    }
    /// `value` clamped into [lower, upper].
    pub fn clamp(&self, value: f64) -> f64 {
        value.clamp(self.lower, self.upper)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SidecarFile {
    joints: BTreeMap<String, SidecarJoint>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SidecarJoint {
    acceleration: Option<f64>,
    jerk: Option<f64>,
}

/// Acceleration and jerk per joint name, as read from a sidecar.
#[derive(Clone, Debug, Default)]
pub struct LimitSidecar {
    entries: BTreeMap<String, (Option<f64>, Option<f64>)>,
}

impl LimitSidecar {
    /// Parses a sidecar; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<LimitSidecar, RobotError> {
        let parsed: SidecarFile =
            serde_yaml_ng::from_str(text).map_err(|e| RobotError::Sidecar {
                file: file.to_string(),
                message: format!("not a limits file: {e}"),
            })?;
        let mut entries = BTreeMap::new();
        for (name, j) in parsed.joints {
            for (what, v) in [("acceleration", j.acceleration), ("jerk", j.jerk)] {
                if let Some(v) = v {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(RobotError::Sidecar {
                            file: file.to_string(),
                            message: format!("joint {name}: {what} must be positive, got {v}"),
                        });
                    }
                }
            }
            entries.insert(name, (j.acceleration, j.jerk));
        }
        Ok(LimitSidecar { entries })
    }

    /// Joint names the sidecar mentions.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.keys().map(|s| s.as_str())
    }

    /// Completes the limits of `joint`: the URDF values win when finite.
    pub fn complete(
        &self,
        joint: &str,
        lower: f64,
        upper: f64,
        velocity: f64,
        urdf_acceleration: f64,
        urdf_jerk: f64,
    ) -> JointLimits {
        let (side_acc, side_jerk) = self.entries.get(joint).copied().unwrap_or((None, None));
        let finite_positive = |v: f64| v.is_finite() && v > 0.0;
        let acceleration = if finite_positive(urdf_acceleration) {
            urdf_acceleration
        } else {
            side_acc.unwrap_or(DEFAULT_ACCELERATION_PER_VELOCITY * velocity)
        };
        let jerk = if finite_positive(urdf_jerk) {
            urdf_jerk
        } else {
            side_jerk.unwrap_or(DEFAULT_JERK_PER_ACCELERATION * acceleration)
        };
        JointLimits {
            lower,
            upper,
            velocity,
            acceleration,
            jerk,
        }
    }
}
