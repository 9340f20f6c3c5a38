//! `copac bench tasks` and `copac bench merge`: CoPa-bench on this machine.
//!
//! `bench tasks` runs every (source, task, seed) case in parallel on a
//! rayon pool (`--jobs`, default: every core; with a live source, also the
//! bound on requests in flight), shows progress on stderr, then prints
//! Table I, where each column's programs came from, the failure histogram,
//! the model's cost and every failed case, and writes the results as JSON
//! (`--json`) and Markdown (`--markdown`), atomically. `--results FILE.jsonl`
//! appends each case as it finishes and skips, on a re-run, the cases
//! already there. `--task T --seed S` runs one case per source and prints
//! one JSON line each, for batch schedulers; `bench merge` joins such lines
//! and results files into one table.

use super::server_args::{seconds, ServerArgs};
use super::{write_atomic, CliError, CliResult, Failure};
use crate::bench::report::{self, FORMAT};
use crate::bench::results::{self, ResultsFile};
use crate::bench::tasks::LONG_HORIZON;
use crate::bench::{run_case_detailed, CaseOptions, CaseResult, Live, Prices, Source, Variant};
use crate::robot::Robot;
use crate::synth;
use crate::vlm::throttle::Throttle;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct BenchTasksArgs {
    /// Program source: `reference`, `rules`, `live`, `live-no-coarse-to-fine`,
    /// `live-no-constraint`, or `replay DIR` (also `replay-no-coarse-to-fine DIR`,
    /// `replay-no-constraint DIR`); repeat for several, side by side
    /// (default: reference).
    #[arg(long = "source", num_args = 1..=2, action = clap::ArgAction::Append, value_names = ["SOURCE", "DIR"])]
    pub sources: Vec<String>,
    #[command(flatten)]
    pub cases: super::task_seeds::TaskSeeds,
    /// Add the long-horizon demos (pour_over_coffee, romantic_table).
    #[arg(long)]
    pub long_horizon: bool,
    /// Run this one seed only; with one `--task`, print one JSON line per source.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Folder of the reference programs.
    #[arg(long, default_value = "examples")]
    pub examples: PathBuf,
    /// Parallel cases, and with a live source the most requests in flight
    /// (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Write the results as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the results as Markdown.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
    /// Append each finished case to this JSON-lines file; a re-run skips
    /// the cases already in it (an interrupted sweep resumes).
    #[arg(long)]
    pub results: Option<PathBuf>,
    /// With `--results`: accept a file written by another copac or prompt version.
    #[arg(long)]
    pub allow_mixed_versions: bool,
    /// With `--task T --seed S`: write what the simulation recorded (grasps,
    /// contacts, final poses) as JSON.
    #[arg(long)]
    pub detail: Option<PathBuf>,
    #[command(flatten)]
    pub server: ServerArgs,
    /// Live sources: keep every exchange as cassettes in DIR/<task>/
    /// (`no-coarse-to-fine/`, `no-constraint/` below it), for `--source replay DIR`.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Live sources: the longest one request waits on 429s in all, seconds.
    #[arg(long, default_value_t = 600.0)]
    pub rate_limit_patience: f64,
    /// Price of prompt tokens, USD per million (with --price-out: a cost column).
    #[arg(long)]
    pub price_in: Option<f64>,
    /// Price of completion tokens, USD per million.
    #[arg(long)]
    pub price_out: Option<f64>,
}

#[derive(clap::Args, Debug)]
pub struct BenchMergeArgs {
    /// Results files (JSON from `--json`, or JSON lines from `--task T --seed S` or `--results`).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Join results of different copac versions or prompt versions.
    #[arg(long)]
    pub allow_mixed_versions: bool,
    /// Write the merged results as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the merged results as Markdown.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
}

fn usage(message: String) -> CliError {
    CliError::new(Failure::Usage, message)
}

/// Sources that take a folder.
const REPLAYS: &[&str] = &["replay", "replay-no-coarse-to-fine", "replay-no-constraint"];

/// The `--source` values in groups: a source name, and after a replay its
/// folder (clap hands the values over flat, in order).
fn group_sources(values: &[String]) -> Vec<Vec<String>> {
    let mut groups: Vec<Vec<String>> = Vec::new();
    for v in values {
        match groups.last_mut() {
            Some(g)
                if g.len() == 1
                    && REPLAYS.contains(&g[0].as_str())
                    && !SOURCE_NAMES.contains(&v.as_str()) =>
            {
                g.push(v.clone())
            }
            _ => groups.push(vec![v.clone()]),
        }
    }
    groups
}

const SOURCE_NAMES: &[&str] = &[
    "reference",
    "rules",
    "replay",
    "replay-no-coarse-to-fine",
    "replay-no-constraint",
    "live",
    "live-no-coarse-to-fine",
    "live-no-constraint",
];

