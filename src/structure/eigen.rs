//! Dense eigenvalues through faer (real, complex and symmetric matrices) and the clustering of
//! computed eigenvalues into multiple ones. The lowest layer of the exact analysis: the modes of
//! [`super::modes`] and every spectral method of `crate::spectral` use it, and it depends on
//! nothing of theirs.
//!
//! **Every routine is bounded.** faer 0.21's real Schur form reorders blocks in its aggressive
//! early deflation with a loop (`schur_move`) that steps by 2 past its target and never ends on
//! some matrices (the 399-state block of a 200-ship ring pinned alternately,
//! `tests/repro/inspect-ring200-alternating-pinning-schur-hang.json`); its symmetric QR
//! iteration is capped only at `30 n^2` sweeps. Below [`INLINE_MAX`] rows faer uses the plain
//! double-shift QR (`lahqr`, capped at `30 max(10, n)` iterations) and the call runs inline;
//! from that size on it runs on a worker thread ([`crate::stop::run_bounded`]) that is
//! abandoned when the caller's [`Stop`] fires or after [`time_bound`], far beyond what the size
//! needs: the caller gets [`EigenError::Stopped`] and takes its safe path.
//!
//! Clustering matters because a multiple eigenvalue with a Jordan block of size `m` is computed
//! only to about `eps^(1/m)`, while the *mean* of the computed cluster is accurate to about
//! `eps` (the trace of the invariant subspace is well conditioned; Wilkinson, *The Algebraic
//! Eigenvalue Problem*, 1965, ch. 2). Identical or defective modes are therefore handled by
//! working with cluster means and cluster sizes rather than individual computed eigenvalues.

use std::fmt;
use std::time::Duration;

use faer::Mat;
use num_complex::Complex64 as C64;

use crate::stop::{run_bounded, Halted, Stop};

/// Unit roundoff of binary64.
pub const EPS: f64 = f64::EPSILON;

/// Below this many rows a dense eigen-routine runs inline: faer's `blocking_threshold` (75),
/// under which its Schur form is the iteration-capped `lahqr` and its symmetric solver the
/// capped tridiagonal QR.
pub const INLINE_MAX: usize = 75;

/// The CPU time an `n x n` eigen-routine may use before it is taken as not converging:
/// `2 s + 5e-8 n^3 s` (5.2 s at n = 399, where faer 0.24 needs 0.12 s for the nonsymmetric
/// eigenvalues: measured), far beyond what any size needs and short enough that a hang ends.
pub fn time_bound(n: usize) -> Duration {
    let n = n as f64;
    Duration::from_secs_f64(2.0 + 5e-8 * n * n * n)
}

/// Why eigenvalues could not be computed.
#[derive(Clone, Debug, PartialEq)]
pub enum EigenError {
    /// The matrix has an infinite or NaN entry (0-based row and column).
    NonFinite {
        /// What the matrix is, for the message.
        matrix: String,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// The QR iteration did not converge.
    NoConvergence {
        /// What the matrix is, for the message.
        matrix: String,
        /// Its size.
        size: usize,
    },
    /// No proven enclosure separates the eigenvalues (a defective or badly conditioned matrix).
    NotEnclosed {
        /// What the matrix is, for the message.
        matrix: String,
        /// Its size.
        size: usize,
        /// Why, in words.
        reason: String,
    },
    /// The computation was abandoned: interrupted, past the deadline, or past its own
    /// [`time_bound`].
    Stopped {
        /// What the matrix is, for the message.
        matrix: String,
        /// Its size.
        size: usize,
        /// Why.
        why: Halted,
    },
}

impl EigenError {
    /// True when the run was interrupted or reached its deadline (not a numerical failure):
    /// the caller must stop too, not take another path.
    pub fn is_halt(&self) -> bool {
        matches!(
            self,
            EigenError::Stopped {
                why: Halted::Interrupted | Halted::Deadline,
                ..
            }
        )
    }
}

impl fmt::Display for EigenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EigenError::NonFinite { matrix, row, col } => write!(
                f,
                "{matrix} has a non-finite entry in row {}, column {}; every entry must be a finite number (check the input for overflowing values)",
                row + 1,
                col + 1
            ),
            EigenError::NoConvergence { matrix, size } => write!(
                f,
                "the eigenvalue iteration did not converge for {matrix} ({size} x {size})"
            ),
            EigenError::NotEnclosed {
                matrix,
                size,
                reason,
            } => write!(
                f,
                "the eigenvalues of {matrix} ({size} x {size}) cannot be enclosed separately: {reason}"
            ),
            EigenError::Stopped { matrix, size, why } => match why {
                Halted::Interrupted => write!(
                    f,
                    "the eigenvalue computation for {matrix} ({size} x {size}) was interrupted"
                ),
                Halted::Deadline => write!(
                    f,
                    "the eigenvalue computation for {matrix} ({size} x {size}) reached the time limit; raise --time-limit"
                ),
                Halted::TimeBound { seconds } => write!(
                    f,
                    "the eigenvalue iteration for {matrix} ({size} x {size}) did not finish within {seconds:.0} s and was abandoned (taken as not converging)"
                ),
            },
        }
    }
}

