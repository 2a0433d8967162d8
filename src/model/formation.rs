//! Consistency of paper-style formation spacing matrices (eq. 47's `d_ij`, Case I's `K^x`,
//! `K^y`): `K_ij` is the desired `p_i - p_j` along one axis. Spacings are realisable only when
//! some positions reproduce them; otherwise a consensus controller settles with a permanent
//! formation error whatever the delay (math.md section 9).
//!
//! The least-squares positions minimise `sum_{i != j} (p_i - p_j - K_ij)^2`. Setting the
//! gradient to zero gives `2 sum_j (p_i - p_j) = sum_j (K_ij - K_ji)`, so with the positions
//! centred (`sum p = 0`) the solution is `p_i = sum_j (K_ij - K_ji) / (2n)` in closed form,
//! `O(n^2)`. The residuals `p_i - p_j - K_ij` over the `n (n - 1)` ordered pairs give the RMS
//! and worst mismatch in metres; for Case I's printed `K^x` they are about 28.6 m and 65.6 m.

/// Result of checking one axis of a spacing matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisFit {
    /// Least-squares positions along this axis, centred on 0, metres.
    pub positions: Vec<f64>,
    /// RMS of `p_i - p_j - K_ij` over the ordered pairs `i != j`, metres.
    pub rms: f64,
    /// Largest `|p_i - p_j - K_ij|`, metres.
    pub worst: f64,
    /// The pair (0-based `i`, `j`) where the worst residual occurs.
    pub worst_pair: (usize, usize),
    /// The spacing `K_ij` asked for at the worst pair, metres.
    pub worst_wanted: f64,
}

/// The smallest residual worth calling an inconsistency: `1e-9` of the largest spacing, at
/// least a nanometre. Spacings given to the millimetre are reproduced far below it.
pub fn tolerance(k: &[Vec<f64>]) -> f64 {
    let scale = k.iter().flatten().fold(0.0f64, |m, &x| m.max(x.abs()));
    1e-9 * scale.max(1.0)
}

/// Fits positions to the spacing matrix `k` (square, `n >= 1`, assumed already checked).
pub fn fit_axis(k: &[Vec<f64>]) -> AxisFit {
    let n = k.len();
    let positions: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| k[i][j] - k[j][i]).sum::<f64>() / (2.0 * n as f64))
        .collect();
    let mut sum_sq = 0.0;
    let mut worst = 0.0;
    let mut worst_pair = (0, 0);
    for i in 0..n {
        for j in 0..n {
            if i == j {
                continue;
            }
            let r = positions[i] - positions[j] - k[i][j];
            sum_sq += r * r;
            if r.abs() > worst {
                worst = r.abs();
                worst_pair = (i, j);
            }
        }
    }
    let pairs = (n * n.saturating_sub(1)).max(1) as f64;
    let worst_wanted = if n > 1 {
        k[worst_pair.0][worst_pair.1]
    } else {
        0.0
    };
    AxisFit {
        positions,
        rms: (sum_sq / pairs).sqrt(),
        worst,
        worst_pair,
        worst_wanted,
    }
}

/// Both axes of a `spacing` formation.
#[derive(Clone, Debug, PartialEq)]
pub struct SpacingCheck {
    /// Fit of `spacing.x`.
    pub x: AxisFit,
    /// Fit of `spacing.y`.
    pub y: AxisFit,
    /// Tolerance used, metres.
    pub tolerance: f64,
}

impl SpacingCheck {
    /// Whether both axes are reproduced within the tolerance.
    pub fn consistent(&self) -> bool {
        self.x.worst <= self.tolerance && self.y.worst <= self.tolerance
    }

    /// The least-squares positions as `[x, y]` offsets.
    pub fn offsets(&self) -> Vec<[f64; 2]> {
        self.x
            .positions
            .iter()
            .zip(&self.y.positions)
            .map(|(&x, &y)| [x, y])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Case I of the seed paper, section 5.1.
    fn case1_kx() -> Vec<Vec<f64>> {
        vec![
            vec![0.0, 75.0, 0.0, 75.0],
            vec![-75.0, 0.0, 0.0, -75.0],
            vec![-75.0, 0.0, 0.0, -75.0],
            vec![0.0, 75.0, 75.0, 0.0],
        ]
    }

    #[test]
    fn case1_printed_kx_is_inconsistent_by_the_hand_computed_residuals() {
        // By hand: p = (37.5, -37.5, -28.125, 28.125); residuals 0, 65.625, -65.625, 0, -9.375,
        // 9.375, 9.375, 9.375, 18.75, -9.375, -9.375, -18.75 -> RMS sqrt(9843.75 / 12).
        let f = fit_axis(&case1_kx());
        assert_eq!(f.positions, vec![37.5, -37.5, -28.125, 28.125]);
        assert!(
            (f.rms - (9843.75f64 / 12.0).sqrt()).abs() < 1e-12,
            "rms {}",
            f.rms
        );
        assert!((f.rms - 28.64).abs() < 0.01);
        assert!((f.worst - 65.625).abs() < 1e-12);
        assert_eq!(f.worst_pair, (0, 2));
    }

    #[test]
    fn case1_ky_is_consistent() {
        let k = vec![
            vec![0.0, 0.0, 59.0, 59.0],
            vec![0.0, 0.0, 59.0, 59.0],
            vec![-59.0, -59.0, 0.0, 0.0],
            vec![-59.0, -59.0, 0.0, 0.0],
        ];
        let f = fit_axis(&k);
        assert_eq!(f.positions, vec![29.5, 29.5, -29.5, -29.5]);
        assert_eq!(f.worst, 0.0);
        assert!(f.worst <= tolerance(&k));
    }

    #[test]
    fn consistent_spacing_from_positions_is_reproduced() {
        let p = [3.25, -7.0, 12.5, 0.125, -8.875];
        let mean = p.iter().sum::<f64>() / 5.0;
        let k: Vec<Vec<f64>> = (0..5)
            .map(|i| (0..5).map(|j| p[i] - p[j]).collect())
            .collect();
        let f = fit_axis(&k);
        for i in 0..5 {
            assert!((f.positions[i] - (p[i] - mean)).abs() < 1e-12);
        }
        assert!(f.worst < 1e-12 && f.worst <= tolerance(&k));
    }
}
