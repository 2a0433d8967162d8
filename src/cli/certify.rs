//! `delaycert certify`.

use std::process::ExitCode;

use super::CliError;

/// Arguments of `delaycert certify`.
#[derive(clap::Args, Debug)]
pub struct CertifyArgs {
    /// Input file.
    pub file: String,
}

/// Runs `delaycert certify`.
pub fn run(args: &CertifyArgs) -> Result<ExitCode, CliError> {
    Err(CliError::Usage(format!("{}: `certify` is not implemented yet", args.file)))
}