impl std::error::Error for EigenError {}

fn check_finite_real(a: &Mat<f64>, what: &str) -> Result<(), EigenError> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(EigenError::NonFinite {
                    matrix: what.to_string(),
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// Runs `work` (an eigen-routine on an `n x n` matrix; `None`: it did not converge) inline
/// below [`INLINE_MAX`] rows, else bounded by `halt` and [`time_bound`].
pub fn bounded<T: Send + 'static>(
    n: usize,
    what: &str,
    halt: &Stop,
    work: impl FnOnce() -> Option<T> + Send + 'static,
) -> Result<T, EigenError> {
    let stopped = |why| EigenError::Stopped {
        matrix: what.to_string(),
        size: n,
        why,
    };
    let out = if n < INLINE_MAX {
        halt.check().map_err(stopped)?;
        work()
    } else {
        run_bounded(work, time_bound(n), halt).map_err(stopped)?
    };
    out.ok_or_else(|| EigenError::NoConvergence {
        matrix: what.to_string(),
        size: n,
    })
}

/// Eigenvalues of a real square matrix.
pub fn eig_real(a: &Mat<f64>, what: &str) -> Result<Vec<C64>, EigenError> {
    eig_real_until(a, what, &Stop::never())
}

/// [`eig_real`], abandoned when `halt` fires.
pub fn eig_real_until(a: &Mat<f64>, what: &str, halt: &Stop) -> Result<Vec<C64>, EigenError> {
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    check_finite_real(a, what)?;
    let a = a.clone();
    bounded(a.nrows(), what, halt, move || {
        a.as_ref().eigenvalues_from_real().ok()
    })
}

/// Eigenvalues of a complex square matrix.
pub fn eig_complex(a: &Mat<C64>, what: &str) -> Result<Vec<C64>, EigenError> {
    eig_complex_until(a, what, &Stop::never())
}

/// [`eig_complex`], abandoned when `halt` fires.
pub fn eig_complex_until(a: &Mat<C64>, what: &str, halt: &Stop) -> Result<Vec<C64>, EigenError> {
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let x = a[(i, j)];
            if !(x.re.is_finite() && x.im.is_finite()) {
                return Err(EigenError::NonFinite {
                    matrix: what.to_string(),
                    row: i,
                    col: j,
                });
            }
        }
    }
    let a = a.clone();
    bounded(a.nrows(), what, halt, move || a.as_ref().eigenvalues().ok())
}

/// Eigenvalues of a real symmetric matrix (only its lower triangle is read), ascending.
pub fn eig_symmetric(a: &Mat<f64>, what: &str) -> Result<Vec<f64>, EigenError> {
    eig_symmetric_until(a, what, &Stop::never())
}

/// [`eig_symmetric`], abandoned when `halt` fires.
pub fn eig_symmetric_until(a: &Mat<f64>, what: &str, halt: &Stop) -> Result<Vec<f64>, EigenError> {
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    check_finite_real(a, what)?;
    let a = a.clone();
    bounded(a.nrows(), what, halt, move || {
        a.as_ref().self_adjoint_eigenvalues(faer::Side::Lower).ok()
    })
}

