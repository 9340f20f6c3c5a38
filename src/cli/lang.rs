//! `copac check`, `fmt`, `import`, `doc`. (Owner: language.)

use super::{CliError, CliResult, Failure};

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    pub files: Vec<std::path::PathBuf>,
}
#[derive(clap::Args, Debug)]
pub struct FmtArgs {
    pub file: std::path::PathBuf,
}
#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    pub file: std::path::PathBuf,
}
#[derive(clap::Args, Debug)]
pub struct DocArgs {}

fn unbuilt() -> CliResult {
    Err(CliError::new(Failure::Internal, "not built yet"))
}
pub fn run_check(_: CheckArgs) -> CliResult {
    unbuilt()
}
pub fn run_fmt(_: FmtArgs) -> CliResult {
    unbuilt()
}
pub fn run_import(_: ImportArgs) -> CliResult {
    unbuilt()
}
pub fn run_doc(_: DocArgs) -> CliResult {
    unbuilt()
}
