//! Rigorous enclosures of the eigenvalues of a component's `L_CC`: disks in the complex plane
//! that together contain every eigenvalue, so that a mode certificate proven for every `mu` in
//! its disk ([`crate::proof::mode_disk`]) certifies the component without trusting a floating-point
//! eigenvalue or eigenvector (docs/math.md section 4a, "Verifying a decomposed certificate").
//!
//! A floating-point eigendecomposition `A V ~ V D` only *proposes* centres; the radii are
//! proven from the residual `R = A V - V D`, bounded above with the standard a-priori rounding
//! bounds of floating-point dot products (`|fl(x.y) - x.y| <= gamma_k |x|.|y|`,
//! `gamma_k = k u / (1 - k u)`, u = 2^-53; Higham, *Accuracy and Stability of Numerical
//! Algorithms*, 2nd ed., section 3.1), every bound rounded up:
//!
//! - **single ship**: `L_CC` is the in-degree, exactly; radius 0.
//! - **symmetric `L_CC`** (undirected links): with `delta >= |V^T V - I|_2` (< 1) and the polar
//!   factor `Q` of `V = Q H`, `Q^T A Q = D + X` with `X` symmetric and
//!   `|X|_2 <= eps = (2 |D|_2 delta + |R|_2) / (1 - delta)`; Weyl's theorem then puts the i-th
//!   smallest eigenvalue of `A` within `eps` of the i-th smallest `d` (so every eigenvalue has
//!   its own interval, multiplicities included).
//! - **any other `L_CC`**: with `W ~ V^-1` and `eta >= |I - W V|_2 < 1`,
//!   `|V^-1|_2 <= |W|_2 / (1 - eta)`, and `V^-1 A V = D + V^-1 R`: by the Bauer-Fike theorem
//!   every eigenvalue lies within `rho = |V^-1|_2 |R|_2` of some `d_i`; by continuity (the
//!   eigenvalues of `D + t V^-1 R`, t in [0, 1]) a connected component of the union of disks that
//!   holds k disks holds exactly k eigenvalues, so an isolated disk with a real centre holds one
//!   real eigenvalue (the spectrum of a real matrix is symmetric about the real axis).
//! - A defective or badly conditioned `L_CC` fails the test `eta < 1` (or gives huge disks):
//!   [`Enclosure::Whole`], and the component is certified as one block of its own size.
//!
//! The root component's eigenvalue 0 (the translation of the whole formation, `L_RR 1 = 0`
//! checked exactly) is not a mode: its disk must be isolated and hold exactly that eigenvalue,
//! and is then left out.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use num_complex::Complex64 as C64;

use super::components::Component;
use crate::exact::dyadic::Dyadic;

/// A disk `|mu - center| <= radius` holding `count` eigenvalues of `L_CC` (for a complex pair:
/// the upper member; the block of a pair covers its conjugate too).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    /// Centre.
    pub center: C64,
    /// Radius, a rigorous upper bound (0: the centre is the eigenvalue, exactly).
    pub radius: f64,
    /// Eigenvalues inside, with multiplicity.
    pub count: usize,
    /// Every eigenvalue inside is real (a 2-state mode block suffices); otherwise the 4-state
    /// block of a complex pair covers the disk.
    pub real: bool,
}

/// How a component's spectrum is enclosed.
#[derive(Clone, Debug, PartialEq)]
pub enum Enclosure {
    /// Disks covering every eigenvalue (the root's translation zero excluded).
    Disks(Vec<Disk>),
    /// No separate enclosure: certify the component as one block; `reason` says why.
    Whole {
        /// Why, in words.
        reason: String,
    },
}

/// The proven per-eigenvalue disks of a matrix (before clustering): every eigenvalue lies in
/// the union; for a symmetric matrix the i-th smallest eigenvalue lies in the i-th disk.
#[derive(Clone, Debug, PartialEq)]
pub struct EigenDisks {
    /// One centre per computed eigenvalue.
    pub centers: Vec<C64>,
    /// One radius for all (proven).
    pub radius: f64,
    /// The matrix is symmetric (every eigenvalue real; sorted pairing holds).
    pub symmetric: bool,
}

/// Unit roundoff of binary64.
const U: f64 = f64::EPSILON / 2.0;

/// `gamma_k = k u / (1 - k u)`, rounded up.
fn gamma(k: usize) -> f64 {
    let ku = (k as f64 * U).next_up();
    (ku / (1.0 - ku)).next_up().next_up()
}

