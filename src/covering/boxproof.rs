//! The proof that `G(omega, z) = j omega I - E - z F` is nonsingular on one box: every
//! `omega` within `d_omega` of `omega_c`, every `z` with `|z| <= 1` within `rho` of a centre
//! `z_c`, and every member `(E, F)` of a [`Family`] (docs/math.md section 5b).
//!
//! With `G_hat` the binary64 matrix formed at the centre, `G0 = j omega_c I - E0 - z_c F0` its
//! exact value, and `X` any approximate inverse of `G_hat` (floating point, [`super::inverse`]),
//!
//! ```text
//! I - X G = (I - X G_hat) + X (G_hat - G0) - j (omega - omega_c) X + (z - z_c) X F0
//!           + sum_i p_i X (E_i + z F_i) + X (D_E + z D_F)
//! |I - X G|_2 <= |I - X G_hat|_F + |X|_F (eps_G + d_omega + slack_e + slack_f)
//!                + rho |X F0|_F + radius sqrt(sum_i (|X E_i|_F + |X F_i|_F)^2)
//! ```
//!
//! (`|z| <= 1`; Cauchy-Schwarz for the parameter sum). If the right-hand side is below 1,
//! `X G` is nonsingular, so `G` is, everywhere in the box. Every term is bounded above in
//! binary64 (module [`super::round`]):
//!
//! - `eps_G`: each entry of `G_hat` is `fl(-e - fl(re(z_c) f))` and `fl(delta omega_c -
//!   fl(im(z_c) f))`, two roundings each, so `|G_hat - G0|_ij <= u (|p| + |re| + |q| + |im|)`
//!   with `p, q` the rounded products;
//! - the residual `R_hat = fl(I - X G_hat)`: each real and imaginary part of an entry is a dot
//!   product of at most `2 m + 1` terms (`m` the nonzeros of a column of `G_hat`), so it errs by
//!   at most `gamma_{2m+1} (delta_ij + sum_k |x_ik| |g_kj|)` (`|a_re b_re| + |a_im b_im| <= |a| |b|`),
//!   and `|R_hat - (I - X G_hat)|_F <= sqrt(2) gamma_{2m+1} (sqrt(N) + |X|_F |G_hat|_F)`;
//! - `|X F0|_F` (and `|X E_i|_F`, `|X F_i|_F`): the computed product plus
//!   `sqrt(2) gamma_m |X|_F |F0|_F` by the same argument.
//!
//! Floating point only chooses `X`; a poor `X` makes the bound large, never wrong. The products
//! use the sparsity of E and F (zeros contribute exact zeros), so a sparse fleet's residual
//! costs `N nnz(G)`, and the inverse `N^3`, per box.

use num_complex::Complex64 as C64;

use super::family::Family;
use super::inverse::{invert_in_place, SplitMatrix};
use super::round::{
    add_up, fro_from_sum, fro_up, gamma, inflate, mul_up, sqrt_up, sum_up, TINY, U,
};

/// A sparse matrix by columns: column j is its list of `(row, value)` nonzeros.
type Columns = Vec<Vec<(usize, f64)>>;

fn columns(m: &faer::Mat<f64>) -> Columns {
    (0..m.ncols())
        .map(|j| {
            (0..m.nrows())
                .filter(|&i| m[(i, j)] != 0.0)
                .map(|i| (i, m[(i, j)]))
                .collect()
        })
        .collect()
}

fn fro_of(m: &faer::Mat<f64>) -> f64 {
    fro_up((0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])))
}

/// A sparse factor with what its product bound needs.
struct Factor {
    cols: Columns,
    /// Upper bound of its Frobenius norm.
    fro: f64,
    /// `sqrt(2) gamma_m`, `m` the largest number of nonzeros in a column.
    rounding: f64,
}

impl Factor {
    fn of(m: &faer::Mat<f64>) -> Factor {
        let cols = columns(m);
        let terms = cols.iter().map(Vec::len).max().unwrap_or(0);
        Factor {
            cols,
            fro: fro_of(m),
            rounding: mul_up(sqrt_2_up(), gamma(terms.max(1))),
        }
    }

