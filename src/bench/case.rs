//! One bench case: a task, a seed and a program source, from the rendered
//! recording to a judged simulated outcome.
//!
//! The pipeline sees only the recording (perception, not ground truth);
//! the simulator and the predicates see the ground truth. Every failure is
//! put in one [`Stage`] with a reason, the first stage that failed.

use super::live::{session_job, Answers, Live, ModelUse, Variant};
use super::stage::Failed;
pub use super::stage::Stage;
use super::tasks::program_path;
use crate::check;
use crate::check::hir::Program;
use crate::diag::has_errors;
use crate::perception::recording::{from_recording, SensorScene};
use crate::pipeline::{run_job, JobError, JobOptions, JobResult};
use crate::plan::sample::violations;
use crate::plan::PlanError;
use crate::robot::Robot;
use crate::scene::model::Scene;
use crate::sensor::mcap::reader::Recording;
use crate::sim::{judge, simulate, Schedule, SimOptions};
use crate::solve::PoseStatus;
use crate::synth::{self, DepthNoise, SynthOutput};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the program comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// The hand-written programs of `examples/` (this folder).
    Reference(PathBuf),
    /// The paper's "w/o foundation" baseline: objects by name, the rule table.
    Rules,
    /// `copac run`'s loop answered from the cassettes of `DIR`
    /// ([`Variant::folder`]).
    Replay(PathBuf, Variant),
    /// `copac run`'s loop against the sweep's live server ([`Live`]).
    Live(Variant),
}

impl Source {
    /// The short name in tables and files.
    pub fn label(&self) -> String {
        match self {
            Source::Reference(_) => "reference".into(),
            Source::Rules => "rules".into(),
            Source::Replay(_, v) => format!("replay{}", v.suffix()),
            Source::Live(v) => format!("live{}", v.suffix()),
        }
    }
}

/// Prices of a model, per million tokens (USD, as the providers quote them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prices {
    pub input_per_mtok: f64,
    pub output_per_mtok: f64,
}

/// What a case needs besides its task, seed and source.
#[derive(Clone, Copy, Default)]
pub struct CaseOptions<'a> {
    /// The live server of `live` sources.
    pub live: Option<&'a Live>,
    /// Prices for the cost column.
    pub prices: Option<Prices>,
    /// The depth model the case's recording is rendered with.
    pub noise: DepthNoise,
}

/// What every figure is: a simulated outcome.
pub const SIMULATOR: &str = "rapier3d-f64";

fn simulator() -> String {
    SIMULATOR.into()
}

/// One judged case (one JSON line of `copac bench tasks --task T --seed S`,
/// one line of a `--results` file).
///
/// The fields after `sim_wall_s` came later; a line without them reads
/// with their defaults (and an empty `copac_version`, which `bench merge`
/// refuses to mix with others unless told).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    pub task: String,
    pub seed: u64,
    pub source: String,
    pub success: bool,
    pub stage: Stage,
    /// The predicate's measurement, or why the case failed.
    pub reason: String,
    /// Simulated seconds of the executed trajectory (0 when none).
    pub trajectory_s: f64,
    /// Wall seconds: perception and the job (the model's answers
    /// included), and the simulation.
    pub plan_wall_s: f64,
    pub sim_wall_s: f64,
    /// The simulator the outcome comes from (`rapier3d-f64`).
    #[serde(default = "simulator")]
    pub simulator: String,
    /// The copac that ran the case (`CARGO_PKG_VERSION`).
    #[serde(default)]
    pub copac_version: String,
    /// The prompts' version ([`crate::vlm::prompts::VERSION`]) for the
    /// sources that ask a model (live, replay); `None` otherwise.
    #[serde(default)]
    pub prompt_version: Option<String>,
    /// The model the requests named (live, replay).
    #[serde(default)]
    pub model: Option<String>,
    /// The answers came from copac's scripted stand-in server, not a model.
    #[serde(default)]
    pub stand_in: bool,
    /// Requests sent (or replayed), and the tokens the server counted.
    #[serde(default)]
    pub requests: usize,
    #[serde(default)]
    pub prompt_tokens: u64,
    #[serde(default)]
    pub completion_tokens: u64,
    /// Answered requests whose reply had no `usage` (tokens then undercount).
    #[serde(default)]
    pub usage_missing: usize,
    /// Wall seconds waiting for the model, retries included.
    #[serde(default)]
    pub model_s: f64,
    /// copac's own wall seconds: the case's wall time less `model_s`.
    #[serde(default)]
    pub copac_s: f64,
    /// Answers judged: the first program and every repair round.
    #[serde(default)]
    pub rounds: usize,
    /// At the given prices (USD); `None` without prices or without `usage`.
    #[serde(default)]
    pub cost_usd: Option<f64>,
}

