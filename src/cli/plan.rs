//! `copac plan` (the default command) and `copac ir`. (Owner: solver.)

use super::{CliError, CliResult, Failure};

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    pub file: std::path::PathBuf,
}
#[derive(clap::Args, Debug)]
pub struct IrArgs {
    pub file: std::path::PathBuf,
}
fn unbuilt() -> CliResult {
    Err(CliError::new(Failure::Internal, "not built yet"))
}
pub fn run_plan(_: PlanArgs) -> CliResult {
    unbuilt()
}
pub fn run_ir(_: IrArgs) -> CliResult {
    unbuilt()
}