/// An upper bound of `sqrt(sum x_i^2)` computed in floating point.
fn fro_up(values: impl Iterator<Item = f64>) -> f64 {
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

fn add_up(a: f64, b: f64) -> f64 {
    (a + b).next_up()
}

fn mul_up(a: f64, b: f64) -> f64 {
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

/// Proven disks of a symmetric matrix (Weyl's theorem with a non-orthonormal basis).
fn symmetric_disks(a: &Mat<f64>) -> Result<EigenDisks, String> {
    let n = a.nrows();
    let eig = a
        .as_ref()
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| "the symmetric eigensolver did not converge".to_string())?;
    let v = eig.U().to_owned();
    let d: Vec<f64> = (0..n).map(|i| eig.S()[i]).collect();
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
        return Err(format!(
            "the computed eigenvectors are not orthonormal enough (|V^T V - I| <= {delta:.1e})"
        ));
    }
    let dmax = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let eps =
        (add_up(mul_up(mul_up(2.0, dmax), delta), r_norm) / (1.0 - delta).next_down()).next_up();
    Ok(EigenDisks {
        centers: d.into_iter().map(|x| C64::new(x, 0.0)).collect(),
        radius: eps,
        symmetric: true,
    })
}

/// Proven disks of any real matrix (Bauer-Fike with an approximate inverse of the eigenvectors).
fn general_disks(a: &Mat<f64>) -> Result<EigenDisks, String> {
    let n = a.nrows();
    let eig = a
        .as_ref()
        .eigen_from_real()
        .map_err(|_| "the eigensolver did not converge".to_string())?;
    let v = eig.U().to_owned();
    let d: Vec<C64> = (0..n).map(|i| eig.S()[i]).collect();
    let rows = sparse_rows(a);
    let kmax = rows.iter().map(Vec::len).max().unwrap_or(0);
    let l1 = |z: C64| z.re.abs() + z.im.abs();
    let mut r = Vec::with_capacity(2 * n * n);
    let mut t = Vec::with_capacity(n * n);
    for (i, row) in rows.iter().enumerate() {
        for j in 0..n {
            let mut s = C64::new(0.0, 0.0);
            let mut abs = 0.0;
            for &(l, x) in row {
                s += v[(l, j)] * x;
                abs += x.abs() * l1(v[(l, j)]);
            }
            let e = s - v[(i, j)] * d[j];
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
        return Err(format!(
            "the eigenvectors are too ill-conditioned to enclose the eigenvalues separately \
             (|I - V^-1 V| <= {eta:.1e}; a defective or nearly defective L_CC)"
        ));
    }
    let w_norm = l1_fro(&w);
    let inv = (w_norm / (1.0 - eta).next_down()).next_up();
    let rho = mul_up(inv, r_norm);
    Ok(EigenDisks {
        centers: d,
        radius: rho,
        symmetric: false,
    })
}

/// The proven disks of `a`'s eigenvalues (symmetric matrices by Weyl, others by Bauer-Fike).
pub fn eigen_disks(a: &Mat<f64>) -> Result<EigenDisks, String> {
    let n = a.nrows();
    if n == 0 {
        return Ok(EigenDisks {
            centers: Vec::new(),
            radius: 0.0,
            symmetric: true,
        });
    }
    if (0..n).any(|i| (0..n).any(|j| !a[(i, j)].is_finite())) {
        return Err("L_CC has a non-finite entry".into());
    }
    let symmetric = (0..n).all(|i| (0..i).all(|j| a[(i, j)] == a[(j, i)]));
    if symmetric {
        symmetric_disks(a)
    } else {
        general_disks(a)
    }
}

/// True when every row of `a` sums to exactly 0 (exact dyadic sums).
fn rows_sum_to_zero(a: &Mat<f64>) -> bool {
    (0..a.nrows()).all(|i| {
        let s = (0..a.ncols()).fold(Dyadic::zero(), |s, j| s.add(&Dyadic::from_f64(a[(i, j)])));
        s.mant.sign() == num_bigint::Sign::NoSign
    })
}

/// Groups of overlapping disks (connected components of the union), each as the indices of its
/// disks. Disks of radius `r` around `c_i` overlap when `|c_i - c_j| <= 2 r`.
fn groups(centers: &[C64], r: f64) -> Vec<Vec<usize>> {
    let n = centers.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| centers[a].re.total_cmp(&centers[b].re));
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let reach = (2.0 * r).next_up();
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if centers[j].re - centers[i].re > reach {
                break;
            }
            if (centers[i] - centers[j]).norm() <= reach.next_up() {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                parent[a] = b;
            }
        }
    }
    let mut out: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in 0..n {
        let root = find(&mut parent, i);
        out.entry(root).or_default().push(i);
    }
    out.into_values().collect()
}

