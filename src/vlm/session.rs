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

use super::chat::{ChatReply, ChatRequest, Message};
use super::generate::{self, Accepted, Conversation};
use super::grounding::{self, Grounded};
use super::{ablation, Model, VlmError};
use crate::check::hir;
use crate::diag::render_text;
use crate::pipeline::{self, JobError, JobOptions, JobResult};
use crate::robot::Robot;
use crate::scene::model::Scene;
use crate::scene::observation::Observation;
use serde_json::{json, Value};

/// Where progress and files go (the CLI writes files atomically into the
/// output folder; tests keep them in memory).
pub trait Sink {
    /// One line of progress.
    fn progress(&mut self, line: &str);
    /// A file of the output folder, by relative path.
    fn file(&mut self, path: &str, bytes: &[u8]) -> Result<(), String>;
}

/// Why the loop stopped before a job result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SessionError {
    #[error("{0}")]
    Model(#[from] VlmError),
    /// A grounding answer stayed unusable after its corrective round.
    #[error("grounding failed: {0}")]
    Grounding(String),
    /// The last answer still had errors after the allowed repair rounds.
    #[error("the program still has errors after {rounds} round(s):\n{rendered}")]
    Program { rounds: usize, rendered: String },
    /// The recording cannot be annotated.
    #[error("scene: {0}")]
    Scene(String),
    /// No grasp, no start configuration.
    #[error("{0}")]
    NoMotion(String),
    /// An output file could not be written.
    #[error("{0}")]
    Output(String),
    /// A bug in copac.
    #[error("internal error: {0}")]
    Internal(String),
}

/// What a round of generation was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RoundKind {
    /// The first answer.
    Generate,
    /// An answer after diagnostics.
    Diagnostics,
    /// An answer after the solver's report.
    Report,
    /// A program copac wrote itself (ablations).
    Rules,
}

impl RoundKind {
    pub fn as_str(self) -> &'static str {
        match self {
            RoundKind::Generate => "first answer",
            RoundKind::Diagnostics => "after diagnostics",
            RoundKind::Report => "after the solver report",
            RoundKind::Rules => "written by copac",
        }
    }
}

/// One judged answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Round {
    pub index: usize,
    pub kind: RoundKind,
    pub errors: usize,
    pub accepted: bool,
}

/// One request sent (or replayed).
#[derive(Clone, Debug, PartialEq)]
pub struct Exchange {
    pub stage: String,
    pub key: String,
    pub ok: bool,
    pub seconds: f64,
}

/// The model, the sink and the record of a run.
pub struct Ctx<'a> {
    pub model: Option<Box<dyn Model + 'a>>,
    pub sink: &'a mut dyn Sink,
    pub model_name: String,
    /// Ask for structured output (JSON schema) in grounding.
    pub structured: bool,
    pub max_tokens: u32,
    pub exchanges: Vec<Exchange>,
    pub rounds: Vec<Round>,
}

impl<'a> Ctx<'a> {
    pub fn new(
        model: Option<Box<dyn Model + 'a>>,
        sink: &'a mut dyn Sink,
        model_name: &str,
    ) -> Ctx<'a> {
        Ctx {
            model,
            sink,
            model_name: model_name.to_string(),
            structured: true,
            max_tokens: 2048,
            exchanges: Vec::new(),
            rounds: Vec::new(),
        }
    }

    pub fn progress(&mut self, line: &str) {
        self.sink.progress(line);
    }

    pub fn file(&mut self, path: &str, bytes: &[u8]) -> Result<(), SessionError> {
        self.sink.file(path, bytes).map_err(SessionError::Output)
    }

    /// The number the next judged answer gets (1-based).
    pub fn next_round(&self) -> usize {
        self.rounds.len() + 1
    }

    pub fn record_round(&mut self, kind: RoundKind, errors: usize, accepted: bool) {
        let index = self.next_round();
        self.rounds.push(Round {
            index,
            kind,
            errors,
            accepted,
        });
    }

    /// Sends one request; the request and the reply (or the error) go to
    /// `exchanges/NN_<stage>.*.json` in the output folder.
    pub fn ask(
        &mut self,
        stage: &str,
        messages: Vec<Message>,
        schema: Option<&Value>,
    ) -> Result<ChatReply, SessionError> {
        let request = ChatRequest {
            model: self.model_name.clone(),
            messages,
            temperature: 0.0,
            max_tokens: self.max_tokens,
            response_format: schema.filter(|_| self.structured).map(|s| {
                super::prompts::json_schema(
                    &format!("copac_{}", stage.replace('-', "_")),
                    s.clone(),
                )
            }),
            stage: stage.to_string(),
        };
        let n = self.exchanges.len() + 1;
        let base = format!("exchanges/{n:02}_{stage}");
        let mut tape = request.to_cassette();
        if let Some(obj) = tape.as_object_mut() {
            obj.insert("x_copac_prompts".into(), json!(super::prompts::VERSION));
        }
        self.file(
            &format!("{base}.request.json"),
            super::files::pretty(&tape).as_bytes(),
        )?;
        self.progress(&format!(
            "model: {stage} request ({} message(s))",
            request.messages.len()
        ));
        let started = std::time::Instant::now();
        let Some(model) = self.model.as_deref_mut() else {
            return Err(SessionError::Internal(format!(
                "the `{stage}` stage needs a model, and none is configured"
            )));
        };
        let mut notes = Vec::new();
        let result = model.complete(&request, &mut |note| notes.push(note));
        for note in &notes {
            self.sink.progress(&format!("model: {stage}: {note}"));
        }
        let seconds = started.elapsed().as_secs_f64();
        self.exchanges.push(Exchange {
            stage: stage.to_string(),
            key: request.key(),
            ok: result.is_ok(),
            seconds,
        });
        let body = match &result {
            Ok(r) => {
                json!({"text": r.text, "finish_reason": r.finish_reason, "seconds": seconds, "notes": notes})
            }
            Err(e) => json!({"error": e.to_string(), "seconds": seconds, "notes": notes}),
        };
        self.file(
            &format!("{base}.response.json"),
            super::files::pretty(&body).as_bytes(),
        )?;
        let reply = result?;
        self.progress(&format!(
            "model: {stage} answered in {seconds:.2} s ({} chars)",
            reply.text.len()
        ));
        if reply.finish_reason == "length" {
            self.progress(&format!(
                "warning: the `{stage}` answer was cut at the token limit"
            ));
        }
        Ok(reply)
    }
}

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
    let annotated =
        crate::scene::annotate::parts_image(&obs.views, &obs.labels, &restricted, 0, None, 0.0)
            .and_then(|img| crate::scene::annotate::encode_png(&img))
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
