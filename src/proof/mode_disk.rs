//! The proof of a mode certificate for every Laplacian eigenvalue in a disk (docs/math.md
//! section 4a, "Verifying a decomposed certificate").
//!
//! A mode block of a component pinned alike is `E(mu) = [[0, 1], [0, -eta2 (mu + b)]]`,
//! `F(mu) = [[0, 0], [-eta1 mu, 0]]` for a real eigenvalue `mu` of `L_CC`, and the 4-state real
//! block with `mu` replaced by `[[alpha, -beta], [beta, alpha]]` for a complex pair. The
//! eigenvalue is only known to lie in a disk `|mu - c| <= r` (a rigorous enclosure, not a
//! floating-point value), so one certificate `(P, Q, R, ...)` must hold for every `mu` in it.
//!
//! Every Lyapunov-Krasovskii criterion here forms its condition matrices from products of at
//! most two factors E or F ([`crate::criteria::Criterion::conditions`]), and `E(mu)`, `F(mu)` are
//! affine in `mu = c + x + j y`, so each condition matrix is a polynomial of degree at most 2:
//!
//! ```text
//! K(x, y) = K0 + x Kx + y Ky + x^2 Kxx + x y Kxy + y^2 Kyy .
//! ```
//!
//! The coefficients are found **exactly** from the criterion's own exact conditions at six
//! dyadic points (`(0,0), (+-1,0), (0,+-1), (1,1)`; divisions by 2 are exact), and the
//! interpolation is checked exactly at further points, so a criterion that broke the degree-2
//! rule would be refused, not trusted. For `|x|, |y| <= r`,
//! `||K(x, y) - K0||_2 <= r (|Kx|_F + |Ky|_F) + r^2 (|Kxx|_F + |Kxy|_F + |Kyy|_F) = V`, bounded
//! above in exact arithmetic; `lambda_min(K0) >= l` is proven by [`crate::exact::definite`]; if
//! `l > V`, then `K(x, y) > 0` on the whole disk (Weyl's inequality), with margin `l - V`.
//! Nothing uses a floating-point eigenvector basis.

use num_complex::Complex64 as C64;

use super::{ConditionBound, Proof, ProofOutcome, VerifyError};
use crate::conditions::{Condition, ConditionsOf, ExactSystem, Sense};
use crate::exact::definite::{prove_positive_definite, Definiteness};
use crate::exact::dyadic::{ratio_down, up_f64, Dyadic, DyadicMatrix};

/// A mode block and the disk of eigenvalues its certificate must cover.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeDisk {
    /// Position gain `eta1`.
    pub eta1: f64,
    /// Velocity gain `eta2`.
    pub eta2: f64,
    /// The component's common pinning gain `b`.
    pub b: f64,
    /// Centre of the disk.
    pub center: C64,
    /// Radius of the disk (0: exactly the centre), a rigorous upper bound.
    pub radius: f64,
    /// A real block (2 states, `mu` real in `[c - r, c + r]`); otherwise the 4-state block of a
    /// complex pair with `(alpha, beta)` in the disk.
    pub real: bool,
}

impl ModeDisk {
    /// States of the block: 2 (real) or 4 (complex pair).
    pub fn dim(&self) -> usize {
        if self.real {
            2
        } else {
            4
        }
    }
}

fn d(x: f64) -> Dyadic {
    Dyadic::from_f64(x)
}