fn variant_of(name: &str, prefix: &str) -> Option<Variant> {
    let rest = name.strip_prefix(prefix)?;
    Variant::ALL.into_iter().find(|v| v.suffix() == rest)
}

fn parse_sources(values: &[String], examples: &PathBuf) -> Result<Vec<Source>, CliError> {
    if values.is_empty() {
        return Ok(vec![Source::Reference(examples.clone())]);
    }
    group_sources(values)
        .iter()
        .map(|a| match a.as_slice() {
            [s] if s == "reference" => Ok(Source::Reference(examples.clone())),
            [s] if s == "rules" => Ok(Source::Rules),
            [s] if variant_of(s, "live").is_some() => {
                Ok(Source::Live(variant_of(s, "live").unwrap_or(Variant::Main)))
            }
            [s, dir] if variant_of(s, "replay").is_some() => {
                let dir = PathBuf::from(dir);
                if !dir.is_dir() {
                    return Err(usage(format!(
                        "error: --source {s} {}: not a folder of cassettes",
                        dir.display()
                    )));
                }
                Ok(Source::Replay(
                    dir,
                    variant_of(s, "replay").unwrap_or(Variant::Main),
                ))
            }
            [s] if REPLAYS.contains(&s.as_str()) => Err(usage(format!(
                "error: --source {s} needs the cassettes' folder: --source {s} DIR"
            ))),
            other => Err(usage(format!(
                "error: --source {}: expected one of {}",
                other.join(" "),
                SOURCE_NAMES.join(", ")
            ))),
        })
        .collect()
}

fn task_list(args: &BenchTasksArgs) -> Result<Vec<String>, CliError> {
    let mut tasks: Vec<String> = args.cases.tasks();
    if args.long_horizon {
        tasks.extend(LONG_HORIZON.iter().map(|t| t.to_string()));
    }
    // A task named and also added by --long-horizon runs once.
    super::task_seeds::keep_first(&mut tasks);
    for t in &tasks {
        if !crate::sim::judge::judged(t) {
            return Err(usage(format!(
                "error: --task {t}: unknown task; tasks: {}, {}",
                synth::TASKS.join(", "),
                LONG_HORIZON.join(", ")
            )));
        }
    }
    Ok(tasks)
}

fn write_outputs(
    results: &[CaseResult],
    json: &Option<PathBuf>,
    md: &Option<PathBuf>,
) -> CliResult {
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report::to_json(results))
            .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
        write_atomic(path, text.as_bytes())?;
    }
    if let Some(path) = md {
        write_atomic(path, report::markdown(results).as_bytes())?;
    }
    Ok(())
}

fn print_summary(results: &[CaseResult]) {
    println!("{}", report::table(results));
    print!("{}", report::legend(results));
    println!();
    println!("{}", report::histogram(results));
    let cost = report::cost_table(results);
    if !cost.is_empty() {
        println!("{cost}");
    }
    let overhead = report::overhead_text(results);
    if !overhead.is_empty() {
        println!("{overhead}");
    }
    print!("{}", report::failures(results));
}

/// The live model of the sweep, when a source needs one.
fn live_setup(
    args: &BenchTasksArgs,
    sources: &[Source],
    jobs: usize,
) -> Result<Option<Live>, CliError> {
    if !sources.iter().any(|s| matches!(s, Source::Live(_))) {
        if args.record.is_some() {
            return Err(usage(
                "error: --record needs a live source (--source live)".into(),
            ));
        }
        return Ok(None);
    }
    let Some(model) = args.server.model.clone() else {
        return Err(usage(
            "error: a live source needs --model (and --base-url for a server other than OpenAI)"
                .into(),
        ));
    };
    let http = args.server.http_config()?;
    eprintln!("copac bench tasks: {}", args.server.describe(&http));
    Ok(Some(Live {
        model,
        http,
        throttle: Arc::new(Throttle::new(
            jobs,
            seconds(args.rate_limit_patience, "--rate-limit-patience")?,
        )),
        record: args.record.clone(),
        structured: !args.server.no_structured_output,
    }))
}

fn prices(args: &BenchTasksArgs) -> Result<Option<Prices>, CliError> {
    match (args.price_in, args.price_out) {
        (None, None) => Ok(None),
        (Some(i), Some(o)) if i.is_finite() && o.is_finite() && i >= 0.0 && o >= 0.0 => {
            Ok(Some(Prices {
                input_per_mtok: i,
                output_per_mtok: o,
            }))
        }
        (Some(_), Some(_)) => Err(usage(
            "error: --price-in and --price-out must be non-negative numbers (USD per million tokens)".into(),
        )),
        _ => Err(usage(
            "error: give both --price-in and --price-out (USD per million tokens), or neither".into(),
        )),
    }
}

