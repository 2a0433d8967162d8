//! Solver-free proof of a certificate (docs/math.md section 6): the criterion forms its
//! conditions exactly from the stored E, F, delay and unknowns ([`crate::criteria::Criterion::conditions`]),
//! and this module proves every condition matrix positive definite in exact arithmetic.
//!
//! Nothing here trusts floating point. Every binary64 number is a dyadic rational, so the
//! conditions are formed **exactly** in big-integer arithmetic; each is then proven positive
//! definite by [`crate::exact::definite`]: a floating-point approximate inverse Cholesky factor
//! `X` (rounded to exact dyadics before use), the exact congruence `C = X (K - cI) X^T`, and
//! Gershgorin's theorem on `C`. If that holds, `K - cI > 0` and
//! `lambda_min(K) >= c + g / |X|_F^2` with `g` the smallest Gershgorin gap of `C`. A
//! floating-point error can only make the proof fail, never make a false certificate pass, and a
//! singular or indefinite matrix can never pass, so strictness is enforced.
//!
//! The **proven margin** is a rigorous lower bound, rounded down, of the smallest eigenvalue of
//! every condition's theorem matrix (for eq. 66: `P, Q, R >= t I` and `M <= -t I`), the same
//! quantity the solver's margin maximises before its normalisation.

pub mod mode_disk;

use std::fmt;

use faer::Mat;
use serde::Serialize;

use crate::conditions::{Condition, ConditionsOf, ExactSystem, Sense, ShapeError, Unknowns};
use crate::exact::definite::{prove_positive_definite, Definiteness, Obstruction};
use crate::exact::dyadic::{ratio_down, Dyadic, DyadicMatrix};
use crate::model::DelaySystem;

/// Errors reading a certificate (not a failed proof: that is a normal [`ProofOutcome`]).
#[derive(Debug)]
pub enum VerifyError {
    /// The certificate is malformed; the message says which field and how.
    Malformed(String),
    /// A matrix row has the wrong number of entries.
    Ragged {
        /// Field, e.g. `certificate.P`.
        field: String,
        /// Row index (0-based).
        row: usize,
        /// Entries found.
        len: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A matrix has the wrong number of rows or columns.
    Size {
        /// Field, e.g. `certificate.F`.
        field: String,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
        /// Expected N (the size of E).
        expected: usize,
    },
    /// A matrix entry is NaN or infinite.
    NonFinite {
        /// Field, e.g. `certificate.Q`.
        field: String,
        /// Row index.
        row: usize,
        /// Column index.
        col: usize,
        /// The value.
        value: f64,
    },
    /// The delay is not a positive finite number.
    Delay {
        /// Where it came from (`certificate.delay` or `--at`).
        field: String,
        /// The value.
        value: f64,
    },
    /// The report file is not a delaycert report.
    Parse {
        /// Report path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The unknowns do not fit the criterion (wrong names or sizes).
    Shape(ShapeError),
    /// An error inside the report at `path`.
    InReport {
        /// Report path.
        path: String,
        /// The error.
        source: Box<VerifyError>,
    },
}

impl fmt::Display for VerifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VerifyError::Malformed(m) => write!(f, "{m}"),
            VerifyError::Ragged { field, row, len, expected } => write!(
                f,
                "{field}[{row}] has {len} entries, expected {expected} (every matrix of the certificate must be \
                 N x N with N = {expected}, the size of E)"
            ),
            VerifyError::Size { field, rows, cols, expected } => write!(
                f,
                "{field} is {rows} x {cols}, expected {expected} x {expected} (the size of E)"
            ),
            VerifyError::NonFinite { field, row, col, value } => {
                write!(f, "{field}[{row}][{col}] = {value} is not a finite number")
            }
            VerifyError::Delay { field, value } => {
                write!(f, "{field} = {value}: the delay must be a positive finite number of seconds")
            }
            VerifyError::Parse { path, message } => write!(f, "{path}: {message}"),
            VerifyError::Shape(e) => write!(f, "{e}"),
            VerifyError::InReport { path, source } => write!(f, "{path}: {source}"),
        }
    }
}

impl std::error::Error for VerifyError {}

impl VerifyError {
    /// The same error with every field name prefixed (`P` -> `certificate.blocks[0].unknowns.P`).
    pub fn within(self, prefix: &str) -> VerifyError {
        let at = |field: String| format!("{prefix}.{field}");
        match self {
            VerifyError::Shape(e) => VerifyError::Shape(ShapeError {
                field: at(e.field),
                message: e.message,
            }),
            VerifyError::Ragged {
                field,
                row,
                len,
                expected,
            } => VerifyError::Ragged {
                field: at(field),
                row,
                len,
                expected,
            },
            VerifyError::Size {
                field,
                rows,
                cols,
                expected,
            } => VerifyError::Size {
                field: at(field),
                rows,
                cols,
                expected,
            },
            VerifyError::NonFinite {
                field,
                row,
                col,
                value,
            } => VerifyError::NonFinite {
                field: at(field),
                row,
                col,
                value,
            },
            VerifyError::Delay { field, value } => VerifyError::Delay {
                field: at(field),
                value,
            },
            other => other,
        }
    }
}

