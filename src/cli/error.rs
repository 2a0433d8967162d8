//! The one place where library errors become messages on stderr and exit codes.

use std::fmt;
use std::process::ExitCode;

use delaycert::model::ModelError;
use delaycert::pipeline::PipelineError;
use delaycert::proof::VerifyError;
use delaycert::simulate::SimError;
use delaycert::spectral::SpectralError;

/// Exit code: success / certified.
pub const EXIT_OK: u8 = 0;
/// Exit code: a valid answer that is "no".
pub const EXIT_NO: u8 = 1;
/// Exit code: bad input or usage.
pub const EXIT_INPUT: u8 = 2;
/// Exit code: numerically inconclusive.
pub const EXIT_INCONCLUSIVE: u8 = 3;

/// Every error a subcommand can end with.
#[derive(Debug)]
pub enum CliError {
    /// Bad topology file.
    Model(ModelError),
    /// Spectral computation failed or was misused.
    Spectral(SpectralError),
    /// Simulation failed or was misused.
    Sim(SimError),
    /// A report could not be read as a certificate.
    Verify(VerifyError),
    /// A library job failed.
    Pipeline(PipelineError),
    /// Bad command-line usage (message names the flag and the fix).
    Usage(String),
    /// A file could not be read or written.
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Model(e) => write!(f, "{e}"),
            CliError::Spectral(e) => write!(f, "{e}"),
            CliError::Sim(e) => write!(f, "{e}"),
            CliError::Verify(e) => write!(f, "{e}"),
            CliError::Pipeline(e) => write!(f, "{e}"),
            CliError::Usage(m) => write!(f, "{m}"),
            CliError::Io { path, source } => write!(f, "{path}: {source}"),
        }
    }
}

impl CliError {
    /// The exit code this error ends the process with.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Spectral(_) => EXIT_INCONCLUSIVE,
            CliError::Pipeline(PipelineError::Spectral(_)) => EXIT_INCONCLUSIVE,
            _ => EXIT_INPUT,
        }
    }
}

impl From<PipelineError> for CliError {
    fn from(e: PipelineError) -> Self {
        CliError::Pipeline(e)
    }
}
impl From<ModelError> for CliError {
    fn from(e: ModelError) -> Self {
        CliError::Model(e)
    }
}
impl From<SpectralError> for CliError {
    fn from(e: SpectralError) -> Self {
        CliError::Spectral(e)
    }
}
impl From<SimError> for CliError {
    fn from(e: SimError) -> Self {
        CliError::Sim(e)
    }
}
impl From<VerifyError> for CliError {
    fn from(e: VerifyError) -> Self {
        CliError::Verify(e)
    }
}

/// Prints `error: ...` on stderr and returns the matching exit code.
pub fn report(e: &CliError) -> ExitCode {
    super::note(&format!("error: {e}"));
    ExitCode::from(e.exit_code())
}
