//! `copac grasp`. (Owner: grasp.)

use super::{CliError, CliResult, Failure};

#[derive(clap::Args, Debug)]
pub struct GraspArgs {}
pub fn run(_: GraspArgs) -> CliResult {
    Err(CliError::new(Failure::Internal, "not built yet"))
}
