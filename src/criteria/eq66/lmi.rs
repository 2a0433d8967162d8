//! eq. 66 as an SDP over the [`sdp`] crate (Clarabel): the margin problem, its settings, and a
//! floating-point re-check of what the solver returns.
//!
//! For `w'(t) = E w(t) + F w(t - tau)` and `tau > 0`, find symmetric P, Q, R (size N) with
//!
//! ```text
//! N1 = (E+F)^T P + P (E+F) + tau E^T R E + Q
//! M  = [[ N1,            P F,      tau E^T R F     ],
//!       [ F^T P,        -R / tau,  0               ],
//!       [ tau F^T R E,   0,        tau F^T R F - Q ]]     P, Q, R > 0, M < 0.
//! ```
//!
//! (docs/math.md section 4: Young's inequality on the cross term, then a Schur complement; a
//! certificate at h covers every delay in [0, h].) The condition is homogeneous in (P, Q, R),
//! so strict feasibility is decided by the margin problem: maximise t subject to
//! `P, Q, R >= t I`, `-M >= t I` and `tr P + tr Q + tr R = 1`, accepting only
//! `t >= threshold` ([`LmiSettings::threshold`]). The returned matrices are re-checked here
//! by a floating-point eigenvalue computation (a solver's claim that fails it is reported
//! inconclusive); the proof proper is the exact check of [`super::exact`] in [`crate::proof`].

use super::super::settings::LmiSettings;
use crate::model::DelaySystem;
use faer::{Mat, MatRef, Side};
use sdp::{BlockMatrix, MatExpr, Problem, Sense, StrictOutcome, SymVar};

/// P, Q, R satisfying eq. 66 at `delay` with strictness margin `margin` (the solver's claim;
/// the independent proof is `crate::proof`).
#[derive(Clone, Debug)]
pub struct Eq66Solution {
    /// The delay tau the certificate is for.
    pub delay: f64,
    /// Lyapunov matrix P (trace-normalised with Q and R).
    pub p: Mat<f64>,
    /// Q of the Krasovskii term.
    pub q: Mat<f64>,
    /// R of the Krasovskii double-integral term.
    pub r: Mat<f64>,
    /// The solver's margin t: `P, Q, R >= t I`, `-M >= t I` (up to solver tolerance).
    pub margin: f64,
}

/// The answer of one eq. 66 solve.
#[derive(Clone, Debug)]
pub enum Eq66Outcome {
    /// Strictly feasible; the solution passed a floating-point eigenvalue re-check.
    Feasible(Eq66Solution),
    /// Strictly infeasible (or margin not above the threshold); `detail` says which.
    /// `margin` is the solver's best margin when it has one.
    Infeasible { margin: Option<f64>, detail: String },
    /// The solver could not decide (almost solved, max iterations, numerical error).
    Inconclusive { detail: String },
    /// Refused before solving: the estimated memory exceeds the limit (`detail` says how much).
    TooLarge { detail: String },
}

/// The eq. 66 block matrix as an expression in the variables (P, Q, R), written block by
/// block as in the paper.
fn m_expr(e: &Mat<f64>, f: &Mat<f64>, tau: f64, p: SymVar, q: SymVar, r: SymVar) -> BlockMatrix {
    let n = e.nrows();
    let ef = e + f;
    let (et, ft, eft) = (
        e.transpose().to_owned(),
        f.transpose().to_owned(),
        ef.transpose().to_owned(),
    );
    let var = MatExpr::var;
    let z = || MatExpr::zeros(n, n);
    // N1 = (E+F)^T P + P (E+F) + tau E^T R E + Q
    let n1 =
        var(p).left_mul(&eft) + var(p).right_mul(&ef) + tau * MatExpr::congruence(r, e) + var(q);
    let m12 = var(p).right_mul(f); //                    P F
    let m13 = tau * var(r).left_mul(&et).right_mul(f); // tau E^T R F
    let m21 = var(p).left_mul(&ft); //                   F^T P
    let m22 = (-1.0 / tau) * var(r); //                  -R / tau
    let m31 = tau * var(r).left_mul(&ft).right_mul(e); // tau F^T R E
    let m33 = tau * MatExpr::congruence(r, f) - var(q); // tau F^T R F - Q
    BlockMatrix::new(vec![
        vec![n1, m12, m13],
        vec![m21, m22, z()],
        vec![m31, z(), m33],
    ])
    .expect("eq. 66 block matrix is symmetric by construction")
}

