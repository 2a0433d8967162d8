//! Proven per-eigenvalue disks of one component's `L_CC`: the one eigendecomposition of the
//! component, shared by its modes ([`super::modes`], the exact split) and its certificate's
//! disks ([`super::enclosure`]), so that the delay-free decision, the exact margin and the
//! certificate all rest on the same proven facts (docs/math.md section 6, "Eigenvalue
//! enclosures").
//!
//! A floating-point computation only *proposes* centres; the radii are proven, with the
//! a-priori rounding bounds of floating-point dot products (`|fl(x.y) - x.y| <= gamma_k |x|.|y|`,
//! `gamma_k = k u / (1 - k u)`, u = 2^-53; Higham, *Accuracy and Stability of Numerical
//! Algorithms*, 2nd ed., section 3.1), every bound rounded up:
//!
//! - **circulant `L_CC`** (rings with chords at fixed offsets): the Fourier formula with proven
//!   rounding ([`super::circulant`]); disk k holds exactly `lambda_k`.
//! - **symmetric `L_CC`**: with `delta >= |V^T V - I|_2 < 1/2` and the polar factor `Q` of
//!   `V = Q H`, `Q^T A Q = D + X`, `|X|_2 <= (2 |D|_2 delta + |R|_2) / (1 - delta)`, `R = A V - V D`;
//!   Weyl's theorem puts the i-th smallest eigenvalue within that of the i-th smallest `d_i`.
//! - **any other `L_CC`**: with `W ~ V^-1` and `eta >= |I - W V|_2 < 1/2`,
//!   `|V^-1|_2 <= |W|_2 / (1 - eta)`, and by the Bauer-Fike theorem every eigenvalue lies within
//!   `|V^-1|_2 |R|_2` of some `d_i`. The computed eigenvectors come from a *balanced* matrix
//!   `B = S^-1 A S` (`S` diagonal powers of 2, exact; Parlett and Reinsch, *Numer. Math.* 13
//!   (1969) 293-304), mapped back exactly (`V = S V_B`): balancing makes the row and column
//!   norms of a badly scaled `A` (one link 5,000 times the others) comparable, which keeps the
//!   small eigenvalues accurate; the proof is on `A` itself, so balancing cannot make it wrong.
//!
//! In every case a connected group of k overlapping disks holds exactly k eigenvalues (Weyl's
//! pairing; for Bauer-Fike by continuity of the eigenvalues of `D + t V^-1 R`, t in [0, 1]; for
//! a circulant by construction), and every eigenvalue lies in some disk.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use num_complex::Complex64 as C64;

use super::circulant;
use super::eigen::{bounded, EigenError};
use crate::stop::Stop;

/// Which disks hold only real eigenvalues.
#[derive(Clone, Debug, PartialEq)]
pub enum RealRule {
    /// Every eigenvalue is real (a symmetric matrix).
    All,
    /// Disk i holds an exactly real eigenvalue when `flags[i]` (a circulant).
    Exact(Vec<bool>),
    /// An isolated disk (a group of one) with a real centre holds one real eigenvalue: its
    /// conjugate is an eigenvalue in the same disk (a real matrix's spectrum is symmetric about
    /// the real axis), and the disk holds only one.
    IsolatedRealCentres,
}

/// The proven per-eigenvalue disks of a matrix (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct EigenDisks {
    /// One centre per eigenvalue.
    pub centers: Vec<C64>,
    /// The proven radius of each disk.
    pub radii: Vec<f64>,
    /// Which disks hold only real eigenvalues.
    pub real: RealRule,
    /// How they were proven.
    pub method: DiskMethod,
}

/// How a matrix's disks were proven.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiskMethod {
    /// A `1 x 1` matrix: its entry, exactly.
    Exact,
    /// The Fourier formula of a circulant.
    Circulant,
    /// Weyl's theorem with the symmetric eigensolver's vectors.
    Symmetric,
    /// The Bauer-Fike theorem with the balanced nonsymmetric eigensolver's vectors.
    General,
}

/// Why no disks were proven.
#[derive(Clone, Debug, PartialEq)]
pub enum Unproven {
    /// The numbers do not separate (in words).
    Reason(String),
    /// The eigensolver failed, was interrupted or ran out of time.
    Eigen(EigenError),
}

/// Unit roundoff of binary64.
const U: f64 = f64::EPSILON / 2.0;

