//! The exact conditions a certificate is proven by, shared by the criteria that produce them
//! ([`crate::criteria`]) and the solver-free proof that checks them ([`crate::proof`]).
//!
//! A Lyapunov-Krasovskii criterion states "these symmetric matrices, formed from E, F, the delay
//! and the unknowns, are positive (or negative) definite" (docs/math.md sections 4 and 6). This
//! module holds that statement's vocabulary: the unknowns by name ([`Unknowns`]), the system
//! converted exactly from binary64 ([`ExactSystem`]), one condition ([`Condition`]) and a
//! certificate of the wrong shape ([`ShapeError`]). It sits below both users so that neither
//! imports the other.

use std::collections::BTreeMap;
use std::fmt;

use faer::Mat;

use crate::exact::DyadicMatrix;
use crate::model::DelaySystem;

/// The unknown matrices of a certificate, by the names the criterion's theorem uses
/// (`P`, `Q`, `R` for eq. 66).
pub type Unknowns = BTreeMap<String, Mat<f64>>;

/// Which side of zero a condition's matrix must be on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// The original matrix is positive definite: `matrix = scale * original`.
    PositiveDefinite,
    /// The original matrix is negative definite: `matrix = -scale * original`.
    NegativeDefinite,
}

/// One exact condition of a certificate: `matrix` must be proven positive definite.
///
/// `matrix` is `scale` times the theorem's matrix (or minus it, for a negative-definiteness
/// condition): scaling by a positive dyadic keeps every entry exact where the theorem divides by
/// the delay (eq. 66's `-R / tau`). The proven margin of the condition is
/// `lambda_min(matrix) / scale`.
#[derive(Clone, Debug)]
pub struct Condition {
    /// The theorem's name of the matrix (`P`, `M(tau = 0.9)`).
    pub name: String,
    /// Positive or negative definiteness of the theorem's matrix.
    pub sense: Sense,
    /// The exact symmetric matrix to prove positive definite.
    pub matrix: DyadicMatrix,
    /// The positive scale (binary64, exact) between `matrix` and the theorem's matrix.
    pub scale: f64,
    /// For messages: the theorem's matrix is made of blocks of this size (eq. 66: N).
    pub block: Option<usize>,
}

/// The system a certificate is proven for, converted exactly from binary64.
#[derive(Clone, Debug)]
pub struct ExactSystem {
    /// State dimension N.
    pub n: usize,
    /// E, exact.
    pub e: DyadicMatrix,
    /// F, exact.
    pub f: DyadicMatrix,
}

impl ExactSystem {
    /// The exact values of a binary64 system.
    pub fn from_system(sys: &DelaySystem) -> ExactSystem {
        let n = sys.dim();
        let flat = |m: &Mat<f64>| (0..n * n).map(|k| m[(k / n, k % n)]).collect::<Vec<_>>();
        ExactSystem {
            n,
            e: DyadicMatrix::from_f64(n, n, &flat(&sys.e)),
            f: DyadicMatrix::from_f64(n, n, &flat(&sys.f)),
        }
    }
}

/// A certificate's unknowns do not fit the criterion (a malformed certificate, not a failed
/// proof).
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeError {
    /// The unknown (`P`) or `unknowns` itself.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ShapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

/// The conditions of one certificate for the exact system it is given: how [`crate::proof`] asks
/// a criterion for its matrices without depending on the criterion (a mode-disk proof asks at
/// several systems, [`crate::proof::mode_disk`]).
pub type ConditionsOf<'a> = &'a dyn Fn(&ExactSystem) -> Result<Vec<Condition>, ShapeError>;
