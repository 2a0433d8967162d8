//! End-to-end LMI tests on the default backend: Lyapunov feasibility (Hurwitz, unstable,
//! marginal), a known-optimum SDP, structural errors, and the iteration-limit outcome. Every
//! feasible answer is checked by an independent eigenvalue computation of the returned
//! matrices, not just by the solver's status.

use faer::{mat, Mat, Side};
use sdp::*;

fn eigvals(m: &Mat<f64>) -> Vec<f64> {
    m.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

fn lyapunov(a: &Mat<f64>) -> (Problem, SymVar, BlockMatrix) {
    let n = a.nrows();
    let mut p = Problem::new();
    let x = p.sym_var(n);
    let lyap = MatExpr::var(x).left_mul(&a.transpose().to_owned()) + MatExpr::var(x).right_mul(a);
    let lmi = BlockMatrix::single(lyap).unwrap();
    p.add_lmi("lyapunov", lmi.clone(), Sense::NegativeDefinite)
        .unwrap();
    p.add_lmi(
        "P",
        BlockMatrix::single(MatExpr::var(x)).unwrap(),
        Sense::PositiveDefinite,
    )
    .unwrap();
    p.add_trace_normalisation(&[x], 1.0).unwrap();
    (p, x, lmi)
}

#[test]
fn lyapunov_feasible_for_hurwitz_matrix_and_residuals_hold() {
    // Eigenvalues -1, -2, -0.5 (upper triangular), strongly non-normal.
    let a = mat![[-1.0, 5.0, 0.0], [0.0, -2.0, 3.0], [0.0, 0.0, -0.5]];
    let (p, x, lmi) = lyapunov(&a);
    match strictly_feasible(&p, &StrictSettings::default()).unwrap() {
        StrictOutcome::Feasible { margin, solution } => {
            let pv = solution.value(x);
            let lp = solution.eval_block(&lmi);
            let (ep, el) = (eigvals(&pv), eigvals(&lp));
            // Independent check: P > 0 and A^T P + P A < 0 with at least the claimed margin
            // (up to the solver's feasibility tolerance).
            assert!(
                ep[0] >= margin * (1.0 - 1e-4),
                "min eig P = {} < margin {margin}",
                ep[0]
            );
            assert!(
                el[2] <= -margin * (1.0 - 1e-4),
                "max eig A'P+PA = {} > -margin {margin}",
                el[2]
            );
            let tr: f64 = (0..3).map(|i| pv[(i, i)]).sum();
            assert!((tr - 1.0).abs() < 1e-7);
            // Also recompute A^T P + P A directly from P (not through the expression layer).
            let direct = a.transpose() * &pv + &pv * &a;
            assert!((&direct - &lp).norm_max() < 1e-12);
        }
        other => panic!("expected feasible, got {other:?}"),
    }
}

#[test]
fn lyapunov_infeasible_with_unstable_eigenvalue() {
    let a = mat![[0.1, 1.0], [0.0, -1.0]];
    let (p, _, _) = lyapunov(&a);
    match strictly_feasible(&p, &StrictSettings::default()).unwrap() {
        StrictOutcome::NotStrictlyFeasible { margin, .. } => {
            // With A^T v = 0.1 v: v^T (A^T P + P A) v = 0.2 v^T P v, so -M >= t I and
            // P >= t I with t > 0 contradict each other: the supremum of t is <= 0.
            assert!(margin.unwrap() <= 1e-8, "margin {margin:?}");
        }
        other => panic!("expected not strictly feasible, got {other:?}"),
    }
}

#[test]
fn lyapunov_not_strictly_feasible_for_marginal_matrix() {
    // Eigenvalue exactly 0: v^T (A^T P + P A) v = 0 for the null vector, margin sup is 0.
    let a = mat![[0.0, 1.0], [0.0, -1.0]];
    let (p, _, _) = lyapunov(&a);
    match strictly_feasible(&p, &StrictSettings::default()).unwrap() {
        StrictOutcome::NotStrictlyFeasible { margin, .. } => {
            let m = margin.unwrap();
            assert!(m.abs() < 1e-6, "margin {m} should be ~0");
        }
        StrictOutcome::Inconclusive { margin, .. } => {
            // A marginal problem may also legitimately end inconclusive; never feasible.
            assert!(margin.unwrap_or(0.0) < 1e-6);
        }
        other => panic!("a marginal A must not be certified: {other:?}"),
    }
}

/// Minimise the largest eigenvalue of `A0 + x1 A1 + x2 A2`: min t s.t. t I - A(x) >= 0.
/// Checked against the eigenvalues of A(x*) computed independently, and against the
/// optimality condition that the optimum cannot be improved along a grid.
#[test]
fn min_max_eigenvalue_matches_independent_eigenvalues() {
    let a0 = mat![[2.0, 1.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0, -1.0]];
    let a1 = mat![[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 0.0]];
    let a2 = mat![[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let mut p = Problem::new();
    let t = p.scalar_var();
    let x1 = p.scalar_var();
    let x2 = p.scalar_var();
    let id = Mat::<f64>::identity(3, 3);
    let s = MatExpr::scalar_times(t, &id)
        - MatExpr::constant(&a0)
        - MatExpr::scalar_times(x1, &a1)
        - MatExpr::scalar_times(x2, &a2);
    p.add_lmi(
        "tI - A(x)",
        BlockMatrix::single(s).unwrap(),
        Sense::PositiveSemidefinite,
    )
    .unwrap();
    p.minimize(ScalarExpr::scalar(t)).unwrap();
    let sol = match solve(&p, &SolverSettings::default()).unwrap() {
        Outcome::Solved(s) => s,
        other => panic!("{other:?}"),
    };
    let (tv, v1, v2) = (sol.scalar(t), sol.scalar(x1), sol.scalar(x2));
    let ax = &a0 + &a1 * faer::Scale(v1) + &a2 * faer::Scale(v2);
    let lmax = |m: &Mat<f64>| *eigvals(m).last().unwrap();
    let at_opt = lmax(&ax);
    assert!(
        (tv - at_opt).abs() < 1e-6,
        "t = {tv}, lambda_max(A(x*)) = {at_opt}"
    );
    assert!((sol.objective - tv).abs() < 1e-12);
    // Independent: a fine grid search around x* never beats the SDP optimum.
    let mut best = f64::INFINITY;
    for i in -200..=200 {
        for j in -200..=200 {
            let (y1, y2) = (v1 + i as f64 * 0.01, v2 + j as f64 * 0.01);
            let m = &a0 + &a1 * faer::Scale(y1) + &a2 * faer::Scale(y2);
            best = best.min(lmax(&m));
        }
    }
    assert!(best >= at_opt - 1e-6, "grid found {best} < SDP {at_opt}");
    assert!(
        best <= at_opt + 1e-3,
        "grid best {best} far above SDP {at_opt}: grid too coarse?"
    );
}

/// A known optimum from Clarabel's own SDP example family: min tr(X) s.t. <C, X> = 1,
/// X >= 0, whose optimum is 1 / lambda_max(C) (attained at X = v v^T / lambda_max).
#[test]
fn trace_minimisation_matches_closed_form() {
    let c = mat![[1.0, 2.0, 4.0], [2.0, 3.0, 5.0], [4.0, 5.0, 6.0]];
    let mut p = Problem::new();
    let x = p.sym_var(3);
    p.add_lmi(
        "X",
        BlockMatrix::single(MatExpr::var(x)).unwrap(),
        Sense::PositiveSemidefinite,
    )
    .unwrap();
    p.add_equality(ScalarExpr::weighted_trace(&c, x) - ScalarExpr::constant(1.0))
        .unwrap();
    p.minimize(ScalarExpr::trace(x)).unwrap();
    let sol = match solve(&p, &SolverSettings::default()).unwrap() {
        Outcome::Solved(s) => s,
        other => panic!("{other:?}"),
    };
    let lmax = *eigvals(&c).last().unwrap();
    assert!(
        (sol.objective - 1.0 / lmax).abs() < 1e-7,
        "{} vs {}",
        sol.objective,
        1.0 / lmax
    );
    // Residuals: X >= 0 and <C, X> = 1 at the returned point.
    let xv = sol.value(x);
    assert!(eigvals(&xv)[0] > -1e-7);
    let cx = &c * &xv;
    assert!(((0..3).map(|i| cx[(i, i)]).sum::<f64>() - 1.0).abs() < 1e-7);
}

#[test]
fn primal_infeasible_problem_reports_certificate() {
    // X >= 0 and tr X = -1: impossible.
    let mut p = Problem::new();
    let x = p.sym_var(2);
    p.add_lmi(
        "X",
        BlockMatrix::single(MatExpr::var(x)).unwrap(),
        Sense::PositiveSemidefinite,
    )
    .unwrap();
    p.add_trace_normalisation(&[x], -1.0).unwrap();
    match solve(&p, &SolverSettings::default()).unwrap() {
        Outcome::Infeasible {
            kind: InfeasibilityKind::Primal,
            residual,
            ..
        } => assert!(residual < 1e-6, "residual {residual}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn asymmetric_block_is_rejected_with_block_position() {
    let mut p = Problem::new();
    let x = p.sym_var(2);
    let f = mat![[1.0, 2.0], [0.0, 1.0]];
    // Off-diagonal blocks X F and X F (should be X F and F^T X).
    let b = BlockMatrix::new(vec![
        vec![MatExpr::var(x), MatExpr::var(x).right_mul(&f)],
        vec![MatExpr::var(x).right_mul(&f), MatExpr::var(x)],
    ]);
    match b {
        Err(SdpError::Asymmetric { row, col, defect }) => {
            assert_eq!((row, col), (1, 0));
            assert!(defect > 1e-3);
        }
        other => panic!("{other:?}"),
    }
    // A diagonal block that is not symmetric on its own: A^T X alone.
    let single = BlockMatrix::single(MatExpr::var(x).left_mul(&f));
    assert!(matches!(
        single,
        Err(SdpError::Asymmetric { row: 0, col: 0, .. })
    ));
    // The correct pair is accepted.
    let ok = BlockMatrix::new(vec![
        vec![MatExpr::var(x), MatExpr::var(x).right_mul(&f)],
        vec![MatExpr::var(x).right_mul(&f).transpose(), MatExpr::var(x)],
    ]);
    assert!(ok.is_ok());
    let msg = SdpError::Asymmetric {
        row: 1,
        col: 0,
        defect: 0.5,
    }
    .to_string();
    assert!(msg.contains("block (1, 0)") && msg.contains("transpose"));
}

#[test]
fn block_shape_mismatch_is_rejected() {
    let mut p = Problem::new();
    let x = p.sym_var(2);
    let y = p.sym_var(3);
    let b = BlockMatrix::new(vec![
        vec![MatExpr::var(x), MatExpr::zeros(2, 2)],
        vec![MatExpr::zeros(3, 2), MatExpr::var(y)],
    ]);
    assert!(matches!(
        b,
        Err(SdpError::BlockShape { row: 0, col: 1, .. })
    ));
}

#[test]
fn foreign_variable_is_rejected() {
    let mut p1 = Problem::new();
    let _ = p1.sym_var(2);
    let mut p2 = Problem::new();
    let x3 = p2.sym_var(3);
    let r = p1.add_lmi(
        "x",
        BlockMatrix::single(MatExpr::var(x3)).unwrap(),
        Sense::PositiveSemidefinite,
    );
    assert!(matches!(r, Err(SdpError::ForeignVariable { .. })));
}

#[test]
fn iteration_limit_is_reported_inconclusive() {
    let a = mat![[-1.0, 5.0, 0.0], [0.0, -2.0, 3.0], [0.0, 0.0, -0.5]];
    let (p, _, _) = lyapunov(&a);
    let mut s = StrictSettings::default();
    s.solver.max_iter = 2;
    match strictly_feasible(&p, &s).unwrap() {
        StrictOutcome::Inconclusive {
            reason: InconclusiveReason::MaxIterations,
            ..
        } => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn captured_log_is_returned_and_quiet_by_default() {
    let a = mat![[-1.0, 0.0], [0.0, -2.0]];
    let (p, _, _) = lyapunov(&a);
    let mut s = StrictSettings::default();
    s.solver.verbosity = Verbosity::Capture;
    match strictly_feasible(&p, &s).unwrap() {
        StrictOutcome::Feasible { solution, .. } => assert!(
            solution.info.log.contains("Clarabel"),
            "log: {}",
            solution.info.log
        ),
        other => panic!("{other:?}"),
    }
    match strictly_feasible(&p, &StrictSettings::default()).unwrap() {
        StrictOutcome::Feasible { solution, .. } => assert!(solution.info.log.is_empty()),
        other => panic!("{other:?}"),
    }
}

#[test]
fn invalid_settings_are_errors() {
    let s = SolverSettings {
        tol_feas: 0.0,
        ..SolverSettings::default()
    };
    assert!(matches!(
        s.validate(),
        Err(SdpError::Setting {
            name: "tol_feas",
            ..
        })
    ));
}

/// NaN settings are refused like out-of-range ones (the range checks are written so that a
/// NaN fails them).
#[test]
fn nan_time_limit_and_threshold_are_errors() {
    for time_limit in [f64::NAN, 0.0, -1.0] {
        let s = SolverSettings {
            time_limit,
            ..SolverSettings::default()
        };
        assert!(matches!(
            s.validate(),
            Err(SdpError::Setting {
                name: "time_limit",
                ..
            })
        ));
    }
    let mut p = Problem::new();
    let x = p.sym_var(1);
    p.add_lmi(
        "x",
        BlockMatrix::single(MatExpr::var(x)).unwrap(),
        Sense::PositiveDefinite,
    )
    .unwrap();
    for (threshold, margin_cap) in [(f64::NAN, 1.0), (1e-6, f64::NAN), (0.0, 1.0), (2.0, 1.0)] {
        let st = StrictSettings {
            threshold,
            margin_cap,
            ..StrictSettings::default()
        };
        assert!(matches!(
            strictly_feasible(&p, &st),
            Err(SdpError::Setting {
                name: "threshold/margin_cap",
                ..
            })
        ));
    }
}

#[test]
fn empty_problem_is_an_error_not_a_panic() {
    assert!(matches!(
        solve(&Problem::new(), &SolverSettings::default()),
        Err(SdpError::EmptyProblem { .. })
    ));
}

/// Cones of side >= 4 go through Clarabel's BLAS/LAPACK path (sides 1-3 use closed forms):
/// a 6 x 6 Lyapunov LMI exercises the faer-backed routines end to end.
#[test]
fn lyapunov_6x6_goes_through_the_blas_backend_and_residuals_hold() {
    // Upper triangular, eigenvalues -0.3 .. -1.8, coupled above the diagonal.
    let a = Mat::from_fn(6, 6, |i, j| {
        if i == j {
            -0.3 * (i + 1) as f64
        } else if j > i {
            0.7 / (j - i) as f64
        } else {
            0.0
        }
    });
    let (p, x, lmi) = lyapunov(&a);
    match strictly_feasible(&p, &StrictSettings::default()).unwrap() {
        StrictOutcome::Feasible { margin, solution } => {
            let pv = solution.value(x);
            let direct = a.transpose() * &pv + &pv * &a;
            assert!((&direct - &solution.eval_block(&lmi)).norm_max() < 1e-12);
            assert!(eigvals(&pv)[0] >= margin * (1.0 - 1e-4));
            assert!(*eigvals(&direct).last().unwrap() <= -margin * (1.0 - 1e-4));
        }
        other => panic!("{other:?}"),
    }
    // The same A shifted to have eigenvalue +0.1 somewhere is not certified.
    let mut b = a.clone();
    b[(5, 5)] = 0.1;
    let (p, _, _) = lyapunov(&b);
    assert!(matches!(
        strictly_feasible(&p, &StrictSettings::default()).unwrap(),
        StrictOutcome::NotStrictlyFeasible { .. }
    ));
}

#[test]
fn a_set_interrupt_stops_the_solve_as_interrupted() {
    let a = mat![[-1.0, 5.0, 0.0], [0.0, -2.0, 3.0], [0.0, 0.0, -0.5]];
    let (p, _, _) = lyapunov(&a);
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
    let settings = SolverSettings {
        interrupt: Some(Interrupt(flag)),
        ..SolverSettings::default()
    };
    match solve(&p, &settings).unwrap() {
        Outcome::Inconclusive { reason, last } => {
            assert_eq!(reason, InconclusiveReason::Interrupted);
            assert_eq!(last.info.status, Status::Interrupted);
            assert_eq!(last.info.status.to_string(), "Interrupted");
        }
        other => panic!("expected an interrupted solve, got {other:?}"),
    }
    // Unset, the same problem solves.
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let settings = SolverSettings {
        interrupt: Some(Interrupt(flag)),
        ..SolverSettings::default()
    };
    assert!(matches!(solve(&p, &settings).unwrap(), Outcome::Solved(_)));
}

#[test]
fn the_solver_named_in_reports_is_the_one_cargo_toml_pins() {
    let toml = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml"))
        .expect("sdp/Cargo.toml");
    let line = toml
        .lines()
        .find(|l| l.starts_with("clarabel"))
        .expect("a clarabel dependency");
    let (name, version) = SOLVER.split_once(' ').expect("`name version`");
    assert_eq!(name, "clarabel");
    assert!(
        line.contains(&format!("version = \"{version}\"")),
        "sdp/Cargo.toml pins `{line}` but SOLVER says {SOLVER}"
    );
}
