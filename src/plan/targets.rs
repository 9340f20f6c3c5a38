//! From a [`TargetSequence`] to one trajectory (see the module docs of
//! [`crate::plan`]).
//!
//! Contact rules, because grasping and placing touch things on purpose:
//! during a `Linear` or `InPlace` motion the object being grasped (held at
//! this waypoint, or at the next one when this waypoint closes the gripper)
//! and the object last released (until the next `Free` motion) are not
//! obstacles, and a held object is not checked against the environment (an
//! insertion or a placement ends in contact). `Free` motions check
//! everything.
//!
//! Exact shapes where it matters: goals and straight lines accept what the
//! exact shapes find free even when the bulging sphere model does not, and
//! so does a free motion's search when its start or goal needs that (a
//! hand beside a rim). Every path is then re-checked densely with the exact
//! shapes.

use super::cartesian::{line_path, CartesianOptions, LineFailure};
use super::motion::{plan_motion_certified, MotionFailure};
use super::rrt::RrtOptions;
use super::simplify::SimplifyOptions;
use super::timing::{dwell, limit_violations, time_motion, TimingOptions};
use super::trajectory::JointTrajectory;
use super::validate::{check_path, VALIDATION_RESOLUTION};
use crate::robot::collision::{Checker, ExactChecker, World};
use crate::robot::rng::Rng;
use crate::robot::{IkError, Robot};
use crate::scene::model::GripperState;
use crate::solve::targets::{Motion, Origin, TargetSequence, Waypoint};
use serde::Serialize;

/// Everything [`plan_targets`] can be told.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanOptions {
    pub rrt: RrtOptions,
    pub simplify: SimplifyOptions,
    pub cartesian: CartesianOptions,
    pub timing: TimingOptions,
    /// Dwell for a gripper action (`InPlace`), seconds.
    pub gripper_time: f64,
    /// Extra IK attempts from random seeds when the nearest solution of a
    /// `Free` waypoint is in collision.
    pub ik_attempts: usize,
    /// Re-check every segment densely with the exact model.
    pub validate: bool,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            rrt: RrtOptions::default(),
            simplify: SimplifyOptions::default(),
            cartesian: CartesianOptions::default(),
            timing: TimingOptions::default(),
            gripper_time: 0.5,
            ik_attempts: 16,
            validate: true,
        }
    }
}

/// What one waypoint's motion became.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SegmentInfo {
    pub waypoint: usize,
    pub origin: Origin,
    pub motion: Motion,
    /// Seconds from the trajectory start.
    pub start_time: f64,
    pub end_time: f64,
    /// Joint configuration at the waypoint, radians.
    pub configuration: Vec<f64>,
    pub gripper: GripperState,
    /// Vertices of the joint path before blending.
    pub vertices: usize,
    /// Path corners where the arm stops because a blend would collide.
    pub stops: usize,
    /// Seconds spent timing this segment (TOPP, filter, 1 kHz samples and
    /// their limit checks), and the part of it in the TOPP solves.
    pub timing_time: f64,
    pub topp_time: f64,
    /// Seconds spent planning this segment.
    pub planning_time: f64,
    /// Seconds spent re-checking it with the exact shapes.
    pub recheck_time: f64,
}

/// A planned sequence.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanOutput {
    pub trajectory: JointTrajectory,
    pub segments: Vec<SegmentInfo>,
}

