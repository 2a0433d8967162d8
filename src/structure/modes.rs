//! The eigenvalues `mu` of a component's `L_CC`, from which the modal theorem (docs/math.md
//! section 4a) builds one small block per eigenvalue when the component's ships are pinned
//! alike.
//!
//! They are the groups of the component's proven disks ([`super::enclosure::prove`]), the same
//! ones its certificate's mode blocks cover: one [`Eigenvalue`] per group, at the group's
//! centre, with the group's size as multiplicity and its proven radius as `error`. So every
//! eigenvalue the tool prints or uses (the delay-free decision, the exact margin, `inspect`)
//! lies in a proven enclosure, and a component whose eigenvalues cannot be enclosed has none
//! here: [`Spectrum::unproven`] says why, and the component is one whole block everywhere.
//!
//! A group of overlapping disks that may hold complex eigenvalues but reaches the real axis
//! (a nearly double real eigenvalue of a nonsymmetric `L_CC`, computed as a close pair) is
//! listed at its centre's real part with the group's size: every eigenvalue in it is within
//! `error` of that value, real or not.

use faer::Mat;
use num_complex::Complex64 as C64;

use super::eigen::EigenError;
use super::enclosure::{prove, Proven};
use super::proven::{DiskMethod, Unproven};
use crate::stop::Stop;

/// How a component's eigenvalues were obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumMethod {
    /// A single ship: its in-degree, exactly.
    Exact,
    /// `L_CC` is circulant: the Fourier formula, with its rounding proven.
    Circulant,
    /// `L_CC` is symmetric: the symmetric eigensolver, enclosed by Weyl's theorem.
    Symmetric,
    /// The balanced nonsymmetric eigensolver, enclosed by the Bauer-Fike theorem.
    General,
    /// No proven enclosure separates the eigenvalues ([`Spectrum::unproven`] says why).
    Unproven,
}