    /// An upper bound of `|X A|_F` for the `n x n` matrix `x` (Frobenius bound `x_fro`).
    fn product_bound(&self, x: &SplitMatrix, n: usize, x_fro: f64) -> f64 {
        let mut s = 0.0f64;
        for col in &self.cols {
            if col.is_empty() {
                continue;
            }
            for i in 0..n {
                let (xr, xi) = (&x.re[i * n..i * n + n], &x.im[i * n..i * n + n]);
                let (mut re, mut im) = (0.0f64, 0.0f64);
                for &(k, v) in col {
                    re += xr[k] * v;
                    im += xi[k] * v;
                }
                s += re * re + im * im;
            }
        }
        add_up(
            fro_from_sum(s, 2 * n * n),
            mul_up(self.rounding, mul_up(x_fro, self.fro)),
        )
    }
}

/// `sqrt(2)` rounded up (`fl(sqrt 2)` is already above it; the successor is certainly).
fn sqrt_2_up() -> f64 {
    std::f64::consts::SQRT_2.next_up()
}

/// A family prepared for box proofs: sparse patterns and norms computed once.
pub struct Prepared {
    n: usize,
    /// Column j of `G`'s pattern: `(row, e, f)` for every row where E or F is nonzero, and the
    /// diagonal.
    g_cols: Vec<Vec<(usize, f64, f64)>>,
    /// `sqrt(2) gamma_{2m+1}`, `m` the longest column of the pattern.
    residual_rounding: f64,
    f0: Factor,
    directions: Vec<(Factor, Factor)>,
    radius: f64,
    slack: f64,
    sqrt_n: f64,
}

impl Prepared {
    /// Prepares a validated family.
    pub fn new(fam: &Family) -> Prepared {
        let n = fam.dim();
        let g_cols: Vec<Vec<(usize, f64, f64)>> = (0..n)
            .map(|j| {
                (0..n)
                    .filter(|&i| i == j || fam.e[(i, j)] != 0.0 || fam.f[(i, j)] != 0.0)
                    .map(|i| (i, fam.e[(i, j)], fam.f[(i, j)]))
                    .collect()
            })
            .collect();
        let m = g_cols.iter().map(Vec::len).max().unwrap_or(0);
        Prepared {
            n,
            g_cols,
            residual_rounding: mul_up(sqrt_2_up(), gamma(2 * m + 1)),
            f0: Factor::of(&fam.f),
            directions: fam
                .directions
                .iter()
                .map(|d| (Factor::of(&d.e), Factor::of(&d.f)))
                .collect(),
            radius: fam.radius,
            slack: add_up(fam.slack_e, fam.slack_f),
            sqrt_n: sqrt_up(n as f64),
        }
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.n
    }
}

/// Scratch space of one thread.
pub struct Workspace {
    g: SplitMatrix,
    x: SplitMatrix,
    swaps: Vec<usize>,
    row: Vec<f64>,
}

impl Workspace {
    /// Space for `n x n` systems.
    pub fn new(n: usize) -> Workspace {
        Workspace {
            g: SplitMatrix::zeros(n),
            x: SplitMatrix::zeros(n),
            swaps: vec![0; n],
            row: vec![0.0; 2 * n],
        }
    }
}

/// The set of `z` a box needs: `|z - center| <= radius` (and `|z| <= 1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZBall {
    /// Centre.
    pub center: C64,
    /// Radius, a rigorous bound.
    pub radius: f64,
}

/// What a box proof found: `bound >= |I - X G|_2` over the box (proven iff `bound < 1`), and
/// the norms the split choice weighs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxBound {
    /// Upper bound of `|I - X G|_2` over the box (infinite when `X` could not be formed).
    pub bound: f64,
    /// Upper bound of `|X|_F` (the weight of the frequency half-width).
    pub x_norm: f64,
    /// Upper bound of `|X F0|_F` (the weight of the radius in z).
    pub xf_norm: f64,
    /// The part of `bound` that does not shrink with the box: the family's parameter and slack
    /// terms (without the residual when the bound was cut short). At 1 or above, no box around
    /// this centre can be proven by halving alone.
    pub fixed: f64,
}

