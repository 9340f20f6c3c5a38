//! The bench's model sources: `copac run`'s whole loop (grounding,
//! generation, repair) answered by a live OpenAI-compatible server, by
//! cassettes, or by no model at all (the rule baseline), and what the
//! model's part of a case cost ([`ModelUse`]).
//!
//! A live case builds its own HTTP client on the sweep's [`Live`] settings;
//! every client shares one [`Throttle`], so `--jobs` bounds the requests in
//! flight and a 429 slows the whole sweep down. `--record DIR` keeps each
//! case's exchanges in the cassette folder [`Variant::folder`] of its task,
//! the layout `--source replay DIR` reads back.

use super::stage::{Failed, Stage};
use super::tasks::instruction;
use crate::perception::recording::SensorScene;
use crate::pipeline::{JobOptions, JobResult};
use crate::robot::Robot;
use crate::vlm::cassette::{Recorder, Replayer};
use crate::vlm::http::{HttpClient, HttpConfig};
use crate::vlm::session::{self, Ctx, Mode, RunOptions, SessionError, Sink};
use crate::vlm::throttle::Throttle;
use crate::vlm::Model;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The model name copac's scripted stand-in server answers as
/// ([`super::stand_in`]); results served by it are labelled so.
pub const STAND_IN_MODEL: &str = "copac-scripted-stand-in";

/// Which form of the loop a model source runs (the paper's ablations).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// Coarse-to-fine grounding, constraints in copa.
    Main,
    /// `--no-coarse-to-fine`: one fine-grained pass on the whole image.
    NoCoarseToFine,
    /// `--no-constraint`: the model gives the poses as numbers.
    NoConstraint,
}

impl Variant {
    pub const ALL: [Variant; 3] = [
        Variant::Main,
        Variant::NoCoarseToFine,
        Variant::NoConstraint,
    ];

    /// `""`, `-no-coarse-to-fine`, `-no-constraint`: the suffix of the
    /// source names (`live-no-constraint`, `replay-no-constraint`).
    pub fn suffix(self) -> &'static str {
        match self {
            Variant::Main => "",
            Variant::NoCoarseToFine => "-no-coarse-to-fine",
            Variant::NoConstraint => "-no-constraint",
        }
    }

    /// The cassette folder of a task: `DIR/<task>/`, or its
    /// `no-coarse-to-fine/` or `no-constraint/` subfolder (as `cassettes/`).
    pub fn folder(self, dir: &Path, task: &str) -> PathBuf {
        let base = dir.join(task);
        match self {
            Variant::Main => base,
            v => base.join(&v.suffix()[1..]),
        }
    }

    fn mode(self) -> (Mode, bool) {
        match self {
            Variant::Main => (Mode::Constraints, true),
            Variant::NoCoarseToFine => (Mode::Constraints, false),
            Variant::NoConstraint => (Mode::Numbers, true),
        }
    }
}

/// A sweep's live model: the server, the shared throttle, the recording.
pub struct Live {
    /// The model name sent in every request.
    pub model: String,
    pub http: HttpConfig,
    pub throttle: Arc<Throttle>,
    /// `--record DIR`: every exchange kept as cassettes.
    pub record: Option<PathBuf>,
    /// Ask for structured output (JSON schema) in grounding.
    pub structured: bool,
}

/// What the model's part of one case used.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelUse {
    /// The model name requests were sent (or replayed) as.
    pub model: Option<String>,
    pub requests: usize,
    pub prompt_tokens: u64,
    pub completion_tokens: u64,
    /// Answered requests whose reply reported no `usage`.
    pub unreported: usize,
    /// Wall seconds spent waiting for the model (retries included).
    pub model_s: f64,
    /// Judged answers: the first one and every repair (0 for the rules).
    pub rounds: usize,
    /// Every answer came from copac's scripted stand-in server (and there was one).
    pub stand_in: bool,
}

