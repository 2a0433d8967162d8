//! `delaycert simulate`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `delaycert simulate`.
#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Input file.
    pub file: String,
}

/// Runs `delaycert simulate`.
pub fn run(args: &SimulateArgs) -> Result<ExitCode, CliError> {
    Err(CliError::Usage(format!("{}: `simulate` is not implemented yet", args.file)))
}
