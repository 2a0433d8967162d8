//! # sdp: linear matrix inequalities over Clarabel
//!
//! Write "find symmetric P, Q, R with these block matrices negative definite" in a few
//! readable lines, solve it with the Clarabel interior-point solver (Goulart & Chen, 2024),
//! and get back the matrices with an honest status. Knows nothing about ships.
//!
//! - [`expr`]: symmetric matrix variables and linear matrix expressions (`A^T X B`, sums,
//!   transposes, scalar multiples, constants).
//! - [`problem`]: block LMIs (symmetry checked when built), equalities, objective.
//! - [`svec`]: the packing convention of Clarabel's PSD-triangle cone.
//! - [`lower`]: sparse assembly into Clarabel's standard form.
//! - [`solve`](mod@solve): typed outcomes, and [`strictly_feasible`] (the margin problem).
//! - [`estimate`](mod@estimate): the size, peak memory and rough time of a solve, predicted
//!   before anything is allocated (the guard behind [`SolverSettings::max_memory_bytes`]).
//! - [`sdpa`]: export in SDPA sparse format for cross-checking with CSDP or SDPA.
//! - `backend` (default build): the BLAS/LAPACK routines Clarabel's PSD cones call,
//!   implemented over faer, so nothing but the Rust toolchain is needed. The `openblas`
//!   feature replaces them by the system OpenBLAS.
//!
//! ```
//! use faer::mat;
//! use sdp::{BlockMatrix, MatExpr, Problem, Sense, StrictOutcome, StrictSettings};
//! // Lyapunov: A^T P + P A < 0, P > 0, tr P = 1.
//! let a = mat![[-1.0, 2.0], [0.0, -3.0]];
//! let mut p = Problem::new();
//! let x = p.sym_var(2);
//! let lyap = MatExpr::var(x).left_mul(&a.transpose().to_owned()) + MatExpr::var(x).right_mul(&a);
//! p.add_lmi("lyapunov", BlockMatrix::single(lyap).unwrap(), Sense::NegativeDefinite).unwrap();
//! p.add_lmi("P", BlockMatrix::single(MatExpr::var(x)).unwrap(), Sense::PositiveDefinite).unwrap();
//! p.add_trace_normalisation(&[x], 1.0).unwrap();
//! let out = sdp::strictly_feasible(&p, &StrictSettings::default()).unwrap();
//! assert!(matches!(out, StrictOutcome::Feasible { .. }));
//! ```

#[cfg(not(feature = "openblas"))]
mod backend;
pub mod error;
pub mod estimate;
pub mod expr;
pub mod lower;
pub mod problem;
pub mod sdpa;
pub mod solve;
pub mod svec;

pub use error::SdpError;
pub use estimate::{estimate, estimate_strict, format_bytes, Estimate};
pub use expr::{MatExpr, ScalarExpr, ScalarVar, SymVar};
pub use problem::{BlockMatrix, LmiId, Problem, Sense};
pub use solve::{
    solve, strictly_feasible, InconclusiveReason, InfeasibilityKind, Interrupt, KktSolver, Outcome,
    Solution, SolveInfo, SolverSettings, Status, StrictOutcome, StrictSettings, Verbosity, SOLVER,
};

/// Make sure the BLAS/LAPACK symbols are linked (see the `backend` module); a no-op with the
/// `openblas` feature.
#[inline]
pub(crate) fn backend_link() {
    #[cfg(not(feature = "openblas"))]
    backend::force_link();
}
