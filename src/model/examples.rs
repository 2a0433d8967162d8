//! The seed paper's fleets as constants, for tests, benchmarks and examples, so that the
//! printed data is written down once. The same graph is shipped as
//! `topologies/tao2025-fig2.json` (a test checks that the two agree).

use faer::Mat;

use super::{Fleet, ModelError};

/// Adjacency of the six-ship graph of Fig. 2 of Tao et al. (2025), exactly as printed
/// (section 3.2): `a_ij = 1` when ship i receives from ship j.
pub const TAO2025_FIG2_ADJACENCY: [[f64; 6]; 6] = [
    [0., 1., 0., 0., 0., 0.],
    [1., 0., 0., 0., 0., 0.],
    [1., 0., 0., 0., 0., 0.],
    [0., 1., 1., 0., 0., 0.],
    [0., 0., 1., 0., 0., 1.],
    [0., 0., 0., 1., 1., 0.],
];

/// The Fig. 2 graph as a matrix.
pub fn tao2025_fig2_adjacency() -> Mat<f64> {
    Mat::from_fn(6, 6, |i, j| TAO2025_FIG2_ADJACENCY[i][j])
}

/// The Fig. 2 fleet with the paper's Case II gains (eta1 = 0.73, eta2 = 1.02) and the given
/// pinning (one value per ship; the paper uses 0.8 for every ship).
pub fn tao2025_fig2(pinning: Vec<f64>) -> Result<Fleet, ModelError> {
    Fleet::from_adjacency(tao2025_fig2_adjacency(), 0.73, 1.02, pinning)
}