/// Why a sequence could not be planned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("start configuration: {0}")]
    InvalidStart(String),
    #[error("start configuration is in collision: {0}")]
    StartInCollision(String),
    #[error("waypoint {waypoint} ({origin}): {error}")]
    Unreachable {
        waypoint: usize,
        origin: String,
        error: IkError,
    },
    #[error(
        "waypoint {waypoint} ({origin}): every IK solution found is in collision ({contacts})"
    )]
    GoalInCollision {
        waypoint: usize,
        origin: String,
        contacts: String,
    },
    #[error("waypoint {waypoint} ({origin}): no collision-free path after {iterations} iterations in {seconds:.2} s ({nodes} tree nodes)")]
    NoPath {
        waypoint: usize,
        origin: String,
        iterations: usize,
        nodes: usize,
        seconds: f64,
    },
    #[error(
        "waypoint {waypoint} ({origin}): the straight TCP line fails at {percent:.0}%: {reason}"
    )]
    Line {
        waypoint: usize,
        origin: String,
        percent: f64,
        reason: String,
    },
    #[error("waypoint {waypoint} ({origin}): output check failed: {detail}")]
    Invalid {
        waypoint: usize,
        origin: String,
        detail: String,
    },
}

/// The contact rules' state along a sequence (see the module docs): what
/// the hand holds and what it last put down.
#[derive(Clone, Debug)]
pub(crate) struct ContactRules {
    held: Option<String>,
    /// The object last put down: not an obstacle until the next free motion.
    released: Option<String>,
}

impl ContactRules {
    pub(crate) fn new(world: &World) -> ContactRules {
        ContactRules {
            held: world.attached().map(|a| a.name.clone()),
            released: None,
        }
    }

    /// The world waypoint `i` moves in, starting at `q`: objects picked up
    /// or put down in `world` where the holding changes, and for a line or
    /// a gripper action, what it may touch disabled.
    pub(crate) fn segment_world(
        &mut self,
        robot: &Robot,
        world: &mut World,
        q: &[f64],
        waypoints: &[Waypoint],
        i: usize,
    ) -> World {
        let wp = &waypoints[i];
        if wp.holding != self.held {
            let tcp = robot.fk_tcp(q);
            if self.held.is_some() {
                world.put_down(&tcp);
                self.released = self.held.clone();
            }
            if let Some(name) = &wp.holding {
                world.pick_up(name, &tcp);
            }
            self.held = wp.holding.clone();
        }
        let mut seg_world = world.clone();
        if wp.motion != Motion::Free {
            let next_holding = if wp.gripper == GripperState::Closed {
                waypoints.get(i + 1).and_then(|n| n.holding.clone())
            } else {
                None
            };
            for name in wp
                .holding
                .iter()
                .chain(next_holding.iter())
                .chain(self.released.iter())
            {
                seg_world.set_enabled(name, false);
            }
            if let Some(att) = seg_world.attached_mut() {
                att.check_environment = false;
            }
        }
        if wp.motion == Motion::Free {
            self.released = None;
        }
        seg_world
    }
}

/// A short description of where a waypoint came from.
pub fn describe(origin: &Origin) -> String {
    match origin {
        Origin::PreGrasp => "pre-grasp".into(),
        Origin::Grasp => "grasp".into(),
        Origin::Lift => "lift".into(),
        Origin::Pose { name } => format!("pose {name}"),
        Origin::Action { pose, index, text } => {
            format!("action {index} `{text}` after pose {pose}")
        }
    }
}

