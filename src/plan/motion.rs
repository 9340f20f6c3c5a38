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
    /// The search gave up after `iterations`, with `nodes` in its trees,
    /// after `elapsed` seconds.
    NoPath {
        iterations: usize,
        nodes: usize,
        elapsed: f64,
    },
    /// Every attempt's path was rejected by the exact re-check; the last
    /// rejection.
    Uncertified {
        attempts: usize,
        detail: String,
    },
}

/// How many times [`plan_motion_certified`] plans before it gives up.
pub const CERTIFY_ATTEMPTS: usize = 3;

/// [`plan_motion`] until `certify` (the exact re-check) accepts the path.
///
/// The planner checks its edges at discrete steps with the sphere model; a
/// contact between two steps is rare but real, and the exact re-check
/// finds it. Such a path is planned again from the next seed, up to
/// [`CERTIFY_ATTEMPTS`] times. Search failures are not retried: the search
/// already spent its budget. Times and checks add up over the attempts.
pub fn plan_motion_certified(
    checker: &mut Checker,
    start: &[f64],
    goal: &[f64],
    rrt: &RrtOptions,
    simplify_options: &SimplifyOptions,
    mut certify: impl FnMut(&[Vec<f64>]) -> Result<(), String>,
) -> Result<MotionPlan, MotionFailure> {
    let (mut planning_time, mut simplify_time, mut checks) = (0.0, 0.0, 0);
    let mut detail = String::new();
    for attempt in 0..CERTIFY_ATTEMPTS {
        let seeded = RrtOptions {
            seed: rrt.seed.wrapping_add(attempt as u64),
            ..*rrt
        };
        let shortcut_seeded = SimplifyOptions {
            seed: simplify_options.seed.wrapping_add(attempt as u64),
            ..*simplify_options
        };
        let plan = plan_motion(checker, start, goal, &seeded, &shortcut_seeded)?;
        planning_time += plan.planning_time;
        simplify_time += plan.simplify_time;
        checks += plan.checks;
        match certify(&plan.path) {
            Ok(()) => {
                return Ok(MotionPlan {
                    planning_time,
                    simplify_time,
                    checks,
                    ..plan
                })
            }
            Err(why) => detail = why,
        }
    }
    Err(MotionFailure::Uncertified {
        attempts: CERTIFY_ATTEMPTS,
        detail,
    })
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
        elapsed: f.elapsed,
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
