//! `--criterion wirtinger`: the Wirtinger-based criteria of Seuret & Gouaisbaut (Automatica 49
//! (2013) 2860-2866): for constant delays their Theorem 5 (order 1 of the Bessel-Legendre
//! hierarchy, [`super::bessel_legendre`]); for time-varying delays their theorem for them, the
//! Wirtinger-based inequality on both pieces of the delay interval combined reciprocally
//! convexly.
//!
//! **Time-varying theorem.** For `x' = A x(t) + A_d x(t - tau(t))` (`A = E`, `A_d = F`),
//! `0 <= tau(t) <= h`, with
//! `Omega_1 = (1/tau) int_{t-tau}^t x`, `Omega_2 = (1/(h - tau)) int_{t-h}^{t-tau} x`,
//! `xi = [x(t); x(t - tau); x(t - h); Omega_1; Omega_2]` (blocks `e_0 .. e_4`),
//! `F_0 = A e_0 + A_d e_1` and the functional
//!
//! ```text
//! V = x~^T P x~ + int_{t-h}^t x^T S x + h int_{-h}^0 int_{t+s}^t x'^T R x'  [+ int_{t-tau(t)}^t x^T Q x],
//! x~ = [x(t); int_{t-h}^t x] = G(tau) xi,   G(tau) = [e_0; tau e_3 + (h - tau) e_4],
//! x~' = H xi,                               H = [F_0; e_0 - e_2],
//! ```
//!
//! the Wirtinger-based inequality on `[t - tau, t]` and on `[t - h, t - tau]` and the
//! reciprocally convex combination with `R~ = diag(R, 3R)`, `W = [[R~, X], [X^T, R~]] >= 0`
//! (X of size 2n) give `V' <= xi^T Phi(tau) xi`,
//!
//! ```text
//! Phi(tau) = He(G(tau)^T P H) + e_0^T S e_0 - e_2^T S e_2 + h^2 F_0^T R F_0 - Pi^T W Pi
//!            [+ e_0^T Q e_0 - (1 - mu) e_1^T Q e_1],
//! Pi = [e_0 - e_1; e_0 + e_1 - 2 e_3; e_1 - e_2; e_1 + e_2 - 2 e_4].
//! ```
//!
//! `Phi(tau)` is affine in tau, so `Phi(0) < 0` and `Phi(h) < 0` give `Phi(tau(t)) < 0` for every
//! value the delay takes (at `tau = 0` take `Omega_1 = x(t)`, at `tau = h` `Omega_2 = x(t - h)`:
//! the empty piece's bound vanishes). Together with `P, S, R > 0` and `W > 0` the theorem proves
//! asymptotic stability for every measurable `tau(t)` in `[0, h]` ([`Coverage::Any`]) without Q,
//! and for every `tau(t)` in `[0, h]` with `tau' <= mu` ([`Coverage::Rate`]) with Q (the paper
//! states `|tau'| <= mu`; only the upper bound enters, through `-(1 - tau') <= -(1 - mu)` and
//! `Q > 0`). (Relaxing `P > 0` to `P + diag(0, S) / h > 0`, as the constant-delay hierarchy
//! does, certified the same delays to 4 digits on the classic example and would cost the
//! monotonicity argument below, so the paper's `P > 0` is kept.)
//!
//! **Monotonicity.** Unknowns feasible at h give feasible unknowns at every `h' < h`: take
//! `P' = D P D` with `D = diag(I, (h / h') I)`. At the vertices `D G'(0) = D [e_0; h' e_4] =
//! G(0)` and `D G'(h') = G(h)`, so `He(G'^T P' H)` is the same matrix; `h'^2 F_0^T R F_0 <= h^2
//! F_0^T R F_0`; every other term and condition is independent of h; and `P' > 0`. So the
//! certified set is an interval `(0, h*)`, as [`super::ksection`] assumes.
//!
//! **Exactness.** Coefficients are copies of h, of entries of E and F, of small integers, and
//! `mu'` (the binary64 just above mu, as in [`super::jensen`]); `1 - mu` is `-Q + mu' Q`.

use faer::Mat;

use super::bessel_legendre::{BesselLegendre, Family};
use super::lkf::{self, Coef, Kind, Layout, Lmi, Term, Theorem, Unknown};
use super::settings::LmiSettings;
use super::tv::{class_argument, Functional, TimeVarying};
use super::{BuildContext, Criterion, CriterionError, DelayClass, Registration};
use crate::conditions::Sense;

/// How `--criterion wirtinger` is found.
pub const REGISTRATION: Registration = Registration {
    name: "wirtinger",
    usage: "wirtinger[:any|:rate:MU]",
    summary: "Seuret & Gouaisbaut (2013) Wirtinger-based criterion: constant delays in [0, h] \
              (Theorem 5), or with --delay-class any|rate:MU time-varying delays",
    build,
};

