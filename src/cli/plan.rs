//! `copac plan` (the default command) and `copac ir`.
//!
//! `copac plan FILE --scene S [--json] [-o OUT]` checks the program (copa or
//! a CoPa-format response) against the YAML scene, solves every pose block
//! and prints the pose table and report (or the JSON result of
//! `docs/result-format.md`). `-o` writes the result to a file atomically
//! instead of printing it. Exit code 3 when any pose is unmet or infeasible.
//! `copac ir FILE --scene S` prints the loss graph of every pose block.

use super::{read_text, write_atomic, CliError, CliResult, Failure};
use crate::check::hir;
use crate::diag::{render_text, to_json};
use crate::scene::model::Scene;
use crate::solve::{self, SolveError, SolveOptions};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// The program: a .copa file or a CoPa-format response.
    pub file: PathBuf,
    /// The scene (YAML, see docs/scene-format.md).
    #[arg(long)]
    pub scene: PathBuf,
    /// Print the JSON result instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the result to this file (atomically) instead of stdout.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Try every deterministic start and keep the best solution.
    #[arg(long)]
    pub all_starts: bool,
}

#[derive(clap::Args, Debug)]
pub struct IrArgs {
    pub file: PathBuf,
    #[arg(long)]
    pub scene: PathBuf,
}

fn display(path: &Path) -> String {
    path.display().to_string()
}

/// Loads and validates the scene file.
pub fn load_scene(path: &Path) -> Result<Scene, CliError> {
    let text = read_text(path)?;
    let name = display(path);
    crate::scene::file::load_scene_yaml(&name, &text)
        .map_err(|d| CliError::input(render_text(&name, &text, &[d])))
}

/// Reads and checks the program (copa, a fenced answer or a CoPa-format
/// response) against the scene. Returns the program and the text its spans
/// point into.
fn load_program(path: &Path, scene: &Scene) -> Result<(hir::Program, String), CliError> {
    let text = read_text(path)?;
    let name = display(path);
    let loaded = crate::check::load(&name, &text, Some(scene));
    let rendered = render_text(&name, &loaded.source, &loaded.diagnostics);
    match loaded.program {
        Some(program) if !crate::diag::has_errors(&loaded.diagnostics) => {
            if !loaded.diagnostics.is_empty() {
                eprint!("{rendered}");
            }
            Ok((program, loaded.source))
        }
        _ => Err(CliError::new(Failure::Diagnostics, rendered)),
    }
}

fn solve_error(name: &str, text: &str, e: SolveError) -> CliError {
    match e {
        SolveError::Program(diags) => {
            CliError::new(Failure::Diagnostics, render_text(name, text, &diags))
        }
    }
}

pub fn run_plan(args: PlanArgs) -> CliResult {
    let scene = load_scene(&args.scene)?;
    let (program, text) = load_program(&args.file, &scene)?;
    let name = display(&args.file);
    let options = SolveOptions {
        exhaustive_starts: args.all_starts,
        ..SolveOptions::default()
    };
    let outcome = solve::solve_program(&program, &scene, &options)
        .map_err(|e| solve_error(&name, &text, e))?;
    let rendered = if args.json {
        let diags = to_json(&name, &text, &outcome.diagnostics);
        let mut s = serde_json::to_string_pretty(&solve::output::to_json(&outcome, diags))
            .map_err(|e| {
                CliError::new(
                    Failure::Internal,
                    format!("error: cannot encode the result: {e}"),
                )
            })?;
        s.push('\n');
        s
    } else {
        solve::output::to_text(&outcome)
    };
    match &args.output {
        Some(path) => write_atomic(path, rendered.as_bytes())?,
        None => print!("{rendered}"),
    }
    if outcome.all_solved() {
        return Ok(());
    }
    let mut message = String::new();
    if !outcome.diagnostics.is_empty() {
        message.push_str(&render_text(&name, &text, &outcome.diagnostics));
    }
    for p in outcome
        .poses
        .iter()
        .filter(|p| p.status != solve::PoseStatus::Solved)
    {
        let unmet: Vec<String> = p
            .constraints
            .iter()
            .filter(|c| !c.met)
            .map(|c| {
                let unit = match c.unit {
                    solve::ReportUnit::Mm => "mm",
                    solve::ReportUnit::Deg => "°",
                };
                format!("`{}` off by {:.3} {unit}", c.label, c.residual)
            })
            .collect();
        let status = match p.status {
            solve::PoseStatus::Infeasible => "infeasible",
            solve::PoseStatus::Unreachable => "unreachable",
            _ => "unmet",
        };
        let detail = if p.status == solve::PoseStatus::Unreachable {
            p.rejections.join("; ")
        } else {
            unmet.join(", ")
        };
        message.push_str(&format!("error: pose `{}` is {status}: {detail}\n", p.name));
    }
    Err(CliError::new(Failure::Unmet, message))
}

pub fn run_ir(args: IrArgs) -> CliResult {
    let scene = load_scene(&args.scene)?;
    let (program, text) = load_program(&args.file, &scene)?;
    let name = display(&args.file);
    let dumps = solve::dump_ir(&program, &scene, &SolveOptions::default())
        .map_err(|e| solve_error(&name, &text, e))?;
    print!("{dumps}");
    Ok(())
}