impl BoxBound {
    const FAILED: BoxBound = BoxBound {
        bound: f64::INFINITY,
        x_norm: f64::INFINITY,
        xf_norm: f64::INFINITY,
        fixed: f64::INFINITY,
    };

    /// The box is proven: `G` is nonsingular on it.
    pub fn proven(&self) -> bool {
        self.bound < 1.0
    }
}

/// Forms `G_hat` at `(omega_c, z_c)` into `w.g`; returns upper bounds of `|G_hat|_F` and of
/// `|G_hat - G0|_F`.
fn form_center(p: &Prepared, w: &mut Workspace, omega_c: f64, zc: C64) -> (f64, f64) {
    let n = p.n;
    w.g.re.iter_mut().for_each(|v| *v = 0.0);
    w.g.im.iter_mut().for_each(|v| *v = 0.0);
    let (mut g_sum, mut eps_sum, mut count) = (0.0f64, 0.0f64, 0usize);
    for (j, col) in p.g_cols.iter().enumerate() {
        for &(i, e, f) in col {
            let pr = zc.re * f;
            let pi = zc.im * f;
            let re = -e - pr;
            let im = if i == j { omega_c - pi } else { -pi };
            w.g.re[i * n + j] = re;
            w.g.im[i * n + j] = im;
            g_sum += re * re + im * im;
            let err = pr.abs() + re.abs() + pi.abs() + im.abs();
            eps_sum += err * err;
            count += 1;
        }
    }
    let g_norm = fro_from_sum(g_sum, 2 * count);
    // Each sum of four magnitudes carries at most 3 roundings below its exact value.
    let eps = add_up(mul_up(U, inflate(fro_from_sum(eps_sum, count), 3)), TINY);
    (g_norm, eps)
}

/// An upper bound of `|fl(I - X G_hat)|_F` (the computed residual, before its rounding bound).
fn residual_norm(p: &Prepared, w: &Workspace) -> f64 {
    let n = p.n;
    let mut s = 0.0f64;
    for (j, col) in p.g_cols.iter().enumerate() {
        for i in 0..n {
            let (xr, xi) = (&w.x.re[i * n..i * n + n], &w.x.im[i * n..i * n + n]);
            let (mut re, mut im) = (f64::from(i == j), 0.0f64);
            for &(k, _, _) in col {
                let (gr, gi) = (w.g.re[k * n + j], w.g.im[k * n + j]);
                re -= xr[k] * gr;
                re += xi[k] * gi;
                im -= xr[k] * gi;
                im -= xi[k] * gr;
            }
            s += re * re + im * im;
        }
    }
    fro_from_sum(s, 2 * n * n)
}

