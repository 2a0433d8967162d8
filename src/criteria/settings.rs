//! The one solver-settings type of every SDP-based criterion ([`LmiSettings`]): eq. 66 and the
//! Lyapunov-Krasovskii criteria built on [`super::lkf`] solve the same kind of problem (maximise
//! the strictness margin t of a trace-normalised LMI) with the same solver, and differ only in
//! their measured defaults ([`LmiSettings::eq66`], [`LmiSettings::lkf`]).
//!
//! The fields that describe the solve are written into every report (`settings.criterion`, by
//! `Serialize`); the run's limits (deadline, memory, interrupt) and the log switch are not
//! settings of the result and are skipped.

use std::time::Instant;

use sdp::{Interrupt, KktSolver, SolverSettings, StrictSettings, Verbosity};
use serde::{Serialize, Serializer};

use super::SdpOptions;

/// Solver settings of one criterion's SDP; every field documented with its default.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LmiSettings {
    /// Smallest accepted strictness margin t of the normalised problem. Default 1e-9 for every
    /// criterion. The margin falls steeply near the largest certifiable delay (eq. 66 on the
    /// classic example: t = 6.6e-3 at 0.77, 1e-7 at 0.9927, 1e-9 at 0.9983), so a larger
    /// threshold gives away reach: 1e-7 certifies 0.9927, 1e-9 certifies 0.9983 against the
    /// independent CVXPY reference's 0.998. A small threshold cannot produce a false
    /// certificate because a candidate counts only after [`crate::proof`] has proven it in
    /// exact arithmetic.
    pub threshold: f64,
    /// Clarabel's absolute and relative duality-gap tolerance. Default 1e-7 (eq. 66), 1e-8
    /// (the other criteria).
    pub tol_gap: f64,
    /// Clarabel's primal/dual feasibility tolerance. Default 1e-8 (eq. 66), 1e-9 (the others).
    pub tol_feas: f64,
    /// Clarabel's iteration limit. Default 100 (eq. 66), 200 (the others).
    pub max_iter: u32,
    /// KKT factorisation. Default faer's supernodal LDL^T (measured 1.5-2 x faster than QDLDL
    /// on the Fig. 2 problem; see [`sdp::KktSolver`] and `sdp/benches/eq66.rs`).
    #[serde(serialize_with = "kkt_name")]
    pub kkt: KktSolver,
    /// Clarabel's chordal decomposition of the PSD cones. Always on (about 10 x faster on
    /// eq. 66, whose block matrix has zero blocks).
    pub chordal_decomposition: bool,
    /// The normalisation that makes the LMI's margin t meaningful (the LMI is homogeneous).
    pub normalisation: &'static str,
    /// The solver and its version ([`sdp::SOLVER`]).
    pub solver: &'static str,
    /// Forward Clarabel's iteration log to stderr (`--verbose`). Default false.
    #[serde(skip)]
    pub verbose: bool,
    /// Stop a solve at this instant (`--time-limit`, the ladder's `--budget`); the solver then
    /// reports an undecided outcome. Default none.
    #[serde(skip)]
    pub deadline: Option<Instant>,
    /// Refuse a solve whose estimated peak memory exceeds this many bytes (`--max-memory`,
    /// divided by the solves run at once). Default none.
    #[serde(skip)]
    pub max_memory: Option<u64>,
    /// Stop a solve in progress when this flag is set (Ctrl-C). Default none.
    #[serde(skip)]
    pub interrupt: Option<Interrupt>,
}

fn kkt_name<S: Serializer>(k: &KktSolver, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(k.as_str())
}

impl LmiSettings {
    /// The defaults of eq. 66 (measured on the paper's fleets and the classic example).
    pub fn eq66() -> LmiSettings {
        LmiSettings {
            threshold: 1e-9,
            tol_gap: 1e-7,
            tol_feas: 1e-8,
            max_iter: 100,
            kkt: KktSolver::FaerSupernodal,
            chordal_decomposition: true,
            normalisation: "tr P + tr Q + tr R = 1",
            solver: sdp::SOLVER,
            verbose: false,
            deadline: None,
            max_memory: None,
            interrupt: None,
        }
    }

