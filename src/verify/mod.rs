//! Solver-free verification of an eq. 66 certificate (math.md section 6): recompute M from the
//! stored E, F, tau, P, Q, R and prove `P, Q, R > 0`, `M < 0` for those binary64 values.

use std::fmt;

/// Errors reading a certificate (not a failed check: that is a normal outcome).
#[derive(Debug)]
pub enum VerifyError {
    /// The certificate is malformed (sizes, non-finite entries); the message says which.
    Malformed(String),
}

impl fmt::Display for VerifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VerifyError::Malformed(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for VerifyError {}
