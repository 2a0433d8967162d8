//! Delay-independent-of-solver stability criteria, one module per theorem, and the search for
//! the largest delay a criterion certifies.
//!
//! - [`eq66`]: the paper's Lyapunov-Krasovskii LMI (Tao et al. 2025, eq. 66).
//! - [`search`]: bisection for the largest certifiable delay (feasibility is monotone in tau,
//!   math.md section 4).

pub mod certify;
pub mod eq66;
pub mod search;
