//! Solving a [`Problem`] with Clarabel and mapping its status to a typed [`Outcome`]
//! (never unwrapped), and the strict-feasibility transformation [`strictly_feasible`].

use crate::error::SdpError;
use crate::estimate::Estimate;
use crate::expr::{MatExpr, ScalarExpr, ScalarVar, SymVar};
use crate::lower::{lower, Lowered};
use crate::problem::{BlockMatrix, Problem};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus};
use faer::Mat;
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The solver and the version this crate is built against (its `Cargo.toml` pins the same;
/// a test checks that the two agree), for the settings written into reports.
pub const SOLVER: &str = "clarabel 0.11";

/// A flag that stops a solve in progress when set: Clarabel checks it once per interior-point
/// iteration (its termination callback), and the solve ends as [`Status::Interrupted`]. The
/// application sets it on Ctrl-C; two settings are equal when they share the same flag.
#[derive(Clone, Debug)]
pub struct Interrupt(pub Arc<AtomicBool>);

impl Interrupt {
    /// True once the flag is set.
    pub fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

impl PartialEq for Interrupt {
    fn eq(&self, other: &Interrupt) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// How a solve ended: Clarabel's `SolverStatus`, named in this crate's words (shown with
/// [`fmt::Display`] in messages, never as debug output).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Not solved yet.
    Unsolved,
    /// Solved to the requested tolerances.
    Solved,
    /// A certificate of primal infeasibility.
    PrimalInfeasible,
    /// A certificate of dual infeasibility (the objective is unbounded).
    DualInfeasible,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// A primal infeasibility certificate of reduced accuracy.
    AlmostPrimalInfeasible,
    /// A dual infeasibility certificate of reduced accuracy.
    AlmostDualInfeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// A numerical error (a failed factorisation).
    NumericalError,
    /// The iterates stopped improving.
    InsufficientProgress,
    /// Stopped by [`SolverSettings::interrupt`].
    Interrupted,
}

impl Status {
    fn of(s: SolverStatus) -> Status {
        match s {
            SolverStatus::Unsolved => Status::Unsolved,
            SolverStatus::Solved => Status::Solved,
            SolverStatus::PrimalInfeasible => Status::PrimalInfeasible,
            SolverStatus::DualInfeasible => Status::DualInfeasible,
            SolverStatus::AlmostSolved => Status::AlmostSolved,
            SolverStatus::AlmostPrimalInfeasible => Status::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => Status::AlmostDualInfeasible,
            SolverStatus::MaxIterations => Status::MaxIterations,
            SolverStatus::MaxTime => Status::MaxTime,
            SolverStatus::NumericalError => Status::NumericalError,
            SolverStatus::InsufficientProgress => Status::InsufficientProgress,
            SolverStatus::CallbackTerminated => Status::Interrupted,
        }
    }
}

impl fmt::Display for Status {
    /// The names Clarabel uses (`NumericalError`), which its documentation explains.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Status::Unsolved => "Unsolved",
            Status::Solved => "Solved",
            Status::PrimalInfeasible => "PrimalInfeasible",
            Status::DualInfeasible => "DualInfeasible",
            Status::AlmostSolved => "AlmostSolved",
            Status::AlmostPrimalInfeasible => "AlmostPrimalInfeasible",
            Status::AlmostDualInfeasible => "AlmostDualInfeasible",
            Status::MaxIterations => "MaxIterations",
            Status::MaxTime => "MaxTime",
            Status::NumericalError => "NumericalError",
            Status::InsufficientProgress => "InsufficientProgress",
            Status::Interrupted => "Interrupted",
        })
    }
}

/// Sparse factorisation used for Clarabel's KKT systems.
///
/// Chosen by measurement (`cargo bench -p sdp --bench eq66`, release, 2 cores shared with
/// other builds, so absolute times are pessimistic): on the eq. 66 margin problem of the
/// Fig. 2 reduced system (N = 11, one 33 x 33 LMI and three 11 x 11) at tau = 1, faer's
/// supernodal solver took 138 ms against 203 ms for QDLDL with chordal decomposition on, and
/// 1215 ms against 2749 ms with it off. Default: [`KktSolver::FaerSupernodal`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KktSolver {
    /// Clarabel's built-in QDLDL (simplicial LDL^T).
    Qdldl,
    /// faer's supernodal LDL^T (Clarabel feature `faer-sparse`).
    FaerSupernodal,
}

