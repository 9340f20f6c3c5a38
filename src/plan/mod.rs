//! Motion planning: target TCP poses → collision-free, time-parameterised
//! joint trajectory.
//!
//! - [`plan_motion`]: one joint-space motion (RRT-Connect + simplification),
//!   the unit the MotionBenchMaker benchmark measures.
//! - [`plan_targets`]: a whole [`TargetSequence`]. Each waypoint is solved
//!   by IK near the previous configuration; `Free` waypoints are reached by
//!   RRT-Connect, `Linear` ones by a Cartesian straight line with IK along
//!   it, `InPlace` ones by a gripper dwell. Objects are picked up when a
//!   waypoint starts holding them and put down when it stops. The segments
//!   are timed ([`timing`]) and concatenated into one [`JointTrajectory`],
//!   then every segment is re-checked densely with the exact (parry) model.
//! - [`moveit`]: MoveIt planning-scene and motion-plan-request YAML.

pub mod bench;
pub mod cartesian;
pub mod edge;
mod motion;
pub mod moveit;
pub mod ros;
pub mod rrt;
pub mod simplify;
mod targets;
pub mod timing;
pub mod trajectory;
pub mod validate;

pub use motion::{plan_motion, MotionPlan};
pub(crate) use targets::{contacts_text, line_error};
pub use targets::{
    describe, plan_targets, trajectory_json, PlanError, PlanOptions, PlanOutput, SegmentInfo,
};
