//! The command line: the only place that prints or renders diagnostics.
//!
//! `copac FILE --scene S` is shorthand for `copac plan FILE --scene S`.
//! Each subcommand's arguments and body live in their own file here.
//!
//! Exit codes (documented in README.md):
//! - 0: success
//! - 1: the program has errors (diagnostics printed)
//! - 2: bad command-line usage
//! - 3: solved, but a hard constraint is unmet or the problem is infeasible
//! - 4: an input file (scene, URDF, MCAP, response) is unreadable or invalid
//! - 5: no motion: unreachable pose, no collision-free path, no feasible grasp
//! - 6: `copac run`: the model server failed or its answers stayed unusable
//! - 70: internal error (a bug in copac)

pub mod bench_marks;
pub mod bench_real;
pub mod bench_recordings;
pub mod bench_segmentation;
pub mod bench_stand_in;
pub mod bench_tasks;
pub mod bench_vamp;
pub mod depth_stats;
pub mod grasp;
pub mod inputs;
pub mod judge;
pub mod lang;
pub mod plan;
pub mod robot;
pub mod run;
pub mod scene;
pub mod scene_rgbd;
pub mod server_args;
mod task_seeds;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Why a command failed, mapped to an exit code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    Diagnostics = 1,
    Usage = 2,
    Unmet = 3,
    Input = 4,
    NoMotion = 5,
    /// The model server failed, or its answers stayed unusable (`copac run`).
    Model = 6,
    Internal = 70,
}

/// A failed command: what to print (already rendered) and the exit code.
#[derive(Debug)]
pub struct CliError {
    pub failure: Failure,
    pub message: String,
}

impl CliError {
    pub fn new(failure: Failure, message: impl Into<String>) -> Self {
        CliError {
            failure,
            message: message.into(),
        }
    }
    pub fn input(message: impl Into<String>) -> Self {
        Self::new(Failure::Input, message)
    }
}

pub type CliResult = Result<(), CliError>;

#[derive(Parser, Debug)]
#[command(name = "copac", version, about = "Compile copa constraint programs to robot motion", long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Solve a program against a scene and plan the motion (the default).
    Plan(plan::PlanArgs),
    /// Dump the loss graph of a program as stable text.
    Ir(plan::IrArgs),
    /// Check programs and print diagnostics.
    Check(lang::CheckArgs),
    /// Print a program in canonical form.
    Fmt(lang::FmtArgs),
    /// Translate a CoPa-format response into a copa program.
    Import(lang::ImportArgs),
    /// Print the language reference (stdlib docs).
    Doc(lang::DocArgs),
    /// Robot model tools: fk, ik, check.
    Robot(robot::RobotArgs),
    /// Scene tools: synth, inspect.
    Scene(scene::SceneArgs),
    /// Draw Set-of-Mark and part annotations as PNG.
    Annotate(scene::AnnotateArgs),
    /// Grasp candidates and the task-oriented filter.
    Grasp(grasp::GraspArgs),
    /// The foundation-model loop: ground, generate, repair, solve, plan.
    Run(Box<run::RunArgs>),
    /// Benchmarks that print figures.
    Bench(BenchArgs),
}

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub kind: BenchKind,
}

#[derive(Subcommand, Debug)]
pub enum BenchKind {
    /// Solve MotionBenchMaker problem folders and print the time distribution.
    Motion(robot::BenchMotionArgs),
    /// Time the main job from synthetic recordings of the ten tasks (seeds per task).
    Recordings(bench_recordings::BenchRecordingsArgs),
    /// Write narrow-passage problems (a cage with a window, a shelf slot) in the MotionBenchMaker format.
    Narrow(robot::BenchNarrowArgs),
    /// CoPa-bench: the ten tasks over seeds, executed in a physics simulation and judged.
    Tasks(bench_tasks::BenchTasksArgs),
    /// Join bench results files (JSON or JSON lines) into one table.
    Merge(bench_tasks::BenchMergeArgs),
    /// A scripted stand-in for a model server on 127.0.0.1 (not a model): dry runs of `--source live`.
    StandIn(bench_stand_in::BenchStandInArgs),
    /// Score the geometric segmenter on synthetic recordings (labels ignored): IoU and time.
    Segmentation(bench_segmentation::BenchSegmentationArgs),
    /// The segmenter on a folder of real RGB-D frames, scored against drawn boxes.
    Real(bench_real::BenchRealArgs),
}