impl CaseResult {
    /// A case not run yet: failed at grounding, no reason, no times.
    pub fn new(task: &str, seed: u64, source: &str) -> CaseResult {
        CaseResult {
            task: task.to_string(),
            seed,
            source: source.to_string(),
            success: false,
            stage: Stage::Grounding,
            reason: String::new(),
            trajectory_s: 0.0,
            plan_wall_s: 0.0,
            sim_wall_s: 0.0,
            simulator: simulator(),
            copac_version: env!("CARGO_PKG_VERSION").into(),
            prompt_version: None,
            model: None,
            stand_in: false,
            requests: 0,
            prompt_tokens: 0,
            completion_tokens: 0,
            usage_missing: 0,
            model_s: 0.0,
            copac_s: 0.0,
            rounds: 0,
            cost_usd: None,
        }
    }
}

/// Runs one case, its recording rendered with `noise`; never panics on
/// bad input (a failure is a result).
pub fn run_case(
    task: &str,
    seed: u64,
    source: &Source,
    robot: &Robot,
    noise: DepthNoise,
) -> CaseResult {
    let options = CaseOptions {
        noise,
        ..CaseOptions::default()
    };
    run_case_detailed(task, seed, source, robot, options).0
}

/// Fills in what the model used, copac's own time and the cost.
fn account(result: &mut CaseResult, usage: &ModelUse, prices: Option<Prices>) {
    result.model = usage.model.clone();
    result.prompt_version = usage
        .model
        .as_ref()
        .map(|_| crate::vlm::prompts::VERSION.to_string());
    result.stand_in = usage.stand_in;
    result.requests = usage.requests;
    result.prompt_tokens = usage.prompt_tokens;
    result.completion_tokens = usage.completion_tokens;
    result.usage_missing = usage.unreported;
    result.model_s = usage.model_s;
    result.copac_s = (result.plan_wall_s + result.sim_wall_s - usage.model_s).max(0.0);
    result.rounds = usage.rounds;
    result.cost_usd = prices
        .filter(|_| usage.unreported == 0 && usage.model.is_some())
        .map(|p| {
            (usage.prompt_tokens as f64 * p.input_per_mtok
                + usage.completion_tokens as f64 * p.output_per_mtok)
                / 1e6
        });
}

/// [`run_case`], with the simulation's summary when it ran
/// ([`crate::sim::SimOutcome::summary`]).
pub fn run_case_detailed(
    task: &str,
    seed: u64,
    source: &Source,
    robot: &Robot,
    options: CaseOptions,
) -> (CaseResult, Option<serde_json::Value>) {
    let t0 = Instant::now();
    let mut result = CaseResult::new(task, seed, &source.label());
    let mut usage = ModelUse::default();
    let planned = synth::generate_with(task, seed, options.noise)
        .map_err(|e| Failed(Stage::Grounding, format!("scene: {e}")))
        .and_then(|synth| {
            let sensed = perceive(&synth)?;
            plan(task, source, &sensed, robot, options, &mut usage).map(|job| (synth, job))
        });
    result.plan_wall_s = t0.elapsed().as_secs_f64();
    let (synth, job) = match planned {
        Ok(p) => p,
        Err(Failed(stage, reason)) => {
            result.stage = stage;
            result.reason = reason;
            account(&mut result, &usage, options.prices);
            return (result, None);
        }
    };
    let t1 = Instant::now();
    let mut summary = None;
    let verdict = execute(task, &synth, &job, robot, &mut result, &mut summary);
    result.sim_wall_s = t1.elapsed().as_secs_f64();
    let (stage, reason) = match verdict {
        Ok(reason) => (Stage::Success, reason),
        Err(Failed(stage, reason)) => (stage, reason),
    };
    result.success = stage == Stage::Success;
    result.stage = stage;
    result.reason = reason;
    account(&mut result, &usage, options.prices);
    (result, summary)
}

/// The recording of a synthetic scene, perceived as `copac run` would.
pub(crate) fn perceive(synth: &SynthOutput) -> Result<SensorScene, Failed> {
    let bytes = synth
        .to_ros2_bag()
        .map_err(|e| Failed(Stage::Grounding, format!("recording: {e}")))?;
    let recording = Recording::from_bytes(&bytes, Path::new("synth.mcap"))
        .map_err(|e| Failed(Stage::Grounding, format!("recording: {e}")))?;
    from_recording(&recording, &crate::robot::panda_sensor_options())
        .map_err(|e| Failed(Stage::Grounding, format!("perception: {e}")))
}