/// The exact block at `mu = c + x + j y` (`x`, `y` small integers added exactly).
fn exact_block(m: &ModeDisk, x: i64, y: i64) -> ExactSystem {
    let add_int = |v: f64, k: i64| d(v).add(&Dyadic::new(k.into(), 0));
    let alpha = add_int(m.center.re, x);
    let beta = add_int(m.center.im, y);
    let zero = Dyadic::zero();
    let one = d(1.0);
    let (eta1, eta2, b) = (d(m.eta1), d(m.eta2), d(m.b));
    let neg = |v: Dyadic| Dyadic::zero().sub(&v);
    if m.real {
        let e = vec![
            zero.clone(),
            one,
            zero.clone(),
            neg(eta2.mul(&alpha.add(&b))),
        ];
        let f = vec![zero.clone(), zero.clone(), neg(eta1.mul(&alpha)), zero];
        ExactSystem {
            n: 2,
            e: DyadicMatrix::from_dyadics(2, 2, &e),
            f: DyadicMatrix::from_dyadics(2, 2, &f),
        }
    } else {
        // M = [[alpha, -beta], [beta, alpha]]; E = [[0, I], [0, -eta2 (M + b I)]], F = [[0, 0], [-eta1 M, 0]].
        let mm = [
            [alpha.clone(), neg(beta.clone())],
            [beta.clone(), alpha.clone()],
        ];
        let mut e = vec![Dyadic::zero(); 16];
        let mut f = vec![Dyadic::zero(); 16];
        e[2] = d(1.0);
        e[4 + 3] = d(1.0);
        for i in 0..2 {
            for j in 0..2 {
                let diag = if i == j { b.clone() } else { Dyadic::zero() };
                e[(2 + i) * 4 + 2 + j] = neg(eta2.mul(&mm[i][j].add(&diag)));
                f[(2 + i) * 4 + j] = neg(eta1.mul(&mm[i][j]));
            }
        }
        ExactSystem {
            n: 4,
            e: DyadicMatrix::from_dyadics(4, 4, &e),
            f: DyadicMatrix::from_dyadics(4, 4, &f),
        }
    }
}

/// An upper bound of the Frobenius norm.
fn fro_up(m: &DyadicMatrix) -> f64 {
    up_f64(&m.frobenius_squared()).sqrt().next_up()
}

/// Exact equality of values (representations may differ by a common power of two).
fn same(a: &DyadicMatrix, b: &DyadicMatrix) -> bool {
    a.rows == b.rows
        && a.cols == b.cols
        && a.sub(b)
            .data
            .iter()
            .all(|x| x.sign() == num_bigint::Sign::NoSign)
}

fn half(m: &DyadicMatrix) -> DyadicMatrix {
    m.scale(0.5)
}

