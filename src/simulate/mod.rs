//! Closed-loop simulation under delay: a DDE integrator, the linear (double-integrator) model
//! and the nonlinear ship model of the paper (eqs. 30, 33, 48-51), delay profiles, metrics.

use std::fmt;

/// Errors of a simulation run.
#[derive(Debug)]
pub enum SimError {
    /// Invalid setting; the message names it and says how to fix it.
    InvalidSetting(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::InvalidSetting(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for SimError {}
