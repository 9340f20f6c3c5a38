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
//! - [`DryRun`]: the goals and lines of a sequence judged as
//!   [`plan_targets`] judges them, without the search: cheap enough to
//!   choose a grasp or a solver start the planner can carry out.
//! - [`moveit`]: MoveIt planning-scene and motion-plan-request YAML;
//!   [`narrow`] writes narrow-passage problems in that format.

pub mod bench;
pub mod cartesian;
pub mod dry_run;
pub mod edge;
pub mod jerk;
pub mod line;
mod motion;
pub mod moveit;
pub mod narrow;
pub mod profile;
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
pub mod vamp;

pub use dry_run::DryRun;
pub use motion::{plan_motion, plan_motion_certified, MotionFailure, MotionPlan, CERTIFY_ATTEMPTS};
pub(crate) use targets::{contacts_text, line_error};
pub use targets::{
    describe, plan_targets, trajectory_json, PlanError, PlanOptions, PlanOutput, SegmentInfo,
};
