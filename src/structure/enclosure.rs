//! Rigorous enclosures of the eigenvalues of a component's `L_CC`: disks in the complex plane
//! that together contain every eigenvalue, so that a mode certificate proven for every `mu` in
//! its disk ([`crate::proof::mode_disk`]) certifies the component without trusting a floating-point
//! eigenvalue or eigenvector (docs/math.md section 4a, "Verifying a decomposed certificate").
//!
//! The per-eigenvalue disks are proven once per component ([`super::proven`]: exact for one
//! ship, the Fourier formula for a circulant, Weyl for a symmetric `L_CC`, Bauer-Fike
//! otherwise). [`prove`] groups them: overlapping disks merge (a connected group of k disks
//! holds exactly k eigenvalues), the root's translation zero is found and left out, and complex
//! pairs are kept once (upper half plane). The groups are what every consumer uses: the modes of
//! the exact split ([`super::modes`]: the delay-free decision and the exact margin), the disks of
//! a certificate ([`enclose`]), and `verify`'s coverage check ([`cover_usage`]). Where the disks
//! do not separate the eigenvalues usefully (a defective or badly conditioned `L_CC`, disks wider
//! than 1e-3 of the spectrum, the translation zero not isolated), there is no group at all: the
//! component is one whole block everywhere ([`Enclosure::Whole`]), never a guessed eigenvalue.
//!
//! The root component's eigenvalue 0 (the translation of the whole formation, `L_RR 1 = 0`
//! checked exactly) is not a mode: exactly one disk may contain 0, alone in its group, and is
//! then left out.

use faer::Mat;
use num_complex::Complex64 as C64;

use super::components::Component;
use super::proven::{add_up, eigen_disks, mul_up, DiskMethod, EigenDisks, Unproven};
use crate::exact::dyadic::Dyadic;
use crate::stop::Stop;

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

/// How a component's spectrum is enclosed for a certificate.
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

/// A component's proven spectrum: its per-eigenvalue disks and their groups.
#[derive(Clone, Debug, PartialEq)]
pub struct Proven {
    /// The per-eigenvalue disks (the translation zero included).
    pub disks: EigenDisks,
    /// One disk per group of overlapping disks, the translation zero left out, complex pairs
    /// once (centre in the closed upper half plane): proven radii, not widened.
    pub groups: Vec<Disk>,
    /// The component has the translation zero (the root), found and left out.
    pub translation_zero: bool,
}