/// One SDP: is eq. 66 strictly feasible at `tau > 0`?
pub fn solve(sys: &DelaySystem, tau: f64, settings: &LmiSettings) -> Eq66Outcome {
    let n = sys.e.nrows();
    if !(tau > 0.0 && tau.is_finite()) {
        return Eq66Outcome::Inconclusive {
            detail: format!("eq. 66 needs a finite delay tau > 0, got {tau}"),
        };
    }
    if n == 0 || sys.e.ncols() != n || sys.f.nrows() != n || sys.f.ncols() != n {
        return Eq66Outcome::Inconclusive {
            detail: format!(
                "E ({}x{}) and F ({}x{}) must be square of the same size",
                sys.e.nrows(),
                sys.e.ncols(),
                sys.f.nrows(),
                sys.f.ncols()
            ),
        };
    }
    let mut prob = Problem::new();
    let (p, q, r) = (prob.sym_var(n), prob.sym_var(n), prob.sym_var(n));
    let m = m_expr(&sys.e, &sys.f, tau, p, q, r);
    let built = (|| -> Result<(), sdp::SdpError> {
        for (name, v) in [("P", p), ("Q", q), ("R", r)] {
            prob.add_lmi(
                name,
                BlockMatrix::single(MatExpr::var(v))?,
                Sense::PositiveDefinite,
            )?;
        }
        prob.add_lmi("M (eq. 66)", m, Sense::NegativeDefinite)?;
        prob.add_trace_normalisation(&[p, q, r], 1.0)
    })();
    if let Err(e) = built {
        return Eq66Outcome::Inconclusive {
            detail: format!("building the eq. 66 SDP failed: {e}"),
        };
    }
    match sdp::strictly_feasible(&prob, &settings.strict()) {
        Err(e @ sdp::SdpError::TooLarge { .. }) => Eq66Outcome::TooLarge {
            detail: format!("eq. 66 for N = {n} states: {e}"),
        },
        Err(e) => Eq66Outcome::Inconclusive {
            detail: format!("eq. 66 SDP: {e}"),
        },
        Ok(StrictOutcome::NotStrictlyFeasible { margin, detail }) => Eq66Outcome::Infeasible {
            margin,
            detail: format!("eq. 66: {detail}"),
        },
        Ok(StrictOutcome::Inconclusive { detail, .. }) => Eq66Outcome::Inconclusive {
            detail: format!("eq. 66: {detail}"),
        },
        Ok(StrictOutcome::Feasible { margin, solution }) => {
            let sol = Eq66Solution {
                delay: tau,
                p: solution.value(p),
                q: solution.value(q),
                r: solution.value(r),
                margin,
            };
            match float_check(sys, &sol) {
                Ok(()) => Eq66Outcome::Feasible(sol),
                Err(why) => Eq66Outcome::Inconclusive {
                    detail: format!("eq. 66: solver claimed margin {margin:.3e} but {why}"),
                },
            }
        }
    }
}

/// Floating-point re-check of a claimed solution: `P, Q, R > 0` and `max eig M < 0` by
/// faer's symmetric eigenvalues (not a proof; see `crate::proof`).
fn float_check(sys: &DelaySystem, s: &Eq66Solution) -> Result<(), String> {
    let min_eig = |m: &Mat<f64>| {
        m.self_adjoint_eigenvalues(Side::Lower)
            .map(|v| v[0])
            .unwrap_or(f64::NAN)
    };
    for (name, v) in [("P", &s.p), ("Q", &s.q), ("R", &s.r)] {
        let l = min_eig(v);
        if l.is_nan() || l <= 0.0 {
            return Err(format!("min eig {name} = {l:.3e} is not > 0"));
        }
    }
    let m = m_matrix(
        sys.e.as_ref(),
        sys.f.as_ref(),
        s.delay,
        s.p.as_ref(),
        s.q.as_ref(),
        s.r.as_ref(),
    );
    let minus = -m;
    let l = min_eig(&minus);
    if l.is_nan() || l <= 0.0 {
        return Err(format!("max eig M = {:.3e} is not < 0", -l));
    }
    Ok(())
}