    /// The defaults of the Lyapunov-Krasovskii criteria of [`super::lkf`] (Jensen, Wirtinger,
    /// Bessel-Legendre, the time-varying forms): tighter tolerances and more iterations, which
    /// their larger LMIs need near the largest certifiable delay.
    pub fn lkf() -> LmiSettings {
        LmiSettings {
            tol_gap: 1e-8,
            tol_feas: 1e-9,
            max_iter: 200,
            normalisation: "sum of the traces of the positive-definite conditions = 1",
            ..LmiSettings::eq66()
        }
    }

    /// These settings with the user's options applied (`--strictness`, `--verbose`, the
    /// deadline, `--max-memory`, the interrupt flag).
    pub fn with_options(mut self, o: &SdpOptions) -> LmiSettings {
        if let Some(t) = o.threshold {
            self.threshold = t;
        }
        self.verbose = o.verbose;
        self.deadline = o.deadline;
        self.max_memory = o.max_memory;
        self.interrupt = o.interrupt.clone();
        self
    }

    /// Tighter settings for a retry after an inconclusive solve: tolerances / 10 (not below
    /// 1e-12), twice the iterations; the threshold is unchanged.
    pub fn tightened(&self) -> LmiSettings {
        LmiSettings {
            tol_gap: (self.tol_gap / 10.0).max(1e-12),
            tol_feas: (self.tol_feas / 10.0).max(1e-12),
            max_iter: self.max_iter.saturating_mul(2),
            ..self.clone()
        }
    }

    /// The settings as JSON for the report.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// The `sdp` crate's settings of a strict-feasibility solve: every criterion honours the
    /// deadline, the memory limit and the interrupt alike.
    pub(crate) fn strict(&self) -> StrictSettings {
        StrictSettings {
            solver: SolverSettings {
                tol_gap_abs: self.tol_gap,
                tol_gap_rel: self.tol_gap,
                tol_feas: self.tol_feas,
                max_iter: self.max_iter,
                kkt: self.kkt,
                chordal_decomposition: self.chordal_decomposition,
                verbosity: if self.verbose {
                    Verbosity::Stderr
                } else {
                    Verbosity::Quiet
                },
                time_limit: self.deadline.map_or(f64::INFINITY, |d| {
                    d.saturating_duration_since(Instant::now())
                        .as_secs_f64()
                        .max(1e-3)
                }),
                max_memory_bytes: self.max_memory,
                interrupt: self.interrupt.clone(),
                ..SolverSettings::default()
            },
            threshold: self.threshold,
            margin_cap: 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The JSON written into reports is the one the reports in `reports/` hold.
    #[test]
    fn report_json_of_each_default() {
        let v = LmiSettings::eq66().to_json();
        assert_eq!(
            v,
            serde_json::json!({
                "threshold": 1e-9, "tol_gap": 1e-7, "tol_feas": 1e-8, "max_iter": 100,
                "kkt": "faer", "chordal_decomposition": true,
                "normalisation": "tr P + tr Q + tr R = 1", "solver": "clarabel 0.11",
            })
        );
        let v = LmiSettings::lkf().to_json();
        assert_eq!(v["tol_gap"], 1e-8);
        assert_eq!(v["max_iter"], 200);
        assert_eq!(
            v["normalisation"],
            "sum of the traces of the positive-definite conditions = 1"
        );
    }

    #[test]
    fn tightened_keeps_the_threshold() {
        let s = LmiSettings::eq66().tightened();
        assert_eq!((s.tol_gap, s.max_iter, s.threshold), (1e-8, 200, 1e-9));
    }
}