impl KktSolver {
    /// Clarabel's name of the method.
    pub fn as_str(self) -> &'static str {
        match self {
            KktSolver::Qdldl => "qdldl",
            KktSolver::FaerSupernodal => "faer",
        }
    }
}

/// Where Clarabel's iteration log goes. It never goes to stdout (stdout carries JSON).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verbosity {
    /// No log.
    Quiet,
    /// Captured into [`SolveInfo::log`].
    Capture,
    /// Forwarded to stderr as it is produced.
    Stderr,
}

/// Clarabel settings used by this crate (a subset; everything else is Clarabel's default).
#[derive(Clone, Debug, PartialEq)]
pub struct SolverSettings {
    /// Absolute duality-gap tolerance. Default 1e-8 (Clarabel's default).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance. Default 1e-8 (Clarabel's default).
    pub tol_gap_rel: f64,
    /// Primal/dual feasibility tolerance. Default 1e-8 (Clarabel's default).
    pub tol_feas: f64,
    /// Absolute infeasibility-certificate tolerance. Default 1e-8 (Clarabel's default).
    pub tol_infeas_abs: f64,
    /// Relative infeasibility-certificate tolerance. Default 1e-8 (Clarabel's default).
    pub tol_infeas_rel: f64,
    /// Iteration limit. Default 200 (Clarabel's default).
    pub max_iter: u32,
    /// Wall-clock limit in seconds (`f64::INFINITY` = none). Default none.
    pub time_limit: f64,
    /// KKT factorisation. Default [`KktSolver::FaerSupernodal`] (measured faster, see
    /// [`KktSolver`]).
    pub kkt: KktSolver,
    /// Clarabel's chordal decomposition of PSD cones. Default true: the eq. 66 block matrix
    /// has zero blocks (2,3), (3,2), so its 3N x 3N cone splits into smaller cliques; measured
    /// 9-14 x faster on the Fig. 2 problem (138 ms against 1215 ms with faer). The variable
    /// values returned are those of the original problem either way.
    pub chordal_decomposition: bool,
    /// Where the solver log goes. Default [`Verbosity::Quiet`].
    pub verbosity: Verbosity,
    /// Refuse to solve, with [`SdpError::TooLarge`] and before allocating anything for the
    /// problem, when the estimated peak memory of the solve ([`crate::estimate()`]) exceeds
    /// this many bytes. Default `None`: no limit at this level (the application sets one
    /// from the machine's memory).
    pub max_memory_bytes: Option<u64>,
    /// Stop the solve at the next iteration once this flag is set. Default none.
    pub interrupt: Option<Interrupt>,
}

impl Default for SolverSettings {
    fn default() -> SolverSettings {
        SolverSettings {
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            tol_infeas_abs: 1e-8,
            tol_infeas_rel: 1e-8,
            max_iter: 200,
            time_limit: f64::INFINITY,
            kkt: KktSolver::FaerSupernodal,
            chordal_decomposition: true,
            verbosity: Verbosity::Quiet,
            max_memory_bytes: None,
            interrupt: None,
        }
    }
}

impl SolverSettings {
    /// Check the ranges (positive tolerances, at least one iteration, positive time limit).
    pub fn validate(&self) -> Result<(), SdpError> {
        let tols = [
            ("tol_gap_abs", self.tol_gap_abs),
            ("tol_gap_rel", self.tol_gap_rel),
            ("tol_feas", self.tol_feas),
            ("tol_infeas_abs", self.tol_infeas_abs),
            ("tol_infeas_rel", self.tol_infeas_rel),
        ];
        for (name, v) in tols {
            if !(v > 0.0 && v < 1.0) {
                return Err(SdpError::Setting {
                    name,
                    value: v.to_string(),
                    reason: "must be in (0, 1)",
                });
            }
        }
        if self.max_iter == 0 {
            return Err(SdpError::Setting {
                name: "max_iter",
                value: "0".into(),
                reason: "must be at least 1",
            });
        }
        // NaN is refused too.
        if self.time_limit.is_nan() || self.time_limit <= 0.0 {
            return Err(SdpError::Setting {
                name: "time_limit",
                value: self.time_limit.to_string(),
                reason: "must be positive (INFINITY for none)",
            });
        }
        Ok(())
    }

