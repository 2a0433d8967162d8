//! The eigenvalues `mu` of a component's `L_CC`, from which the modal theorem (docs/math.md
//! section 4a) builds one small block per eigenvalue when the component's ships are pinned
//! alike.
//!
//! How they are computed, cheapest exact way first:
//! - one ship: `mu` is its in-degree, the `1 x 1` `L_CC` itself (exact);
//! - `L_CC` circulant in the ship order (rings with chords at fixed offsets): a circulant is
//!   normal and diagonalised by the Fourier basis, `mu_k = sum_m c_m e^{2 pi j m k / n}` with
//!   `c` its first row (Davis, *Circulant Matrices*, 1979, thm. 3.2.2): a few terms per
//!   eigenvalue, accurate to a few ulps;
//! - `L_CC` symmetric (undirected links): the symmetric solver, whose eigenvalues are perfectly
//!   conditioned (Weyl: every computed eigenvalue is within about `n eps |L_CC|_2` of one);
//! - otherwise the dense nonsymmetric solver, with computed eigenvalues grouped into clusters
//!   whose means are taken ([`super::eigen::cluster`]): defective eigenvalues (chains) are then
//!   as accurate as simple ones.
//!
//! The root component's `L_RR` is singular (`L_RR 1 = 0`, the translation of the formation).
//! Its zero is not computed but removed exactly before the solve, as the reduced coordinates of
//! docs/math.md section 3 do: symmetric `L_RR` is compressed by the Householder reflection `H`
//! that maps `1 / sqrt(n)` to `e_1` (`H L_RR H = diag(0, L')` in exact arithmetic, `L'`
//! symmetric with the other eigenvalues); otherwise the eigenvalues of `L_r = S L_RR[:, 2..n]`
//! (`S = [-1, I]`) are exactly the nonzero eigenvalues of `L_RR`. A circulant's zero is its
//! `k = 0` term.
//!
//! The `error` of each eigenvalue is a floating-point estimate of its accuracy (0 when exact),
//! not a rigorous enclosure; the enclosures a proof rests on are
//! [`super::enclosure`] (docs/math.md section 4a, "Verifying a decomposed certificate").

use std::f64::consts::PI;

use faer::Mat;
use num_complex::Complex64 as C64;

use super::eigen::{
    cluster, cluster_radius, eig_real, eig_symmetric, is_symmetric, norm_bound, EigenError,
};

/// How a component's eigenvalues were obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumMethod {
    /// A single ship: its in-degree, exactly.
    Exact,
    /// `L_CC` is circulant: the Fourier formula.
    Circulant,
    /// `L_CC` is symmetric: the symmetric eigensolver.
    Symmetric,
    /// The dense nonsymmetric eigensolver, clustered.
    General,
}

impl SpectrumMethod {
    /// A short name for output.
    pub fn as_str(self) -> &'static str {
        match self {
            SpectrumMethod::Exact => "exact",
            SpectrumMethod::Circulant => "circulant",
            SpectrumMethod::Symmetric => "symmetric",
            SpectrumMethod::General => "general",
        }
    }
}

/// One eigenvalue of `L_CC` with its algebraic multiplicity. A complex eigenvalue stands for
/// its conjugate pair: `value` is the member with positive imaginary part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eigenvalue {
    /// The eigenvalue (for a pair, the member with `im > 0`).
    pub value: C64,
    /// How many times it (and, for a pair, its conjugate) occurs.
    pub multiplicity: usize,
    /// Floating-point estimate of `|mu - value|` (0 when exact); not a rigorous bound.
    pub error: f64,
}

impl Eigenvalue {
    /// True for a real eigenvalue.
    pub fn is_real(&self) -> bool {
        self.value.im == 0.0
    }
}

/// The eigenvalues of one component's `L_CC`.
#[derive(Clone, Debug)]
pub struct Spectrum {
    /// The root component's exact eigenvalue 0 (`L_RR 1 = 0`), removed before the solve.
    pub translation_zero: bool,
    /// The other eigenvalues: real ones, and one entry per complex-conjugate pair.
    pub eigenvalues: Vec<Eigenvalue>,
    /// How they were obtained.
    pub method: SpectrumMethod,
}

impl Spectrum {
    /// Every eigenvalue of `L_CC`, repeated by multiplicity, conjugates and the translation
    /// zero included.
    pub fn all(&self) -> Vec<C64> {
        let mut out = Vec::new();
        if self.translation_zero {
            out.push(C64::new(0.0, 0.0));
        }
        for e in &self.eigenvalues {
            for _ in 0..e.multiplicity {
                out.push(e.value);
                if !e.is_real() {
                    out.push(e.value.conj());
                }
            }
        }
        out
    }
}

