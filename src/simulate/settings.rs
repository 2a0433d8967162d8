//! What a caller may set for a fleet simulation on top of the file's scenario ([`SimSettings`],
//! the command-line overrides) and the paper-style raw spacings ([`Spacing`], the `K^x, K^y`
//! matrices of desired `p_i - p_j`, docs/math.md section 9).

use crate::model::scenario::delay_profile::DelayProfileSpec;
use crate::model::scenario::ModelKind;

/// Desired spacings `d_ij` (desired `p_i - p_j`) given directly, as the paper's `K^x, K^y`
/// matrices; used instead of offsets so that inconsistent spacings act on the controller as
/// printed (docs/math.md section 9).
#[derive(Clone, Debug, PartialEq)]
pub struct Spacing {
    /// `K^x[i][j]`, metres.
    pub x: Vec<Vec<f64>>,
    /// `K^y[i][j]`, metres.
    pub y: Vec<Vec<f64>>,
}

impl Spacing {
    /// Least-squares positions (centred) for the spacings over all ordered pairs:
    /// `o_i = sum_j (K_ij - K_ji) / (2 n)`; exact for a consistent (antisymmetric, realisable)
    /// spacing.
    pub fn offsets(&self) -> Vec<[f64; 2]> {
        let n = self.x.len();
        (0..n)
            .map(|i| {
                let f = |k: &Vec<Vec<f64>>| {
                    (0..n).map(|j| k[i][j] - k[j][i]).sum::<f64>() / (2.0 * n as f64)
                };
                [f(&self.x), f(&self.y)]
            })
            .collect()
    }
}

/// Settings of [`super::simulate_fleet`] (command-line overrides of the scenario).
#[derive(Clone, Debug, Default)]
pub struct SimSettings {
    /// Model; `None`: the scenario's (default linear).
    pub model: Option<ModelKind>,
    /// Nominal constant delay, s (used by the `constant` and `loss` profiles).
    pub delay: f64,
    /// Delay profile; `None`: the scenario's, else `constant`.
    pub profile: Option<DelayProfileSpec>,
    /// Seed of random profiles; `None`: the scenario's (default 1).
    pub seed: Option<u64>,
    /// Simulated time, s; `None`: the scenario's (default 200).
    pub duration: Option<f64>,
    /// Nominal step, s; `None`: the scenario's (default 0.05).
    pub step: Option<f64>,
    /// Convergence threshold on the fleet formation error, m; `None`: the scenario's (0.1).
    pub threshold: Option<f64>,
    /// Raw desired spacings; `None`: `d_ij = o_i - o_j` from the fleet's offsets.
    pub spacing: Option<Spacing>,
    /// Keep the sampled time series (for CSV and SVG output).
    pub record: bool,
}