    /// [`SdpError::TooLarge`] when `estimate` exceeds [`SolverSettings::max_memory_bytes`].
    fn check_memory(&self, estimate: &Estimate) -> Result<(), SdpError> {
        match self.max_memory_bytes {
            Some(limit) if estimate.peak_bytes > limit => Err(SdpError::TooLarge {
                estimated_bytes: estimate.peak_bytes,
                limit_bytes: limit,
                unknowns: estimate.unknowns,
                largest_cone: estimate.psd_cones.iter().copied().max().unwrap_or(0),
                largest_lmi: estimate.lmi_sides.iter().copied().max().unwrap_or(0),
                cones: estimate.psd_cones.len(),
                decomposed: estimate.decomposed,
                estimated_seconds: estimate.seconds,
            }),
            _ => Ok(()),
        }
    }

    fn clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            tol_gap_abs: self.tol_gap_abs,
            tol_gap_rel: self.tol_gap_rel,
            tol_feas: self.tol_feas,
            tol_infeas_abs: self.tol_infeas_abs,
            tol_infeas_rel: self.tol_infeas_rel,
            max_iter: self.max_iter,
            time_limit: self.time_limit,
            direct_solve_method: self.kkt.as_str().to_string(),
            chordal_decomposition_enable: self.chordal_decomposition,
            verbose: self.verbosity != Verbosity::Quiet,
            max_threads: 1,
            ..DefaultSettings::default()
        }
    }
}

/// Solver statistics of one solve.
#[derive(Clone, Debug)]
pub struct SolveInfo {
    /// How the solve ended.
    pub status: Status,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's own solve time in seconds (excludes this crate's assembly).
    pub solve_time: f64,
    /// Time spent lowering the problem, seconds.
    pub assembly_time: f64,
    /// Primal residual.
    pub res_primal: f64,
    /// Dual residual.
    pub res_dual: f64,
    /// Relative duality gap.
    pub gap_rel: f64,
    /// The captured log ([`Verbosity::Capture`]), else empty.
    pub log: String,
}

/// Variable values returned by a solve.
#[derive(Clone, Debug)]
pub struct Solution {
    x: Vec<f64>,
    sym_offsets: Vec<usize>,
    sym_sizes: Vec<usize>,
    scalar_offset: usize,
    /// Objective value (minimised form, including its constant).
    pub objective: f64,
    /// Statistics.
    pub info: SolveInfo,
}

impl Solution {
    /// The value of a matrix variable (symmetric).
    pub fn value(&self, v: SymVar) -> Mat<f64> {
        let off = self.sym_offsets[v.id];
        let n = self.sym_sizes[v.id];
        let mut m = Mat::zeros(n, n);
        for l in 0..n {
            for k in 0..=l {
                let x = self.x[off + crate::svec::svec_index(k, l)];
                m[(k, l)] = x;
                m[(l, k)] = x;
            }
        }
        m
    }
    /// The value of a scalar variable.
    pub fn scalar(&self, s: ScalarVar) -> f64 {
        self.x[self.scalar_offset + s.id]
    }
    /// An expression evaluated at the solution.
    pub fn eval(&self, e: &MatExpr) -> Mat<f64> {
        e.eval(&|v| self.value(v), &|s| self.scalar(s))
    }
    /// A block matrix evaluated at the solution.
    pub fn eval_block(&self, m: &BlockMatrix) -> Mat<f64> {
        m.eval(&|v| self.value(v), &|s| self.scalar(s))
    }
    /// A scalar expression evaluated at the solution.
    pub fn eval_scalar(&self, e: &ScalarExpr) -> f64 {
        e.eval(&|v| self.value(v), &|s| self.scalar(s))
    }
}

/// Which side a certificate of infeasibility is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InfeasibilityKind {
    /// No point satisfies the constraints.
    Primal,
    /// The objective is unbounded below on the feasible set.
    Dual,
}

/// Why a solve could not decide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InconclusiveReason {
    /// Solved to reduced accuracy only.
    AlmostSolved,
    /// Infeasibility certificate of reduced accuracy only.
    AlmostInfeasible,
    /// Iteration limit.
    MaxIterations,
    /// Time limit.
    MaxTime,
    /// Numerical error or lack of progress.
    Numerical,
    /// Stopped by [`SolverSettings::interrupt`].
    Interrupted,
}

