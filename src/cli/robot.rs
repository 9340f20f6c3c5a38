//! `copac robot fk|ik|check` and `copac bench motion`. (Owner: robot.)

use super::{CliError, CliResult, Failure};

#[derive(clap::Args, Debug)]
pub struct RobotArgs {}
#[derive(clap::Args, Debug)]
pub struct BenchMotionArgs {
    pub dirs: Vec<std::path::PathBuf>,
}
fn unbuilt() -> CliResult {
    Err(CliError::new(Failure::Internal, "not built yet"))
}
pub fn run(_: RobotArgs) -> CliResult {
    unbuilt()
}
pub fn run_bench_motion(_: BenchMotionArgs) -> CliResult {
    unbuilt()
}