/// A proven lower bound of one condition: `lambda_min >= lower` for a positive-definiteness
/// condition, `lambda_min(-X) >= lower` for a negative-definiteness one (rounded down).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConditionBound {
    /// The theorem's name of the matrix (`P`, `M(tau = 0.9)`).
    pub name: String,
    /// `true` for a negative-definiteness condition (the bound is on `-X`).
    pub negative: bool,
    /// The proven bound.
    pub lower: f64,
}

/// Everything proven about one certificate at one delay.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Proof {
    /// The delay the conditions were proven at.
    pub delay: f64,
    /// The smallest of the bounds: every condition holds with this margin.
    pub margin: f64,
    /// One bound per condition, in the criterion's order.
    pub bounds: Vec<ConditionBound>,
}

/// The answer of a proof: every condition proven, or the first that could not be.
#[derive(Clone, Debug, PartialEq)]
pub enum ProofOutcome {
    /// Every condition is proven; the certificate is valid.
    Proven(Proof),
    /// A condition failed (or could not be proven); `reason` says which and why.
    Failed {
        /// The delay checked.
        delay: f64,
        /// The first failing condition, in words.
        reason: String,
    },
}

impl ProofOutcome {
    /// The proof, when proven.
    pub fn proof(&self) -> Option<&Proof> {
        match self {
            ProofOutcome::Proven(p) => Some(p),
            ProofOutcome::Failed { .. } => None,
        }
    }
}

/// Checks that a delay is a positive finite number.
pub fn check_delay(field: &str, tau: f64) -> Result<(), VerifyError> {
    if tau.is_finite() && tau > 0.0 {
        Ok(())
    } else {
        Err(VerifyError::Delay {
            field: field.to_string(),
            value: tau,
        })
    }
}

/// A stored matrix (rows of numbers) as a checked `rows x cols` matrix: rectangular, finite.
/// `expected` is the size messages quote (the size of E).
pub fn matrix_from_rows(
    field: &str,
    rows: &[Vec<f64>],
    expected: usize,
) -> Result<Mat<f64>, VerifyError> {
    let cols = rows.first().map_or(0, |r| r.len());
    if rows.is_empty() || cols == 0 {
        return Err(VerifyError::Size {
            field: field.to_string(),
            rows: rows.len(),
            cols,
            expected,
        });
    }
    for (i, row) in rows.iter().enumerate() {
        if row.len() != cols {
            return Err(VerifyError::Ragged {
                field: field.to_string(),
                row: i,
                len: row.len(),
                expected: cols,
            });
        }
        if let Some(j) = row.iter().position(|x| !x.is_finite()) {
            return Err(VerifyError::NonFinite {
                field: field.to_string(),
                row: i,
                col: j,
                value: row[j],
            });
        }
    }
    Ok(Mat::from_fn(rows.len(), cols, |i, j| rows[i][j]))
}

/// A system from stored E and F: both N x N, finite.
pub fn system_from_rows(
    prefix: &str,
    e: &[Vec<f64>],
    f: &[Vec<f64>],
) -> Result<DelaySystem, VerifyError> {
    let n = e.len();
    let square = |field: String, rows: &[Vec<f64>]| -> Result<Mat<f64>, VerifyError> {
        if rows.len() != n {
            return Err(VerifyError::Size {
                field,
                rows: rows.len(),
                cols: rows.first().map_or(0, |r| r.len()),
                expected: n.max(1),
            });
        }
        for (i, row) in rows.iter().enumerate() {
            if row.len() != n {
                return Err(VerifyError::Ragged {
                    field,
                    row: i,
                    len: row.len(),
                    expected: n,
                });
            }
        }
        matrix_from_rows(&field, rows, n)
    };
    let e = square(format!("{prefix}.E"), e)?;
    let f = square(format!("{prefix}.F"), f)?;
    Ok(DelaySystem {
        e,
        f,
        formulation: crate::model::Formulation::General,
    })
}