/// `gamma_k = k u / (1 - k u)`, rounded up.
pub(crate) fn gamma(k: usize) -> f64 {
    let ku = (k as f64 * U).next_up();
    (ku / (1.0 - ku)).next_up().next_up()
}

/// An upper bound of `sqrt(sum x_i^2)` computed in floating point.
pub(crate) fn fro_up(values: impl Iterator<Item = f64>) -> f64 {
    let mut s = 0.0f64;
    let mut m = 0usize;
    for x in values {
        s += x * x;
        m += 1;
    }
    if !s.is_finite() {
        return f64::INFINITY;
    }
    let g = gamma(m + 1);
    (s / (1.0 - g)).next_up().sqrt().next_up()
}

pub(crate) fn add_up(a: f64, b: f64) -> f64 {
    (a + b).next_up()
}

pub(crate) fn mul_up(a: f64, b: f64) -> f64 {
    (a * b).next_up()
}

/// The rows of `a` as (column, value) lists of its nonzeros.
fn sparse_rows(a: &Mat<f64>) -> Vec<Vec<(usize, f64)>> {
    (0..a.nrows())
        .map(|i| {
            (0..a.ncols())
                .filter(|&j| a[(i, j)] != 0.0)
                .map(|j| (j, a[(i, j)]))
                .collect()
        })
        .collect()
}

fn reason(s: impl Into<String>) -> Unproven {
    Unproven::Reason(s.into())
}

/// Proven disks of a symmetric matrix (Weyl's theorem with a non-orthonormal basis).
fn symmetric_disks(a: &Mat<f64>, halt: &Stop) -> Result<EigenDisks, Unproven> {
    let n = a.nrows();
    let owned = a.clone();
    let (v, d) = bounded(n, "a symmetric block of the Laplacian", halt, move || {
        let eig = owned.as_ref().self_adjoint_eigen(Side::Lower).ok()?;
        let d: Vec<f64> = (0..n).map(|i| eig.S()[i]).collect();
        Some((eig.U().to_owned(), d))
    })
    .map_err(Unproven::Eigen)?;
    let rows = sparse_rows(a);
    let kmax = rows.iter().map(Vec::len).max().unwrap_or(0);
    // R = A V - V D and T = |A| |V| + |V| |D| (for the rounding error of R).
    let mut r = Vec::with_capacity(n * n);
    let mut t = Vec::with_capacity(n * n);
    for (i, row) in rows.iter().enumerate() {
        for j in 0..n {
            let mut s = 0.0;
            let mut abs = 0.0;
            for &(l, x) in row {
                s += x * v[(l, j)];
                abs += (x * v[(l, j)]).abs();
            }
            r.push(s - v[(i, j)] * d[j]);
            t.push(abs + (v[(i, j)] * d[j]).abs());
        }
    }
    let g = gamma(kmax + 2);
    let r_norm = add_up(
        fro_up(r.into_iter()),
        mul_up(mul_up(g, 1.0 + g), fro_up(t.into_iter())),
    );
    // delta >= |V^T V - I|_2.
    let gram = v.transpose() * &v;
    let off = fro_up((0..n).flat_map(|i| {
        let gram = &gram;
        (0..n).map(move |j| gram[(i, j)] - f64::from(i == j))
    }));
    let v_fro = fro_up((0..n).flat_map(|i| {
        let v = &v;
        (0..n).map(move |j| v[(i, j)])
    }));
    let delta = add_up(off, mul_up(gamma(n + 1), mul_up(v_fro, v_fro)));
    if delta.is_nan() || delta >= 0.5 {
        return Err(reason(format!(
            "the computed eigenvectors are not orthonormal enough (|V^T V - I| <= {delta:.1e})"
        )));
    }
    let dmax = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let eps =
        (add_up(mul_up(mul_up(2.0, dmax), delta), r_norm) / (1.0 - delta).next_down()).next_up();
    Ok(EigenDisks {
        centers: d.into_iter().map(|x| C64::new(x, 0.0)).collect(),
        radii: vec![eps; n],
        real: RealRule::All,
        method: DiskMethod::Symmetric,
    })
}

