//! `copac bench stand-in`: copac's scripted stand-in for a model server
//! ([`crate::bench::stand_in`]) on 127.0.0.1, for dry runs of a live sweep
//! (`--source live --base-url` the printed URL) and for the tests. It is
//! not a model: it answers copac's prompts from the scenes' ground truth
//! and the reference programs, and labels every reply so.
//!
//! It indexes the cases first (renders and perceives each), prints
//! `listening on http://127.0.0.1:PORT/v1` on stdout, then serves until it
//! is stopped. `--rate-limit-every N`, `--fail-task T` and `--delay S`
//! inject 429s, failures and latency.

use super::{CliError, CliResult, Failure};
use crate::bench::stand_in::server::{self, Faults, StandIn};
use crate::bench::stand_in::Index;
use std::io::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(clap::Args, Debug)]
pub struct BenchStandInArgs {
    #[command(flatten)]
    pub cases: super::task_seeds::TaskSeeds,
    /// Folder of the reference programs.
    #[arg(long, default_value = "examples")]
    pub examples: PathBuf,
    /// Port on 127.0.0.1 (0: any free port; the URL is printed).
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Answer every N-th request with a 429 `rate_limit_exceeded`.
    #[arg(long)]
    pub rate_limit_every: Option<usize>,
    /// The 429's Retry-After, seconds.
    #[arg(long, default_value_t = 1.0)]
    pub retry_after: f64,
    /// Answer every request about this task with a 500 (repeatable).
    #[arg(long = "fail-task")]
    pub fail_tasks: Vec<String>,
    /// Wait this long before each answer, seconds (a model's latency).
    #[arg(long, default_value_t = 0.0)]
    pub delay: f64,
}

pub fn run(args: BenchStandInArgs) -> CliResult {
    let bad = |m: String| CliError::new(Failure::Usage, m);
    for t in args.cases.tasks().iter().chain(&args.fail_tasks) {
        if !crate::synth::TASKS.contains(&t.as_str()) {
            return Err(bad(format!(
                "error: unknown task `{t}`; tasks: {}",
                crate::synth::TASKS.join(", ")
            )));
        }
    }
    if !(args.delay.is_finite() && args.delay >= 0.0) {
        return Err(bad(
            "error: --delay must be a non-negative number of seconds".into(),
        ));
    }
    if !(args.retry_after.is_finite() && args.retry_after >= 0.0) {
        return Err(bad(
            "error: --retry-after must be a non-negative number of seconds".into(),
        ));
    }
    let cases: Vec<(String, u64)> = args
        .cases
        .tasks()
        .iter()
        .flat_map(|t| args.cases.seed_range().map(move |s| (t.clone(), s)))
        .collect();
    let t0 = Instant::now();
    eprintln!("copac bench stand-in: indexing {} case(s)", cases.len());
    let index = Index::build(&args.examples, &cases, args.cases.depth_noise())
        .map_err(|e| CliError::input(format!("error: {e}")))?;
    let listener = std::net::TcpListener::bind(("127.0.0.1", args.port)).map_err(|e| {
        CliError::input(format!(
            "error: cannot listen on 127.0.0.1:{}: {e}",
            args.port
        ))
    })?;
    let addr = listener
        .local_addr()
        .map_err(|e| CliError::new(Failure::Internal, format!("error: {e}")))?;
    eprintln!(
        "copac bench stand-in: {} case(s) indexed in {:.1} s; a scripted stand-in, not a model (replies say \"model\": \"{}\")",
        index.len(),
        t0.elapsed().as_secs_f64(),
        crate::bench::STAND_IN_MODEL
    );
    let faults = Faults {
        rate_limit_every: args.rate_limit_every,
        retry_after_s: args.retry_after,
        fail_tasks: args.fail_tasks.clone(),
        delay: Duration::from_secs_f64(args.delay),
    };
    println!("listening on http://{addr}/v1");
    let _ = std::io::stdout().flush();
    server::serve(listener, Arc::new(StandIn::new(index, faults)));
    Ok(())
}