/// Proves a certificate for the mode block of every `mu` in the disk, at `delay`: `conditions`
/// forms the certificate's conditions for an exact block (a criterion's conditions with its
/// unknowns), `spec` names the criterion in messages.
pub fn prove_mode_disk(
    conditions: ConditionsOf,
    spec: &str,
    mode: &ModeDisk,
    delay: f64,
) -> Result<ProofOutcome, VerifyError> {
    super::check_delay("delay", delay)?;
    for v in [
        mode.eta1,
        mode.eta2,
        mode.b,
        mode.center.re,
        mode.center.im,
        mode.radius,
    ] {
        if !v.is_finite() {
            return Err(VerifyError::Malformed(format!(
                "a mode block needs finite gains, centre and radius, got {v}"
            )));
        }
    }
    if mode.radius < 0.0 || (mode.real && mode.center.im != 0.0) {
        return Err(VerifyError::Malformed(format!(
            "a mode disk needs a radius >= 0 (got {}) and a real centre for a real block",
            mode.radius
        )));
    }
    let at = |x: i64, y: i64| -> Result<Vec<Condition>, VerifyError> {
        conditions(&exact_block(mode, x, y)).map_err(VerifyError::Shape)
    };
    let k0 = at(0, 0)?;
    let fail = |reason: String| Ok(ProofOutcome::Failed { delay, reason });
    // Interpolate each condition's polynomial and bound its variation over the disk.
    let mut variation = vec![0.0f64; k0.len()];
    if mode.radius > 0.0 {
        let r = mode.radius;
        let xp = at(1, 0)?;
        let xm = at(-1, 0)?;
        let x2 = at(2, 0)?;
        let (yp, ym, xy, y2) = if mode.real {
            (None, None, None, None)
        } else {
            (
                Some(at(0, 1)?),
                Some(at(0, -1)?),
                Some(at(1, 1)?),
                Some(at(-1, 2)?),
            )
        };
        for (i, c0) in k0.iter().enumerate() {
            let m0 = &c0.matrix;
            // x part: Kx = (K(1,0) - K(-1,0)) / 2, Kxx = (K(1,0) + K(-1,0)) / 2 - K0.
            let kx = half(&xp[i].matrix.sub(&xm[i].matrix));
            let kxx = half(&xp[i].matrix.add(&xm[i].matrix)).sub(m0);
            // Check at x = 2: K0 + 2 Kx + 4 Kxx.
            let at2 = m0.add(&kx.scale(2.0)).add(&kxx.scale(4.0));
            if !same(&at2, &x2[i].matrix) {
                return Err(not_quadratic(spec, &c0.name));
            }
            let mut lin = fro_up(&kx);
            let mut quad = fro_up(&kxx);
            if let (Some(yp), Some(ym), Some(xy), Some(y2)) = (&yp, &ym, &xy, &y2) {
                let ky = half(&yp[i].matrix.sub(&ym[i].matrix));
                let kyy = half(&yp[i].matrix.add(&ym[i].matrix)).sub(m0);
                let kxy = xy[i].matrix.sub(m0).sub(&kx).sub(&ky).sub(&kxx).sub(&kyy);
                // Check at (x, y) = (-1, 2): K0 - Kx + 2 Ky + Kxx - 2 Kxy + 4 Kyy.
                let check = m0
                    .sub(&kx)
                    .add(&ky.scale(2.0))
                    .add(&kxx)
                    .sub(&kxy.scale(2.0))
                    .add(&kyy.scale(4.0));
                if !same(&check, &y2[i].matrix) {
                    return Err(not_quadratic(spec, &c0.name));
                }
                lin = (lin + fro_up(&ky)).next_up();
                quad = ((quad + fro_up(&kxy)).next_up() + fro_up(&kyy)).next_up();
            }
            // V = r lin + r^2 quad, rounded up at every step.
            let r2 = (r * r).next_up();
            variation[i] = ((r * lin).next_up() + (r2 * quad).next_up()).next_up();
        }
    }
    let mut bounds = Vec::with_capacity(k0.len());
    let centre = |reason: String| {
        format!(
            "{reason}, at mu = {} (the disk's centre)",
            show(mode.center)
        )
    };
    for (c, v) in k0.iter().zip(&variation) {
        if let Some(why) = super::asymmetry(&c.name, &c.matrix) {
            return fail(why);
        }
        let negative = c.sense == Sense::NegativeDefinite;
        match prove_positive_definite(&c.matrix) {
            Definiteness::Proven { num, den } => {
                let lower = ratio_down(&num, &den);
                let slack = (lower - v).next_down();
                if slack.is_nan() || slack <= 0.0 {
                    return fail(format!(
                        "{} is proven at the disk's centre with margin {lower:.3e}, but over the disk of radius {:.3e} \
                         around mu = {} it may change by up to {v:.3e}: the certificate does not cover the disk",
                        c.name,
                        mode.radius,
                        show(mode.center)
                    ));
                }
                bounds.push(ConditionBound {
                    name: c.name.clone(),
                    negative,
                    lower: (slack / c.scale).next_down().max(0.0),
                });
            }
            Definiteness::NotProven(obstruction) => {
                return fail(centre(super::not_proven(c, &obstruction)));
            }
        }
    }
    let margin = bounds.iter().map(|b| b.lower).fold(f64::INFINITY, f64::min);
    Ok(ProofOutcome::Proven(Proof {
        delay,
        margin,
        bounds,
    }))
}

fn not_quadratic(spec: &str, name: &str) -> VerifyError {
    VerifyError::Malformed(format!(
        "criterion `{}`: condition {name} is not a polynomial of degree 2 in E and F, so its variation over an \
         eigenvalue disk cannot be bounded; certify the component whole instead",
        spec
    ))
}

fn show(mu: C64) -> String {
    if mu.im == 0.0 {
        format!("{}", mu.re)
    } else {
        format!(
            "{} {} {}j",
            mu.re,
            if mu.im < 0.0 { '-' } else { '+' },
            mu.im.abs()
        )
    }
}
