//! Small dense linear-algebra helpers shared by the spectral methods: eigenvalues of real and
//! complex matrices through faer, and clustering of computed eigenvalues.
//!
//! Clustering matters because a multiple eigenvalue with a Jordan block of size `m` is computed
//! only to about `eps^(1/m)`, while the *mean* of the computed cluster is accurate to about
//! `eps` (the trace of the invariant subspace is well conditioned; Wilkinson, *The Algebraic
//! Eigenvalue Problem*, 1965, ch. 2). Identical or defective modes are therefore handled by
//! working with cluster means and cluster sizes rather than individual computed eigenvalues.

use faer::Mat;
use num_complex::Complex64 as C64;

use super::SpectralError;

/// Unit roundoff of binary64.
pub(crate) const EPS: f64 = f64::EPSILON;

/// Eigenvalues of a real square matrix.
pub(crate) fn eig_real(a: &Mat<f64>, what: &str) -> Result<Vec<C64>, SpectralError> {
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    check_finite_real(a, what)?;
    a.as_ref().eigenvalues_from_real().map_err(|_| {
        SpectralError::NoConvergence(format!(
            "eigenvalues of {what} ({}x{})",
            a.nrows(),
            a.ncols()
        ))
    })
}

/// Eigenvalues of a complex square matrix.
pub(crate) fn eig_complex(a: &Mat<C64>, what: &str) -> Result<Vec<C64>, SpectralError> {
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let x = a[(i, j)];
            if !(x.re.is_finite() && x.im.is_finite()) {
                return Err(SpectralError::InvalidArgument(format!(
                    "{what} has a non-finite entry at ({i}, {j})"
                )));
            }
        }
    }
    a.as_ref().eigenvalues().map_err(|_| {
        SpectralError::NoConvergence(format!(
            "eigenvalues of {what} ({}x{})",
            a.nrows(),
            a.ncols()
        ))
    })
}

/// Eigenvalues of a real symmetric matrix (as complex numbers with zero imaginary part).
pub(crate) fn eig_symmetric(a: &Mat<f64>, what: &str) -> Result<Vec<C64>, SpectralError> {
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    check_finite_real(a, what)?;
    a.as_ref()
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .map(|v| v.into_iter().map(|x| C64::new(x, 0.0)).collect())
        .map_err(|_| {
            SpectralError::NoConvergence(format!(
                "eigenvalues of {what} ({}x{})",
                a.nrows(),
                a.ncols()
            ))
        })
}

fn check_finite_real(a: &Mat<f64>, what: &str) -> Result<(), SpectralError> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(SpectralError::InvalidArgument(format!(
                    "{what} has a non-finite entry at ({i}, {j}); every entry must be a finite number"
                )));
            }
        }
    }
    Ok(())
}

/// Frobenius norm of a real matrix.
pub(crate) fn fro(a: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)] * a[(i, j)];
        }
    }
    s.sqrt()
}

/// Frobenius norm of a complex matrix.
pub(crate) fn fro_c(a: &Mat<C64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)].norm_sqr();
        }
    }
    s.sqrt()
}

/// Complex copy of a real matrix.
pub(crate) fn to_complex(a: &Mat<f64>) -> Mat<C64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| C64::new(a[(i, j)], 0.0))
}

/// True when `a` equals its transpose exactly.
pub(crate) fn is_symmetric(a: &Mat<f64>) -> bool {
    a.nrows() == a.ncols() && (0..a.nrows()).all(|i| (0..i).all(|j| a[(i, j)] == a[(j, i)]))
}

/// Merge radius for a cluster of `m` computed eigenvalues of a matrix of dimension `n` and norm
/// `scale`. For a normal (e.g. symmetric) matrix eigenvalues are perfectly conditioned and the
/// radius is a small multiple of `n eps scale`. Otherwise a Jordan block of size `m` spreads its
/// computed eigenvalues over about `(n eps)^(1/m) scale`; the radius follows that law, capped at
/// `1e-3 scale` so that genuinely distinct eigenvalues are not merged.
pub(crate) fn cluster_radius(m: usize, n: usize, scale: f64, normal: bool) -> f64 {
    let base = (n.max(1) as f64) * EPS;
    if normal {
        return 100.0 * base * scale;
    }
    let r = 10.0 * base.powf(1.0 / m.max(1) as f64);
    r.min(1e-3) * scale
}

/// A group of computed eigenvalues taken as one eigenvalue of algebraic multiplicity `count`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cluster {
    /// Mean of the computed eigenvalues in the cluster (accurate even when defective).
    pub mean: C64,
    /// Number of computed eigenvalues in the cluster.
    pub count: usize,
}

