//! The pose solver: checked program + scene → the gripper's pose sequence,
//! with an honest report.
//!
//! For each `pose` block, [`crate::ir::lower`] builds the loss graph at the
//! state the previous poses and actions left; [`pose::solve_pose`] finds the
//! rigid motion of the gripper (and the grasped object) that enforces the
//! hard constraints and best meets the soft ones with the smallest motion
//! ([`lm`]); the target TCP is that motion applied to the TCP. The
//! subsequent actions ([`actions`]) then move the TCP and the held object.
//! The result is a [`SolveOutcome`]: one [`PoseResult`] per pose block and
//! the [`targets::TargetSequence`] for the planner.
//!
//! Status per pose: `solved` (every hard constraint met; preferences give
//! way, each reported with its residual and weight, and a warning names
//! those left far from their target), `unmet` (some hard constraint is not,
//! listed with its residual), `unreachable` (solutions met the hard
//! constraints but the caller's acceptance test, [`solve_program_with`],
//! rejected every one; the reasons are kept) or `infeasible` (the hard
//! constraints contradict each other; a minimal contradictory set is named
//! in diagnostics on their spans). `solved` is never reported while a hard
//! constraint is unmet or a pose was rejected.

pub mod actions;
pub mod lm;
pub mod motion;
pub mod output;
pub mod pose;
pub mod report;
pub mod targets;

use crate::check::hir::{self, PartRef};
use crate::diag::{Diagnostic, Label, Severity};
use crate::ir::{self, StartState};
use crate::scene::model::{GripperState, Scene};
use nalgebra::Isometry3;
pub use report::{ConstraintReport, ReportUnit};
use serde::Serialize;
use targets::{Motion, Origin, TargetSequence, Waypoint};

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SolveOptions {
    pub limits: lm::Limits,
    /// Try every start and keep the best, instead of stopping at the first
    /// start that meets every constraint.
    pub exhaustive_starts: bool,
}

/// How a pose came out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseStatus {
    /// Every hard constraint is met within tolerance (preferences may not be).
    Solved,
    /// Some hard constraint is not met (see the reports).
    Unmet,
    /// Solutions met the hard constraints, but the acceptance test of
    /// [`solve_program_with`] rejected all of them (see `rejections`).
    Unreachable,
    /// The hard constraints contradict each other.
    Infeasible,
}

/// One solved pose block.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseResult {
    pub name: String,
    pub step: usize,
    pub status: PoseStatus,
    /// Target TCP pose in the base frame.
    pub tcp: Isometry3<f64>,
    /// The solved rigid motion of the gripper (base frame): `tcp = motion · start tcp`.
    pub motion: Isometry3<f64>,
    pub gripper: GripperState,
    pub constraints: Vec<ConstraintReport>,
    /// Program constraint indices of a minimal contradictory hard set.
    pub conflict: Vec<usize>,
    /// LM iterations over all starts tried.
    pub iterations: usize,
    /// Index of the start that won (0 = the current pose; see
    /// [`pose::starts`] and [`pose::extra_starts`]).
    pub start: usize,
    /// `start i: reason` for each start whose solution met the hard
    /// constraints but was rejected by the acceptance test, in start order.
    pub rejections: Vec<String>,
    /// Wall time of lowering and solving this pose, microseconds.
    pub time_us: f64,
}

/// Everything the solver produced.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveOutcome {
    pub task: String,
    pub poses: Vec<PoseResult>,
    pub targets: TargetSequence,
    /// Warnings, and the `copac::infeasible` errors of infeasible poses.
    pub diagnostics: Vec<Diagnostic>,
}

impl SolveOutcome {
    /// True when every pose is solved.
    pub fn all_solved(&self) -> bool {
        self.poses.iter().all(|p| p.status == PoseStatus::Solved)
    }
}

/// Why no outcome could be produced at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The program does not fit the scene (unknown part, nothing held, …);
    /// the diagnostics point into the program.
    #[error("the program cannot be solved against this scene")]
    Program(Vec<Diagnostic>),
}

fn error(code: &str, message: String, span: crate::diag::Span, label: &str) -> SolveError {
    SolveError::Program(vec![Diagnostic::error(code, message, span, label)])
}

/// Resolves a grasp to its object's name.
fn grasp_object(scene: &Scene, grasp: &PartRef) -> Option<String> {
    match grasp {
        PartRef::Named { object, part } => scene.part(object, part).map(|l| l.object.name.clone()),
        PartRef::Mark(n) => scene.part_by_mark(*n).map(|l| l.object.name.clone()),
    }
}