/// The block matrix M of eq. 66 in floating point (for diagnostics and tests; not a proof).
pub fn m_matrix(
    e: MatRef<f64>,
    f: MatRef<f64>,
    tau: f64,
    p: MatRef<f64>,
    q: MatRef<f64>,
    r: MatRef<f64>,
) -> Mat<f64> {
    let n = e.nrows();
    let ef = e + f;
    let n1 = ef.transpose() * p + p * &ef + (e.transpose() * r * e) * faer::Scale(tau) + q;
    let m12 = p * f;
    let m13 = (e.transpose() * r * f) * faer::Scale(tau);
    let m22 = r * faer::Scale(-1.0 / tau);
    let m33 = (f.transpose() * r * f) * faer::Scale(tau) - q;
    let mut m = Mat::zeros(3 * n, 3 * n);
    let mut put = |bi: usize, bj: usize, b: &Mat<f64>| {
        m.as_mut().submatrix_mut(bi * n, bj * n, n, n).copy_from(b)
    };
    put(0, 0, &n1);
    put(0, 1, &m12);
    put(1, 0, &m12.transpose().to_owned()); // F^T P
    put(0, 2, &m13);
    put(2, 0, &m13.transpose().to_owned()); // tau F^T R E
    put(1, 1, &m22);
    put(2, 2, &m33);
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Formulation;
    use faer::mat;

    fn system(e: Mat<f64>, f: Mat<f64>) -> DelaySystem {
        DelaySystem {
            e,
            f,
            formulation: Formulation::General,
        }
    }

    /// `E=[[-2,0],[0,-0.9]], F=[[-1,0],[-1,-1]]` (Gu, Kharitonov & Chen 2003; exact margin
    /// 6.1726). An independent CVXPY + Clarabel run of eq. 66 gave sup about 0.998.
    fn classic() -> DelaySystem {
        system(
            mat![[-2.0, 0.0], [0.0, -0.9]],
            mat![[-1.0, 0.0], [-1.0, -1.0]],
        )
    }

    /// Fig. 2 of the paper in reduced coordinates (docs/math.md section 3, pinned case):
    /// eta1 = 0.73, eta2 = 1.02, b_i = 0.8, the printed adjacency. N = 11.
    pub(crate) fn fig2_reduced() -> DelaySystem {
        // E and F are built here by hand from docs/math.md section 3, independently of
        // `crate::model::closed_loop`; only the printed adjacency is shared.
        let a = crate::model::examples::TAO2025_FIG2_ADJACENCY;
        let (n, eta1, eta2, b) = (6usize, 0.73, 1.02, 0.8);
        let l = Mat::from_fn(n, n, |i, j| {
            if i == j {
                a[i].iter().sum::<f64>()
            } else {
                -a[i][j]
            }
        });
        let big = 2 * n - 1;
        let mut e = Mat::zeros(big, big);
        let mut f = Mat::zeros(big, big);
        for i in 0..n - 1 {
            // z = S e_p, S = [-1, I]: z' = S e_q
            e[(i, n - 1)] = -1.0;
            e[(i, n - 1 + i + 1)] += 1.0;
        }
        for i in 0..n {
            for j in 0..n {
                e[(n - 1 + i, n - 1 + j)] = -eta2 * (l[(i, j)] + if i == j { b } else { 0.0 });
            }
            for j in 1..n {
                f[(n - 1 + i, j - 1)] = -eta1 * l[(i, j)];
            }
        }
        system(e, f)
    }

    fn min_eig(m: &Mat<f64>) -> f64 {
        m.self_adjoint_eigenvalues(Side::Lower).unwrap()[0]
    }

    fn feasible(sys: &DelaySystem, tau: f64) -> Eq66Solution {
        match solve(sys, tau, &LmiSettings::eq66()) {
            Eq66Outcome::Feasible(s) => s,
            other => panic!("tau = {tau}: expected feasible, got {other:?}"),
        }
    }

    fn assert_certificate(sys: &DelaySystem, s: &Eq66Solution) {
        // Independent eigenvalue checks of the returned matrices (faer, not the solver).
        for (name, v) in [("P", &s.p), ("Q", &s.q), ("R", &s.r)] {
            assert!(min_eig(v) > 0.0, "{name} not > 0: {}", min_eig(v));
            assert!(
                (v - v.transpose()).norm_max() == 0.0,
                "{name} not symmetric"
            );
        }
        let m = m_matrix(
            sys.e.as_ref(),
            sys.f.as_ref(),
            s.delay,
            s.p.as_ref(),
            s.q.as_ref(),
            s.r.as_ref(),
        );
        let top = -min_eig(&-&m);
        assert!(top < 0.0, "max eig M = {top}");
        // The margin claimed by the solver is consistent with the eigenvalues (to tolerance).
        assert!(
            -top >= s.margin * 0.99 - 1e-8,
            "max eig M = {top}, margin {}",
            s.margin
        );
        let tr: f64 = (0..s.p.nrows())
            .map(|i| s.p[(i, i)] + s.q[(i, i)] + s.r[(i, i)])
            .sum();
        assert!((tr - 1.0).abs() < 1e-6, "trace {tr}");
    }

    #[test]
    fn classic_system_feasible_below_and_infeasible_above_0_998() {
        let sys = classic();
        let s = feasible(&sys, 0.99);
        assert_certificate(&sys, &s);
        match solve(&sys, 1.01, &LmiSettings::eq66()) {
            Eq66Outcome::Infeasible { margin, .. } => assert!(margin.unwrap_or(-1.0) < 1e-7),
            other => panic!("tau = 1.01: expected infeasible, got {other:?}"),
        }
    }

    #[test]
    fn singular_e_plus_f_is_infeasible_at_every_delay() {
        // E + F = [[0, 1], [0, -1]] has the eigenvalue 0 (docs/math.md section 2: the (1,1) block
        // forces (E+F)^T P + P (E+F) < 0, impossible with E+F singular).
        let sys = system(mat![[-1.0, 1.0], [0.0, -1.0]], mat![[1.0, 0.0], [0.0, 0.0]]);
        let ef = &sys.e + &sys.f;
        assert_eq!(ef[(0, 0)] * ef[(1, 1)] - ef[(0, 1)] * ef[(1, 0)], 0.0);
        for tau in [1e-3, 0.1, 0.5, 1.0, 3.0] {
            match solve(&sys, tau, &LmiSettings::eq66()) {
                Eq66Outcome::Infeasible { .. } => {}
                other => panic!("tau = {tau}: expected infeasible, got {other:?}"),
            }
        }
    }

    #[test]
    fn fig2_reduced_system_certified_at_1_75_not_at_1_80() {
        // Expected sup about 1.77 s (docs/math.md section 7, independent reference).
        let sys = fig2_reduced();
        let s = feasible(&sys, 1.75);
        assert_certificate(&sys, &s);
        assert!(matches!(
            solve(&sys, 1.80, &LmiSettings::eq66()),
            Eq66Outcome::Infeasible { .. }
        ));
    }

    #[test]
    fn m_matrix_matches_scalar_closed_form() {
        // N = 1: every block is a scalar product, written out by hand.
        let (e, f, tau, p, q, r) = (-2.0, 0.5, 0.7, 1.3, 0.4, 0.9);
        let m = m_matrix(
            mat![[e]].as_ref(),
            mat![[f]].as_ref(),
            tau,
            mat![[p]].as_ref(),
            mat![[q]].as_ref(),
            mat![[r]].as_ref(),
        );
        let want = [
            [
                2.0 * (e + f) * p + tau * e * r * e + q,
                p * f,
                tau * e * r * f,
            ],
            [f * p, -r / tau, 0.0],
            [tau * f * r * e, 0.0, tau * f * r * f - q],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!((m[(i, j)] - want[i][j]).abs() < 1e-15, "({i},{j})");
            }
        }
    }

    #[test]
    fn expression_layer_matches_m_matrix() {
        // The SDP's block matrix (sdp expressions) equals the dense m_matrix at arbitrary
        // symmetric P, Q, R: the two codings of eq. 66 agree.
        let sys = fig2_reduced();
        let n = sys.dim();
        let mut prob = Problem::new();
        let (p, q, r) = (prob.sym_var(n), prob.sym_var(n), prob.sym_var(n));
        let block = m_expr(&sys.e, &sys.f, 0.8, p, q, r);
        let val = |k: usize| {
            Mat::from_fn(n, n, |i, j| {
                ((i + j + k) % 5) as f64 - 1.5 + (i * j) as f64 * 0.01
            })
        };
        let (pv, qv, rv) = (val(0), val(1), val(2));
        let got = block.eval(
            &|v| {
                if v == p {
                    pv.clone()
                } else if v == q {
                    qv.clone()
                } else {
                    rv.clone()
                }
            },
            &|_| 0.0,
        );
        let want = m_matrix(
            sys.e.as_ref(),
            sys.f.as_ref(),
            0.8,
            pv.as_ref(),
            qv.as_ref(),
            rv.as_ref(),
        );
        assert!((&got - &want).norm_max() < 1e-12);
    }

    #[test]
    fn invalid_delay_is_inconclusive_not_a_panic() {
        assert!(matches!(
            solve(&classic(), 0.0, &LmiSettings::eq66()),
            Eq66Outcome::Inconclusive { .. }
        ));
        assert!(matches!(
            solve(&classic(), f64::NAN, &LmiSettings::eq66()),
            Eq66Outcome::Inconclusive { .. }
        ));
    }

    #[test]
    fn tightened_settings_are_tighter() {
        let s = LmiSettings::eq66();
        let t = s.tightened();
        assert!(t.tol_gap < s.tol_gap && t.tol_feas < s.tol_feas && t.max_iter > s.max_iter);
        assert_eq!(s.to_json()["kkt"], "faer");
    }
}
