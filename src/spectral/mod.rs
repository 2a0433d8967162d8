//! Exact delay margin, crossing frequencies, stability at `tau = 0` and rightmost
//! characteristic roots of `w' = E w + F w(t - tau)` (docs/math.md section 5).
//!
//! The characteristic equation is `det(s I - E - F e^{-s tau}) = 0`. Stability can only change
//! at a delay where a root sits on the imaginary axis, `s = j omega`, i.e. where
//! `E + z F` has the eigenvalue `j omega` for some `z = e^{-j omega tau}` on the unit circle.
//! Everything is computed on the exact split of [`crate::structure`] (the characteristic
//! function is the product over blocks), each block by the cheapest method that cannot miss a
//! crossing:
//!
//! - [`mode`]: a consensus mode `s^2 + c s + k e^{-s tau}` (one eigenvalue of a component's
//!   `L_CC`), crossings in closed form at any scale;
//! - [`kronecker`]: any other block, by the general method of Chen, Gu & Nett (1995, Systems &
//!   Control Letters 24, "A new method for computing delay margins for stability of linear delay
//!   systems"): the unit-circle eigenvalues of `z^2 (F (x) I) + z (E (+) E) + I (x) F`, each
//!   refined on the eigenvalue branch of `E + e^{-j theta} F`.
//!
//! [`stability`] is the one decision of stability at `tau = 0` (exact: [`hurwitz`],
//! [`lyapunov`]); [`margin`] chooses the method for a plant ([`exact_margin`]) and holds the
//! analysis; the private `blockwise` merges the blocks and `intervals` lists crossings and
//! stability intervals; [`crossing`] holds the types every method shares (a leaf: it imports
//! none of the others); [`summary`] is the docs/formats.md `system` object from the same decision;
//! [`roots`] computes the rightmost roots at a given delay by spectral discretisation of the
//! infinitesimal generator (Breda, Maset & Vermiglio, SIAM J. Sci. Comput. 27, 2005) and
//! confirms a margin just below and just above it; [`modal`] and [`quasi`] are the eigenvalues
//! of a bare Laplacian and general scalar quasi-polynomials.

mod blockwise;
pub mod crossing;
pub mod hurwitz;
mod intervals;
pub mod kronecker;
pub(crate) mod linalg;
pub mod lyapunov;
pub mod margin;
pub mod modal;
pub mod mode;
pub mod quasi;
pub mod roots;
pub mod stability;
pub mod summary;

use std::fmt;

pub use crossing::{Crossing, CrossingFrequency, DelayMargin, Direction};
pub use margin::{
    delay_margin, exact_margin, exact_margin_of_split, fleet_delay_margin, fleet_margin,
    Confirmation, ConfirmedBy, MarginAnalysis, MarginMethod, MarginSettings,
};
pub use modal::laplacian_eigenvalues;
pub use mode::ConsensusMode;
pub use quasi::QuasiPolynomial;
pub use roots::{rightmost_roots, rightmost_roots_complex};
pub use stability::DelayFreeStability;

use crate::structure::{EigenError, StructureError};

/// Errors of the spectral computations. Messages say what could not be done and what to do.
#[derive(Debug)]
pub enum SpectralError {
    /// Invalid argument (e.g. a negative delay); the message says which and why.
    InvalidArgument(String),
    /// An eigenvalue iteration failed or met a non-finite entry.
    Eigen(EigenError),
    /// The fleet could not be split into components.
    Structure(StructureError),
    /// An iteration did not converge; the message names the matrix.
    NoConvergence(String),
    /// The problem is too large for the method; the message gives the size and an alternative.
    TooLarge(String),
    /// A full block (a component with unequal pinning, or a block of a general system) is too
    /// large for the general (Kronecker) method.
    BlockTooLarge {
        /// Which block (`component 2 (ships a, b, c)`).
        block: String,
        /// Its number of states.
        states: usize,
        /// The method's limit.
        limit: usize,
        /// The block is a fleet component (the fix is to pin its ships alike).
        fleet: bool,
    },
    /// A result is beyond the range of double precision (e.g. a delay margin above 1.8e308 s).
    OutOfRange(String),
    /// Stability at `tau = 0` could not be decided without guessing; the reason.
    DelayFreeInconclusive(String),
    /// Two independent computations disagree (e.g. the rightmost root just below the margin is
    /// not stable); the numbers cannot be trusted and are not reported as an answer.
    Inconsistent(String),
    /// Another error, about the system read from `file`.
    Context {
        /// The input file.
        file: String,
        /// The error.
        source: Box<SpectralError>,
    },
}

impl fmt::Display for SpectralError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpectralError::InvalidArgument(m) => write!(f, "{m}"),
            SpectralError::Eigen(e) => write!(f, "{e}"),
            SpectralError::Structure(e) => write!(f, "{e}"),
            SpectralError::NoConvergence(m) => write!(f, "no convergence: {m}"),
            SpectralError::TooLarge(m) => write!(f, "problem too large: {m}"),
            SpectralError::BlockTooLarge {
                block,
                states,
                limit,
                fleet,
            } => {
                write!(
                    f,
                    "{block} is one full block of {states} states, but the general (Kronecker) method handles at most {limit} states (its cost grows like N^6); "
                )?;
                if *fleet {
                    write!(
                        f,
                        "its ships are not pinned alike: give them one common pinning gain (`controller.pinning` or --pinning) so that it splits into 2-state modes, or split the component by removing links"
                    )
                } else {
                    write!(f, "give a smaller or block-triangular system")
                }
            }
            SpectralError::OutOfRange(m) => write!(f, "out of range: {m}"),
            SpectralError::DelayFreeInconclusive(m) => write!(
                f,
                "stability without delay (tau = 0) could not be decided: {m}"
            ),
            SpectralError::Inconsistent(m) => write!(f, "numerically inconsistent: {m}"),
            SpectralError::Context { file, source } => write!(f, "{file}: {source}"),
        }
    }
}

impl std::error::Error for SpectralError {}

impl From<EigenError> for SpectralError {
    fn from(e: EigenError) -> Self {
        SpectralError::Eigen(e)
    }
}

impl From<StructureError> for SpectralError {
    fn from(e: StructureError) -> Self {
        SpectralError::Structure(e)
    }
}

#[cfg(test)]
mod tests;