/// The model a case of this source will name, when it is known up front.
fn expected_model(source: &Source, live: Option<&Live>) -> Option<String> {
    match source {
        Source::Live(_) => live.map(|l| l.model.clone()),
        _ => None,
    }
}

/// Opens `--results`: the cases already done (for this sweep's cases),
/// after checking they come from this copac and these prompts.
fn resume(
    args: &BenchTasksArgs,
    cases: &[(Source, String, u64)],
    live: Option<&Live>,
) -> Result<(Option<ResultsFile>, Vec<CaseResult>), CliError> {
    let Some(path) = &args.results else {
        return Ok((None, Vec::new()));
    };
    let (file, existing) =
        ResultsFile::open(path).map_err(|e| CliError::input(format!("error: {e}")))?;
    let name = path.display().to_string();
    if let Some(n) = existing.dropped_torn_line {
        eprintln!(
            "copac bench tasks: {name}: dropped a torn last line ({n} bytes) of an interrupted run"
        );
    }
    let this_run = CaseResult {
        prompt_version: Some(crate::vlm::prompts::VERSION.into()),
        ..CaseResult::new("", 0, "")
    };
    let mut pairs: Vec<(&str, &CaseResult)> =
        existing.cases.iter().map(|c| (name.as_str(), c)).collect();
    pairs.push(("this copac", &this_run));
    results::check_versions(&pairs, args.allow_mixed_versions)
        .map_err(|e| CliError::input(format!("error: --results {e}")))?;
    let mut done = Vec::new();
    for (source, task, seed) in cases {
        let label = source.label();
        let want = expected_model(source, live);
        let found = existing
            .cases
            .iter()
            .filter(|c| c.source == label && c.task == *task && c.seed == *seed)
            .find(|c| want.is_none() || c.model == want);
        if let Some(c) = found {
            done.push(c.clone());
        } else if let Some(other) = existing
            .cases
            .iter()
            .find(|c| c.source == label && c.task == *task && c.seed == *seed && want.is_some())
        {
            return Err(CliError::input(format!(
                "error: --results {name} holds {label} cases of model {}, not {}; use another results file per model",
                other.model.as_deref().unwrap_or("?"),
                want.as_deref().unwrap_or("?")
            )));
        }
    }
    Ok((Some(file), done))
}

