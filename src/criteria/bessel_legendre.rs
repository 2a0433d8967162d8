//! The Bessel-Legendre hierarchy for constant delays (Seuret & Gouaisbaut, Systems & Control
//! Letters 81 (2015) 1-7, "Hierarchy of LMI conditions for the stability analysis of time-delay
//! systems"): order N = 0 is the Jensen-based criterion, N = 1 the Wirtinger-based criterion of
//! Seuret & Gouaisbaut (Automatica 49 (2013) 2860-2866, Theorem 5), and every order proves at
//! least as much as the one below it.
//!
//! **Notation.** The paper writes `x' = A x(t) + A_d x(t - h)` with state dimension n and
//! order N; here `A = E`, `A_d = F`, and n is the state dimension (the N of the rest of
//! delaycert), N the order ([`BesselLegendre::order`]). The shifted Legendre polynomials
//! on `[-h, 0]` are `L_k(u) = P_k(2 (u + h) / h - 1)` (`L_k(0) = 1`, `L_k(-h) = (-1)^k`,
//! `int L_j L_k = h / (2k + 1) delta_jk`), and
//!
//! ```text
//! Omega_k(t) = (1/h) int_{-h}^0 L_k(u) x(t + u) du,         k = 0, ..., N - 1,
//! xi_N       = [x(t); x(t - h); Omega_0; ...; Omega_{N-1}]   (N + 2 blocks),
//! x_N        = [x(t); h Omega_0; ...; h Omega_{N-1}]          (N + 1 blocks).
//! ```
//!
//! **Functional** (the paper's `V_N`): `V_N = x_N^T P_N x_N + int_{t-h}^t x^T S x
//! + h int_{-h}^0 int_{t+s}^t x'^T R x'`. Integrating by parts with
//! `L_k' = (2/h) sum_{j < k, k - j odd} (2j + 1) L_j` gives
//!
//! ```text
//! int_{-h}^0 L_k(u) x'(t + u) du = Gamma_k xi_N,
//! Gamma_k = e_0 - (-1)^k e_1 - sum_{j < k} (2j + 1) (1 - (-1)^{k + j}) e_{2 + j},
//! ```
//!
//! so `x_N' = F_N xi_N` with `F_N = [A e_0 + A_d e_1; Gamma_0; ...; Gamma_{N-1}]` and
//! `x_N = G_N(h) xi_N` with `G_N(h) = [e_0; h e_2; ...; h e_{N+1}]`. The Bessel-Legendre
//! inequality (the paper's lemma),
//! `h int_{t-h}^t x'^T R x' >= sum_{k=0}^N (2k + 1) (Gamma_k xi)^T R (Gamma_k xi)`,
//! then bounds `V_N'` by `xi_N^T Phi_N(h) xi_N` with
//!
//! ```text
//! Phi_N(h) = He(G_N(h)^T P_N F_N) + e_0^T S e_0 - e_1^T S e_1 + h^2 F_0^T R F_0
//!            - sum_{k=0}^N (2k + 1) Gamma_k^T R Gamma_k,            F_0 = A e_0 + A_d e_1,
//! ```
//!
//! and the paper's stability theorem of order N is: `S > 0, R > 0, Phi_N(h) < 0` and
//!
//! ```text
//! P_N(h) = P_N + (1/h) diag(0, S, 3 S, ..., (2N - 1) S) > 0
//! ```
//!
//! prove the system stable for the constant delay h. `P_N(h) > 0` is the paper's relaxation of
//! `P_N > 0`: Bessel's inequality on `int_{t-h}^t x^T S x` gives `V_N >= x_N^T P_N(h) x_N`, so
//! `P_N` itself need not be definite. (With `P_N > 0` instead, order 2 certifies 6.1579 s on the
//! classic example instead of the published 6.1689 s, measured here.) N = 0 has no integral
//! state: `P_0 > 0`, `Phi_0 = He(e_0^T P F_0) + ... - (e_0 - e_1)^T R (e_0 - e_1)` (Jensen);
//! N = 1 adds `3 (x + x_h - 2 Omega_0)^T R (...)` and the state `int x` (Wirtinger, Seuret &
//! Gouaisbaut 2013, Theorem 5, with its `P > 0` relaxed the same way).
//!
//! **Interval coverage (docs/math.md section 4b).** As printed, the theorem proves the one
//! delay h, and stability can switch inside `[0, h]` (docs/math.md section 7's example is unstable at
//! 0 and stable on (0.1002, 1.7179)). For fixed unknowns `Phi_N(tau)` is the sum of a part affine
//! in tau and `tau^2 F_0^T R F_0` with `R > 0`, so it is matrix-convex in tau:
//! `Phi_N(tau) <= (1 - tau/h) Phi_N(0) + (tau/h) Phi_N(h)`. With [`Ends::Interval`] (the default)
//! the certificate proves **both ends**, `Phi_N(h) < 0` and `Phi_N(0) < 0`, with the same
//! unknowns, hence `Phi_N(tau) < 0` for every tau in `(0, h]`, and `E + F` is Hurwitz (at
//! `xi = [v; v; v; 0; ...]` every `Gamma_k xi` vanishes and `xi^T Phi_N(0) xi =
//! v^T He(P_11 (A + A_d)) v`, with `P_11 > 0` the leading block of `P_N(h)`). The positivity
//! condition holds at every `tau` in `(0, h]` too: `tau P_N + D = (tau/h) (h P_N + D) +
//! (1 - tau/h) D` with `D = diag(0, S, 3S, ...) >= 0`. So a certificate at h covers every
//! constant delay in `[0, h]`: [`Coverage::ConstantInterval`]. For N = 0,
//! `Phi_0(h) - Phi_0(0) = h^2 F_0^T R F_0 >= 0`, so `Phi_0(0) < 0` follows from `Phi_0(h) < 0`
//! and is not proven separately. The same argument makes the set of certified delays an
//! interval `(0, h*)`, as [`super::ksection`] assumes: unknowns that prove both ends at h prove
//! both ends at every smaller delay (convexity again, and the positivity argument above). The
//! extra condition `Phi_N(0) < 0` costs reach only where the printed point criterion would
//! certify a delay that the interval does not support (on the classic example: nothing, at
//! every order from 0 to 4, measured here).
//!
//! **Exactness.** Every entry of `G_N(h)`, `F_N`, `Gamma_k` is a copy of h, of an entry of E or
//! F, or a small integer, and `h^2` is applied as two exact factors, so the conditions are formed
//! exactly ([`super::lkf`]). The one condition that divides by h, `P_N(h) > 0`, is proven as
//! `h P_N + diag(0, S, 3S, ...) > 0` (`scale = h`: the proven margin is its smallest eigenvalue
//! over h); every other condition has `scale = 1`.

