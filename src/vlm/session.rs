//! The whole loop: a recording and an instruction → grounded parts →
//! program → checked → solved → planned ([`run`]).
//!
//! 1. grounding ([`super::grounding`]; `--no-foundation`: by name,
//!    [`super::ablation::ground_by_name`]);
//! 2. the annotated parts image of the grounded parts;
//! 3. the program: generated and repaired ([`super::generate`]), or the
//!    ablations' poses-as-numbers / rule-table programs;
//! 4. [`crate::pipeline::run_job`]: grasp stage, pose solve, motion plan;
//!    a pose unmet, infeasible or unreachable gets one round with the
//!    solver's report (when a model is in the loop), then the job runs again.
//!
//! [`Ctx`] carries the model, the [`Sink`] (progress lines and output
//! files, supplied by the CLI) and the record of every request and round,
//! which stays readable after a failure.

use super::ablation;
pub use super::context::{Ctx, Exchange, Round, RoundKind, SessionError, Sink};
use super::generate::{self, Accepted, Conversation};
use super::grounding::{self, Grounded};
use crate::check::hir;
use crate::diag::render_text;
use crate::pipeline::{self, JobError, JobOptions, JobResult};
use crate::robot::Robot;
use crate::scene::model::Scene;
use crate::sensor::observation::Observation;
use serde_json::json;

/// Which loop to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The paper's method: constraints in copa.
    Constraints,
    /// `--no-constraint`: the model gives the poses as numbers.
    Numbers,
    /// `--no-foundation`: no model; name match and the rule table.
    NoFoundation,
}

/// Settings of a run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub task: String,
    pub mode: Mode,
    pub coarse_to_fine: bool,
    /// Diagnostics rounds (default 3).
    pub repair_rounds: usize,
    /// Solver-report rounds (default 1).
    pub report_rounds: usize,
    pub job: JobOptions,
}

/// A finished run (the job may still have an unmet pose or no motion:
/// the caller reports that).
pub struct RunOutcome {
    pub grounded: Grounded,
    pub accepted: Accepted,
    pub job: JobResult,
}

fn job_error(e: JobError, accepted: &Accepted) -> SessionError {
    match e {
        JobError::Program(diags) => SessionError::Program {
            rounds: 0,
            rendered: render_text("answer", &accepted.answer, &diags),
        },
        JobError::Grasp { error, .. } => {
            SessionError::NoMotion(format!("no feasible grasp: {error}"))
        }
        JobError::Start(why) => SessionError::NoMotion(why),
    }
}

fn run_program(
    program: &hir::Program,
    scene: &Scene,
    obs: &Observation,
    robot: &Robot,
    o: &RunOptions,
) -> Result<JobResult, JobError> {
    pipeline::run_job(program, scene, Some(obs), None, robot, &o.job)
}

/// Runs the loop; see the module docs.
pub fn run(
    cx: &mut Ctx,
    scene: &Scene,
    obs: &Observation,
    robot: &Robot,
    o: &RunOptions,
) -> Result<RunOutcome, SessionError> {
    let parts: usize = scene.objects.iter().map(|s| s.parts.len()).sum();
    cx.progress(&format!(
        "scene: {} objects, {parts} parts, {} camera(s)",
        scene.objects.len(),
        obs.views.len()
    ));
    let grounded = match (o.mode, o.coarse_to_fine) {
        (Mode::NoFoundation, _) => {
            ablation::ground_by_name(scene, &o.task).map_err(SessionError::Grounding)?
        }
        (_, true) => grounding::ground(cx, scene, obs, &o.task)?,
        (_, false) => grounding::ground_single(cx, scene, obs, &o.task)?,
    };
    let names: Vec<String> = grounded.parts.iter().map(|p| p.to_string()).collect();
    cx.progress(&format!(
        "grounded: grasp {}; parts {}",
        grounded.grasp,
        names.join(", ")
    ));
    let restricted = grounded.restrict(scene);
    let annotated = crate::perception::annotate::parts_image(
        &obs.views,
        &obs.labels,
        &restricted,
        0,
        None,
        0.0,
    )
    .and_then(|img| crate::perception::annotate::encode_png(&img))
    .map_err(|e| SessionError::Scene(e.to_string()))?;
    cx.file("images/annotated.png", &annotated)?;
    cx.file(
        "grounding.json",
        super::files::pretty(&json!(grounded)).as_bytes(),
    )?;

    let grasp = grounded.grasp.to_string();
    match o.mode {
        Mode::Constraints => {
            let prompt = generate::generation_prompt(&o.task, &grounded, scene)?;
            let mut conv = Conversation::start(cx, prompt, annotated, &grasp)?;
            let mut accepted = conv.accept(cx, scene, o.repair_rounds, RoundKind::Generate)?;
            let mut reports = 0;
            loop {
                cx.progress("job: grasp, solve, plan");
                let job = run_program(&accepted.program, scene, obs, robot, o)
                    .map_err(|e| job_error(e, &accepted))?;
                let report = generate::solver_report(&job, &accepted);
                if report.is_empty() || reports >= o.report_rounds {
                    return Ok(RunOutcome {
                        grounded,
                        accepted,
                        job,
                    });
                }
                reports += 1;
                cx.progress(&format!(
                    "solver: a pose is not met; sending the report back (round {reports} of {})",
                    o.report_rounds
                ));
                let n = cx.rounds.len();
                cx.file(&format!("rounds/{n}_solver_report.txt"), report.as_bytes())?;
                conv.report(cx, &accepted, report)?;
                accepted = conv.accept(cx, scene, o.repair_rounds, RoundKind::Report)?;
            }
        }
        Mode::Numbers => {
            let accepted = ablation::poses_as_numbers(cx, scene, &grounded, &o.task, annotated)?;
            let job = run_program(&accepted.program, scene, obs, robot, o)
                .map_err(|e| job_error(e, &accepted))?;
            Ok(RunOutcome {
                grounded,
                accepted,
                job,
            })
        }
        Mode::NoFoundation => {
            let accepted = ablation::rule_program(cx, scene, &grounded, &o.task)?;
            let job = run_program(&accepted.program, scene, obs, robot, o)
                .map_err(|e| job_error(e, &accepted))?;
            Ok(RunOutcome {
                grounded,
                accepted,
                job,
            })
        }
    }
}