/// Solves every pose block of `program` against `scene`.
///
/// The scene must be post-grasp (`held` set) and the program's first step
/// must grasp the held object. Later steps (a long-horizon program's next
/// grasps) need the grasp stage and are rejected here.
pub fn solve_program(
    program: &hir::Program,
    scene: &Scene,
    options: &SolveOptions,
) -> Result<SolveOutcome, SolveError> {
    solve_program_with(program, scene, options, &|_| Ok(()))
}

/// [`solve_program`] with an acceptance test, e.g. "the arm can reach these
/// TCPs without collision".
///
/// For each pose block, every start's solution that meets the hard
/// constraints is turned into that block's waypoints (the pose, then its
/// actions, exactly as they would be emitted) and passed to `accept`;
/// `Err(reason)` rejects it and the next start is tried. The first accepted
/// solution that meets every constraint wins (with `exhaustive_starts`, the
/// accepted one of lowest cost). If every such solution is rejected, the
/// pose is [`PoseStatus::Unreachable`] with the reasons in
/// [`PoseResult::rejections`], and the best rejected solution is reported
/// (and later blocks start from it, as they do after an `unmet` pose).
pub fn solve_program_with(
    program: &hir::Program,
    scene: &Scene,
    options: &SolveOptions,
    accept: &dyn Fn(&[Waypoint]) -> Result<(), String>,
) -> Result<SolveOutcome, SolveError> {
    run(program, scene, options, accept, &mut |_| {})
}

/// The loss graph of every pose block as stable text (`copac ir`). Later
/// blocks depend on the solved earlier ones, so this solves too.
pub fn dump_ir(
    program: &hir::Program,
    scene: &Scene,
    options: &SolveOptions,
) -> Result<String, SolveError> {
    let mut text = String::new();
    run(program, scene, options, &|_| Ok(()), &mut |loss| {
        text.push_str(&ir::dump(loss))
    })?;
    Ok(text)
}

/// [`solve_program_with`], showing each pose block's loss graph to `inspect`.
fn run(
    program: &hir::Program,
    scene: &Scene,
    options: &SolveOptions,
    accept: &dyn Fn(&[Waypoint]) -> Result<(), String>,
    inspect: &mut dyn FnMut(&ir::LossGraph),
) -> Result<SolveOutcome, SolveError> {
    let Some(held) = scene.held.as_ref() else {
        let span = program
            .steps
            .first()
            .map(|s| s.grasp_span.clone())
            .unwrap_or_default();
        return Err(error(
            "copac::nothing-held",
            "the scene has no object in the hand (`held`); the solver needs the post-grasp scene"
                .into(),
            span,
            "this grasp has not happened in the scene",
        ));
    };
    let mut state = StartState::after_grasp(scene).ok_or_else(|| {
        error(
            "copac::nothing-held",
            "the scene has no held object".into(),
            0..0,
            "here",
        )
    })?;
    let mut gripper = scene.robot.gripper;
    let mut poses = Vec::new();
    let mut waypoints = Vec::new();
    let mut diagnostics = Vec::new();
    for (si, step) in program.steps.iter().enumerate() {
        let object = grasp_object(scene, &step.grasp);
        if si > 0 {
            return Err(error(
                "copac::regrasp",
                format!("step {} grasps `{}`; solving a later grasp needs the grasp stage (`copac grasp`) first", si + 1, step.grasp),
                step.grasp_span.clone(),
                "a second grasp",
            ));
        }
        if object.as_deref() != Some(held.object.as_str()) {
            return Err(error(
                "copac::grasp-mismatch",
                format!(
                    "the program grasps `{}` but the scene holds `{}.{}`",
                    step.grasp, held.object, held.part
                ),
                step.grasp_span.clone(),
                "not what the scene holds",
            ));
        }
        for (pi, block) in step.poses.iter().enumerate() {
            let clock = std::time::Instant::now();
            let loss = ir::lower(program, scene, si, pi, &state)
                .map_err(|d| SolveError::Program(vec![d]))?;
            inspect(&loss);
            let mut candidate = Vec::new();
            let mut accept_motion = |s: &lm::Solution| {
                let (mut st, mut g) = (state.clone(), gripper);
                candidate.clear();
                let motion = s.motion.to_world();
                match emit_block(
                    block,
                    &motion,
                    &mut st,
                    &mut g,
                    &held.object,
                    &mut candidate,
                ) {
                    Ok(()) => accept(&candidate),
                    Err(ai) => Err(format!("action {} has a non-finite or zero motion", ai + 1)),
                }
            };
            let solved = pose::solve_pose_with(
                &loss,
                &options.limits,
                options.exhaustive_starts,
                &mut accept_motion,
            );
            let motion = solved.solution.motion.to_world();
            let time_us = clock.elapsed().as_secs_f64() * 1e6;
            let conflict: Vec<usize> = solved
                .conflict
                .iter()
                .flatten()
                .map(|&ci| loss.constraints[ci].index)
                .collect();
            let status = if solved.conflict.is_some() {
                PoseStatus::Infeasible
            } else if solved.unreachable {
                PoseStatus::Unreachable
            } else if solved.constraints.iter().all(|r| r.met || !r.hard) {
                PoseStatus::Solved
            } else {
                PoseStatus::Unmet
            };
            for (c, r) in loss.constraints.iter().zip(&solved.constraints) {
                if r.far_from_target() {
                    diagnostics.push(far_preference_warning(&block.name, c.span.clone(), r));
                }
            }
            if let Some(set) = &solved.conflict {
                diagnostics.push(conflict_diagnostic(
                    &loss,
                    set,
                    &block.name,
                    block.span.clone(),
                ));
            }
            let pose_gripper = gripper;
            let first = waypoints.len();
            emit_block(
                block,
                &motion,
                &mut state,
                &mut gripper,
                &held.object,
                &mut waypoints,
            )
            .map_err(|ai| {
                error(
                    "copac::bad-action",
                    format!(
                        "action {} of pose `{}` has a non-finite or zero motion",
                        ai + 1,
                        block.name
                    ),
                    block.span.clone(),
                    "in this pose's actions",
                )
            })?;
            let tcp = waypoints.get(first).map_or(state.tcp, |w| w.tcp);
            poses.push(PoseResult {
                name: block.name.clone(),
                step: si,
                status,
                tcp,
                motion,
                gripper: pose_gripper,
                constraints: solved.constraints,
                conflict,
                iterations: solved.iterations,
                start: solved.start,
                rejections: solved.rejections,
                time_us,
            });
        }
    }
    Ok(SolveOutcome {
        task: program.task.clone(),
        poses,
        targets: TargetSequence { waypoints },
        diagnostics,
    })
}