use faer::Mat;

use super::lkf::{self, Coef, Kind, Layout, Lmi, Term, Theorem, Unknown};
use super::settings::LmiSettings;
use super::{BuildContext, Coverage, Criterion, CriterionError, Registration, SolveOutcome};
use crate::conditions::{Condition, ExactSystem, Sense, ShapeError, Unknowns};
use crate::model::DelaySystem;

/// The largest order accepted (`bessel-legendre:N`). The SDP of order N has `(N + 1) n` rows in
/// `P_N` and two LMIs of side `(N + 2) n`, so its cost grows like `N^6` for a fixed state
/// dimension n. Measured on the classic example (release build, 22 solves each): order 3
/// certifies 6.17248 s at 13 ms of CPU per solve, order 4 6.17255 s (the bracket then closes on
/// the exact margin 6.1725814 s), orders 5 to 8 add nothing, at 30 to 110 ms per solve, and from
/// order 6 on the solver starts leaving probes near the end undecided. Higher orders would cost
/// more and prove no more.
pub const MAX_ORDER: usize = 8;

/// How `--criterion bessel-legendre:N` is found.
pub const REGISTRATION: Registration = Registration {
    name: "bessel-legendre",
    usage: "bessel-legendre:N",
    summary: "Seuret & Gouaisbaut (2015) Bessel-Legendre hierarchy of order N = 0..8, constant delays in [0, h]",
    build,
};

