//! The [`Criterion`] behind the time-varying theorems of [`super::jensen`] and
//! [`super::wirtinger`]: the delay class comes from the spec (`jensen:any`,
//! `wirtinger:rate:0.5`) or, for a bare name, from [`BuildContext::delay_class`], and the spec a
//! certificate records names the class, so `verify` rebuilds the very theorem it was proven with.

use faer::Mat;

use super::bessel_legendre::check_input;
use super::lkf::{self, Theorem};
use super::settings::LmiSettings;
use super::{
    BuildContext, Condition, Coverage, Criterion, CriterionError, DelayClass, ExactSystem,
    ShapeError, SolveOutcome, Unknowns,
};
use crate::model::DelaySystem;

/// The delay class a criterion spec asks for: `name` alone takes the run's class, `name:any`,
/// `name:constant` and `name:rate:MU` name it.
pub fn class_argument(
    name: &str,
    arg: &str,
    context: &BuildContext,
) -> Result<DelayClass, CriterionError> {
    if arg.is_empty() {
        return Ok(context.delay_class);
    }
    arg.parse::<DelayClass>()
        .map_err(|e| CriterionError::Argument {
            spec: format!("{name}:{arg}"),
            message: format!(
                "{e}; write `{name}` (the delay class of --delay-class), `{name}:constant`, `{name}:any` or \
                 `{name}:rate:MU`"
            ),
        })
}

/// The smallest binary64 above `x` (finite, `x >= 0`): the rate bound the LMI is written for,
/// so that the decimal bound a user typed is covered whatever the rounding of its parsing.
pub fn next_up(x: f64) -> f64 {
    if x.is_finite() && x >= 0.0 {
        f64::from_bits(x.abs().to_bits() + 1)
    } else {
        x
    }
}

/// Which functional the theorem is built on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Functional {
    /// Jensen's inequality with the reciprocally convex combination ([`super::jensen`]).
    Jensen,
    /// The Wirtinger-based inequality with it ([`super::wirtinger`]).
    Wirtinger,
}

/// A time-varying-delay criterion for the class `any` or `rate:MU`.
#[derive(Clone, Debug)]
pub struct TimeVarying {
    /// The functional.
    pub functional: Functional,
    /// [`DelayClass::Any`] or [`DelayClass::Rate`] (a constant class is the constant-delay
    /// criterion instead, see the registrations).
    pub class: DelayClass,
    /// Solver settings of the first attempt.
    pub settings: LmiSettings,
}

impl TimeVarying {
    /// The criterion for `class` (`Constant` is treated as `rate:0`, which contains it).
    pub fn new(functional: Functional, class: DelayClass, settings: LmiSettings) -> TimeVarying {
        let class = match class {
            DelayClass::Constant => DelayClass::Rate { mu: 0.0 },
            c => c,
        };
        TimeVarying {
            functional,
            class,
            settings,
        }
    }

    /// The rate bound the LMI is written for (`None` for the class `any`).
    pub fn lmi_rate(&self) -> Option<f64> {
        match self.class {
            // 0 is exact: no rounding to cover.
            DelayClass::Rate { mu: 0.0 } => Some(0.0),
            DelayClass::Rate { mu } => Some(next_up(mu)),
            _ => None,
        }
    }

    fn name(&self) -> &'static str {
        match self.functional {
            Functional::Jensen => "jensen",
            Functional::Wirtinger => "wirtinger",
        }
    }

    fn theorem(&self, e: &Mat<f64>, f: &Mat<f64>, h: f64) -> Theorem {
        match self.functional {
            Functional::Jensen => super::jensen::tv_theorem(e, f, h, self.lmi_rate()),
            Functional::Wirtinger => super::wirtinger::tv_theorem(e, f, h, self.lmi_rate()),
        }
    }
}

impl Criterion for TimeVarying {
    fn spec(&self) -> String {
        format!("{}:{}", self.name(), self.class)
    }

    fn citation(&self) -> &'static str {
        match (self.functional, self.class) {
            (Functional::Jensen, DelayClass::Any) => {
                "Park, Ko & Jeong (2011), Reciprocally convex approach to stability of systems with \
                 time-varying delays, Automatica 47(1):235-238, Lemma 1 with Jensen's inequality, \
                 functional without the delay-derivative term (any time-varying delay in [0, h])"
            }
            (Functional::Jensen, _) => {
                "Park, Ko & Jeong (2011), Reciprocally convex approach to stability of systems with \
                 time-varying delays, Automatica 47(1):235-238, Lemma 1 with Jensen's inequality \
                 (delay rate tau' <= mu)"
            }
            (Functional::Wirtinger, DelayClass::Any) => {
                "Seuret & Gouaisbaut (2013), Wirtinger-based integral inequality: application to \
                 time-delay systems, Automatica 49(9):2860-2866, time-varying-delay theorem, \
                 functional without the delay-derivative term (any time-varying delay in [0, h])"
            }
            (Functional::Wirtinger, _) => {
                "Seuret & Gouaisbaut (2013), Wirtinger-based integral inequality: application to \
                 time-delay systems, Automatica 49(9):2860-2866, time-varying-delay theorem (delay rate \
                 tau' <= mu)"
            }
        }
    }

    fn coverage(&self) -> Coverage {
        match self.class {
            DelayClass::Rate { mu } => Coverage::Rate { mu },
            _ => Coverage::Any,
        }
    }

    fn solve(&self, sys: &DelaySystem, delay: f64, attempt: usize) -> SolveOutcome {
        let what = self.spec();
        if let Err(detail) = check_input(sys, delay) {
            return SolveOutcome::Inconclusive {
                detail: format!("{what}: {detail}"),
            };
        }
        let mut s = self.settings.clone();
        for _ in 0..attempt {
            s = s.tightened();
        }
        lkf::solve(&self.theorem(&sys.e, &sys.f, delay), &s, delay, &what)
    }

    fn conditions(
        &self,
        sys: &ExactSystem,
        delay: f64,
        unknowns: &Unknowns,
    ) -> Result<Vec<Condition>, ShapeError> {
        lkf::exact_conditions_of(sys, &|e, f| self.theorem(e, f, delay), unknowns)
    }

    fn settings(&self) -> serde_json::Value {
        let mut v = self.settings.to_json();
        v["delay_class"] = self.class.to_string().into();
        if let Some(mu) = self.lmi_rate() {
            v["lmi_rate_bound"] = mu.into();
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_up_is_the_next_binary64() {
        assert!(next_up(0.3) > 0.3);
        assert_eq!(next_up(0.5), 0.5 + f64::EPSILON / 2.0);
        assert_eq!(next_up(0.0), f64::from_bits(1));
    }

    #[test]
    fn the_class_comes_from_the_spec_or_the_context() {
        let any = BuildContext {
            delay_class: DelayClass::Any,
            ..BuildContext::default()
        };
        assert_eq!(class_argument("jensen", "", &any), Ok(DelayClass::Any));
        assert_eq!(
            class_argument("jensen", "rate:0.5", &any),
            Ok(DelayClass::Rate { mu: 0.5 })
        );
        assert_eq!(
            class_argument("jensen", "constant", &any),
            Ok(DelayClass::Constant)
        );
        let e = class_argument("wirtinger", "rate:1.5", &any).unwrap_err();
        assert!(
            e.to_string().contains("must be in [0, 1)") && e.to_string().contains("wirtinger:any"),
            "{e}"
        );
    }
}