impl ModelUse {
    fn from_ctx(cx: &Ctx, model: Option<String>) -> ModelUse {
        let x = &cx.exchanges;
        ModelUse {
            model,
            requests: x.len(),
            prompt_tokens: x
                .iter()
                .filter_map(|e| e.usage)
                .map(|u| u.prompt_tokens)
                .sum(),
            completion_tokens: x
                .iter()
                .filter_map(|e| e.usage)
                .map(|u| u.completion_tokens)
                .sum(),
            unreported: x.iter().filter(|e| e.ok && e.usage.is_none()).count(),
            model_s: x.iter().map(|e| e.seconds).sum(),
            rounds: cx.rounds.len(),
            stand_in: x.iter().any(|e| e.ok)
                && x.iter()
                    .filter(|e| e.ok)
                    .all(|e| e.served_by == STAND_IN_MODEL),
        }
    }
}

/// A sink that keeps nothing: the bench writes no run folders.
struct Discard;

impl Sink for Discard {
    fn progress(&mut self, _line: &str) {}
    fn file(&mut self, _path: &str, _bytes: &[u8]) -> Result<(), String> {
        Ok(())
    }
}

/// Where a model source's answers come from.
pub(crate) enum Answers<'a> {
    /// The rule baseline: no model.
    Rules,
    Replay(&'a Path, Variant),
    Live(Variant, Option<&'a Live>),
}

fn cassette_error(e: impl std::fmt::Display) -> Failed {
    Failed(Stage::Model, format!("cassette: {e}"))
}

/// Runs `copac run`'s loop for a case; `usage` is filled in either way.
pub(crate) fn session_job(
    task: &str,
    answers: &Answers,
    sensed: &SensorScene,
    robot: &Robot,
    usage: &mut ModelUse,
) -> Result<JobResult, Failed> {
    let task_text = instruction(task)
        .ok_or_else(|| Failed(Stage::Grounding, format!("no instruction for `{task}`")))?;
    let mut structured = true;
    let (variant, model, name): (Variant, Option<Box<dyn Model>>, String) = match answers {
        Answers::Rules => (Variant::Main, None, String::new()),
        // A replay asks as the recorded model did: the model's name is
        // part of every request's key.
        Answers::Replay(dir, v) => {
            let r = Replayer::open(&v.folder(dir, task)).map_err(cassette_error)?;
            let name = r.meta.model.clone();
            (*v, Some(Box::new(r)), name)
        }
        Answers::Live(v, live) => {
            let live = live.ok_or_else(|| {
                Failed(
                    Stage::Model,
                    "a live source needs a server (--model, --base-url)".into(),
                )
            })?;
            structured = live.structured;
            let client = HttpClient::new(live.http.clone())
                .map_err(|e| Failed(Stage::Model, e.to_string()))?
                .with_throttle(live.throttle.clone());
            let model: Box<dyn Model> = match &live.record {
                Some(dir) => Box::new(
                    Recorder::new(client, &v.folder(dir, task), &live.model)
                        .map_err(cassette_error)?,
                ),
                None => Box::new(client),
            };
            (*v, Some(model), live.model.clone())
        }
    };
    let (mode, coarse_to_fine) = match answers {
        Answers::Rules => (Mode::NoFoundation, true),
        _ => variant.mode(),
    };
    let has_model = model.is_some();
    let mut sink = Discard;
    let mut cx = Ctx::new(model, &mut sink, &name);
    cx.structured = structured;
    let options = RunOptions {
        task: task_text.to_string(),
        mode,
        coarse_to_fine,
        repair_rounds: 3,
        report_rounds: 1,
        job: JobOptions::default(),
    };
    let result = session::run(&mut cx, &sensed.scene, &sensed.observation, robot, &options);
    *usage = ModelUse::from_ctx(&cx, has_model.then_some(name));
    result.map(|o| o.job).map_err(session_failure)
}

fn session_failure(e: SessionError) -> Failed {
    use SessionError as E;
    let text = e.to_string();
    let first = text.lines().next().unwrap_or("").to_string();
    match e {
        E::Model(_) => Failed(Stage::Model, text),
        E::NoMotion(why) if why.contains("grasp") => Failed(Stage::Grasp, why),
        E::NoMotion(why) => Failed(Stage::Unreachable, why),
        _ => Failed(Stage::Grounding, first),
    }
}