impl Proven {
    /// How the disks were proven.
    pub fn method(&self) -> DiskMethod {
        self.disks.method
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
/// disks. Disks i and j overlap when `|c_i - c_j| <= r_i + r_j`.
pub fn groups(centers: &[C64], radii: &[f64]) -> Vec<Vec<usize>> {
    let n = centers.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| centers[a].re.total_cmp(&centers[b].re));
    let rmax = radii.iter().fold(0.0f64, |m, &r| m.max(r));
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for (k, &i) in order.iter().enumerate() {
        let window = add_up(radii[i], rmax).next_up();
        for &j in &order[k + 1..] {
            if centers[j].re - centers[i].re > window {
                break;
            }
            let reach = add_up(radii[i], radii[j]).next_up();
            if (centers[i] - centers[j]).norm() <= reach {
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

/// One disk enclosing the disks `idx`.
fn hull(d: &EigenDisks, idx: &[usize]) -> (C64, f64) {
    if let [i] = idx {
        return (d.centers[*i], d.radii[*i]);
    }
    let (mut lo_re, mut hi_re, mut lo_im, mut hi_im) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &i in idx {
        let c = d.centers[i];
        lo_re = lo_re.min(c.re);
        hi_re = hi_re.max(c.re);
        lo_im = lo_im.min(c.im);
        hi_im = hi_im.max(c.im);
    }
    let c = C64::new(0.5 * (lo_re + hi_re), 0.5 * (lo_im + hi_im));
    let far = idx
        .iter()
        .map(|&i| add_up((d.centers[i] - c).norm().next_up(), d.radii[i]))
        .fold(0.0f64, f64::max);
    (c, far)
}

/// The proven spectrum of `l` (a component's `L_CC`; `root`: the source component, whose
/// translation zero is left out): `Err` with the reason when the eigenvalues cannot be
/// separated usefully, or with the eigensolver's error (a halt among them).
pub fn prove(l: &Mat<f64>, root: bool, halt: &Stop) -> Result<Proven, Unproven> {
    let reason = |s: &str| Unproven::Reason(s.to_string());
    if root && !rows_sum_to_zero(l) {
        return Err(reason(
            "its rows do not sum to exactly 0 in binary64, so the translation eigenvalue is not exact",
        ));
    }
    let disks = eigen_disks(l, halt)?;
    let scale = disks
        .centers
        .iter()
        .fold(0.0f64, |m, z| m.max(z.norm()))
        .max(f64::MIN_POSITIVE);
    let widest = disks.radii.iter().fold(0.0f64, |m, &r| m.max(r));
    if widest.is_nan() || widest >= 1e-3 * scale {
        return Err(Unproven::Reason(format!(
            "its eigenvalues are only enclosed to within {widest:.1e} (L_CC nearly defective)"
        )));
    }
    let mut out = Vec::new();
    let mut zero_found = false;
    let holds_zero = |i: usize| disks.centers[i].norm() <= disks.radii[i];
    for g in groups(&disks.centers, &disks.radii) {
        if root && g.iter().any(|&i| holds_zero(i)) {
            if g.len() != 1 || zero_found {
                return Err(reason(
                    "an eigenvalue other than the translation zero lies too close to 0 to be told apart",
                ));
            }
            zero_found = true;
            continue;
        }
        let (h, radius) = hull(&disks, &g);
        let real = g.iter().all(|&i| disks.real_at(i, g.len() == 1));
        if !real && h.im < 0.0 && h.im + radius < 0.0 {
            continue; // the conjugate of a group kept in the upper half plane
        }
        let center = if real {
            C64::new(h.re, 0.0)
        } else {
            C64::new(h.re, h.im.abs())
        };
        out.push(Disk {
            center,
            radius,
            count: g.len(),
            real,
        });
    }
    if root && !zero_found {
        return Err(reason("no enclosed eigenvalue is the translation zero"));
    }
    Ok(Proven {
        disks,
        groups: out,
        translation_zero: root,
    })
}

/// How much wider than proven the disks of a certificate are, so that a re-computation on
/// another machine (whose floating-point eigenvectors differ in the last bits) still finds its
/// own proven disks inside them.
pub const CERTIFICATE_WIDENING: f64 = 4.0;

/// Encloses the eigenvalues of `c`'s `L_CC` for certificates: its proven groups, radii widened
/// by [`CERTIFICATE_WIDENING`] plus a few units in the last place of the centre.
pub fn enclose(c: &Component) -> Enclosure {
    let n = c.len();
    match &c.proven {
        Ok(p) => Enclosure::Disks(
            p.groups
                .iter()
                .map(|g| {
                    let widen = if g.radius == 0.0 {
                        0.0
                    } else {
                        add_up(
                            mul_up(CERTIFICATE_WIDENING, g.radius),
                            mul_up(8.0 * f64::EPSILON, g.center.norm()),
                        )
                    };
                    Disk {
                        radius: widen,
                        ..*g
                    }
                })
                .collect(),
        ),
        Err(why) => Enclosure::Whole {
            reason: format!("component of {n} ships certified whole: {why}"),
        },
    }
}

/// Checks that every eigenvalue of `c`'s `L_CC` (the root's translation zero excepted) lies in
/// one of `disks`, from `c`'s own proven disks (what `verify` runs, on its own computation).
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
    let inside = |z: C64, r: f64, d: &Disk| {
        let dist = (z - d.center).norm();
        if dist == 0.0 && r == 0.0 {
            return true;
        }
        add_up(dist.next_up(), r) <= d.radius
    };
    let proven = c
        .proven
        .as_ref()
        .map_err(|e| format!("component {}: {e}", c.index))?;
    let d = &proven.disks;
    let mut isolated = vec![false; d.centers.len()];
    for g in groups(&d.centers, &d.radii) {
        if g.len() == 1 {
            isolated[g[0]] = true;
        }
    }
    let mut zero_seen = false;
    for (i, &z) in d.centers.iter().enumerate() {
        let r = d.radii[i];
        if proven.translation_zero && z.norm() <= r && !zero_seen && isolated[i] {
            zero_seen = true; // the translation zero: no mode
            continue;
        }
        let real_here = d.real_at(i, isolated[i]);
        let holder = disks
            .iter()
            .position(|k| (inside(z, r, k) || inside(z.conj(), r, k)) && (!k.real || real_here));
        if let Some(k) = holder {
            usage[k] += 1;
        } else {
            return Err(format!(
                "component {}: the eigenvalue near {} (proven within {r:.1e}) lies in no mode disk of the \
                 certificate{}",
                c.index,
                show(z),
                if disks.iter().any(|k| k.real && inside(z, r, k)) {
                    " that may hold a complex eigenvalue (only real disks contain it)"
                } else {
                    ""
                }
            ));
        }
    }
    if proven.translation_zero && !zero_seen {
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

    /// A directed ring with chords (circulant): complex pairs, enclosed around the Fourier
    /// closed form sum_j c_j w^{jk} with its rounding proven.
    #[test]
    fn a_directed_ring_with_chords_is_enclosed_by_its_fourier_formula() {
        let controller = generators::Controller {
            eta1: 0.8,
            eta2: 1.1,
            pinning: generators::Pinning::Uniform(0.7),
        };
        let fleet = generators::ring_with_chords(24, 1, 7, &controller).unwrap();
        let comps = components(&fleet).unwrap();
        assert_eq!(comps.len(), 1);
        assert_eq!(
            comps[0].proven.as_ref().unwrap().method(),
            DiskMethod::Circulant
        );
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
                let t = std::time::Instant::now();
                let comps = components(&fleet).unwrap();
                let t1 = t.elapsed().as_secs_f64();
                let big = comps.iter().max_by_key(|c| c.len()).unwrap();
                let e = enclose(big);
                let t = std::time::Instant::now();
                let ok = match &e {
                    Enclosure::Disks(d) => covers(big, d).map(|_| d.len()),
                    Enclosure::Whole { reason } => Err(reason.clone()),
                };
                println!(
                    "{what:>10} n = {n:>5}: components and proven disks {t1:.3} s, covers {:.3} s, {ok:?}, radius {:?}",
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
