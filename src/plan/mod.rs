//! Motion planning: target TCP poses → collision-free, time-parameterised
//! joint trajectory.
//!
//! - [`plan_motion`]: one joint-space motion (RRT-Connect + simplification),
//!   the unit the MotionBenchMaker benchmark measures.
//! - [`plan_targets`]: a whole [`TargetSequence`]. Each waypoint is solved
//!   by IK near the previous configuration; `Free` waypoints are reached by
//!   RRT-Connect, `Linear` ones by a Cartesian straight line with IK along
//!   it, `InPlace` ones by a gripper dwell. Objects are picked up when a
//!   waypoint starts holding them and put down when it stops. Every segment
//!   is re-checked densely with the exact (parry) model, then timed
//!   ([`timing`]): free paths are blended ([`smooth`], B-splines from
//!   [`spline`]), parameterised time-optimally ([`topp`], reachability analysis) and
//!   jerk-limited ([`profile`]); lines follow the TCP line with a ruckig
//!   law ([`line`], [`jerk`]). The result is one [`JointTrajectory`] sampled
//!   at 1 kHz ([`sample`]) and checked against every limit.
//! - [`moveit`]: MoveIt planning-scene and motion-plan-request YAML.

pub mod bench;
pub mod cartesian;
pub mod edge;
pub mod export;
pub mod jerk;
pub mod line;
mod motion;
pub mod moveit;
pub mod profile;
pub mod ros;
pub mod rrt;
pub mod sample;
pub mod simplify;
pub mod smooth;
pub mod spline;
mod targets;
pub mod timing;
pub mod topp;
pub mod trajectory;
pub mod validate;

pub use motion::{plan_motion, MotionPlan};
pub(crate) use targets::{contacts_text, line_error};
pub use targets::{
    describe, plan_targets, trajectory_json, PlanError, PlanOptions, PlanOutput, SegmentInfo,
};