/// Stored unknowns as checked matrices: every one square of size N (the size of E), finite.
/// A criterion whose unknowns are not N x N checks their shape itself in `conditions`.
pub fn unknowns_from_rows<'a>(
    prefix: &str,
    stored: impl IntoIterator<Item = (&'a String, &'a Vec<Vec<f64>>)>,
    n: usize,
) -> Result<Unknowns, VerifyError> {
    let mut out = Unknowns::new();
    for (name, rows) in stored {
        let field = format!("{prefix}.{name}");
        for (i, row) in rows.iter().enumerate() {
            if row.len() != rows[0].len() {
                return Err(VerifyError::Ragged {
                    field,
                    row: i,
                    len: row.len(),
                    expected: n,
                });
            }
        }
        out.insert(name.clone(), matrix_from_rows(&field, rows, n)?);
    }
    Ok(out)
}

/// Proves, in exact arithmetic, the conditions a certificate gives for `sys` at `delay`
/// (`conditions` forms them for the exact system: a criterion's
/// [`crate::criteria::Criterion::conditions`] with its unknowns).
///
/// A malformed certificate (wrong shape for the criterion, a delay that is not positive) is an
/// error; a certificate that does not prove stability is a normal outcome.
pub fn prove_conditions(
    conditions: ConditionsOf,
    sys: &DelaySystem,
    delay: f64,
) -> Result<ProofOutcome, VerifyError> {
    check_delay("delay", delay)?;
    let exact = ExactSystem::from_system(sys);
    let conditions = conditions(&exact).map_err(VerifyError::Shape)?;
    let fail = |reason: String| ProofOutcome::Failed { delay, reason };
    let mut bounds = Vec::with_capacity(conditions.len());
    for c in &conditions {
        if let Some(msg) = asymmetry(&c.name, &c.matrix) {
            return Ok(fail(msg));
        }
        let negative = c.sense == Sense::NegativeDefinite;
        match prove_positive_definite(&c.matrix) {
            Definiteness::Proven { num, den } => {
                let lower = ratio_down(&num, &den.mul(&Dyadic::from_f64(c.scale)));
                bounds.push(ConditionBound {
                    name: c.name.clone(),
                    negative,
                    lower,
                });
            }
            Definiteness::NotProven(obstruction) => return Ok(fail(not_proven(c, &obstruction))),
        }
    }
    let margin = bounds.iter().map(|b| b.lower).fold(f64::INFINITY, f64::min);
    Ok(ProofOutcome::Proven(Proof {
        delay,
        margin,
        bounds,
    }))
}

/// Why condition `c` is not proven, in words: its nonpositive diagonal entry (exact), or the
/// floating-point estimate of its extreme eigenvalue when the exact test failed.
pub(crate) fn not_proven(c: &Condition, obstruction: &Obstruction) -> String {
    let negative = c.sense == Sense::NegativeDefinite;
    let (definite, sign) = if negative {
        ("negative definite", -1.0)
    } else {
        ("positive definite", 1.0)
    };
    let extreme = if negative { "largest" } else { "smallest" };
    match *obstruction {
        Obstruction::NonPositiveDiagonal { index, value } => {
            let place = match c.block {
                Some(n) => format!(
                    "{}[{index}][{index}] ({})",
                    base_name(&c.name),
                    block_of(index, n)
                ),
                None => format!("{}[{index}][{index}]", c.name),
            };
            let entry = sign * value / c.scale;
            let want = if negative { "< 0" } else { "> 0" };
            format!(
                "{} is not {definite}: its diagonal entry {place} = {entry:e} is not {want}",
                c.name
            )
        }
        Obstruction::Unproven { estimate } => {
            let value = sign * estimate / c.scale;
            if estimate <= 0.0 {
                format!(
                    "{} is not {definite}: its {extreme} eigenvalue is about {value:+.3e} \
                     (floating-point estimate; the exact test failed)",
                    c.name
                )
            } else {
                format!(
                    "{} could not be proven {definite}: its {extreme} eigenvalue, about {value:.3e}, \
                     is too close to 0 relative to its largest for an exact proof",
                    c.name
                )
            }
        }
    }
}

/// `M(tau = 0.9)` -> `M`.
fn base_name(name: &str) -> &str {
    name.split('(').next().unwrap_or(name)
}

/// Index `k` of a matrix of `n x n` blocks as "row r of block row b" for messages.
fn block_of(k: usize, n: usize) -> String {
    format!("row {} of block row {}", k % n, k / n + 1)
}

/// Describes the first asymmetric pair of a condition matrix, if any.
pub(crate) fn asymmetry(name: &str, m: &DyadicMatrix) -> Option<String> {
    let n = m.rows;
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (m.get(i, j), m.get(j, i));
            if a.cmp_value(&b) != std::cmp::Ordering::Equal {
                return Some(format!(
                    "{name} is not symmetric: {name}[{i}][{j}] = {:e} but {name}[{j}][{i}] = {:e} (the criterion \
                     needs exactly symmetric matrices; symmetrise before writing the certificate)",
                    a.to_f64_approx(),
                    b.to_f64_approx()
                ));
            }
        }
    }
    None
}
