//! One joint-space motion: check the ends, RRT-Connect, simplify, and time
//! each phase.

use super::rrt::{rrt_connect, RrtOptions};
use super::simplify::{simplify, SimplifyOptions};
use crate::robot::collision::Checker;
use std::time::Instant;

/// A planned joint-space path and what it cost.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionPlan {
    /// Vertices from start to goal, both included.
    pub path: Vec<Vec<f64>>,
    /// Seconds spent searching (RRT-Connect).
    pub planning_time: f64,
    /// Seconds spent simplifying.
    pub simplify_time: f64,
    /// Configurations collision-checked.
    pub checks: u64,
}

/// Why a joint-space motion failed.
#[derive(Clone, Debug, PartialEq)]
pub enum MotionFailure {
    StartInCollision,
    GoalInCollision,
    NoPath { iterations: usize, nodes: usize },
}

/// Plans `start → goal` (both must have the robot's dof entries).
pub fn plan_motion(
    checker: &mut Checker,
    start: &[f64],
    goal: &[f64],
    rrt: &RrtOptions,
    simplify_options: &SimplifyOptions,
) -> Result<MotionPlan, MotionFailure> {
    let before = checker.checks;
    let t0 = Instant::now();
    if !checker.is_free(start) {
        return Err(MotionFailure::StartInCollision);
    }
    if !checker.is_free(goal) {
        return Err(MotionFailure::GoalInCollision);
    }
    let raw = rrt_connect(checker, start, goal, rrt).map_err(|f| MotionFailure::NoPath {
        iterations: f.iterations,
        nodes: f.nodes,
    })?;
    let planning_time = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let path = simplify(checker, raw, simplify_options);
    let simplify_time = t1.elapsed().as_secs_f64();
    Ok(MotionPlan {
        path,
        planning_time,
        simplify_time,
        checks: checker.checks - before,
    })
}