/// The contacts at `q`, as text.
pub(crate) fn contacts_text(robot: &Robot, world: &World, q: &[f64]) -> String {
    let list = ExactChecker::new(robot, world).contacts(q, 3);
    if list.is_empty() {
        return "sphere model only: within the margin".into();
    }
    list.iter()
        .map(|c| format!("{} touches {}", c.a, c.b))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Plans the whole sequence from `start`; see the module docs.
pub fn plan_targets(
    robot: &Robot,
    world: &World,
    start: &[f64],
    targets: &TargetSequence,
    options: &PlanOptions,
) -> Result<PlanOutput, PlanError> {
    robot
        .check_configuration(start, 1e-9)
        .map_err(PlanError::InvalidStart)?;
    let mut world = world.clone();
    if !Checker::new(robot, &world)
        .with_exact_fallback()
        .is_free(start)
    {
        return Err(PlanError::StartInCollision(contacts_text(
            robot, &world, start,
        )));
    }
    let limits = robot.limits();
    let mut trajectory = JointTrajectory::new(robot.joint_names());
    let mut segments = Vec::new();
    let mut q = start.to_vec();
    let mut time = 0.0;
    let mut contacts = ContactRules::new(&world);
    let waypoints = &targets.waypoints;
    for (i, wp) in waypoints.iter().enumerate() {
        let origin = describe(&wp.origin);
        let t_plan = std::time::Instant::now();
        let seg_world = contacts.segment_world(robot, &mut world, &q, waypoints, i);
        // Goals and straight lines are judged by the exact shapes where the
        // spheres reject them: a hand 5 mm from a rim is free.
        let mut checker = Checker::new(robot, &seg_world).with_exact_fallback();
        // One exact checker per segment, for the re-check and the timing.
        let exact = ExactChecker::new(robot, &seg_world);
        // Free paths are re-checked inside the planning loop, which plans
        // again if the check fails; the time is the re-check's all the same.
        let mut recheck_time = 0.0;
        let path = match wp.motion {
            Motion::InPlace => vec![q.clone()],
            Motion::Free => {
                let goal = free_goal(robot, &mut checker, &seg_world, wp, &q, options, i, &origin)?;
                // The search runs on the spheres alone unless an end of it
                // lies where only the exact shapes find room.
                let close = !checker.spheres_free(&q) || !checker.spheres_free(&goal);
                checker.set_exact_fallback(close);
                let certify = |path: &[Vec<f64>]| {
                    let t = std::time::Instant::now();
                    let verdict = match options.validate {
                        true => check_path(robot, &exact, path, VALIDATION_RESOLUTION),
                        false => Ok(()),
                    };
                    recheck_time += t.elapsed().as_secs_f64();
                    verdict
                };
                plan_motion_certified(&mut checker, &q, &goal, &options.rrt, &options.simplify, certify)
                    .map_err(|f| match f {
                        MotionFailure::StartInCollision => PlanError::Invalid {
                            waypoint: i,
                            origin: origin.clone(),
                            detail: format!(
                                "the motion starts in collision ({})",
                                contacts_text(robot, &seg_world, &q)
                            ),
                        },
                        MotionFailure::GoalInCollision => PlanError::GoalInCollision {
                            waypoint: i,
                            origin: origin.clone(),
                            contacts: contacts_text(robot, &seg_world, &goal),
                        },
                        MotionFailure::NoPath {
                            iterations,
                            nodes,
                            elapsed,
                        } => PlanError::NoPath {
                            waypoint: i,
                            origin: origin.clone(),
                            iterations,
                            nodes,
                            seconds: elapsed,
                        },
                        MotionFailure::Uncertified { attempts, detail } => PlanError::Invalid {
                            waypoint: i,
                            origin: origin.clone(),
                            detail: format!("{detail} (planned {attempts} times, each path rejected by the exact re-check)"),
                        },
                    })?
                    .path
            }
            Motion::Linear => line_path(
                &mut checker,
                &q,
                &wp.tcp,
                &options.cartesian,
                options.rrt.resolution,
            )
            .map_err(|f| line_error(f, i, &origin, robot, &seg_world))?,
        };
        let planning_time = t_plan.elapsed().as_secs_f64() - recheck_time;
        let t_check = std::time::Instant::now();
        if options.validate && wp.motion != Motion::Free {
            check_path(robot, &exact, &path, VALIDATION_RESOLUTION).map_err(|detail| {
                PlanError::Invalid {
                    waypoint: i,
                    origin: origin.clone(),
                    detail,
                }
            })?;
        }
        let recheck_time = recheck_time + t_check.elapsed().as_secs_f64();
        let start_time = time;
        let timed = time_motion(
            robot,
            &exact,
            wp.motion,
            &path,
            &options.timing,
            &mut trajectory,
        )
        .map_err(|detail| PlanError::Invalid {
            waypoint: i,
            origin: origin.clone(),
            detail,
        })?;
        time = timed.end_time;
        if let Some(last) = path.last() {
            q.clone_from(last);
        }
        if wp.motion == Motion::InPlace {
            time = dwell(&mut trajectory, options.gripper_time, &options.timing);
        }
        segments.push(SegmentInfo {
            waypoint: i,
            origin: wp.origin.clone(),
            motion: wp.motion,
            start_time,
            end_time: time,
            configuration: q.clone(),
            gripper: wp.gripper,
            vertices: path.len(),
            stops: timed.stops,
            timing_time: timed.timing_time,
            topp_time: timed.topp_time,
            planning_time,
            recheck_time,
        });
    }
    let violations = limit_violations(&trajectory, limits);
    if let Some(v) = violations.first() {
        return Err(PlanError::Invalid {
            waypoint: waypoints.len().saturating_sub(1),
            origin: "trajectory".into(),
            detail: v.clone(),
        });
    }
    Ok(PlanOutput {
        trajectory,
        segments,
    })
}

pub(crate) fn line_error(
    f: LineFailure,
    waypoint: usize,
    origin: &str,
    robot: &Robot,
    world: &World,
) -> PlanError {
    let (fraction, reason) = match f {
        LineFailure::Unreachable { fraction, error } => (fraction, error.to_string()),
        LineFailure::Jump {
            fraction,
            joint,
            jump,
        } => (
            fraction,
            format!(
                "joint {} would jump {:.1}° (a singularity or a limit on the line)",
                joint + 1,
                jump.to_degrees()
            ),
        ),
        LineFailure::JointLimit {
            fraction,
            joint,
            limit,
            needed,
        } => (
            fraction,
            format!(
                "joint {} would pass its {} limit {:.1}° by {:.1}° (the rotation about the TCP z axis needs it at {:.1}°; the requested direction is kept)",
                joint + 1,
                if needed > limit { "upper" } else { "lower" },
                limit.to_degrees(),
                (needed - limit).abs().to_degrees(),
                needed.to_degrees()
            ),
        ),
        LineFailure::Collision {
            fraction,
            configuration,
        } => (
            fraction,
            format!(
                "the arm would collide ({})",
                contacts_text(robot, world, &configuration)
            ),
        ),
    };
    PlanError::Line {
        waypoint,
        origin: origin.to_string(),
        percent: 100.0 * fraction,
        reason,
    }
}

/// A collision-free IK solution for a `Free` waypoint: the one nearest the
/// current configuration if free, else from seeded random restarts.
#[allow(clippy::too_many_arguments)]
pub(crate) fn free_goal(
    robot: &Robot,
    checker: &mut Checker,
    world: &World,
    wp: &Waypoint,
    q: &[f64],
    options: &PlanOptions,
    i: usize,
    origin: &str,
) -> Result<Vec<f64>, PlanError> {
    let first = robot
        .ik_tcp(&wp.tcp, q)
        .map_err(|error| PlanError::Unreachable {
            waypoint: i,
            origin: origin.to_string(),
            error,
        })?;
    if checker.is_free(&first) {
        return Ok(first);
    }
    let mut rng = Rng::new(options.rrt.seed ^ (i as u64 + 1));
    let mut best: Option<(f64, Vec<f64>)> = None;
    for _ in 0..options.ik_attempts {
        let seed = robot.random_configuration(&mut rng);
        if let Ok(sol) = robot.ik_tcp(&wp.tcp, &seed) {
            if checker.is_free(&sol) {
                let d = super::edge::distance(&sol, q);
                if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                    best = Some((d, sol));
                }
            }
        }
    }
    best.map(|(_, s)| s)
        .ok_or_else(|| PlanError::GoalInCollision {
            waypoint: i,
            origin: origin.to_string(),
            contacts: contacts_text(robot, world, &first),
        })
}

/// The trajectory as pretty JSON (`joint_names`, `points` with `time`,
/// `positions`, `velocities`, `accelerations`; SI units).
pub fn trajectory_json(trajectory: &JointTrajectory) -> String {
    serde_json::to_string_pretty(trajectory).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}