/// One disk enclosing the disks `idx` (centres `centers`, radius `r` each).
fn hull(centers: &[C64], idx: &[usize], r: f64) -> C64AndRadius {
    let (mut lo_re, mut hi_re, mut lo_im, mut hi_im) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &i in idx {
        lo_re = lo_re.min(centers[i].re);
        hi_re = hi_re.max(centers[i].re);
        lo_im = lo_im.min(centers[i].im);
        hi_im = hi_im.max(centers[i].im);
    }
    let c = C64::new(0.5 * (lo_re + hi_re), 0.5 * (lo_im + hi_im));
    let far = idx
        .iter()
        .map(|&i| (centers[i] - c).norm().next_up())
        .fold(0.0f64, f64::max);
    C64AndRadius {
        center: c,
        radius: add_up(far, r),
    }
}

struct C64AndRadius {
    center: C64,
    radius: f64,
}

/// How much wider than proven the disks of a certificate are, so that a re-computation on
/// another machine (whose floating-point eigenvectors differ in the last bits) still finds its
/// own proven disks inside them.
pub const CERTIFICATE_WIDENING: f64 = 4.0;

/// Encloses the eigenvalues of `c`'s `L_CC` for certificates: the root's translation zero left
/// out, overlapping disks merged, complex pairs kept once (upper half plane), radii widened by
/// [`CERTIFICATE_WIDENING`] plus a few units in the last place of the centre.
pub fn enclose(c: &Component) -> Enclosure {
    let n = c.len();
    if n == 1 {
        let l = c.laplacian[(0, 0)];
        if c.root {
            // The leader: its only eigenvalue is the translation zero.
            return Enclosure::Disks(Vec::new());
        }
        return Enclosure::Disks(vec![Disk {
            center: C64::new(l, 0.0),
            radius: 0.0,
            count: 1,
            real: true,
        }]);
    }
    if c.root && !rows_sum_to_zero(&c.laplacian) {
        return whole(
            n,
            "its rows do not sum to exactly 0 in binary64, so the translation eigenvalue is not exact",
        );
    }
    let disks = match eigen_disks(&c.laplacian) {
        Ok(d) => d,
        Err(why) => return whole(n, &why),
    };
    let scale = disks
        .centers
        .iter()
        .fold(0.0f64, |m, z| m.max(z.norm()))
        .max(f64::MIN_POSITIVE);
    if disks.radius.is_nan() || disks.radius >= 1e-3 * scale {
        return whole(
            n,
            &format!(
                "its eigenvalues are only enclosed to within {:.1e} (L_CC nearly defective)",
                disks.radius
            ),
        );
    }
    let mut out = Vec::new();
    let mut zero_found = false;
    for g in groups(&disks.centers, disks.radius) {
        let h = hull(&disks.centers, &g, disks.radius);
        let holds_zero = h.center.norm() <= h.radius;
        if c.root && holds_zero {
            if g.len() != 1 {
                return whole(
                    n,
                    "an eigenvalue other than the translation zero lies too close to 0 to be told apart",
                );
            }
            zero_found = true;
            continue;
        }
        let real = disks.symmetric || (g.len() == 1 && disks.centers[g[0]].im == 0.0);
        if !real && h.center.im < 0.0 {
            continue; // the conjugate of a disk kept in the upper half plane
        }
        let center = if real {
            C64::new(h.center.re, 0.0)
        } else {
            h.center
        };
        let ulp = mul_up(8.0 * f64::EPSILON, center.norm());
        out.push(Disk {
            center,
            radius: add_up(mul_up(CERTIFICATE_WIDENING, h.radius), ulp),
            count: g.len(),
            real,
        });
    }
    if c.root && !zero_found {
        return whole(n, "no enclosed eigenvalue is the translation zero");
    }
    Enclosure::Disks(out)
}

fn whole(n: usize, why: &str) -> Enclosure {
    Enclosure::Whole {
        reason: format!("component of {n} ships certified whole: {why}"),
    }
}

/// Checks that every eigenvalue of `c`'s `L_CC` (the root's translation zero excepted) lies in
/// one of `disks`, from an independent computation of proven disks (what `verify` runs).
/// A real disk must hold only real eigenvalues. Returns the reason when it does not.
pub fn covers(c: &Component, disks: &[Disk]) -> Result<(), String> {
    cover_usage(c, disks).map(|_| ())
}

