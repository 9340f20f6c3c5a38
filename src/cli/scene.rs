//! `copac scene synth|inspect` and `copac annotate`. (Owner: scene.)

use super::{CliError, CliResult, Failure};

#[derive(clap::Args, Debug)]
pub struct SceneArgs {}
#[derive(clap::Args, Debug)]
pub struct AnnotateArgs {}
fn unbuilt() -> CliResult {
    Err(CliError::new(Failure::Internal, "not built yet"))
}
pub fn run(_: SceneArgs) -> CliResult {
    unbuilt()
}
pub fn run_annotate(_: AnnotateArgs) -> CliResult {
    unbuilt()
}
