//! `copac.bench`: one CoPa-bench case ([`copac::bench::case::run_case`]):
//! the task's synthetic recording, the program from the source, the job on
//! the perceived scene, the simulation on the ground truth, the verdict.

use crate::errors::scene_error;
use copac::bench::case::{run_case as core_run_case, Source};
use copac::synth::DepthNoise;
use pyo3::prelude::*;
use std::path::PathBuf;

/// The case's verdict as the JSON line of `copac bench tasks --task T
/// --seed S`. `source` is `reference` (the program `<path>/<task>.copa`,
/// `path` defaulting to `examples`), `rules` (the paper's no-foundation
/// baseline) or `replay` (cassettes `<path>/<task>/`, default `cassettes`).
/// `depth_noise` is the synthetic camera's model: `realistic` or `ideal`
/// (the shipped cassettes were made on `ideal` recordings).
#[pyfunction]
#[pyo3(signature = (task, seed=1, source="reference", path=None, depth_noise="realistic"))]
pub fn run_case(
    py: Python<'_>,
    task: &str,
    seed: u64,
    source: &str,
    path: Option<PathBuf>,
    depth_noise: &str,
) -> PyResult<String> {
    crate::guard(|| {
        let Some(noise) = DepthNoise::from_name(depth_noise) else {
            return Err(scene_error(&format!(
                "depth_noise: `{depth_noise}` (expected {})",
                DepthNoise::NAMES.join(" or ")
            )));
        };
        if copac::bench::tasks::instruction(task).is_none() {
            let known: Vec<&str> = tasks().into_iter().map(|(t, _)| t).collect();
            return Err(scene_error(&format!(
                "task `{task}` is not a bench task ({})",
                known.join(", ")
            )));
        }
        let source = match source {
            "reference" => Source::Reference(path.unwrap_or_else(|| "examples".into())),
            "rules" => Source::Rules,
            "replay" => Source::Replay(
                path.unwrap_or_else(|| "cassettes".into()),
                copac::bench::Variant::Main,
            ),
            other => {
                return Err(scene_error(&format!(
                    "source: `{other}` (expected reference, rules or replay)"
                )))
            }
        };
        let robot = copac::robot::Robot::panda();
        let result = py.detach(|| core_run_case(task, seed, &source, &robot, noise));
        serde_json::to_string(&result)
            .map_err(|e| crate::errors::copac_error(&format!("cannot encode the verdict: {e}")))
    })
}

/// The bench's tasks and their instructions.
#[pyfunction]
pub fn tasks() -> Vec<(&'static str, &'static str)> {
    copac::bench::tasks::INSTRUCTIONS.to_vec()
}