/// Groups computed eigenvalues into clusters (see [`cluster_radius`]). Greedy: for each
/// unassigned eigenvalue (in order of real part), the largest `k` such that at least `k`
/// unassigned eigenvalues lie within the radius for size `k` decides the cluster; a genuine
/// `k`-fold defective eigenvalue satisfies this, isolated eigenvalues do not.
pub(crate) fn cluster(values: &[C64], scale: f64, normal: bool) -> Vec<Cluster> {
    let n = values.len();
    let scale = scale.max(f64::MIN_POSITIVE);
    let mut sorted: Vec<C64> = values.to_vec();
    sorted.sort_by(|a, b| a.re.total_cmp(&b.re));
    let mut used = vec![false; n];
    let mut out = Vec::new();
    let within = |used: &[bool], centre: C64, r: f64| -> Vec<usize> {
        let lo = sorted.partition_point(|v| v.re < centre.re - r);
        let mut v = Vec::new();
        let mut k = lo;
        while k < n && sorted[k].re <= centre.re + r {
            if !used[k] && (sorted[k] - centre).norm() <= r {
                v.push(k);
            }
            k += 1;
        }
        v
    };
    let kmax = if normal { 2 } else { n.clamp(1, 12) };
    for start in 0..n {
        if used[start] {
            continue;
        }
        let mut members = vec![start];
        for k in (2..=kmax).rev() {
            let r = cluster_radius(k, n, scale, normal);
            let near = within(&used, sorted[start], r);
            if near.len() >= k || (normal && near.len() >= 2) {
                members = near;
                // Re-centre once on the mean and absorb what is within the same radius.
                let mean = members.iter().map(|&i| sorted[i]).sum::<C64>() / members.len() as f64;
                for i in within(&used, mean, r) {
                    if !members.contains(&i) {
                        members.push(i);
                    }
                }
                break;
            }
        }
        for &i in &members {
            used[i] = true;
        }
        let mean = members.iter().map(|&i| sorted[i]).sum::<C64>() / members.len() as f64;
        out.push(Cluster {
            mean,
            count: members.len(),
        });
    }
    out
}

/// Real roots of the real polynomial `sum_k c[k] x^k` (ascending coefficients), by the
/// eigenvalues of the companion matrix, polished by Newton's method on the polynomial.
/// Roots whose imaginary part exceeds `1e-7 (1 + |x|)` are not real and are dropped.
pub(crate) fn real_poly_roots(c: &[f64]) -> Result<Vec<f64>, SpectralError> {
    let mut deg = c.len();
    while deg > 0 && c[deg - 1] == 0.0 {
        deg -= 1;
    }
    if deg <= 1 {
        return Ok(Vec::new());
    }
    let d = deg - 1;
    let lead = c[d];
    let comp = Mat::from_fn(d, d, |i, j| {
        if i == 0 {
            -c[d - 1 - j] / lead
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    let ev = eig_real(&comp, "companion matrix of the crossing polynomial")?;
    let eval = |x: f64| -> (f64, f64) {
        let mut p = 0.0;
        let mut dp = 0.0;
        for k in (0..deg).rev() {
            dp = dp * x + p;
            p = p * x + c[k];
        }
        (p, dp)
    };
    let mut roots = Vec::new();
    for z in ev {
        if z.im.abs() > 1e-7 * (1.0 + z.norm()) {
            continue;
        }
        let mut x = z.re;
        for _ in 0..50 {
            let (p, dp) = eval(x);
            if dp == 0.0 || !dp.is_finite() {
                break;
            }
            let step = p / dp;
            if !step.is_finite() || step.abs() > 1e-3 * (1.0 + x.abs()) {
                break;
            }
            x -= step;
            if step.abs() <= 4.0 * EPS * x.abs().max(1e-300) {
                break;
            }
        }
        roots.push(x);
    }
    Ok(roots)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;

    #[test]
    fn cluster_recovers_a_defective_triple_eigenvalue_to_near_roundoff() {
        // Jordan block of size 3 at 2 plus a separate eigenvalue -1, hidden by a similarity.
        let j = Mat::from_fn(4, 4, |i, k| match (i, k) {
            (0, 0) | (1, 1) | (2, 2) => 2.0,
            (0, 1) | (1, 2) => 1.0,
            (3, 3) => -1.0,
            _ => 0.0,
        });
        let t = Mat::from_fn(4, 4, |i, k| {
            1.0 / (1.0 + i as f64 + 2.0 * k as f64) + if i == k { 1.0 } else { 0.0 }
        });
        let tinv = t
            .as_ref()
            .partial_piv_lu()
            .solve(Mat::<f64>::identity(4, 4));
        let a = &t * &j * &tinv;
        let ev = eig_real(&a, "test").unwrap();
        let cl = cluster(&ev, fro(&a), false);
        assert_eq!(cl.len(), 2, "{cl:?}");
        let triple = cl.iter().find(|c| c.count == 3).expect("a triple cluster");
        assert!(
            (triple.mean - C64::new(2.0, 0.0)).norm() < 1e-12,
            "{:?}",
            triple.mean
        );
    }

    #[test]
    fn real_roots_of_a_quartic() {
        // (x - 1)(x + 2)(x^2 + 1) = x^4 + x^3 - x^2 + x - 2
        let mut r = real_poly_roots(&[-2.0, 1.0, -1.0, 1.0, 1.0]).unwrap();
        r.sort_by(f64::total_cmp);
        assert_eq!(r.len(), 2);
        assert!(
            (r[0] + 2.0).abs() < 1e-15 && (r[1] - 1.0).abs() < 1e-15,
            "{r:?}"
        );
    }
}