/// Frobenius norm of a real matrix.
pub fn fro(a: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)] * a[(i, j)];
        }
    }
    s.sqrt()
}

/// `sqrt(|A|_1 |A|_inf)`, an upper bound of the 2-norm that, unlike the Frobenius norm, does not
/// grow with the size of a sparse matrix (a Laplacian's is at most twice its largest in-degree).
pub fn norm_bound(a: &Mat<f64>) -> f64 {
    let (m, n) = (a.nrows(), a.ncols());
    let row = (0..m)
        .map(|i| (0..n).map(|j| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let col = (0..n)
        .map(|j| (0..m).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    row.sqrt() * col.sqrt()
}

/// True when `a` equals its transpose exactly.
pub fn is_symmetric(a: &Mat<f64>) -> bool {
    a.nrows() == a.ncols() && (0..a.nrows()).all(|i| (0..i).all(|j| a[(i, j)] == a[(j, i)]))
}

/// Merge radius for a cluster of `m` computed eigenvalues of a matrix of dimension `n` and norm
/// `scale`. For a normal (e.g. symmetric) matrix eigenvalues are perfectly conditioned and the
/// radius is a small multiple of `n eps scale`. Otherwise a Jordan block of size `m` spreads its
/// computed eigenvalues over about `(n eps)^(1/m) scale`; the radius follows that law, capped at
/// `1e-3 scale` so that genuinely distinct eigenvalues are not merged.
pub fn cluster_radius(m: usize, n: usize, scale: f64, normal: bool) -> f64 {
    let base = (n.max(1) as f64) * EPS;
    if normal {
        return 100.0 * base * scale;
    }
    let r = 10.0 * base.powf(1.0 / m.max(1) as f64);
    r.min(1e-3) * scale
}

/// A group of computed eigenvalues taken as one eigenvalue of algebraic multiplicity `count`.
#[derive(Clone, Copy, Debug)]
pub struct Cluster {
    /// Mean of the computed eigenvalues in the cluster (accurate even when defective).
    pub mean: C64,
    /// Number of computed eigenvalues in the cluster.
    pub count: usize,
    /// The merge radius that formed it ([`cluster_radius`] for its size): a floating-point
    /// estimate of how far the mean may be from the exact eigenvalue, not a rigorous bound.
    pub radius: f64,
}

/// Groups computed eigenvalues into clusters (see [`cluster_radius`]). Greedy: for each
/// unassigned eigenvalue (in order of real part), the largest `k` such that at least `k`
/// unassigned eigenvalues lie within the radius for size `k` decides the cluster; a genuine
/// `k`-fold defective eigenvalue satisfies this, isolated eigenvalues do not.
pub fn cluster(values: &[C64], scale: f64, normal: bool) -> Vec<Cluster> {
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
        let mut radius = cluster_radius(1, n, scale, normal);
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
                radius = r;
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
            radius,
        });
    }
    out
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
    fn non_finite_entries_are_an_error_naming_the_entry() {
        let mut a = Mat::<f64>::zeros(3, 3);
        a[(1, 2)] = f64::NAN;
        let e = eig_real(&a, "the test matrix").unwrap_err();
        assert_eq!(
            e,
            EigenError::NonFinite {
                matrix: "the test matrix".into(),
                row: 1,
                col: 2
            }
        );
        assert!(e.to_string().contains("row 2, column 3"), "{e}");
    }

    #[test]
    fn norm_bound_bounds_the_two_norm_of_a_ring_laplacian_without_growing_with_n() {
        let n = 200;
        let l = Mat::from_fn(n, n, |i, j| {
            if i == j {
                2.0
            } else if (i + 1) % n == j || (j + 1) % n == i {
                -1.0
            } else {
                0.0
            }
        });
        // The largest eigenvalue of the undirected ring's Laplacian is 4.
        let lmax = eig_symmetric(&l, "ring").unwrap().last().copied().unwrap();
        assert!((lmax - 4.0).abs() < 1e-12);
        assert!(norm_bound(&l) >= lmax && norm_bound(&l) <= 4.0 + 1e-12);
    }
}
