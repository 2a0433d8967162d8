//! Errors of the modelling layer. A solver outcome (infeasible, inconclusive) is not an
//! error: see [`crate::Outcome`].

use std::fmt;

/// What went wrong while building or lowering a problem.
#[derive(Clone, Debug, PartialEq)]
pub enum SdpError {
    /// A block matrix whose blocks do not tile: block `(row, col)` has the wrong shape.
    BlockShape {
        row: usize,
        col: usize,
        expected: (usize, usize),
        found: (usize, usize),
    },
    /// An LMI block matrix that is not symmetric: block `(row, col)` is not the transpose of
    /// block `(col, row)` (or a diagonal block is not symmetric). `defect` is the largest
    /// entry of `S - S^T` at a random point, relative to the largest entry of S.
    Asymmetric { row: usize, col: usize, defect: f64 },
    /// A variable used in a constraint or objective that belongs to another problem.
    ForeignVariable { what: &'static str, id: usize },
    /// A setting outside its valid range.
    Setting {
        name: &'static str,
        value: String,
        reason: &'static str,
    },
    /// A problem without unknowns or without constraints (Clarabel cannot take it).
    EmptyProblem { unknowns: usize, constraints: usize },
    /// The solve would need more memory than [`crate::SolverSettings::max_memory_bytes`]
    /// allows (by the estimate of [`crate::estimate()`], made before anything was allocated).
    TooLarge {
        /// Estimated peak memory of the solve, bytes.
        estimated_bytes: u64,
        /// The limit, bytes.
        limit_bytes: u64,
        /// Scalar unknowns of the problem Clarabel would solve.
        unknowns: usize,
        /// Side of the largest PSD cone after the chordal decomposition.
        largest_cone: usize,
        /// Side of the largest LMI as written.
        largest_lmi: usize,
        /// Number of PSD cones after the decomposition.
        cones: usize,
        /// Whether the chordal decomposition is predicted to split an LMI.
        decomposed: bool,
        /// Estimated solve time, seconds (rough).
        estimated_seconds: f64,
    },
    /// Clarabel refused the lowered problem (a bug in this crate if it ever happens).
    Solver(String),
    /// Writing an export file failed.
    Io(String),
}

impl fmt::Display for SdpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SdpError::BlockShape { row, col, expected, found } => write!(
                f,
                "block ({row}, {col}) is {}x{} but its block row and column need {}x{}; \
                 every block in a block row must have the same height and every block in a \
                 block column the same width",
                found.0, found.1, expected.0, expected.1
            ),
            SdpError::Asymmetric { row, col, defect } => write!(
                f,
                "the LMI is not symmetric: block ({row}, {col}) is not the transpose of block \
                 ({col}, {row}) (relative defect {defect:.3e}); write both blocks explicitly, \
                 e.g. `x.clone()` and `x.transpose()`; this crate never symmetrises silently"
            ),
            SdpError::ForeignVariable { what, id } => {
                write!(f, "{what} variable #{id} does not belong to this problem; create variables with the problem they are used in")
            }
            SdpError::Setting { name, value, reason } => write!(f, "setting `{name}` = {value}: {reason}"),
            SdpError::EmptyProblem { unknowns, constraints } => write!(
                f,
                "the problem has {unknowns} unknowns and {constraints} constraint rows; add variables and constraints before solving"
            ),
            SdpError::TooLarge {
                estimated_bytes,
                limit_bytes,
                unknowns,
                largest_cone,
                largest_lmi,
                cones,
                decomposed,
                estimated_seconds,
            } => {
                let split = if *decomposed {
                    format!(", split by the chordal decomposition into {cones} PSD cones of side up to {largest_cone}")
                } else {
                    format!(", {cones} PSD cones")
                };
                // Below a second the time says nothing; large ones in short form.
                let time = if *estimated_seconds >= 1e5 {
                    format!(" (and about {estimated_seconds:.1e} s)")
                } else if *estimated_seconds >= 1.0 {
                    format!(" (and about {estimated_seconds:.0} s)")
                } else {
                    String::new()
                };
                write!(
                    f,
                    "the SDP is too large for the memory limit: {unknowns} unknowns, LMIs of side up to \
                     {largest_lmi}{split}; solving it needs an estimated {} of memory{time}, above \
                     the limit of {}; raise the limit if the machine has that much memory free, or \
                     split the problem into smaller LMIs",
                    crate::estimate::format_bytes(*estimated_bytes),
                    crate::estimate::format_bytes(*limit_bytes),
                )
            }
            SdpError::Solver(m) => write!(f, "Clarabel rejected the lowered problem: {m}"),
            SdpError::Io(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for SdpError {}
