//! The paper's criterion: the Lyapunov-Krasovskii LMI of Tao et al. (2025), eq. 66.
//!
//! For `w'(t) = E w(t) + F w(t - tau)` and `tau > 0`, symmetric P, Q, R (size N) with
//!
//! ```text
//! N1 = (E+F)^T P + P (E+F) + tau E^T R E + Q
//! M  = [[ N1,            P F,      tau E^T R F     ],
//!       [ F^T P,        -R / tau,  0               ],
//!       [ tau F^T R E,   0,        tau F^T R F - Q ]]     P, Q, R > 0, M < 0
//! ```
//!
//! prove stability (Young's inequality on the cross term, then a Schur complement; the
//! derivation in the paper checks out). After the congruence `diag(I, tau I, I)` M is affine in
//! tau, and `M(h) < 0` forces `M(0) <= 0`, so **one certificate at h covers every constant delay
//! in `[0, h]`** (docs/math.md section 4): [`Coverage::ConstantInterval`].
//!
//! - [`lmi`]: the SDP over the `sdp` crate (Clarabel) with its settings;
//! - [`exact`]: `K = -tau M(tau)` formed exactly, the matrix [`crate::proof`] proves.

pub mod exact;
pub mod lmi;

use std::collections::BTreeMap;

use faer::Mat;

use super::settings::LmiSettings;
use super::{
    BuildContext, Coverage, Criterion, CriterionError, Registration, Solution, SolveOutcome,
};
use crate::conditions::{Condition, ExactSystem, Sense, ShapeError, Unknowns};
use crate::exact::DyadicMatrix;
use crate::model::DelaySystem;
pub use lmi::{m_matrix, Eq66Outcome, Eq66Solution};

/// How `--criterion eq66` is found.
pub const REGISTRATION: Registration = Registration {
    name: "eq66",
    usage: "eq66",
    summary: "Tao et al. (2025) eq. 66: Lyapunov-Krasovskii LMI, constant delays in [0, h] (the paper's criterion)",
    build,
};

fn build(arg: &str, context: &BuildContext) -> Result<Box<dyn Criterion>, CriterionError> {
    if !arg.is_empty() {
        return Err(CriterionError::Argument {
            spec: format!("eq66:{arg}"),
            message: "eq66 takes no argument; write `eq66`".into(),
        });
    }
    Ok(Box::new(Eq66 {
        settings: LmiSettings::eq66().with_options(&context.sdp),
    }))
}

/// eq. 66 with its solver settings.
#[derive(Clone, Debug)]
pub struct Eq66 {
    /// Settings of the first attempt; retries tighten them ([`LmiSettings::tightened`]).
    pub settings: LmiSettings,
}

impl Default for Eq66 {
    /// eq. 66 with its default settings ([`LmiSettings::eq66`]).
    fn default() -> Eq66 {
        Eq66 {
            settings: LmiSettings::eq66(),
        }
    }
}

impl Criterion for Eq66 {
    fn spec(&self) -> String {
        "eq66".into()
    }

    fn citation(&self) -> &'static str {
        "Tao, Tan, Sui, Wang, Xiong (2025), Cooperative Formation Control of Multiple Ships with \
         Time Delay Conditions, J. Mar. Sci. Eng. 13(3):549, eq. 66"
    }

    fn coverage(&self) -> Coverage {
        Coverage::ConstantInterval
    }

    fn solve(&self, sys: &DelaySystem, delay: f64, attempt: usize) -> SolveOutcome {
        let mut s = self.settings.clone();
        for _ in 0..attempt {
            s = s.tightened();
        }
        match lmi::solve(sys, delay, &s) {
            Eq66Outcome::Feasible(sol) => {
                let mut unknowns = BTreeMap::new();
                unknowns.insert("P".to_string(), sol.p);
                unknowns.insert("Q".to_string(), sol.q);
                unknowns.insert("R".to_string(), sol.r);
                SolveOutcome::Feasible(Solution {
                    delay,
                    unknowns,
                    margin: sol.margin,
                })
            }
            Eq66Outcome::Infeasible { margin, detail } => SolveOutcome::Infeasible {
                margin: margin.map(|m| m - s.threshold),
                detail,
            },
            Eq66Outcome::Inconclusive { detail } => SolveOutcome::Inconclusive { detail },
            Eq66Outcome::TooLarge { detail } => SolveOutcome::Refused { detail },
        }
    }

    fn conditions(
        &self,
        sys: &ExactSystem,
        delay: f64,
        unknowns: &Unknowns,
    ) -> Result<Vec<Condition>, ShapeError> {
        let n = sys.n;
        let mut exact = Vec::with_capacity(3);
        for name in ["P", "Q", "R"] {
            let m = unknowns.get(name).ok_or_else(|| ShapeError {
                field: name.into(),
                message: "missing; an eq. 66 certificate has the unknowns P, Q and R".into(),
            })?;
            exact.push(dyadic(name, m, n)?);
        }
        if let Some(extra) = unknowns
            .keys()
            .find(|k| !["P", "Q", "R"].contains(&k.as_str()))
        {
            return Err(ShapeError {
                field: extra.clone(),
                message: "is not an unknown of eq. 66 (P, Q, R); remove it".into(),
            });
        }
        let k = exact::minus_tau_m(&sys.e, &sys.f, &exact[0], &exact[1], &exact[2], delay);
        let mut out: Vec<Condition> = ["P", "Q", "R"]
            .iter()
            .zip(exact)
            .map(|(name, matrix)| Condition {
                name: name.to_string(),
                sense: Sense::PositiveDefinite,
                matrix,
                scale: 1.0,
                block: None,
            })
            .collect();
        out.push(Condition {
            name: format!("M(tau = {delay})"),
            sense: Sense::NegativeDefinite,
            matrix: k,
            scale: delay,
            block: Some(n),
        });
        Ok(out)
    }

    fn settings(&self) -> serde_json::Value {
        self.settings.to_json()
    }
}

/// The exact value of an N x N unknown.
fn dyadic(name: &str, m: &Mat<f64>, n: usize) -> Result<DyadicMatrix, ShapeError> {
    if m.nrows() != n || m.ncols() != n {
        return Err(ShapeError {
            field: name.into(),
            message: format!(
                "is {} x {}, expected {n} x {n} (the size of E)",
                m.nrows(),
                m.ncols()
            ),
        });
    }
    let flat: Vec<f64> = (0..n * n).map(|k| m[(k / n, k % n)]).collect();
    Ok(DyadicMatrix::from_f64(n, n, &flat))
}