/// The eigenvalues of `l` (a component's `L_CC`; `root`: the source component, whose exact zero
/// is removed first).
pub fn spectrum(l: &Mat<f64>, root: bool) -> Result<Spectrum, EigenError> {
    let n = l.nrows();
    if n == 1 {
        let eigenvalues = if root {
            Vec::new()
        } else {
            vec![Eigenvalue {
                value: C64::new(l[(0, 0)], 0.0),
                multiplicity: 1,
                error: 0.0,
            }]
        };
        return Ok(Spectrum {
            translation_zero: root,
            eigenvalues,
            method: SpectrumMethod::Exact,
        });
    }
    let scale = norm_bound(l).max(f64::MIN_POSITIVE);
    if let Some(values) = circulant_eigenvalues(l, root) {
        return Ok(Spectrum {
            translation_zero: root,
            eigenvalues: group(&values, scale, n, true),
            method: SpectrumMethod::Circulant,
        });
    }
    if is_symmetric(l) {
        let m = if root {
            deflate_symmetric(l)
        } else {
            l.clone()
        };
        let values: Vec<C64> = eig_symmetric(&m, "a strongly connected block of the Laplacian")?
            .into_iter()
            .map(|x| C64::new(x, 0.0))
            .collect();
        return Ok(Spectrum {
            translation_zero: root,
            eigenvalues: group(&values, scale, n, true),
            method: SpectrumMethod::Symmetric,
        });
    }
    let m = if root {
        Mat::from_fn(n - 1, n - 1, |i, j| l[(i + 1, j + 1)] - l[(0, j + 1)])
    } else {
        l.clone()
    };
    let values = eig_real(&m, "a strongly connected block of the Laplacian")?;
    // A normal L_CC (e.g. a circulant with its ships out of ring order) has perfectly
    // conditioned eigenvalues: merging close ones as if they were defective would only move them.
    let normal = is_normal(l);
    Ok(Spectrum {
        translation_zero: root,
        eigenvalues: group(&values, scale, n, normal),
        method: SpectrumMethod::General,
    })
}

/// Whether `l` is normal to rounding, `|l l^T - l^T l|_F <= 1e3 eps |l|_F^2`, computed on the
/// nonzeros only (`O(n d^2)` for `d` nonzeros per row). A normal matrix's eigenvalues are
/// perfectly conditioned; a non-normal one's may be defective (a chain's Jordan block).
fn is_normal(l: &Mat<f64>) -> bool {
    let n = l.nrows();
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    let mut fro2 = 0.0;
    for i in 0..n {
        for j in 0..n {
            let x = l[(i, j)];
            if x != 0.0 {
                rows[i].push((j, x));
                cols[j].push((i, x));
                fro2 += x * x;
            }
        }
    }
    let mut acc = vec![0.0f64; n];
    let mut touched: Vec<usize> = Vec::new();
    let mut commutator = 0.0;
    for i in 0..n {
        // Row i of l l^T minus row i of l^T l.
        for &(k, a) in &rows[i] {
            for &(j, b) in &cols[k] {
                if acc[j] == 0.0 {
                    touched.push(j);
                }
                acc[j] += a * b;
            }
        }
        for &(k, a) in &cols[i] {
            for &(j, b) in &rows[k] {
                if acc[j] == 0.0 {
                    touched.push(j);
                }
                acc[j] -= a * b;
            }
        }
        for &j in &touched {
            commutator += acc[j] * acc[j];
            acc[j] = 0.0;
        }
        touched.clear();
    }
    commutator.sqrt() <= 1e3 * super::eigen::EPS * fro2
}

/// Clusters computed eigenvalues (of a real matrix: conjugate pairs come together) into
/// distinct real eigenvalues and one entry per complex pair.
fn group(values: &[C64], scale: f64, n: usize, normal: bool) -> Vec<Eigenvalue> {
    let mut out = Vec::new();
    for c in cluster(values, scale, normal) {
        let error = c.radius.max(cluster_radius(1, n, scale, normal));
        if c.mean.im.abs() <= error {
            out.push(Eigenvalue {
                value: C64::new(c.mean.re, 0.0),
                multiplicity: c.count,
                error,
            });
        } else if c.mean.im > 0.0 {
            out.push(Eigenvalue {
                value: c.mean,
                multiplicity: c.count,
                error,
            });
        }
    }
    out.sort_by(|a, b| {
        a.value
            .re
            .total_cmp(&b.value.re)
            .then(a.value.im.total_cmp(&b.value.im))
    });
    out
}