/// The job's result for the source's program, or the stage that failed.
fn plan(
    task: &str,
    source: &Source,
    sensed: &SensorScene,
    robot: &Robot,
    options: CaseOptions,
    usage: &mut ModelUse,
) -> Result<JobResult, Failed> {
    let answers = match source {
        Source::Reference(examples) => {
            let path = program_path(examples, task);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                Failed(
                    Stage::Grounding,
                    format!("cannot read {}: {e}", path.display()),
                )
            })?;
            let program = checked_program(&path.display().to_string(), &text, &sensed.scene)
                .map_err(|why| Failed(Stage::Grounding, why))?;
            return run_job(
                &program,
                &sensed.scene,
                Some(&sensed.observation),
                None,
                robot,
                &JobOptions::default(),
            )
            .map_err(job_failure);
        }
        Source::Rules => Answers::Rules,
        Source::Replay(dir, v) => Answers::Replay(dir, *v),
        Source::Live(v) => Answers::Live(*v, options.live),
    };
    session_job(task, &answers, sensed, robot, usage)
}

/// The program checked against a (perceived) scene, or its first error.
pub fn checked_program(name: &str, text: &str, scene: &Scene) -> Result<Program, String> {
    let loaded = check::load(name, text, Some(scene));
    match loaded.program {
        Some(p) if !has_errors(&loaded.diagnostics) => Ok(p),
        _ => {
            let first = loaded
                .diagnostics
                .iter()
                .find(|d| d.is_error())
                .map_or("errors", |d| d.message.as_str());
            Err(format!(
                "the program does not fit the perceived scene: {first}"
            ))
        }
    }
}

fn job_failure(e: JobError) -> Failed {
    match e {
        JobError::Program(d) => Failed(
            Stage::Grounding,
            format!(
                "program: {}",
                d.first().map_or("errors", |d| d.message.as_str())
            ),
        ),
        JobError::Grasp { step, error, .. } => Failed(
            Stage::Grasp,
            format!("step {}: no feasible grasp: {error}", step + 1),
        ),
        JobError::Start(why) => Failed(Stage::Unreachable, format!("start: {why}")),
    }
}

/// Which stage an unsolved or unplanned job stopped at.
fn job_stage(job: &JobResult) -> Result<&crate::plan::PlanOutput, Failed> {
    for (si, step) in job.steps.iter().enumerate() {
        for p in &step.solve.poses {
            let why = |what: &str| {
                let unmet: Vec<String> = p
                    .constraints
                    .iter()
                    .filter(|c| c.hard && !c.met)
                    .map(|c| {
                        format!(
                            "{} off by {:.1} {}",
                            c.label,
                            c.residual,
                            match c.unit {
                                crate::solve::report::ReportUnit::Mm => "mm",
                                crate::solve::report::ReportUnit::Deg => "deg",
                            }
                        )
                    })
                    .collect();
                let detail = if p.status == PoseStatus::Unreachable {
                    p.rejections.first().cloned().unwrap_or_default()
                } else {
                    unmet.join("; ")
                };
                format!("step {}: pose `{}` {what}: {detail}", si + 1, p.name)
            };
            match p.status {
                PoseStatus::Solved => {}
                PoseStatus::Unreachable => {
                    return Err(Failed(Stage::Unreachable, why("unreachable")))
                }
                PoseStatus::Unmet => return Err(Failed(Stage::Solve, why("unmet"))),
                PoseStatus::Infeasible => return Err(Failed(Stage::Solve, why("infeasible"))),
            }
        }
    }
    match &job.motion {
        Some(Ok(out)) => Ok(out),
        Some(Err(e)) => {
            let stage = match e {
                PlanError::NoPath { .. } | PlanError::Line { .. } | PlanError::Invalid { .. } => {
                    Stage::NoPath
                }
                _ => Stage::Unreachable,
            };
            Err(Failed(stage, format!("motion: {e}")))
        }
        None => Err(Failed(Stage::Solve, "no motion was planned".into())),
    }
}

/// Checks limits, simulates and judges; `Ok` holds the predicate's text.
fn execute(
    task: &str,
    synth: &SynthOutput,
    job: &JobResult,
    robot: &Robot,
    result: &mut CaseResult,
    summary: &mut Option<serde_json::Value>,
) -> Result<String, Failed> {
    let out = job_stage(job)?;
    let trajectory = &out.trajectory;
    result.trajectory_s = trajectory.duration();
    let over = violations(
        &trajectory.samples,
        robot.limits(),
        trajectory.control_period,
        1,
    );
    if let Some(v) = over.first() {
        return Err(Failed(Stage::TaskFailed, format!("limits: {v}")));
    }
    let schedule = Schedule::new(&job.targets, out);
    let outcome = simulate(&synth.bodies, robot, &schedule, &SimOptions::default());
    *summary = Some(outcome.summary());
    if let Some(g) = outcome.grasps.iter().find(|g| !g.attached) {
        return Err(Failed(
            Stage::Grasp,
            format!(
                "simulated: the gripper closed {:.1} mm from `{}` and missed it",
                g.gap * 1e3,
                g.object
            ),
        ));
    }
    let verdict = judge(task, &synth.bodies, &outcome);
    if verdict.success {
        Ok(verdict.reason)
    } else {
        Err(Failed(Stage::TaskFailed, verdict.reason))
    }
}