fn build(arg: &str, context: &BuildContext) -> Result<Box<dyn Criterion>, CriterionError> {
    let spec = format!("bessel-legendre:{arg}");
    let accepted = format!("write bessel-legendre:N with an integer order N from 0 to {MAX_ORDER}");
    if arg.is_empty() {
        return Err(CriterionError::Argument {
            spec: "bessel-legendre".into(),
            message: format!("the order is missing; {accepted}"),
        });
    }
    let order: usize = match arg.parse::<i64>() {
        Ok(v) if (0..=MAX_ORDER as i64).contains(&v) => v as usize,
        Ok(v) if v < 0 => {
            return Err(CriterionError::Argument {
                spec,
                message: format!("the order must not be negative, got {v}; {accepted}"),
            })
        }
        Ok(v) => {
            return Err(CriterionError::Argument {
                spec,
                message: format!(
                    "order {v} is above the maximum {MAX_ORDER} (the SDP grows like N^6 and higher orders \
                     add nothing measurable); {accepted}"
                ),
            })
        }
        Err(_) => {
            return Err(CriterionError::Argument {
                spec,
                message: format!("`{arg}` is not an integer; {accepted}"),
            })
        }
    };
    Ok(Box::new(BesselLegendre::new(
        order,
        Family::Hierarchy,
        LmiSettings::lkf().with_options(&context.sdp),
    )))
}

/// Which delays one certificate proves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ends {
    /// `Phi_N(h) < 0` and `Phi_N(0) < 0`: every constant delay in `[0, h]` (the default).
    Interval,
    /// `Phi_N(h) < 0` only, as printed in the paper: the single delay h. Not usable for the
    /// gate ([`Coverage::ConstantPoint`] covers no class); kept to show what the interval
    /// argument adds.
    Point,
}

/// Under which name (and citation) the criterion runs: the same LMI is the Jensen-based
/// criterion at order 0 and the Wirtinger-based criterion at order 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// `jensen` (order 0).
    Jensen,
    /// `wirtinger` (order 1).
    Wirtinger,
    /// `bessel-legendre:N`.
    Hierarchy,
}

/// The Bessel-Legendre criterion of order N for constant delays.
#[derive(Clone, Debug)]
pub struct BesselLegendre {
    /// The order N (0 to [`MAX_ORDER`]).
    pub order: usize,
    /// Which delays a certificate proves.
    pub ends: Ends,
    /// The name it runs under.
    pub family: Family,
    /// Solver settings of the first attempt.
    pub settings: LmiSettings,
}

impl BesselLegendre {
    /// The interval form of order `order` (clamped to [`MAX_ORDER`]).
    pub fn new(order: usize, family: Family, settings: LmiSettings) -> BesselLegendre {
        BesselLegendre {
            order: order.min(MAX_ORDER),
            ends: Ends::Interval,
            family,
            settings,
        }
    }

    /// The paper's point form (the single delay h).
    pub fn point(order: usize) -> BesselLegendre {
        BesselLegendre {
            ends: Ends::Point,
            ..BesselLegendre::new(order, Family::Hierarchy, LmiSettings::lkf())
        }
    }

    fn label(&self) -> String {
        match self.family {
            Family::Jensen => "the Jensen-based criterion".into(),
            Family::Wirtinger => "the Wirtinger-based criterion".into(),
            Family::Hierarchy => format!("Bessel-Legendre order {}", self.order),
        }
    }
}