/// Proves (or fails to prove) that every `G(omega, z)` of the family with
/// `|omega - omega_c| <= d_omega` and `z` in `z` is nonsingular (module documentation).
pub fn prove_box(
    p: &Prepared,
    w: &mut Workspace,
    omega_c: f64,
    d_omega: f64,
    z: ZBall,
) -> BoxBound {
    let n = p.n;
    let (g_norm, eps_g) = form_center(p, w, omega_c, z.center);
    w.x.re.copy_from_slice(&w.g.re);
    w.x.im.copy_from_slice(&w.g.im);
    if !invert_in_place(&mut w.x, n, &mut w.swaps, &mut w.row) {
        return BoxBound::FAILED;
    }
    let x_norm = fro_up(w.x.re.iter().chain(&w.x.im).copied());
    if !x_norm.is_finite() {
        return BoxBound::FAILED;
    }
    let xf_norm = p.f0.product_bound(&w.x, n, x_norm);
    let mut dirs = 0.0f64;
    for (de, df) in &p.directions {
        let a = add_up(
            de.product_bound(&w.x, n, x_norm),
            df.product_bound(&w.x, n, x_norm),
        );
        dirs = add_up(dirs, mul_up(a, a));
    }
    let dir_term = mul_up(p.radius, sqrt_up(sum_up(dirs, p.directions.len() + 1)));
    let fixed = add_up(mul_up(x_norm, add_up(eps_g, p.slack)), dir_term);
    let variation = add_up(
        add_up(mul_up(x_norm, d_omega), mul_up(z.radius, xf_norm)),
        fixed,
    );
    let out = |bound: f64, fixed: f64| BoxBound {
        bound,
        x_norm,
        xf_norm,
        fixed,
    };
    if variation.is_nan() || variation >= 1.0 {
        return out(variation, fixed);
    }
    let r_norm = residual_norm(p, w);
    let r_rounding = add_up(
        mul_up(
            p.residual_rounding,
            add_up(p.sqrt_n, mul_up(x_norm, g_norm)),
        ),
        TINY,
    );
    let residual = add_up(r_norm, r_rounding);
    out(add_up(residual, variation), add_up(residual, fixed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    fn ball(center: C64, radius: f64) -> ZBall {
        ZBall { center, radius }
    }

    /// x' = -a x(t - tau): G = j omega + a z, singular exactly at omega = a, z = -j (the
    /// crossing e^{-j a tau*} = -j, a tau* = pi / 2). A box around it cannot be proven, boxes
    /// away from it can, and the bound grows with the box.
    #[test]
    fn a_scalar_box_is_proven_exactly_away_from_the_crossing() {
        let a = 2.0;
        let fam = Family::single(&Mat::zeros(1, 1), &Mat::from_fn(1, 1, |_, _| -a));
        let p = Prepared::new(&fam);
        let mut w = Workspace::new(1);
        let at = |wc: f64, dw: f64, z: ZBall| prove_box(&p, &mut { Workspace::new(1) }, wc, dw, z);
        // |G| = |j omega + a z| >= a - omega for omega < a: sigma = 1 at omega = 1, z = 1... here
        // G(1, 1) = 2 + j, |G| = sqrt(5).
        let b = prove_box(&p, &mut w, 1.0, 0.1, ball(C64::new(1.0, 0.0), 0.1));
        assert!(b.proven(), "{b:?}");
        // sigma_min(G_c) = sqrt(5) = 2.236; the variation 0.1 + 2 * 0.1 = 0.3 is small:
        // |I - X G| <= 0.3 / 2.236 = 0.134 up to rounding.
        assert!((0.134..0.135).contains(&b.bound), "{b:?}");
        assert!(!at(a, 1e-3, ball(C64::new(0.0, -1.0), 1e-3)).proven());
        // Large enough to contain the crossing: refused whatever X is.
        assert!(!at(1.9, 0.2, ball(C64::new(0.0, -1.0), 0.05)).proven());
        // The disk |z| <= 1 at a frequency above 2a: proven for every delay at once.
        assert!(at(5.0, 0.5, ball(C64::new(0.0, 0.0), 1.0)).proven());
    }

    #[test]
    fn a_singular_centre_or_a_non_finite_box_fails() {
        let fam = Family::single(&Mat::zeros(1, 1), &Mat::from_fn(1, 1, |_, _| -1.0));
        let p = Prepared::new(&fam);
        let mut w = Workspace::new(1);
        // G(1, -j) = j - j = 0.
        let b = prove_box(&p, &mut w, 1.0, 0.0, ball(C64::new(0.0, -1.0), 0.0));
        assert_eq!(b, BoxBound::FAILED);
        for bad in [f64::NAN, f64::INFINITY] {
            assert!(!prove_box(&p, &mut w, bad, 0.0, ball(C64::new(1.0, 0.0), 0.0)).proven());
            assert!(!prove_box(&p, &mut w, 0.5, bad, ball(C64::new(1.0, 0.0), 0.0)).proven());
            assert!(!prove_box(&p, &mut w, 0.5, 0.0, ball(C64::new(1.0, 0.0), bad)).proven());
        }
    }
}
