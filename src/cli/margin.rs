//! `delaycert margin`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `delaycert margin`.
#[derive(clap::Args, Debug)]
pub struct MarginArgs {
    /// Input file.
    pub file: String,
}

/// Runs `delaycert margin`.
pub fn run(args: &MarginArgs) -> Result<ExitCode, CliError> {
    Err(CliError::Usage(format!("{}: `margin` is not implemented yet", args.file)))
}