/// The typed outcome of one solve.
#[derive(Clone, Debug)]
pub enum Outcome {
    /// Solved to the requested tolerances.
    Solved(Solution),
    /// An infeasibility certificate was found; `residual` is its residual
    /// (Clarabel's `res_primal_inf` or `res_dual_inf`).
    Infeasible {
        kind: InfeasibilityKind,
        residual: f64,
        info: SolveInfo,
    },
    /// The solver could not decide; the last iterate is kept for diagnostics only.
    Inconclusive {
        reason: InconclusiveReason,
        last: Solution,
    },
}

fn run(p: &Problem, settings: &SolverSettings) -> Result<(Outcome, Lowered), SdpError> {
    settings.validate()?;
    crate::backend_link();
    let t0 = std::time::Instant::now();
    let low = lower(p);
    let assembly_time = t0.elapsed().as_secs_f64();
    let n = low.q.len();
    if n == 0 || low.b.is_empty() {
        return Err(SdpError::EmptyProblem {
            unknowns: n,
            constraints: low.b.len(),
        });
    }
    let pm = CscMatrix::<f64>::zeros((n, n));
    let mut solver =
        DefaultSolver::new(&pm, &low.q, &low.a, &low.b, &low.cones, settings.clarabel())
            .map_err(|e| SdpError::Solver(format!("{e:?}")))?;
    match settings.verbosity {
        Verbosity::Quiet => {}
        Verbosity::Capture => clarabel::io::ConfigurablePrintTarget::print_to_buffer(&mut solver),
        Verbosity::Stderr => clarabel::io::ConfigurablePrintTarget::print_to_stream(
            &mut solver,
            Box::new(std::io::stderr()),
        ),
    }
    if let Some(flag) = settings.interrupt.clone() {
        solver.set_termination_callback(move |_| flag.is_set());
    }
    solver.solve();
    let log = if settings.verbosity == Verbosity::Capture {
        clarabel::io::ConfigurablePrintTarget::get_print_buffer(&mut solver).unwrap_or_default()
    } else {
        String::new()
    };
    let sol = &solver.solution;
    let info = SolveInfo {
        status: Status::of(sol.status),
        iterations: sol.iterations,
        solve_time: sol.solve_time,
        assembly_time,
        res_primal: solver.info.res_primal,
        res_dual: solver.info.res_dual,
        gap_rel: solver.info.gap_rel,
        log,
    };
    let solution = Solution {
        x: sol.x.clone(),
        sym_offsets: low.sym_offsets.clone(),
        sym_sizes: p.sym_sizes.clone(),
        scalar_offset: low.scalar_offset,
        objective: sol.obj_val + low.q0,
        info: info.clone(),
    };
    let inconclusive = |reason| Outcome::Inconclusive {
        reason,
        last: solution.clone(),
    };
    let outcome = match sol.status {
        SolverStatus::Solved => Outcome::Solved(solution.clone()),
        SolverStatus::PrimalInfeasible => Outcome::Infeasible {
            kind: InfeasibilityKind::Primal,
            residual: solver.info.res_primal_inf,
            info,
        },
        SolverStatus::DualInfeasible => Outcome::Infeasible {
            kind: InfeasibilityKind::Dual,
            residual: solver.info.res_dual_inf,
            info,
        },
        SolverStatus::AlmostSolved => inconclusive(InconclusiveReason::AlmostSolved),
        SolverStatus::AlmostPrimalInfeasible | SolverStatus::AlmostDualInfeasible => {
            inconclusive(InconclusiveReason::AlmostInfeasible)
        }
        SolverStatus::MaxIterations => inconclusive(InconclusiveReason::MaxIterations),
        SolverStatus::MaxTime => inconclusive(InconclusiveReason::MaxTime),
        SolverStatus::CallbackTerminated => inconclusive(InconclusiveReason::Interrupted),
        SolverStatus::NumericalError
        | SolverStatus::InsufficientProgress
        | SolverStatus::Unsolved => inconclusive(InconclusiveReason::Numerical),
    };
    Ok((outcome, low))
}

/// Solve `p` (minimise its objective) with Clarabel. With
/// [`SolverSettings::max_memory_bytes`] set, a problem whose estimated peak memory exceeds
/// it is refused with [`SdpError::TooLarge`] before anything is allocated for it.
pub fn solve(p: &Problem, settings: &SolverSettings) -> Result<Outcome, SdpError> {
    settings.validate()?;
    if settings.max_memory_bytes.is_some() {
        settings.check_memory(&crate::estimate::estimate(p, settings))?;
    }
    run(p, settings).map(|(o, _)| o)
}