impl SpectrumMethod {
    /// A short name for output.
    pub fn as_str(self) -> &'static str {
        match self {
            SpectrumMethod::Exact => "exact",
            SpectrumMethod::Circulant => "circulant",
            SpectrumMethod::Symmetric => "symmetric",
            SpectrumMethod::General => "general",
            SpectrumMethod::Unproven => "not enclosed",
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
    /// Proven: each of the eigenvalues it stands for is within this of `value` (0 when exact).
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
    /// The root component's exact eigenvalue 0 (`L_RR 1 = 0`), left out of `eigenvalues`.
    pub translation_zero: bool,
    /// The other eigenvalues: real ones, and one entry per complex-conjugate pair (empty when
    /// `unproven`).
    pub eigenvalues: Vec<Eigenvalue>,
    /// How they were obtained.
    pub method: SpectrumMethod,
    /// Why no eigenvalue is given (no proven enclosure separates them).
    pub unproven: Option<String>,
}

impl Spectrum {
    /// Every eigenvalue of `L_CC`, repeated by multiplicity, conjugates and the translation
    /// zero included (only the translation zero when unproven).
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

/// The spectrum listed by a component's proven groups (`Err`: why there are none).
pub fn from_proven(proven: &Result<Proven, String>, root: bool) -> Spectrum {
    match proven {
        Ok(p) => Spectrum {
            translation_zero: p.translation_zero,
            eigenvalues: p
                .groups
                .iter()
                .map(|g| Eigenvalue {
                    value: if g.real || g.center.im <= g.radius {
                        C64::new(g.center.re, 0.0)
                    } else {
                        g.center
                    },
                    multiplicity: g.count,
                    error: g.radius,
                })
                .collect(),
            method: match p.method() {
                DiskMethod::Exact => SpectrumMethod::Exact,
                DiskMethod::Circulant => SpectrumMethod::Circulant,
                DiskMethod::Symmetric => SpectrumMethod::Symmetric,
                DiskMethod::General => SpectrumMethod::General,
            },
            unproven: None,
        },
        Err(why) => Spectrum {
            translation_zero: root,
            eigenvalues: Vec::new(),
            method: SpectrumMethod::Unproven,
            unproven: Some(why.clone()),
        },
    }
}

/// The proven eigenvalues of `l` (a square matrix, e.g. a component's `L_CC`; `root`: it is the
/// source component, whose translation zero is left out). An error when no proven enclosure
/// separates them ([`EigenError::NotEnclosed`]): never an unproven number.
pub fn spectrum(l: &Mat<f64>, root: bool) -> Result<Spectrum, EigenError> {
    match proven_or_reason(l, root, &Stop::never())? {
        Ok(p) => Ok(from_proven(&Ok(p), root)),
        Err(reason) => Err(EigenError::NotEnclosed {
            matrix: "a strongly connected block of the Laplacian".into(),
            size: l.nrows(),
            reason,
        }),
    }
}

/// [`prove`] with every failure but a halt turned into its reason.
pub fn proven_or_reason(
    l: &Mat<f64>,
    root: bool,
    halt: &Stop,
) -> Result<Result<Proven, String>, EigenError> {
    match prove(l, root, halt) {
        Ok(p) => Ok(Ok(p)),
        Err(Unproven::Eigen(e)) if e.is_halt() => Err(e),
        Err(Unproven::Eigen(e)) => Ok(Err(e.to_string())),
        Err(Unproven::Reason(r)) => Ok(Err(r)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    use super::super::eigen::{eig_real, eig_symmetric};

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
        // Each nonzero eigenvalue of the ring is double, and proven to within its error.
        assert!(s.eigenvalues.iter().all(|e| e.multiplicity == 2));
        assert!(s
            .eigenvalues
            .iter()
            .all(|e| e.error > 0.0 && e.error < 1e-13));
    }

    #[test]
    fn symmetric_root_leaves_out_exactly_one_zero() {
        // A path 0 - 1 - 2 - 3 with weights 1, 2, 3 (not circulant): eigenvalues of L computed
        // densely, the smallest (0) dropped, must equal the proven ones.
        let w = [1.0, 2.0, 3.0];
        let l = laplacian(4, |i, j| if i.abs_diff(j) == 1 { w[i.min(j)] } else { 0.0 });
        let s = spectrum(&l, true).unwrap();
        assert_eq!(s.method, SpectrumMethod::Symmetric);
        let mut dense = eig_symmetric(&l, "t").unwrap();
        dense.remove(0);
        let got: Vec<f64> = sorted(s.all()).iter().skip(1).map(|z| z.re).collect();
        assert_eq!(got.len(), 3);
        for (g, d) in got.iter().zip(&dense) {
            assert!((g - d).abs() < 1e-12, "{got:?} vs {dense:?}");
        }
        assert!(dense[0] > 0.1);
    }

    #[test]
    fn directed_root_keeps_the_nonzero_eigenvalues() {
        // Directed cycle 0 -> 1 -> 2 -> 0 plus a chord 0 -> 2 (not circulant).
        let l = laplacian(3, |i, j| match (i, j) {
            (1, 0) | (2, 1) | (0, 2) => 1.0,
            (2, 0) => 0.5,
            _ => 0.0,
        });
        let s = spectrum(&l, true).unwrap();
        assert_eq!(s.method, SpectrumMethod::General);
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
    fn a_defective_block_has_no_eigenvalue_and_says_why() {
        // L_CC of a chain of 4 ships each hearing the one ahead with weight 1 and the first
        // hearing upstream: lower bidiagonal with 1 on the diagonal (one Jordan block of size 4).
        // No proven enclosure separates its eigenvalue: no number, a reason.
        let l = Mat::from_fn(4, 4, |i, j| f64::from(i == j) - f64::from(i == j + 1));
        let e = spectrum(&l, false).unwrap_err();
        assert!(matches!(e, EigenError::NotEnclosed { .. }), "{e:?}");
        assert!(e.to_string().contains("defective"), "{e}");
        let s = from_proven(&proven_or_reason(&l, false, &Stop::never()).unwrap(), false);
        assert_eq!(s.method, SpectrumMethod::Unproven);
        assert!(s.eigenvalues.is_empty() && s.unproven.is_some());
    }

    /// Regression: a directed ring with chords of 1,000 ships came out with a margin 1% too
    /// large when close eigenvalues of the normal L were merged as if defective. The same ring
    /// with its ships shuffled (no longer circulant in ship order) keeps them apart.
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
        assert!(crate::structure::circulant::first_row(&l).is_none());
        let s = spectrum(&l, true).unwrap();
        assert_eq!(s.method, SpectrumMethod::General);
        let got = s.all();
        assert_eq!(got.len(), n);
        // The exact eigenvalues 3 - sum_o e^{2 pi j o k / n}: each within its proven error.
        for k in 1..n {
            let want: C64 = C64::new(3.0, 0.0)
                - [1usize, 101, 201]
                    .iter()
                    .map(|&o| C64::from_polar(1.0, 2.0 * PI * (o * k % n) as f64 / n as f64))
                    .sum::<C64>();
            let hit = s.eigenvalues.iter().any(|e| {
                (e.value - want).norm() <= e.error + 1e-13
                    || (e.value.conj() - want).norm() <= e.error + 1e-13
            });
            assert!(hit, "eigenvalue {want} in no proven enclosure");
        }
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
