//! A time-parameterised joint trajectory: the planner's output.
//!
//! Mirrors `trajectory_msgs/JointTrajectory`: joint names, then points with
//! positions (rad), velocities (rad/s), accelerations (rad/s²) and the time
//! from the start (s). Written as JSON by the CLI and as a ROS 2 message in
//! an MCAP by the scene exporter.

use serde::{Deserialize, Serialize};

/// One sample of a joint trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Seconds from the start of the trajectory.
    pub time: f64,
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
}

/// A whole trajectory. `points` are in increasing `time`, starting at 0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    pub joint_names: Vec<String>,
    pub points: Vec<TrajectoryPoint>,
}