/// Powers of 2 `s_i` such that `S^-1 A S` (entries `a_ij s_j / s_i`) has comparable row and
/// column norms (the iteration of Parlett and Reinsch, with the 1-norms of LAPACK's `gebal`).
/// Powers of 2 make the scaling exact.
fn balancing(a: &Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut s = vec![1.0f64; n];
    for _sweep in 0..64 {
        let mut changed = false;
        for i in 0..n {
            let (mut row, mut col) = (0.0f64, 0.0f64);
            for j in 0..n {
                if j != i {
                    col += (a[(j, i)] * s[i] / s[j]).abs();
                    row += (a[(i, j)] * s[j] / s[i]).abs();
                }
            }
            if row == 0.0 || col == 0.0 {
                continue;
            }
            let mut f = 1.0f64;
            let total = row + col;
            let (mut c, mut r) = (col, row);
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if (c + r) < 0.95 * total {
                s[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    s
}

/// Proven disks of any real matrix (Bauer-Fike with an approximate inverse of the eigenvectors
/// of the balanced matrix, mapped back exactly).
fn general_disks(a: &Mat<f64>, halt: &Stop) -> Result<EigenDisks, Unproven> {
    let n = a.nrows();
    let s = balancing(a);
    let balanced = Mat::from_fn(n, n, |i, j| a[(i, j)] * s[j] / s[i]);
    let (vb, d) = bounded(n, "a block of the Laplacian", halt, move || {
        let eig = balanced.as_ref().eigen_from_real().ok()?;
        let d: Vec<C64> = (0..n).map(|i| eig.S()[i]).collect();
        Some((eig.U().to_owned(), d))
    })
    .map_err(Unproven::Eigen)?;
    // V = S V_B (exact: powers of 2), each column then scaled by a power of 2 to a 2-norm in
    // [1, 2) (a column scaling keeps A V = V D and makes cond(V) near its best); the proof
    // below is for this V, whatever it is.
    let mut v = Mat::from_fn(n, n, |i, j| vb[(i, j)] * s[i]);
    for j in 0..n {
        let norm = (0..n).map(|i| v[(i, j)].norm_sqr()).sum::<f64>().sqrt();
        if norm > 0.0 && norm.is_finite() {
            let k = 2f64.powi(-(norm.log2().floor() as i32));
            for i in 0..n {
                v[(i, j)] *= k;
            }
        }
    }
    let rows = sparse_rows(a);
    let kmax = rows.iter().map(Vec::len).max().unwrap_or(0);
    let l1 = |z: C64| z.re.abs() + z.im.abs();
    let mut r = Vec::with_capacity(2 * n * n);
    let mut t = Vec::with_capacity(n * n);
    for (i, row) in rows.iter().enumerate() {
        for j in 0..n {
            let mut acc = C64::new(0.0, 0.0);
            let mut abs = 0.0;
            for &(l, x) in row {
                acc += v[(l, j)] * x;
                abs += x.abs() * l1(v[(l, j)]);
            }
            let e = acc - v[(i, j)] * d[j];
            r.push(e.re);
            r.push(e.im);
            t.push(abs + l1(v[(i, j)]) * l1(d[j]));
        }
    }
    // Each real and imaginary part is a sum of at most k + 3 rounded terms.
    let g = gamma(kmax + 4);
    let r_norm = add_up(
        fro_up(r.into_iter()),
        mul_up(mul_up(mul_up(2.0, g), 1.0 + g), fro_up(t.into_iter())),
    );
    let w = v
        .as_ref()
        .partial_piv_lu()
        .solve(Mat::<C64>::identity(n, n));
    let p = &w * &v;
    let l1_fro =
        |m: &Mat<C64>| fro_up((0..n).flat_map(move |i| (0..n).map(move |j| l1(m[(i, j)]))));
    let off = fro_up((0..n).flat_map(|i| {
        let p = &p;
        (0..n).flat_map(move |j| {
            let e = p[(i, j)] - C64::new(f64::from(i == j), 0.0);
            [e.re, e.im]
        })
    }));
    // |fl(W V) - W V| <= gamma_{2n+2} |W|_1 |V|_1 entrywise, in each part.
    let eta = add_up(
        off,
        mul_up(
            mul_up(2.0, gamma(2 * n + 2)),
            mul_up(l1_fro(&w), l1_fro(&v)),
        ),
    );
    if eta.is_nan() || eta >= 0.5 {
        return Err(reason(format!(
            "the eigenvectors are too ill-conditioned to enclose the eigenvalues separately \
             (|I - V^-1 V| <= {eta:.1e}; a defective or nearly defective L_CC)"
        )));
    }
    let w_norm = l1_fro(&w);
    let inv = (w_norm / (1.0 - eta).next_down()).next_up();
    let rho = mul_up(inv, r_norm);
    Ok(EigenDisks {
        centers: d,
        radii: vec![rho; n],
        real: RealRule::IsolatedRealCentres,
        method: DiskMethod::General,
    })
}

fn circulant_disks(c: &[f64]) -> EigenDisks {
    let ev = circulant::eigenvalues(c);
    EigenDisks {
        centers: ev.iter().map(|e| e.center).collect(),
        radii: ev.iter().map(|e| e.radius).collect(),
        real: RealRule::Exact(ev.iter().map(|e| e.real).collect()),
        method: DiskMethod::Circulant,
    }
}

/// The proven disks of `a`'s eigenvalues: a `1 x 1` matrix exactly, a circulant by its Fourier
/// formula, a symmetric matrix by Weyl, any other by Bauer-Fike; `halt` abandons the
/// eigensolver.
pub fn eigen_disks(a: &Mat<f64>, halt: &Stop) -> Result<EigenDisks, Unproven> {
    let n = a.nrows();
    if n == 0 {
        return Ok(EigenDisks {
            centers: Vec::new(),
            radii: Vec::new(),
            real: RealRule::All,
            method: DiskMethod::Exact,
        });
    }
    if (0..n).any(|i| (0..n).any(|j| !a[(i, j)].is_finite())) {
        return Err(reason("L_CC has a non-finite entry"));
    }
    if n == 1 {
        return Ok(EigenDisks {
            centers: vec![C64::new(a[(0, 0)], 0.0)],
            radii: vec![0.0],
            real: RealRule::All,
            method: DiskMethod::Exact,
        });
    }
    if let Some(c) = circulant::first_row(a) {
        return Ok(circulant_disks(&c));
    }
    if super::eigen::is_symmetric(a) {
        symmetric_disks(a, halt)
    } else {
        general_disks(a, halt)
    }
}

impl EigenDisks {
    /// Whether disk `i`, alone in its group when `isolated`, holds only real eigenvalues.
    pub fn real_at(&self, i: usize, isolated: bool) -> bool {
        match &self.real {
            RealRule::All => true,
            RealRule::Exact(flags) => flags[i],
            RealRule::IsolatedRealCentres => isolated && self.centers[i].im == 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 6-ring with one link of weight 5001 (tests/repro/inspect-weight-5001-...json): the
    /// eigenvalues are 0, 1, 1.381821333, 3, 3.617978707, 5003.00019996 (the characteristic
    /// polynomial factors as x (x - 1) (x - 3) (x^3 - 5008 x^2 + 25019 x - 25012)). Each must
    /// lie in its own proven disk, and the disks must separate them.
    #[test]
    fn a_badly_scaled_ring_keeps_its_small_eigenvalues() {
        let mut a = Mat::<f64>::zeros(6, 6);
        for i in 0..6 {
            a[(i, (i + 1) % 6)] = 1.0;
            a[(i, (i + 5) % 6)] = 1.0;
        }
        a[(0, 5)] = 5001.0;
        let l = crate::model::graph::laplacian(&a);
        let d = eigen_disks(&l, &Stop::never()).unwrap();
        assert_eq!(d.method, DiskMethod::General);
        let truth = [
            0.0,
            1.0,
            1.381_821_333_137_15,
            3.0,
            3.617_978_706_854_85,
            5_003.000_199_960_01,
        ];
        for t in truth {
            let hits = (0..6)
                .filter(|&i| (d.centers[i] - C64::new(t, 0.0)).norm() <= d.radii[i] + 1e-12)
                .count();
            assert_eq!(hits, 1, "{t}: {d:?}");
        }
        assert!(d.radii[0] < 1e-6, "{d:?}");
    }

    #[test]
    fn balancing_is_exact_powers_of_two_and_evens_out_a_heavy_link() {
        let mut a = Mat::<f64>::zeros(3, 3);
        a[(0, 1)] = 4096.0;
        a[(1, 0)] = 1.0;
        a[(1, 2)] = 1.0;
        a[(2, 1)] = 1.0;
        let s = balancing(&a);
        assert!(s.iter().all(|x| x.log2().fract() == 0.0), "{s:?}");
        let b01 = a[(0, 1)] * s[1] / s[0];
        let b10 = a[(1, 0)] * s[0] / s[1];
        assert!(b01 / b10 <= 64.0, "{b01} {b10}");
    }
}