const SUBCOMMANDS: &[&str] = &[
    "plan", "ir", "check", "fmt", "import", "doc", "robot", "scene", "annotate", "grasp", "run",
    "bench", "help",
];

/// Inserts `plan` when the first argument is a file rather than a subcommand.
fn with_default_subcommand(mut args: Vec<String>) -> Vec<String> {
    if let Some(first) = args.get(1) {
        if !first.starts_with('-') && !SUBCOMMANDS.contains(&first.as_str()) {
            args.insert(1, "plan".to_string());
        }
    }
    args
}

/// Exit status of a process whose standard output was closed early
/// (128 + SIGPIPE, what a C tool killed by the signal reports).
const CLOSED_PIPE_EXIT: i32 = 141;

/// `copac … | head` closes the pipe while copac still prints, and Rust's
/// `println!` panics on that. The reader has what it asked for: end quietly
/// with the shell's status for a closed pipe instead of a panic message.
/// Output files are unaffected, being written atomically.
fn end_quietly_on_closed_stdout() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let text = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if text.contains("failed printing to stdout") && text.contains("Broken pipe") {
            std::process::exit(CLOSED_PIPE_EXIT);
        }
        default(info);
    }));
}

/// Parses the process arguments, runs the command, prints any error.
pub fn main() -> ExitCode {
    end_quietly_on_closed_stdout();
    let args = with_default_subcommand(std::env::args().collect());
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() {
                Failure::Usage as u8
            } else {
                0
            });
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if !e.message.is_empty() {
                eprintln!("{}", e.message.trim_end());
            }
            ExitCode::from(e.failure as u8)
        }
    }
}

/// Runs one parsed command.
pub fn run(command: Command) -> CliResult {
    match command {
        Command::Plan(a) => plan::run_plan(a),
        Command::Ir(a) => plan::run_ir(a),
        Command::Check(a) => lang::run_check(a),
        Command::Fmt(a) => lang::run_fmt(a),
        Command::Import(a) => lang::run_import(a),
        Command::Doc(a) => lang::run_doc(a),
        Command::Robot(a) => robot::run(a),
        Command::Scene(a) => scene::run(a),
        Command::Annotate(a) => scene::run_annotate(a),
        Command::Grasp(a) => grasp::run(a),
        Command::Run(a) => run::run(*a),
        Command::Bench(b) => match b.kind {
            BenchKind::Motion(a) => robot::run_bench_motion(a),
            BenchKind::Recordings(a) => bench_recordings::run(a),
            BenchKind::Narrow(a) => robot::run_bench_narrow(a),
            BenchKind::Tasks(a) => bench_tasks::run_tasks(a),
            BenchKind::Merge(a) => bench_tasks::run_merge(a),
            BenchKind::StandIn(a) => bench_stand_in::run(a),
            BenchKind::Segmentation(a) => bench_segmentation::run(a),
            BenchKind::Real(a) => bench_real::run(a),
        },
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder,
/// then a rename, so a failure never leaves a partial output file.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> CliResult {
    crate::vlm::files::write_atomic(path, bytes).map_err(|e| {
        CliError::new(
            Failure::Input,
            format!("error: cannot write {}: {e}", path.display()),
        )
    })
}

/// Reads a text file with a clear error.
pub fn read_text(path: &std::path::Path) -> Result<String, CliError> {
    crate::perception::load::read_text(path).map_err(|e| CliError::input(format!("error: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn file_first_means_plan() {
        assert_eq!(with_default_subcommand(v(&["copac", "x.copa"]))[1], "plan");
        assert_eq!(
            with_default_subcommand(v(&["copac", "check", "x.copa"]))[1],
            "check"
        );
        assert_eq!(
            with_default_subcommand(v(&["copac", "--help"]))[1],
            "--help"
        );
    }
}