/// Applies the solved `motion` and then the block's actions to `state` and
/// `gripper`, appending the pose's waypoint and one per action to `out`.
/// `Err(i)` if action `i` has a non-finite or zero motion.
fn emit_block(
    block: &hir::Pose,
    motion: &Isometry3<f64>,
    state: &mut StartState,
    gripper: &mut GripperState,
    held: &str,
    out: &mut Vec<Waypoint>,
) -> Result<(), usize> {
    state.tcp = motion * state.tcp;
    if state.holding {
        state.object_motion = motion * state.object_motion;
    }
    out.push(Waypoint {
        origin: Origin::Pose {
            name: block.name.clone(),
        },
        tcp: state.tcp,
        motion: Motion::Free,
        gripper: *gripper,
        holding: state.holding.then(|| held.to_string()),
    });
    for (ai, action) in block.then.iter().enumerate() {
        let effect = actions::effect(action, &state.tcp).ok_or(ai)?;
        let holding = state.holding.then(|| held.to_string());
        actions::apply(action, &effect, state, gripper);
        out.push(Waypoint {
            origin: Origin::Action {
                pose: block.name.clone(),
                index: ai,
                text: effect.text,
            },
            tcp: state.tcp,
            motion: effect.kind,
            gripper: *gripper,
            holding,
        });
    }
    Ok(())
}

/// The warning for a preference the solved pose left far from its target.
fn far_preference_warning(pose: &str, span: crate::diag::Span, r: &ConstraintReport) -> Diagnostic {
    let unit = r.unit_text();
    Diagnostic::warning(
        "copac::preference-far",
        format!("pose `{pose}`: {}", r.far_from_target_text()),
        span,
        format!(
            "{:.1} {unit} off (tolerance {:.1} {unit})",
            r.residual, r.tolerance
        ),
    )
    .with_help(
        "the hard constraints pull the other way and the pose is solved without it; \
         raise its weight, or write `require` if it must hold",
    )
}

/// `copac::infeasible` on the first constraint of the conflict, with the
/// others as secondary labels.
fn conflict_diagnostic(
    loss: &ir::LossGraph,
    set: &[usize],
    pose: &str,
    pose_span: crate::diag::Span,
) -> Diagnostic {
    let mut labels: Vec<Label> = set
        .iter()
        .map(|&ci| {
            let c = &loss.constraints[ci];
            Label {
                span: c.span.clone(),
                message: format!("`{}`", c.label),
            }
        })
        .collect();
    if labels.is_empty() {
        labels.push(Label {
            span: pose_span,
            message: format!("pose `{pose}`"),
        });
    }
    let names: Vec<String> = set
        .iter()
        .map(|&ci| format!("`{}`", loss.constraints[ci].label))
        .collect();
    Diagnostic {
        severity: Severity::Error,
        code: "copac::infeasible".into(),
        message: format!(
            "pose `{pose}`: these hard constraints cannot hold together: {}",
            names.join(", ")
        ),
        labels,
        help: Some("remove one of them, or make one `prefer` (soft) so it can give way".into()),
    }
}