pub fn run_tasks(args: BenchTasksArgs) -> CliResult {
    let sources = parse_sources(&args.sources, &args.examples)?;
    let tasks = task_list(&args)?;
    let seeds: Vec<u64> = match args.seed {
        Some(s) => vec![s],
        None => args.cases.seed_range().collect(),
    };
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let live = live_setup(&args, &sources, jobs)?;
    let prices = prices(&args)?;
    let options = CaseOptions {
        live: live.as_ref(),
        prices,
        noise: args.cases.depth_noise(),
    };
    let robot = Robot::panda();
    let cases: Vec<(Source, String, u64)> = sources
        .iter()
        .flat_map(|s| {
            tasks.iter().flat_map(|t| {
                seeds
                    .iter()
                    .map(|seed| (s.clone(), t.clone(), *seed))
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    let (file, done) = resume(&args, &cases, live.as_ref())?;
    let todo: Vec<&(Source, String, u64)> = cases
        .iter()
        .filter(|(s, t, seed)| {
            !done
                .iter()
                .any(|c| c.source == s.label() && c.task == *t && c.seed == *seed)
        })
        .collect();
    if !done.is_empty() {
        eprintln!(
            "copac bench tasks: {} of {} case(s) already in {}; running the other {}",
            done.len(),
            cases.len(),
            args.results
                .as_ref()
                .map_or(String::new(), |p| p.display().to_string()),
            todo.len()
        );
    }
    let append_error: Mutex<Option<String>> = Mutex::new(None);
    let finish = |r: &CaseResult| {
        if let Some(f) = &file {
            if let Err(e) = f.append(r) {
                append_error
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .get_or_insert(e);
            }
        }
    };
    if args.seed.is_some() && tasks.len() == 1 {
        let mut details = Vec::new();
        for c in &done {
            println!("{}", serde_json::to_string(c).unwrap_or_default());
        }
        for (source, task, seed) in &todo {
            let (r, detail) = run_case_detailed(task, *seed, source, &robot, options);
            finish(&r);
            let line = serde_json::to_string(&r)
                .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
            println!("{line}");
            details.push(serde_json::json!({"source": r.source, "simulation": detail}));
        }
        if let Some(path) = &args.detail {
            let text = serde_json::to_string_pretty(&details)
                .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
            write_atomic(path, text.as_bytes())?;
        }
        return appended(append_error);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::new(Failure::Internal, format!("error: thread pool: {e}")))?;
    let finished = AtomicUsize::new(0);
    let total = todo.len();
    let t0 = Instant::now();
    eprintln!(
        "copac bench tasks: {total} cases on {jobs} thread(s), {} depth",
        options.noise.name()
    );
    let new: Vec<CaseResult> = pool.install(|| {
        todo.par_iter()
            .map(|(source, task, seed)| {
                let r = run_case_detailed(task, *seed, source, &robot, options).0;
                finish(&r);
                let k = finished.fetch_add(1, Ordering::Relaxed) + 1;
                let model = if r.requests > 0 {
                    format!(
                        "; {} request(s), {} + {} tokens, model {:.1} s",
                        r.requests, r.prompt_tokens, r.completion_tokens, r.model_s
                    )
                } else {
                    String::new()
                };
                eprintln!(
                    "[{k}/{total}] {task} seed {seed} ({}): {} in {:.1} s{model}",
                    r.source,
                    r.stage.label(),
                    r.plan_wall_s + r.sim_wall_s
                );
                r
            })
            .collect()
    });
    let wall = t0.elapsed().as_secs_f64();
    // Every case of the sweep, in the order of its sources, tasks and seeds.
    let all: Vec<CaseResult> = cases
        .iter()
        .filter_map(|(s, t, seed)| {
            let label = s.label();
            done.iter()
                .chain(&new)
                .find(|c| c.source == label && c.task == *t && c.seed == *seed)
                .cloned()
        })
        .collect();
    print_summary(&all);
    let median = report::median_wall(&new).unwrap_or(0.0);
    println!(
        "{total} cases run in {wall:.1} s wall on {jobs} thread(s); median case {median:.1} s (plan + simulation)"
    );
    if let Some(l) = &live {
        let t = l.throttle.stats();
        println!(
            "live requests: {} attempt(s); {} answered 429, the sweep held new requests back {:.1} s in all, at worst {} at once",
            t.attempts, t.rate_limited, t.paused_s, t.lowest_limit
        );
    }
    write_outputs(&all, &args.json, &args.markdown)?;
    appended(append_error)
}

fn appended(error: Mutex<Option<String>>) -> CliResult {
    match error.into_inner().unwrap_or_else(|e| e.into_inner()) {
        Some(e) => Err(CliError::input(format!("error: {e}"))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replay_takes_the_next_value_as_its_folder() {
        let v: Vec<String> = ["reference", "replay", "cassettes", "rules"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let g = group_sources(&v);
        assert_eq!(
            g,
            vec![
                vec!["reference".to_string()],
                vec!["replay".into(), "cassettes".into()],
                vec!["rules".into()]
            ]
        );
        let e = parse_sources(&["replay".to_string()], &PathBuf::from("examples")).unwrap_err();
        assert!(e.message.contains("replay DIR"), "{}", e.message);
        let v: Vec<String> = [
            "live-no-constraint",
            "replay-no-coarse-to-fine",
            "cassettes",
            "live",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let s = parse_sources(&v, &PathBuf::from("examples")).unwrap();
        assert_eq!(
            s,
            vec![
                Source::Live(Variant::NoConstraint),
                Source::Replay("cassettes".into(), Variant::NoCoarseToFine),
                Source::Live(Variant::Main)
            ]
        );
        let e = parse_sources(&["lives".to_string()], &PathBuf::from("examples")).unwrap_err();
        assert!(e.message.contains("live-no-constraint"), "{}", e.message);
    }

    #[test]
    fn a_task_named_twice_runs_once() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            args: BenchTasksArgs,
        }
        let cli = <Cli as clap::Parser>::try_parse_from([
            "bench",
            "--task",
            "romantic_table",
            "--task",
            "spoon_cup",
            "--task",
            "spoon_cup",
            "--long-horizon",
        ])
        .unwrap();
        let tasks = task_list(&cli.args).unwrap();
        assert_eq!(tasks, ["romantic_table", "spoon_cup", "pour_over_coffee"]);
    }
}

pub fn run_merge(args: BenchMergeArgs) -> CliResult {
    let mut files = Vec::new();
    for path in &args.files {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::input(format!("error: {}: {e}", path.display())))?;
        files.push((path.display().to_string(), text));
    }
    let results = results::merge(&files, args.allow_mixed_versions)
        .map_err(|e| CliError::input(format!("error: {e}")))?;
    if results.is_empty() {
        return Err(CliError::input(format!(
            "error: no cases in {} file(s) ({FORMAT} or JSON lines)",
            files.len()
        )));
    }
    print_summary(&results);
    write_outputs(&results, &args.json, &args.markdown)
}