/// [`covers`], and for each of `disks` how many of the independently proven eigenvalue disks
/// were placed in it (each in the first of `disks` that contains it whole and may hold it): a
/// disk with none holds no eigenvalue that an earlier disk does not already cover (a redundant
/// block of a certificate).
pub fn cover_usage(c: &Component, disks: &[Disk]) -> Result<Vec<usize>, String> {
    let mut usage = vec![0usize; disks.len()];
    let n = c.len();
    let inside = |z: C64, r: f64, d: &Disk| {
        let dist = (z - d.center).norm();
        if dist == 0.0 && r == 0.0 {
            return true;
        }
        add_up(dist.next_up(), r) <= d.radius
    };
    if n == 1 {
        let l = C64::new(c.laplacian[(0, 0)], 0.0);
        if c.root {
            return Ok(usage);
        }
        return if let Some(k) = disks.iter().position(|d| inside(l, 0.0, d)) {
            usage[k] += 1;
            Ok(usage)
        } else {
            Err(format!(
                "the eigenvalue {} of component {} lies in no mode disk of the certificate",
                l.re, c.index
            ))
        };
    }
    if c.root && !rows_sum_to_zero(&c.laplacian) {
        return Err(format!(
            "component {}: its rows do not sum to exactly 0, so it cannot be certified by modes",
            c.index
        ));
    }
    let proven = eigen_disks(&c.laplacian).map_err(|e| format!("component {}: {e}", c.index))?;
    let isolated: Vec<bool> = {
        let mut iso = vec![false; proven.centers.len()];
        for g in groups(&proven.centers, proven.radius) {
            if g.len() == 1 {
                iso[g[0]] = true;
            }
        }
        iso
    };
    let mut zero_seen = false;
    for (i, &z) in proven.centers.iter().enumerate() {
        let r = proven.radius;
        if c.root && z.norm() <= r && !zero_seen && isolated[i] {
            zero_seen = true; // the translation zero: no mode
            continue;
        }
        let real_here = proven.symmetric || (isolated[i] && z.im == 0.0);
        let holder = disks
            .iter()
            .position(|d| (inside(z, r, d) || inside(z.conj(), r, d)) && (!d.real || real_here));
        if let Some(k) = holder {
            usage[k] += 1;
        } else {
            return Err(format!(
                "component {}: the eigenvalue near {} (proven within {r:.1e}) lies in no mode disk of the \
                 certificate{}",
                c.index,
                show(z),
                if disks.iter().any(|d| d.real && inside(z, r, d)) {
                    " that may hold a complex eigenvalue (only real disks contain it)"
                } else {
                    ""
                }
            ));
        }
    }
    if c.root && !zero_seen {
        return Err(format!(
            "component {}: the translation zero could not be told apart from the other eigenvalues",
            c.index
        ));
    }
    Ok(usage)
}

