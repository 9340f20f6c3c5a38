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
//! Status per pose: `solved` (every constraint met), `unmet` (some are not,
//! listed with their residuals) or `infeasible` (the hard constraints
//! contradict each other; a minimal contradictory set is named in
//! diagnostics on their spans). `solved` is never reported while a hard
//! constraint is unmet.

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
    /// Every constraint is met within tolerance.
    Solved,
    /// Some constraint is not met (see the reports).
    Unmet,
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
    /// Index of the start that won (0 = the current pose).
    pub start: usize,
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
    run(program, scene, options, &mut |_| {})
}

/// The loss graph of every pose block as stable text (`copac ir`). Later
/// blocks depend on the solved earlier ones, so this solves too.
pub fn dump_ir(
    program: &hir::Program,
    scene: &Scene,
    options: &SolveOptions,
) -> Result<String, SolveError> {
    let mut text = String::new();
    run(program, scene, options, &mut |loss| {
        text.push_str(&ir::dump(loss))
    })?;
    Ok(text)
}

/// [`solve_program`], showing each pose block's loss graph to `inspect`.
fn run(
    program: &hir::Program,
    scene: &Scene,
    options: &SolveOptions,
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
            let solved = pose::solve_pose(&loss, &options.limits, options.exhaustive_starts);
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
            } else if solved.constraints.iter().all(|r| r.met) {
                PoseStatus::Solved
            } else {
                PoseStatus::Unmet
            };
            if let Some(set) = &solved.conflict {
                diagnostics.push(conflict_diagnostic(
                    &loss,
                    set,
                    &block.name,
                    block.span.clone(),
                ));
            }
            state.tcp = motion * state.tcp;
            if state.holding {
                state.object_motion = motion * state.object_motion;
            }
            let holding = state.holding.then(|| held.object.clone());
            waypoints.push(Waypoint {
                origin: Origin::Pose {
                    name: block.name.clone(),
                },
                tcp: state.tcp,
                motion: Motion::Free,
                gripper,
                holding: holding.clone(),
            });
            poses.push(PoseResult {
                name: block.name.clone(),
                step: si,
                status,
                tcp: state.tcp,
                motion,
                gripper,
                constraints: solved.constraints,
                conflict,
                iterations: solved.iterations,
                start: solved.start,
                time_us,
            });
            for (ai, action) in block.then.iter().enumerate() {
                let effect = actions::effect(action, &state.tcp).ok_or_else(|| {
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
                let holding = state.holding.then(|| held.object.clone());
                actions::apply(action, &effect, &mut state, &mut gripper);
                waypoints.push(Waypoint {
                    origin: Origin::Action {
                        pose: block.name.clone(),
                        index: ai,
                        text: effect.text,
                    },
                    tcp: state.tcp,
                    motion: effect.kind,
                    gripper,
                    holding,
                });
            }
        }
    }
    Ok(SolveOutcome {
        task: program.task.clone(),
        poses,
        targets: TargetSequence { waypoints },
        diagnostics,
    })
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
