//! `--criterion jensen`: the Jensen-based criterion, for constant delays (order 0 of the
//! Bessel-Legendre hierarchy, [`super::bessel_legendre`]) and for time-varying delays with the
//! reciprocally convex combination of Park, Ko & Jeong (Automatica 47 (2011) 235-238, Lemma 1).
//!
//! **Time-varying theorem.** For `x' = A x(t) + A_d x(t - tau(t))` with `A = E`, `A_d = F`,
//! `0 <= tau(t) <= h`, take `xi = [x(t); x(t - tau(t)); x(t - h)]` (blocks `e_0, e_1, e_2`,
//! `F_0 = A e_0 + A_d e_1`) and the functional
//!
//! ```text
//! V = x^T P x + int_{t-h}^t x^T S x + h int_{-h}^0 int_{t+s}^t x'^T R x'  [+ int_{t-tau(t)}^t x^T Q x]
//! ```
//!
//! (the bracketed term only for a rate bound `tau' <= mu`). Splitting
//! `h int_{t-h}^t x'^T R x'` at `t - tau(t)`, Jensen's inequality on each piece and the
//! reciprocally convex combination (`(1/a) u^T R u + (1/(1-a)) v^T R v >= [u; v]^T W [u; v]` for
//! `a` in (0, 1) and `W = [[R, X], [X^T, R]] >= 0`) give `V' <= xi^T Phi xi` with
//!
//! ```text
//! Phi = He(e_0^T P F_0) + e_0^T S e_0 - e_2^T S e_2 + h^2 F_0^T R F_0
//!       - Pi_1^T R Pi_1 - Pi_2^T R Pi_2 - He(Pi_1^T X Pi_2)
//!       [+ e_0^T Q e_0 - (1 - mu) e_1^T Q e_1],          Pi_1 = e_0 - e_1, Pi_2 = e_1 - e_2,
//! ```
//!
//! and `P, S, R > 0` (and `Q > 0`), `W > 0`, `Phi < 0` prove asymptotic stability for the
//! class. This is the functional and the bound of Park, Ko & Jeong (2011) with the
//! lower delay bound 0: Jensen's inequality on both pieces of the split integral, combined by
//! their Lemma 1 (the reciprocally convex combination). Without Q, nothing in V or in the bound
//! depends on `tau'(t)` or on the continuity of tau: the certificate covers **every measurable
//! tau(t) in [0, h]** ([`Coverage::Any`]: random switching, packet loss with hold, sampling).
//! With Q, `d/dt int_{t-tau}^t x^T Q x = x^T Q x - (1 - tau') x_tau^T Q x_tau <= x^T Q x -
//! (1 - mu) x_tau^T Q x_tau` needs only the upper bound `tau' <= mu` ([`Coverage::Rate`]). At
//! `tau(t) = 0` or `h` one piece is empty and the bound holds with the other alone.
//!
//! **Interval and monotonicity.** The class already contains every constant delay in `[0, h]`.
//! h enters `Phi` only through `h^2 F_0^T R F_0 >= 0`, so unknowns feasible at h are feasible
//! at every smaller delay: the certified set is an interval, as [`super::ksection`] assumes.
//!
//! **Exactness.** `1 - mu` is applied as `-Q + mu' Q` (two exact terms), with `mu'` the binary64
//! just above the class's `mu`, so the decimal bound the user typed is covered whatever the
//! rounding of its parsing; every other coefficient is a copy of h, of an entry of E or F, or
//! 0 and +-1.

use faer::Mat;

use super::bessel_legendre::{BesselLegendre, Family};
use super::lkf::{Coef, Kind, Layout, Lmi, Term, Theorem, Unknown};
use super::settings::LmiSettings;
use super::tv::{class_argument, Functional, TimeVarying};
use super::{BuildContext, Criterion, CriterionError, DelayClass, Registration};
use crate::conditions::Sense;

/// How `--criterion jensen` is found.
pub const REGISTRATION: Registration = Registration {
    name: "jensen",
    usage: "jensen[:any|:rate:MU]",
    summary:
        "Jensen-based criterion: constant delays in [0, h] (Bessel-Legendre order 0), or with \
              --delay-class any|rate:MU time-varying delays (Park, Ko & Jeong 2011)",
    build,
};

fn build(arg: &str, context: &BuildContext) -> Result<Box<dyn Criterion>, CriterionError> {
    let settings = LmiSettings::lkf().with_options(&context.sdp);
    Ok(match class_argument("jensen", arg, context)? {
        DelayClass::Constant => Box::new(BesselLegendre::new(0, Family::Jensen, settings)),
        class => Box::new(TimeVarying::new(Functional::Jensen, class, settings)),
    })
}

/// The time-varying theorem at `h` (module doc). `mu = None`: the class `any` (no Q term);
/// `Some(mu)`: `tau' <= mu` with the LMI written for the binary64 `mu` given.
pub fn tv_theorem(e: &Mat<f64>, f: &Mat<f64>, h: f64, mu: Option<f64>) -> Theorem {
    let n = e.nrows();
    let lay = Layout { n, blocks: 3 };
    let f0 = lay.row(&[(0, Coef::Matrix(e)), (1, Coef::Matrix(f))]);
    let pi1 = lay.row(&[(0, Coef::Scalar(1.0)), (1, Coef::Scalar(-1.0))]);
    let pi2 = lay.row(&[(1, Coef::Scalar(1.0)), (2, Coef::Scalar(-1.0))]);
    let sym = |name| Unknown {
        name,
        size: n,
        kind: Kind::Symmetric,
    };
    let (p, s, r, x, q) = (0, 1, 2, 3, 4);
    let mut unknowns = vec![
        sym("P"),
        sym("S"),
        sym("R"),
        Unknown {
            name: "X",
            size: n,
            kind: Kind::General,
        },
    ];
    if mu.is_some() {
        unknowns.push(sym("Q"));
    }
    let mut th = Theorem {
        unknowns,
        lmis: Vec::new(),
    };
    let mut terms = vec![
        Term::he(p, &lay.e(0), &f0, &[1.0]),
        Term::quad(s, &lay.e(0), &[1.0]),
        Term::quad(s, &lay.e(2), &[-1.0]),
        Term::quad(r, &f0, &[h, h]),
        Term::quad(r, &pi1, &[-1.0]),
        Term::quad(r, &pi2, &[-1.0]),
        Term::he(x, &pi1, &pi2, &[-1.0]),
    ];
    if let Some(mu) = mu {
        terms.push(Term::quad(q, &lay.e(0), &[1.0]));
        terms.push(Term::quad(q, &lay.e(1), &[-1.0]));
        terms.push(Term::quad(q, &lay.e(1), &[mu]));
    }
    let w = Layout { n, blocks: 2 };
    let rcc = Lmi {
        name: "[[R, X], [X^T, R]]".into(),
        sense: Sense::PositiveDefinite,
        size: 2 * n,
        terms: vec![
            Term::quad(r, &w.e(0), &[1.0]),
            Term::quad(r, &w.e(1), &[1.0]),
            Term::he(x, &w.e(0), &w.e(1), &[1.0]),
        ],
        scale: 1.0,
        block: Some(n),
    };
    let phi = Lmi {
        name: format!("Phi(h = {h})"),
        sense: Sense::NegativeDefinite,
        size: lay.dim(),
        terms,
        scale: 1.0,
        block: Some(n),
    };
    th.lmis = vec![th.positive(p), th.positive(s), th.positive(r)];
    if mu.is_some() {
        th.lmis.push(th.positive(q));
    }
    th.lmis.push(rcc);
    th.lmis.push(phi);
    th
}