fn show(z: C64) -> String {
    if z.im == 0.0 {
        format!("{:.6}", z.re)
    } else {
        format!(
            "{:.6} {} {:.6}j",
            z.re,
            if z.im < 0.0 { '-' } else { '+' },
            z.im.abs()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::generators;
    use crate::model::Fleet;
    use crate::structure::components::components;

    fn disks_of(c: &Component) -> Vec<Disk> {
        match enclose(c) {
            Enclosure::Disks(d) => d,
            Enclosure::Whole { reason } => panic!("{reason}"),
        }
    }

    #[test]
    fn a_chain_is_all_exact_single_ship_disks() {
        // 0 <- 1 <- 2 <- 3, weights 1, 0.5, 2: in-degrees 0, 1, 0.5, 2.
        let mut a = Mat::<f64>::zeros(4, 4);
        a[(1, 0)] = 1.0;
        a[(2, 1)] = 0.5;
        a[(3, 2)] = 2.0;
        let fleet = Fleet::from_adjacency(a, 0.8, 1.1, vec![0.7; 4]).unwrap();
        let comps = components(&fleet).unwrap();
        let disks: Vec<Vec<Disk>> = comps.iter().map(disks_of).collect();
        assert!(
            disks[0].is_empty(),
            "the leader has only the translation zero"
        );
        let centers: Vec<f64> = disks[1..].iter().map(|d| d[0].center.re).collect();
        assert_eq!(centers, [1.0, 0.5, 2.0]);
        assert!(disks[1..].iter().all(|d| d[0].radius == 0.0 && d[0].real));
        for (c, d) in comps.iter().zip(&disks) {
            covers(c, d).unwrap();
        }
    }

    /// An undirected ring of 8: eigenvalues 2 - 2 cos(2 pi k / 8), each (but 0 and 4) twice.
    #[test]
    fn an_undirected_ring_is_enclosed_around_its_closed_form_eigenvalues() {
        let n = 8;
        let a = Mat::from_fn(n, n, |i, j| f64::from((i + 1) % n == j || (j + 1) % n == i));
        let fleet = Fleet::from_adjacency(a, 1.0, 1.0, vec![0.5; n]).unwrap();
        let comps = components(&fleet).unwrap();
        assert_eq!(comps.len(), 1);
        let d = disks_of(&comps[0]);
        let want: Vec<f64> = (1..=4)
            .map(|k| 2.0 - 2.0 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
            .collect();
        assert_eq!(d.len(), 4, "{d:?}");
        let counts: usize = d.iter().map(|x| x.count).sum();
        assert_eq!(counts, n - 1, "the translation zero is left out");
        for w in &want {
            assert!(
                d.iter()
                    .any(|x| (x.center.re - w).abs() <= x.radius && x.real),
                "{w} not enclosed: {d:?}"
            );
        }
        assert!(d.iter().all(|x| x.radius < 1e-10), "{d:?}");
        covers(&comps[0], &d).unwrap();
        // A disk too small, or a missing one, is caught.
        let mut shrunk = d.clone();
        shrunk[1].radius = 0.0;
        shrunk[1].center.re += 1e-6;
        assert!(covers(&comps[0], &shrunk).is_err());
        assert!(covers(&comps[0], &d[1..]).is_err());
    }

    /// A directed ring with chords (circulant): complex pairs, enclosed by Bauer-Fike around
    /// the Fourier closed form sum_j c_j w^{jk}.
    #[test]
    fn a_directed_ring_with_chords_is_enclosed_by_bauer_fike() {
        let controller = generators::Controller {
            eta1: 0.8,
            eta2: 1.1,
            pinning: generators::Pinning::Uniform(0.7),
        };
        let fleet = generators::ring_with_chords(24, 1, 7, &controller).unwrap();
        let comps = components(&fleet).unwrap();
        assert_eq!(comps.len(), 1);
        let d = disks_of(&comps[0]);
        assert!(d.iter().any(|x| !x.real), "complex pairs expected");
        covers(&comps[0], &d).unwrap();
        // Every closed-form eigenvalue but 0 is in a disk (or its conjugate is).
        let l = &comps[0].laplacian;
        let row: Vec<f64> = (0..24).map(|j| l[(0, j)]).collect();
        for k in 1..24 {
            let mu: C64 = (0..24)
                .map(|j| {
                    row[j]
                        * C64::from_polar(1.0, 2.0 * std::f64::consts::PI * (j * k) as f64 / 24.0)
                })
                .sum();
            assert!(
                d.iter().any(|x| (mu - x.center).norm() <= x.radius + 1e-9
                    || (mu.conj() - x.center).norm() <= x.radius + 1e-9),
                "mode {k}: {mu} not enclosed"
            );
        }
    }
}

#[cfg(test)]
mod timing {
    use super::*;
    use crate::model::generators::{self, Controller, Pinning};
    use crate::structure::components::components;

    /// `cargo test --release --lib structure::enclosure::timing -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn enclosure_cost_on_large_generated_fleets() {
        let controller = Controller {
            eta1: 0.73,
            eta2: 1.02,
            pinning: Pinning::Uniform(0.8),
        };
        for n in [100, 300, 1000] {
            for (what, fleet) in [
                (
                    "geometric",
                    generators::random_geometric(n, 1, &controller).unwrap(),
                ),
                (
                    "ring+2",
                    generators::ring_with_chords(n, 2, 1, &controller).unwrap(),
                ),
            ] {
                let comps = components(&fleet).unwrap();
                let big = comps.iter().max_by_key(|c| c.len()).unwrap();
                let t = std::time::Instant::now();
                let e = enclose(big);
                let t1 = t.elapsed().as_secs_f64();
                let t = std::time::Instant::now();
                let ok = match &e {
                    Enclosure::Disks(d) => covers(big, d).map(|_| d.len()),
                    Enclosure::Whole { reason } => Err(reason.clone()),
                };
                println!(
                    "{what:>10} n = {n:>5}: enclose {t1:.3} s, covers {:.3} s, {ok:?}, radius {:?}",
                    t.elapsed().as_secs_f64(),
                    match &e {
                        Enclosure::Disks(d) => d.iter().map(|x| x.radius).fold(0.0, f64::max),
                        _ => f64::NAN,
                    }
                );
            }
        }
    }
}
