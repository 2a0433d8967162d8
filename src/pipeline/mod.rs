//! The jobs delaycert does, as library functions: one module per job, each taking a typed
//! request and returning a typed run, so that the command line, a gain sweep or any library user
//! call the same code. The binary only turns arguments into requests and runs into text, JSON or
//! JUnit.
//!
//! - [`load`]: read and validate a topology file, apply gain overrides, build E and F;
//! - [`certify`]: the exact margin, the criterion's search with every candidate proven, the
//!   simulation cross-checks and the verdict (the CI gate);
//! - [`ladder`]: `--criterion best`, criteria of growing strength until the certified delay
//!   reaches 0.9995 of the exact margin or the time budget runs out;
//! - [`verify`]: re-prove a report's certificate without a solver;
//! - [`sweep`]: the design map over a grid of gains (every cell a certify run), sharded runs;
//! - [`merge`]: join the shards of a sweep into the unsharded gain map.
//!
//! Long jobs report progress through a callback ([`Progress`]), never by printing: the caller
//! decides whether and where to show it.

pub mod certify;
pub mod decomposed;
pub mod ladder;
pub mod load;
pub mod merge;
pub mod sweep;
pub mod verdict;
pub mod verify;

use std::fmt;

use crate::model::ModelError;
use crate::proof::VerifyError;
use crate::simulate::SimError;
use crate::spectral::SpectralError;

pub use certify::{certify, CertifyRequest, CertifyRun};
pub use load::{load, GainOverrides, LoadRequest, Loaded, PinningOverride};
pub use verify::{verify, VerifyOutcome, VerifyRequest, VerifyRun};

/// Every error a job can end with. A "no" (not certified, requirement missed, certificate
/// rejected) is not an error: it is part of the job's run.
#[derive(Debug)]
pub enum PipelineError {
    /// The topology file is unreadable or invalid.
    Model(ModelError),
    /// An exact spectral computation failed or was misused.
    Spectral(SpectralError),
    /// A simulation failed or was misused.
    Sim(SimError),
    /// A report could not be read as a certificate.
    Verify(VerifyError),
    /// A request is invalid; `what` names the flag or field (`--tolerance`, `--pinning`).
    Request {
        /// The flag or field.
        what: String,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// The job would need more than the resources it may use (`--max-memory`); the message
    /// names the size, the estimate and what to do.
    Resource {
        /// The flag that sets the limit.
        what: String,
        /// What was refused and what to do.
        message: String,
    },
    /// A file could not be read or written; `what` says which (`--report`, `input`).
    Io {
        /// The flag or role of the file.
        what: String,
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}

impl PipelineError {
    /// Shorthand for [`PipelineError::Request`].
    pub fn request(what: impl Into<String>, message: impl Into<String>) -> PipelineError {
        PipelineError::Request {
            what: what.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for PipelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PipelineError::Model(e) => write!(f, "{e}"),
            PipelineError::Spectral(e) => write!(f, "{e}"),
            PipelineError::Sim(e) => write!(f, "{e}"),
            PipelineError::Verify(e) => write!(f, "{e}"),
            PipelineError::Request { what, message } => write!(f, "{what}: {message}"),
            PipelineError::Resource { what, message } => write!(f, "{what}: {message}"),
            PipelineError::Io { what, path, source } => write!(f, "{what} {path}: {source}"),
        }
    }
}

impl std::error::Error for PipelineError {}

impl From<ModelError> for PipelineError {
    fn from(e: ModelError) -> Self {
        PipelineError::Model(e)
    }
}
impl From<SpectralError> for PipelineError {
    fn from(e: SpectralError) -> Self {
        PipelineError::Spectral(e)
    }
}
impl From<SimError> for PipelineError {
    fn from(e: SimError) -> Self {
        PipelineError::Sim(e)
    }
}
impl From<VerifyError> for PipelineError {
    fn from(e: VerifyError) -> Self {
        PipelineError::Verify(e)
    }
}

/// A progress callback: called from the job's threads (hence `Sync`) with one event at a time.
pub type Progress<'a> = &'a (dyn Fn(&ProgressEvent) + Sync);

/// What a long job reports while it runs.
#[derive(Clone, Debug, PartialEq)]
pub enum ProgressEvent {
    /// A free-form stage message ("exact margin", "simulating at 1.77 s").
    Stage(String),
    /// One solve of a criterion finished: its number, the block it was for, the delay probed
    /// and the result in words.
    Solve {
        /// 1-based count of solves so far.
        count: usize,
        /// The block (0 for an undecomposed system).
        block: usize,
        /// Delay probed, seconds.
        delay: f64,
        /// The outcome in words.
        outcome: String,
    },
    /// A fraction of a job with a known size is done (cells of a sweep, steps of a simulation).
    Fraction {
        /// Units done.
        done: usize,
        /// Units in all.
        total: usize,
    },
}

/// A progress callback that ignores everything.
pub fn no_progress(_: &ProgressEvent) {}
