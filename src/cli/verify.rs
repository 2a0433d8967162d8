//! `delaycert verify`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `delaycert verify`.
#[derive(clap::Args, Debug)]
pub struct VerifyArgs {
    /// Input file.
    pub file: String,
}

/// Runs `delaycert verify`.
pub fn run(args: &VerifyArgs) -> Result<ExitCode, CliError> {
    Err(CliError::Usage(format!("{}: `verify` is not implemented yet", args.file)))
}