/// Settings of [`strictly_feasible`].
#[derive(Clone, Debug, PartialEq)]
pub struct StrictSettings {
    /// Solver settings of the margin problem.
    pub solver: SolverSettings,
    /// Smallest margin t accepted as strict feasibility. Must be clearly above the solver's
    /// feasibility tolerance: a margin within the tolerance is not evidence of strictness.
    /// Default `1e-6` (100 x the default `tol_feas`).
    pub threshold: f64,
    /// Upper bound imposed on t so the margin problem stays bounded when the constraints are
    /// not homogeneous. Default 1.
    pub margin_cap: f64,
}

impl Default for StrictSettings {
    fn default() -> StrictSettings {
        StrictSettings {
            solver: SolverSettings::default(),
            threshold: 1e-6,
            margin_cap: 1.0,
        }
    }
}

/// The answer of [`strictly_feasible`].
#[derive(Clone, Debug)]
pub enum StrictOutcome {
    /// Every strict LMI holds with margin `margin >= threshold` (`S - margin I >= 0` for each
    /// `S > 0`, `-S - margin I >= 0` for each `S < 0`), the non-strict constraints hold.
    Feasible { margin: f64, solution: Solution },
    /// The best margin is below the threshold (`margin`), or the non-strict constraints
    /// are infeasible (`margin = None`, with the certificate's residual in `detail`).
    NotStrictlyFeasible { margin: Option<f64>, detail: String },
    /// The solver could not decide.
    Inconclusive {
        reason: InconclusiveReason,
        margin: Option<f64>,
        detail: String,
    },
}

/// Solve the margin problem: maximise t subject to every strict LMI shifted by `t I`
/// (`S > 0` becomes `S - t I >= 0`; `S < 0` becomes `-S - t I >= 0`), the other constraints
/// unchanged, and `t <= margin_cap`. The problem's own objective is ignored. A homogeneous
/// problem needs a normalisation (e.g. [`Problem::add_trace_normalisation`]) or the margin is
/// meaningless.
pub fn strictly_feasible(
    p: &Problem,
    settings: &StrictSettings,
) -> Result<StrictOutcome, SdpError> {
    // NaN in either is refused too.
    let threshold_ok = settings.threshold > 0.0 && settings.margin_cap > settings.threshold;
    if !threshold_ok {
        return Err(SdpError::Setting {
            name: "threshold/margin_cap",
            value: format!("{}/{}", settings.threshold, settings.margin_cap),
            reason: "need 0 < threshold < margin_cap",
        });
    }
    settings.solver.validate()?;
    if settings.solver.max_memory_bytes.is_some() {
        // Before the margin problem is even copied.
        let estimate = crate::estimate::estimate_strict(p, settings);
        settings.solver.check_memory(&estimate)?;
    }
    let mut q = p.clone();
    let t = q.scalar_var();
    for l in &mut q.lmis {
        if l.sense.strict() {
            l.shift = Some(t);
        }
    }
    q.add_nonnegative(ScalarExpr::constant(settings.margin_cap) - ScalarExpr::scalar(t))?;
    q.maximize(ScalarExpr::scalar(t))?;
    let (outcome, _) = run(&q, &settings.solver)?;
    Ok(match outcome {
        Outcome::Solved(sol) => {
            let margin = sol.scalar(t);
            if margin >= settings.threshold {
                StrictOutcome::Feasible { margin, solution: sol }
            } else {
                StrictOutcome::NotStrictlyFeasible {
                    margin: Some(margin),
                    detail: format!("best margin {margin:.3e} is below the strictness threshold {:.1e}", settings.threshold),
                }
            }
        }
        Outcome::Infeasible { kind: InfeasibilityKind::Primal, residual, .. } => StrictOutcome::NotStrictlyFeasible {
            margin: None,
            detail: format!("the non-strict constraints are infeasible (certificate residual {residual:.3e})"),
        },
        Outcome::Infeasible { kind: InfeasibilityKind::Dual, residual, info } => StrictOutcome::Inconclusive {
            reason: InconclusiveReason::Numerical,
            margin: None,
            detail: format!("margin problem reported unbounded although t <= margin_cap (residual {residual:.3e}, status {})", info.status),
        },
        Outcome::Inconclusive { reason, last } => {
            let m = last.scalar(t);
            StrictOutcome::Inconclusive {
                reason,
                margin: Some(m),
                detail: format!("solver stopped with status {} after {} iterations (last margin {m:.3e})", last.info.status, last.info.iterations),
            }
        }
    })
}
