//! `delaycert inspect`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `delaycert inspect`.
#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// Input file.
    pub file: String,
}

/// Runs `delaycert inspect`.
pub fn run(args: &InspectArgs) -> Result<ExitCode, CliError> {
    Err(CliError::Usage(format!("{}: `inspect` is not implemented yet", args.file)))
}
