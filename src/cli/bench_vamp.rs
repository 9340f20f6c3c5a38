//! `copac bench motion --compare-vamp`: VAMP on the same problems, in a
//! child Python process, printed beside copac's row.

use super::{CliError, CliResult, Failure};
use crate::plan::bench::{distribution, ProblemResult};
use crate::plan::vamp::{find_python, run_vamp, setup_hint};
use crate::robot::Robot;
use std::path::PathBuf;

/// One row: solved count and medians of planning, simplification, total (s).
fn row(label: &str, solved: usize, total: usize, times: [Vec<f64>; 3], note: &str) {
    let median = |v: &[f64]| {
        distribution(v)
            .map(|d| format!("{:.1} µs", d[1] * 1e6))
            .unwrap_or_else(|| "–".to_string())
    };
    println!(
        "  {label:<12} {:>9}  {:>14}  {:>14}  {:>14}{note}",
        format!("{solved}/{total}"),
        median(&times[0]),
        median(&times[1]),
        median(&times[2]),
    );
}

/// Runs VAMP on `problems` (scene, request, scenario) and prints both rows;
/// without a Python that imports vamp, prints how to get one.
pub fn compare(
    python: Option<&std::path::Path>,
    robot: &Robot,
    copac: &[ProblemResult],
    problems: &[(PathBuf, PathBuf, String)],
    dirs: &str,
) -> CliResult {
    let python = match find_python(python) {
        Ok(p) => p,
        Err(why) => {
            eprintln!(
                "--compare-vamp: {why}. To compare, run:\n{}",
                setup_hint(dirs)
            );
            return Ok(());
        }
    };
    let run = run_vamp(&python, robot, problems)
        .map_err(|e| CliError::new(Failure::Internal, format!("error: --compare-vamp: {e}")))?;
    let solved: Vec<&ProblemResult> = copac.iter().filter(|r| r.solved).collect();
    println!(
        "same {} problems, back to back in one process tree (VAMP {} via {}):",
        problems.len(),
        run.version,
        run.python.display()
    );
    println!(
        "  {:<12} {:>9}  {:>14}  {:>14}  {:>14}",
        "", "solved", "planning", "simplification", "total (medians)"
    );
    row(
        "copac",
        solved.len(),
        copac.len(),
        [
            solved.iter().map(|r| r.planning_time).collect(),
            solved.iter().map(|r| r.simplify_time).collect(),
            solved.iter().map(|r| r.total_time()).collect(),
        ],
        "  every path certified",
    );
    let vamp: Vec<_> = run.results.iter().filter(|r| r.solved).collect();
    let rejected: Vec<_> = vamp.iter().filter(|r| r.cross_check.is_some()).collect();
    row(
        &format!("VAMP {}", run.version),
        vamp.len(),
        run.results.len(),
        [
            vamp.iter().map(|r| r.planning_time).collect(),
            vamp.iter().map(|r| r.simplify_time).collect(),
            vamp.iter().map(|r| r.total_time()).collect(),
        ],
        &format!(
            "  copac's exact cross-check: {} of {} paths collision-free",
            vamp.len() - rejected.len(),
            vamp.len()
        ),
    );
    for r in rejected {
        eprintln!(
            "VAMP path rejected by copac's cross-check: {}: {}",
            r.name,
            r.cross_check.as_deref().unwrap_or("")
        );
    }
    for r in run.results.iter().filter(|r| !r.solved) {
        eprintln!("VAMP failed: {}", r.name);
    }
    Ok(())
}