/// `H L H` without its first row and column, `H` the Householder reflection mapping
/// `1 / sqrt(n)` to `e_1`: for a symmetric `L` with `L 1 = 0` its eigenvalues are those of `L`
/// without one zero. `H L H = L - beta (v w^T + w v^T) + beta^2 (v^T w) v v^T` with
/// `v = 1 / sqrt(n) - e_1`, `w = L v`, `beta = 2 / v^T v`: `O(n^2)`.
fn deflate_symmetric(l: &Mat<f64>) -> Mat<f64> {
    let n = l.nrows();
    let u = 1.0 / (n as f64).sqrt();
    let v: Vec<f64> = (0..n).map(|i| if i == 0 { u - 1.0 } else { u }).collect();
    let vv: f64 = v.iter().map(|x| x * x).sum();
    let beta = 2.0 / vv;
    let w: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| l[(i, j)] * v[j]).sum())
        .collect();
    let vw: f64 = v.iter().zip(&w).map(|(a, b)| a * b).sum();
    Mat::from_fn(n - 1, n - 1, |a, b| {
        let (i, j) = (a + 1, b + 1);
        l[(i, j)] - beta * (v[i] * w[j] + w[i] * v[j]) + beta * beta * vw * v[i] * v[j]
    })
}

/// The eigenvalues of `l` when it is circulant (`l[i][j]` depends only on `(j - i) mod n`),
/// without the `k = 0` one when `root` (it is `sum_m c_m = 0` for a Laplacian); `None` otherwise.
fn circulant_eigenvalues(l: &Mat<f64>, root: bool) -> Option<Vec<C64>> {
    let n = l.nrows();
    for i in 1..n {
        for j in 0..n {
            if l[(i, j)] != l[(0, (j + n - i) % n)] {
                return None;
            }
        }
    }
    let terms: Vec<(usize, f64)> = (0..n)
        .filter(|&m| l[(0, m)] != 0.0)
        .map(|m| (m, l[(0, m)]))
        .collect();
    let first = usize::from(root);
    Some(
        (first..n)
            .map(|k| {
                terms.iter().fold(C64::new(0.0, 0.0), |acc, &(m, c)| {
                    // m k mod n keeps the angle in [0, 2 pi) for accuracy.
                    let angle = 2.0 * PI * ((m * k) % n) as f64 / n as f64;
                    acc + C64::from_polar(c, angle)
                })
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn laplacian(n: usize, edge: impl Fn(usize, usize) -> f64) -> Mat<f64> {
        let a = Mat::from_fn(n, n, |i, j| if i == j { 0.0 } else { edge(i, j) });
        crate::model::graph::laplacian(&a)
    }

    fn sorted(mut v: Vec<C64>) -> Vec<C64> {
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    }

    #[test]
    fn undirected_ring_matches_two_minus_two_cos() {
        let n = 9;
        let l = laplacian(n, |i, j| {
            if (i + 1) % n == j || (j + 1) % n == i {
                1.0
            } else {
                0.0
            }
        });
        let s = spectrum(&l, true).unwrap();
        assert_eq!(s.method, SpectrumMethod::Circulant);
        let want = sorted(
            (0..n)
                .map(|k| C64::new(2.0 - 2.0 * (2.0 * PI * k as f64 / n as f64).cos(), 0.0))
                .collect(),
        );
        let got = sorted(s.all());
        assert_eq!(got.len(), n);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).norm() < 1e-13, "{got:?}");
        }
        // Each nonzero eigenvalue of the ring is double.
        assert!(s.eigenvalues.iter().all(|e| e.multiplicity == 2));
    }

    #[test]
    fn symmetric_root_deflation_removes_exactly_one_zero() {
        // A path 0 - 1 - 2 - 3 with weights 1, 2, 3 (not circulant): eigenvalues of L computed
        // densely, the smallest (0) dropped, must equal the deflated ones.
        let w = [1.0, 2.0, 3.0];
        let l = laplacian(4, |i, j| if i.abs_diff(j) == 1 { w[i.min(j)] } else { 0.0 });
        let s = spectrum(&l, true).unwrap();
        assert_eq!(s.method, SpectrumMethod::Symmetric);
        let mut dense = eig_symmetric(&l, "t").unwrap();
        dense.remove(0);
        let got: Vec<f64> = sorted(s.all()).iter().skip(1).map(|z| z.re).collect();
        for (g, d) in got.iter().zip(&dense) {
            assert!((g - d).abs() < 1e-13 * 10.0, "{got:?} vs {dense:?}");
        }
        assert!(dense[0] > 0.1);
    }

    #[test]
    fn directed_root_uses_the_reduced_laplacian() {
        // Directed cycle 0 -> 1 -> 2 -> 0 plus a chord 0 -> 2 (not circulant): the reduced
        // Laplacian's eigenvalues are the nonzero ones of L.
        let l = laplacian(3, |i, j| match (i, j) {
            (1, 0) | (2, 1) | (0, 2) => 1.0,
            (2, 0) => 0.5,
            _ => 0.0,
        });
        let s = spectrum(&l, true).unwrap();
        assert_eq!(s.method, SpectrumMethod::General);
        // Char. polynomial of L is s (s^2 - tr s + m2): compare power sums of the nonzero ones.
        let ev = eig_real(&l, "t").unwrap();
        let nonzero: Vec<C64> = ev.into_iter().filter(|z| z.norm() > 1e-9).collect();
        let all = s.all();
        let got: Vec<C64> = all.iter().copied().filter(|z| z.norm() > 0.0).collect();
        for p in 1..=2 {
            let a: C64 = nonzero.iter().map(|z| z.powi(p)).sum();
            let b: C64 = got.iter().map(|z| z.powi(p)).sum();
            assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn defective_chain_block_is_one_eigenvalue_of_multiplicity_four() {
        // L_CC of a non-root chain of 4 ships each hearing the one ahead with weight 1 and the
        // first hearing upstream: lower bidiagonal with 1 on the diagonal (one Jordan block).
        let l = Mat::from_fn(4, 4, |i, j| {
            if i == j {
                1.0
            } else if i == j + 1 {
                -1.0
            } else {
                0.0
            }
        });
        let s = spectrum(&l, false).unwrap();
        assert_eq!(s.eigenvalues.len(), 1, "{:?}", s.eigenvalues);
        assert_eq!(s.eigenvalues[0].multiplicity, 4);
        assert!((s.eigenvalues[0].value - C64::new(1.0, 0.0)).norm() < 1e-12);
    }

    /// Regression: a directed ring with chords of 1,000 ships came out with a margin 1% too
    /// large (0.39351 s instead of 0.38961 s, checked by an independent brute-force scan of
    /// the 999 modes): the dense eigenvalues of the normal L were merged into clusters as if
    /// defective. The same ring with its ships shuffled (no longer circulant in ship order) must
    /// keep its eigenvalues apart.
    #[test]
    fn a_shuffled_ring_keeps_its_close_eigenvalues_apart() {
        let n = 300;
        let mut perm: Vec<usize> = (0..n).collect();
        let mut rng = crate::model::generators::SplitMix64::new(11);
        for i in (1..n).rev() {
            perm.swap(i, rng.below(i + 1));
        }
        let l = laplacian(n, |i, j| {
            let (a, b) = (perm[i], perm[j]);
            f64::from(b == (a + 1) % n || b == (a + 101) % n || b == (a + 201) % n)
        });
        assert!(circulant_eigenvalues(&l, true).is_none());
        let s = spectrum(&l, true).unwrap();
        assert_eq!(s.method, SpectrumMethod::General);
        let got = s.all();
        assert_eq!(got.len(), n);
        // The exact eigenvalues 3 - sum_o e^{2 pi j o k / n}: each computed one is within 1e-9.
        for k in 1..n {
            let want: C64 = C64::new(3.0, 0.0)
                - [1usize, 101, 201]
                    .iter()
                    .map(|&o| C64::from_polar(1.0, 2.0 * PI * (o * k % n) as f64 / n as f64))
                    .sum::<C64>();
            let d = got
                .iter()
                .map(|z| (z - want).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-9, "eigenvalue {want} missed by {d}");
        }
        assert!(is_normal(&l));
        // A chain block is far from normal.
        let chain = Mat::from_fn(4, 4, |i, j| f64::from(i == j) - f64::from(i == j + 1));
        assert!(!is_normal(&chain));
    }

    #[test]
    fn directed_circulant_gives_conjugate_pairs_by_the_fourier_formula() {
        // Each ship hears the one ahead and the one 3 ahead.
        let n = 7;
        let l = laplacian(n, |i, j| {
            if j == (i + 1) % n || j == (i + 3) % n {
                1.0
            } else {
                0.0
            }
        });
        let s = spectrum(&l, true).unwrap();
        assert_eq!(s.method, SpectrumMethod::Circulant);
        let dense = sorted(eig_real(&l, "t").unwrap());
        let got = sorted(s.all());
        for (g, d) in got.iter().zip(&dense) {
            assert!((g - d).norm() < 1e-12, "{got:?} vs {dense:?}");
        }
    }
}