/// The theorem of order `order` at delay `h` for `x' = E x + F x(t - h)` (module doc).
pub fn theorem(e: &Mat<f64>, f: &Mat<f64>, h: f64, order: usize, ends: Ends) -> Theorem {
    let n = e.nrows();
    let lay = Layout {
        n,
        blocks: order + 2,
    };
    let f0 = lay.row(&[(0, Coef::Matrix(e)), (1, Coef::Matrix(f))]);
    let sign = |k: usize| if k % 2 == 0 { 1.0 } else { -1.0 };
    // Gamma_k = e_0 - (-1)^k e_1 - sum_{j<k} (2j+1)(1 - (-1)^{k+j}) e_{2+j}
    let gamma: Vec<Mat<f64>> = (0..=order)
        .map(|k| {
            let mut parts = vec![(0, Coef::Scalar(1.0)), (1, Coef::Scalar(-sign(k)))];
            for j in 0..k {
                let c = (2 * j + 1) as f64 * (1.0 - sign(k + j));
                if c != 0.0 {
                    parts.push((2 + j, Coef::Scalar(-c)));
                }
            }
            lay.row(&parts)
        })
        .collect();
    // F_N = [F_0; Gamma_0; ...; Gamma_{N-1}]
    let mut fn_rows = vec![f0.clone()];
    fn_rows.extend(gamma[..order].iter().cloned());
    let f_n = lkf::stack(&fn_rows);
    // G_N(tau) = [e_0; tau e_2; ...; tau e_{N+1}]
    let g = |tau: f64| {
        let mut rows = vec![lay.e(0)];
        rows.extend((0..order).map(|j| lay.row(&[(2 + j, Coef::Scalar(tau))])));
        lkf::stack(&rows)
    };
    const P: usize = 0;
    const S: usize = 1;
    const R: usize = 2;
    let mut th = Theorem {
        unknowns: vec![
            Unknown {
                name: "P",
                size: (order + 1) * n,
                kind: Kind::Symmetric,
            },
            Unknown {
                name: "S",
                size: n,
                kind: Kind::Symmetric,
            },
            Unknown {
                name: "R",
                size: n,
                kind: Kind::Symmetric,
            },
        ],
        lmis: Vec::new(),
    };
    let phi = |tau: f64, name: String| {
        let mut terms = vec![
            Term::he(P, &g(tau), &f_n, &[1.0]),
            Term::quad(S, &lay.e(0), &[1.0]),
            Term::quad(S, &lay.e(1), &[-1.0]),
        ];
        if tau != 0.0 {
            terms.push(Term::quad(R, &f0, &[tau, tau]));
        }
        for (k, gk) in gamma.iter().enumerate() {
            terms.push(Term::quad(R, gk, &[-((2 * k + 1) as f64)]));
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
    let positivity = if order > 0 {
        // h P_N + diag(0, S, 3 S, ..., (2N - 1) S) > 0: P_N + diag(0, S_N) / h > 0 scaled by h.
        let xl = Layout {
            n,
            blocks: order + 1,
        };
        let mut terms = vec![Term::quad(P, &Mat::identity(xl.dim(), xl.dim()), &[h])];
        for k in 0..order {
            terms.push(Term::quad(S, &xl.e(k + 1), &[(2 * k + 1) as f64]));
        }
        Lmi {
            name: format!("P_{order}(h = {h}) = P + diag(0, S, 3S, ...) / h"),
            sense: Sense::PositiveDefinite,
            size: xl.dim(),
            terms,
            scale: h,
            block: Some(n),
        }
    } else {
        th.positive(P)
    };
    th.lmis = vec![positivity, th.positive(S), th.positive(R)];
    th.lmis.push(phi(h, format!("Phi_{order}(tau = {h})")));
    if ends == Ends::Interval && order > 0 {
        th.lmis.push(phi(0.0, format!("Phi_{order}(tau = 0)")));
    }
    th
}

/// `Err` describing why a delay or a system cannot be solved.
pub(crate) fn check_input(sys: &DelaySystem, delay: f64) -> Result<(), String> {
    if !(delay > 0.0 && delay.is_finite()) {
        return Err(format!("needs a finite delay h > 0, got {delay}"));
    }
    let n = sys.e.nrows();
    if n == 0 || sys.e.ncols() != n || sys.f.nrows() != n || sys.f.ncols() != n {
        return Err(format!(
            "E ({}x{}) and F ({}x{}) must be square of the same size",
            sys.e.nrows(),
            sys.e.ncols(),
            sys.f.nrows(),
            sys.f.ncols()
        ));
    }
    Ok(())
}

impl Criterion for BesselLegendre {
    fn spec(&self) -> String {
        let base = match self.family {
            Family::Jensen => "jensen".to_string(),
            Family::Wirtinger => "wirtinger".to_string(),
            Family::Hierarchy => format!("bessel-legendre:{}", self.order),
        };
        match self.ends {
            Ends::Interval => base,
            Ends::Point => format!("{base} (point form)"),
        }
    }

    fn citation(&self) -> &'static str {
        match self.family {
            Family::Jensen => {
                "Gu (2000), An integral inequality in the stability problem of time-delay systems, \
                 IEEE CDC (Jensen's inequality); as order 0 of Seuret & Gouaisbaut (2015), Syst. Control \
                 Lett. 81:1-7, stability theorem of order 0; proven at both ends of [0, h]"
            }
            Family::Wirtinger => {
                "Seuret & Gouaisbaut (2013), Wirtinger-based integral inequality: application to \
                 time-delay systems, Automatica 49(9):2860-2866, Theorem 5 (order 1 of their 2015 \
                 hierarchy); proven at both ends of [0, h]"
            }
            Family::Hierarchy => {
                "Seuret & Gouaisbaut (2015), Hierarchy of LMI conditions for the stability analysis of \
                 time-delay systems, Syst. Control Lett. 81:1-7, stability theorem of order N (Bessel-Legendre \
                 inequality); proven at both ends of [0, h]"
            }
        }
    }

    fn coverage(&self) -> Coverage {
        match self.ends {
            Ends::Interval => Coverage::ConstantInterval,
            Ends::Point => Coverage::ConstantPoint,
        }
    }

    fn solve(&self, sys: &DelaySystem, delay: f64, attempt: usize) -> SolveOutcome {
        if let Err(detail) = check_input(sys, delay) {
            return SolveOutcome::Inconclusive {
                detail: format!("{}: {detail}", self.label()),
            };
        }
        let mut s = self.settings.clone();
        for _ in 0..attempt {
            s = s.tightened();
        }
        let th = theorem(&sys.e, &sys.f, delay, self.order, self.ends);
        lkf::solve(&th, &s, delay, &self.label())
    }

    fn conditions(
        &self,
        sys: &ExactSystem,
        delay: f64,
        unknowns: &Unknowns,
    ) -> Result<Vec<Condition>, ShapeError> {
        lkf::exact_conditions_of(
            sys,
            &|e, f| theorem(e, f, delay, self.order, self.ends),
            unknowns,
        )
    }

    fn settings(&self) -> serde_json::Value {
        let mut v = self.settings.to_json();
        v["order"] = self.order.into();
        v["ends"] = match self.ends {
            Ends::Interval => "tau = 0 and tau = h".into(),
            Ends::Point => "tau = h".into(),
        };
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Formulation;
    use faer::mat;

    fn classic() -> DelaySystem {
        DelaySystem {
            e: mat![[-2.0, 0.0], [0.0, -0.9]],
            f: mat![[-1.0, 0.0], [-1.0, -1.0]],
            formulation: Formulation::General,
        }
    }

    #[test]
    fn gamma_rows_are_the_legendre_integrals() {
        // N = 3, n = 1: Gamma_0 = x - x_h, Gamma_1 = x + x_h - 2 O0, Gamma_2 = x - x_h - 6 O1,
        // Gamma_3 = x + x_h - 2 O0 - 10 O2 (integration by parts of L_k against x').
        let e = mat![[-1.0]];
        let f = mat![[0.5]];
        let th = theorem(&e, &f, 2.0, 3, Ends::Interval);
        // Recover the Gamma_k from the R terms of Phi(h): quad terms with factor -(2k+1).
        let phi = &th.lmis[3];
        let gammas: Vec<Vec<f64>> = phi
            .terms
            .iter()
            .filter(|t| t.var == 2 && t.factors.len() == 1)
            .map(|t| (0..5).map(|j| t.left[(0, j)]).collect())
            .collect();
        assert_eq!(
            gammas,
            vec![
                vec![1.0, -1.0, 0.0, 0.0, 0.0],
                vec![1.0, 1.0, -2.0, 0.0, 0.0],
                vec![1.0, -1.0, 0.0, -6.0, 0.0],
                vec![1.0, 1.0, -2.0, 0.0, -10.0],
            ]
        );
        assert_eq!(th.lmis.len(), 5, "P, S, R, Phi(h), Phi(0)");
        assert_eq!(th.unknowns[0].size, 4);
    }

    #[test]
    fn order_zero_proves_only_phi_at_h() {
        let sys = classic();
        let th = theorem(&sys.e, &sys.f, 1.0, 0, Ends::Interval);
        assert_eq!(th.lmis.len(), 4);
    }

    #[test]
    fn spec_argument_errors_name_the_accepted_values() {
        let ctx = BuildContext::default();
        for (arg, needle) in [
            ("-1", "must not be negative"),
            ("x", "is not an integer"),
            ("99", "above the maximum 8"),
            ("", "the order is missing"),
            ("1.5", "is not an integer"),
        ] {
            let e = build(arg, &ctx).err().expect("rejected");
            let s = e.to_string();
            assert!(s.contains(needle), "{arg}: {s}");
            assert!(s.contains("from 0 to 8"), "{arg}: {s}");
        }
        assert_eq!(build("3", &ctx).unwrap().spec(), "bessel-legendre:3");
    }
}
