//! Exact delay margin, crossing frequencies and rightmost characteristic roots of
//! `w' = E w + F w(t - tau)` (math.md section 5).

use std::fmt;

/// Errors of the spectral computations.
#[derive(Debug)]
pub enum SpectralError {
    /// Invalid argument (e.g. a negative delay); the message says which and why.
    InvalidArgument(String),
}

impl fmt::Display for SpectralError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpectralError::InvalidArgument(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for SpectralError {}
