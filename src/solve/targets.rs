//! The pose sequence handed from the pose solver (and the grasp stage) to the
//! motion planner.
//!
//! A [`TargetSequence`] is the paper's P0 … PN made explicit: every TCP pose
//! the arm must reach, in order, with how to get there (free motion or a
//! straight Cartesian line) and the gripper command once there.

use crate::scene::model::GripperState;
use nalgebra::Isometry3;
use serde::Serialize;

/// How the arm travels to a waypoint from the one before.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// Any collision-free joint path (RRT-Connect).
    Free,
    /// The TCP moves on a straight line with constant orientation change
    /// (approach, lift, hammer stroke, insertion, drawer pull).
    Linear,
    /// The TCP stays put; only the gripper acts.
    InPlace,
}

/// Where a waypoint came from, for reports and output.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Origin {
    PreGrasp,
    Grasp,
    Lift,
    /// A solved `pose NAME { … }` block.
    Pose {
        name: String,
    },
    /// The `index`-th action after pose `pose`.
    Action {
        pose: String,
        index: usize,
        text: String,
    },
}

/// One TCP target.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Waypoint {
    pub origin: Origin,
    /// TCP pose in the base frame.
    pub tcp: Isometry3<f64>,
    pub motion: Motion,
    /// Gripper state once the waypoint is reached.
    pub gripper: GripperState,
    /// The object in the hand while moving to this waypoint, if any.
    pub holding: Option<String>,
}

/// Every waypoint of one task, in order.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct TargetSequence {
    pub waypoints: Vec<Waypoint>,
}
