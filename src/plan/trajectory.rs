//! A time-parameterised joint trajectory: the planner's output.
//!
//! Mirrors `trajectory_msgs/JointTrajectory`: joint names, then points with
//! positions (rad), velocities (rad/s), accelerations (rad/s²) and the time
//! from the start (s). Two samplings of the same motion: `points`, the
//! waypoints (every segment end and at most `TimingOptions::sample_period`
//! apart), and `samples`, every control period (1 kHz) from 0 to the end,
//! for a controller that streams them. Written as JSON, CSV and ROS 2
//! messages by the `output` module, above this one. Formats:
//! docs/trajectory-format.md.

use serde::{Deserialize, Serialize};

/// The Franka control period, seconds (1 kHz): the spacing of `samples`.
pub const CONTROL_PERIOD: f64 = 0.001;

/// One sample of a joint trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Seconds from the start of the trajectory.
    pub time: f64,
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
}

/// A whole trajectory. `points` are in increasing `time`, starting at 0;
/// `samples[i]` is at `i · control_period`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    pub joint_names: Vec<String>,
    /// Seconds between two `samples` (0.001).
    #[serde(default)]
    pub control_period: f64,
    pub points: Vec<TrajectoryPoint>,
    /// The trajectory every control period.
    #[serde(default)]
    pub samples: Vec<TrajectoryPoint>,
}

impl JointTrajectory {
    /// An empty trajectory over `joint_names`.
    pub fn new(joint_names: &[String]) -> JointTrajectory {
        JointTrajectory {
            joint_names: joint_names.to_vec(),
            control_period: CONTROL_PERIOD,
            points: Vec::new(),
            samples: Vec::new(),
        }
    }

    /// Duration, seconds.
    pub fn duration(&self) -> f64 {
        let p = self.points.last().map_or(0.0, |p| p.time);
        let s = self.samples.last().map_or(0.0, |p| p.time);
        p.max(s)
    }
}
