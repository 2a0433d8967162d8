//! Serde types of the JSON written by delaycert (formats.md): the report `delaycert.report/1`
//! that `certify` writes and `verify` reads, and the `system` object shared with `inspect`.
//! Types only, no logic.
#![allow(non_snake_case)] // P, Q, R, E, F are the paper's names.

use serde::{Deserialize, Serialize};

/// Schema tag of the report.
pub const REPORT_SCHEMA: &str = "delaycert.report/1";

/// A dense matrix as rows of numbers (JSON `[[...], ...]`).
pub type Rows = Vec<Vec<f64>>;

/// The `system` object: what was certified (shared by `inspect --format json` and the report).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SystemSummary {
    /// Number of ships (0 for a general `system: {E, F}` file).
    pub ships: usize,
    /// State dimension N of E and F.
    pub state_dim: usize,
    /// `reduced`, `paper` or `general`.
    pub formulation: String,
    /// Eigenvalues of the Laplacian as `[re, im]` pairs, sorted by real part then imaginary part
    /// (empty for a general system).
    pub laplacian_eigenvalues: Vec<[f64; 2]>,
    /// Whether `E + F` is Hurwitz (stable at tau = 0).
    pub delay_free_stable: bool,
    /// Largest real part of the eigenvalues of `E + F`.
    pub spectral_abscissa: f64,
}

/// The tool that wrote a report.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ToolInfo {
    /// Always `delaycert`.
    pub name: String,
    /// Crate version.
    pub version: String,
}

/// The input a report was computed from.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InputInfo {
    /// Path as given on the command line.
    pub path: String,
    /// sha256 of the file's bytes, lowercase hex.
    pub sha256: String,
}

/// How the largest certifiable delay was bracketed.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SearchInfo {
    /// Largest delay proven (the certified delay).
    pub lower: f64,
    /// Smallest delay shown infeasible, or the exact margin when that closed the bracket.
    pub upper: f64,
    /// Bisection tolerance, seconds.
    pub tolerance: f64,
    /// Number of SDP solves.
    pub solves: usize,
    /// Delays where the solver stayed undecided after a retry (treated as not certified).
    #[serde(default)]
    pub undecided: Vec<f64>,
    /// Delays where the solver claimed feasibility but the exact check refused the matrices.
    #[serde(default)]
    pub refused: Vec<f64>,
}

/// Everything `verify` needs to re-check an eq. 66 certificate.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Certificate {
    /// The delay the certificate was computed at (it covers every delay in `[0, delay]`).
    pub delay: f64,
    /// Lyapunov matrix P (symmetric, positive definite).
    pub P: Rows,
    /// Krasovskii matrix Q.
    pub Q: Rows,
    /// Krasovskii matrix R.
    pub R: Rows,
    /// E of `w' = E w + F w(t - tau)`.
    pub E: Rows,
    /// F of `w' = E w + F w(t - tau)`.
    pub F: Rows,
    /// Strictness margin t the solver reported (`P, Q, R >= t I`, `M <= -t I`, normalised).
    pub margin: f64,
    /// Rigorous lower bound of the smallest eigenvalue of P, Q, R and -M, proven in exact
    /// arithmetic by `verify` when the report was written.
    #[serde(default)]
    pub proven_margin: Option<f64>,
}

/// The exact delay margin (`delay_margin` is a number, `"inf"`, or null).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExactInfo {
    /// Number, the string `"inf"` (stable for every delay), or null (unstable without delay).
    pub delay_margin: serde_json::Value,
    /// Frequency of the first crossing, rad/s (null when there is none).
    pub crossing_frequency: Option<f64>,
}

/// One simulation cross-check.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CrossCheck {
    /// `linear` or `ship`.
    pub model: String,
    /// Delay simulated, seconds.
    pub delay: f64,
    /// Whether the formation error decayed.
    pub converged: bool,
    /// Exponential rate fitted to the error envelope, 1/s.
    pub decay_rate: f64,
    /// Real part of the rightmost characteristic root at this delay, 1/s (when computed).
    #[serde(default)]
    pub rightmost_root_real: Option<f64>,
    /// Whether this outcome is what the certificate and margin predict.
    #[serde(default)]
    pub as_expected: Option<bool>,
}

/// The delay requirement of the CI gate.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Requirement {
    /// Required delay, seconds.
    pub delay: f64,
    /// Whether the certified delay reaches it.
    pub met: bool,
}

/// The report `delaycert.report/1`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Report {
    /// Always [`REPORT_SCHEMA`].
    pub schema: String,
    /// Who wrote it.
    pub tool: ToolInfo,
    /// What it was computed from.
    pub input: InputInfo,
    /// The system that was certified.
    pub system: SystemSummary,
    /// Criterion name (`eq66`).
    pub criterion: String,
    /// Largest delay proven; 0 when none.
    pub certified_delay: f64,
    /// Bracket of the search.
    pub search: SearchInfo,
    /// The certificate (absent when nothing was certified).
    pub certificate: Option<Certificate>,
    /// Exact delay margin.
    pub exact: ExactInfo,
    /// `certified_delay / exact.delay_margin` (null when the margin is not finite).
    pub conservatism: Option<f64>,
    /// Simulation cross-checks.
    pub crosscheck: Vec<CrossCheck>,
    /// Requirement of the gate, if any.
    pub requirement: Option<Requirement>,
    /// `certified`, `not-certified`, `requirement-not-met`, `inconclusive`.
    pub verdict: String,
    /// Every setting used.
    pub settings: serde_json::Value,
    /// Wall times, milliseconds (the only fields that differ between runs).
    pub timing_ms: serde_json::Value,
}