fn build(arg: &str, context: &BuildContext) -> Result<Box<dyn Criterion>, CriterionError> {
    let settings = LmiSettings::lkf().with_options(&context.sdp);
    Ok(match class_argument("wirtinger", arg, context)? {
        DelayClass::Constant => Box::new(BesselLegendre::new(1, Family::Wirtinger, settings)),
        class => Box::new(TimeVarying::new(Functional::Wirtinger, class, settings)),
    })
}

/// The time-varying theorem at `h` (module doc). `mu = None`: the class `any`; `Some(mu)`:
/// `tau' <= mu` with the LMI written for the binary64 `mu` given.
pub fn tv_theorem(e: &Mat<f64>, f: &Mat<f64>, h: f64, mu: Option<f64>) -> Theorem {
    let n = e.nrows();
    let lay = Layout { n, blocks: 5 };
    let c = Coef::Scalar;
    let f0 = lay.row(&[(0, Coef::Matrix(e)), (1, Coef::Matrix(f))]);
    let hh = lkf::stack(&[f0.clone(), lay.row(&[(0, c(1.0)), (2, c(-1.0))])]);
    // G(tau) at the two vertices: tau = 0 -> [e_0; h e_4], tau = h -> [e_0; h e_3].
    let g0 = lkf::stack(&[lay.e(0), lay.row(&[(4, c(h))])]);
    let gh = lkf::stack(&[lay.e(0), lay.row(&[(3, c(h))])]);
    // The four rows of Pi (Wirtinger pairs on both pieces).
    let eta = [
        lay.row(&[(0, c(1.0)), (1, c(-1.0))]),
        lay.row(&[(0, c(1.0)), (1, c(1.0)), (3, c(-2.0))]),
        lay.row(&[(1, c(1.0)), (2, c(-1.0))]),
        lay.row(&[(1, c(1.0)), (2, c(1.0)), (4, c(-2.0))]),
    ];
    let sym = |name, size| Unknown {
        name,
        size,
        kind: Kind::Symmetric,
    };
    let (p, s, r, x, q) = (0, 1, 2, 3, 4);
    let mut unknowns = vec![
        sym("P", 2 * n),
        sym("S", n),
        sym("R", n),
        Unknown {
            name: "X",
            size: 2 * n,
            kind: Kind::General,
        },
    ];
    if mu.is_some() {
        unknowns.push(sym("Q", n));
    }
    let mut th = Theorem {
        unknowns,
        lmis: Vec::new(),
    };
    let eta1 = lkf::stack(&[eta[0].clone(), eta[1].clone()]);
    let eta2 = lkf::stack(&[eta[2].clone(), eta[3].clone()]);
    let phi = |g: &Mat<f64>, name: String| {
        let mut terms = vec![
            Term::he(p, g, &hh, &[1.0]),
            Term::quad(s, &lay.e(0), &[1.0]),
            Term::quad(s, &lay.e(2), &[-1.0]),
            Term::quad(r, &f0, &[h, h]),
            Term::quad(r, &eta[0], &[-1.0]),
            Term::quad(r, &eta[1], &[-3.0]),
            Term::quad(r, &eta[2], &[-1.0]),
            Term::quad(r, &eta[3], &[-3.0]),
            Term::he(x, &eta1, &eta2, &[-1.0]),
        ];
        if let Some(mu) = mu {
            terms.push(Term::quad(q, &lay.e(0), &[1.0]));
            terms.push(Term::quad(q, &lay.e(1), &[-1.0]));
            terms.push(Term::quad(q, &lay.e(1), &[mu]));
        }
        Lmi {
            name,
            sense: Sense::NegativeDefinite,
            size: lay.dim(),
            terms,
            scale: 1.0,
            block: Some(n),
        }
    };
    // W = [[R~, X], [X^T, R~]], R~ = diag(R, 3R), in a layout of four blocks of size n.
    let w = Layout { n, blocks: 4 };
    let left = lkf::stack(&[w.e(0), w.e(1)]);
    let right = lkf::stack(&[w.e(2), w.e(3)]);
    let rcc = Lmi {
        name: "[[R~, X], [X^T, R~]], R~ = diag(R, 3R)".into(),
        sense: Sense::PositiveDefinite,
        size: 4 * n,
        terms: vec![
            Term::quad(r, &w.e(0), &[1.0]),
            Term::quad(r, &w.e(1), &[3.0]),
            Term::quad(r, &w.e(2), &[1.0]),
            Term::quad(r, &w.e(3), &[3.0]),
            Term::he(x, &left, &right, &[1.0]),
        ],
        scale: 1.0,
        block: Some(n),
    };
    th.lmis = vec![th.positive(p), th.positive(s), th.positive(r)];
    if mu.is_some() {
        th.lmis.push(th.positive(q));
    }
    th.lmis.push(rcc);
    th.lmis.push(phi(&g0, format!("Phi(tau = 0; h = {h})")));
    th.lmis.push(phi(&gh, format!("Phi(tau = h; h = {h})")));
    th
}
