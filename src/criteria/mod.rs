//! Stability criteria for `w'(t) = E w(t) + F w(t - tau)`, one module per theorem, behind one
//! interface, [`Criterion`], and the search for the largest delay a criterion certifies.
//!
//! A criterion is a theorem of the form "if these matrix inequalities hold for some unknown
//! matrices, the system is stable for every delay of a class" (docs/math.md sections 4 and 4b).
//! It owns four things, so that adding a criterion means one new module and one registration
//! line in [`Registry::builtin`]:
//!
//! - its **SDP** at a delay h ([`Criterion::solve`]): find the unknowns numerically;
//! - its **exact conditions** ([`Criterion::conditions`]): the symmetric matrices, formed exactly
//!   from E, F, h and the unknowns, that must be positive definite; [`crate::proof`] proves them
//!   in big-integer arithmetic, so a solver status is never trusted;
//! - its **coverage** ([`Coverage`]): which delays a proven certificate at h covers;
//! - its **citation** and its settings, written into every report.
//!
//! The user-facing choice (`--criterion eq66`) is a string spec resolved by a [`Registry`];
//! the search and the proof are generic over `&dyn Criterion` (the way Clarabel keeps its
//! user-facing `SupportedConeT` apart from the internal dispatch over the `Cone` trait).
//!
//! - [`eq66`]: the paper's Lyapunov-Krasovskii LMI (Tao et al. 2025, eq. 66).
//! - [`ksection`]: k-section for the largest certified delay (feasibility is monotone in h for a
//!   criterion whose coverage is an interval, docs/math.md section 4).
//! - [`proven_search`]: the search driven by a criterion, every candidate proven exactly;
//! - [`block_search`]: the same over the diagonal blocks of a decomposed system, bisecting only the
//!   blocks that bind.

pub mod bessel_legendre;
pub mod block_search;
pub mod eq66;
pub mod jensen;
pub mod ksection;
pub mod lkf;
pub mod proven_search;
pub mod settings;
pub mod tv;
pub mod wirtinger;

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::conditions::{Condition, ExactSystem, ShapeError, Unknowns};
use crate::model::DelaySystem;
use crate::proof::mode_disk::{prove_mode_disk, ModeDisk};
use crate::proof::{prove_conditions, ProofOutcome, VerifyError};

/// The delays a user needs covered (`--delay-class`), docs/math.md section 4b.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum DelayClass {
    /// Every constant delay in `[0, h]`.
    #[default]
    Constant,
    /// Every time-varying `tau(t)` in `[0, h]` with `tau'(t) <= mu < 1`.
    Rate {
        /// The bound on the delay's rate of change.
        mu: f64,
    },
    /// Every measurable `tau(t)` in `[0, h]` (random switching, packet loss with hold, sampling).
    Any,
}

impl std::str::FromStr for DelayClass {
    type Err = String;

    /// `constant`, `rate:MU` (`0 <= MU < 1`) or `any`; the error says what is accepted.
    fn from_str(s: &str) -> Result<DelayClass, String> {
        let accepted = "accepted: constant, rate:MU with 0 <= MU < 1, any";
        match s {
            "constant" => Ok(DelayClass::Constant),
            "any" => Ok(DelayClass::Any),
            _ => match s.strip_prefix("rate:") {
                Some(m) => match m.parse::<f64>() {
                    Ok(mu) if (0.0..1.0).contains(&mu) => Ok(DelayClass::Rate { mu }),
                    Ok(mu) => Err(format!(
                        "`{s}`: the rate bound must be in [0, 1) (a delay growing as fast as time \
                         itself, tau' >= 1, defeats every Lyapunov-Krasovskii functional), got {mu}; {accepted}"
                    )),
                    Err(_) => Err(format!("`{s}`: `{m}` is not a number; {accepted}")),
                },
                None => Err(format!("unknown delay class `{s}`; {accepted}")),
            },
        }
    }
}

impl Serialize for DelayClass {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl<'de> Deserialize<'de> for DelayClass {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

impl fmt::Display for DelayClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DelayClass::Constant => write!(f, "constant"),
            DelayClass::Rate { mu } => write!(f, "rate:{mu}"),
            DelayClass::Any => write!(f, "any"),
        }
    }
}

/// What a proven certificate at delay h proves (docs/math.md section 4b).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Coverage {
    /// Every constant delay in `[0, h]` (e.g. eq. 66: affine in the delay after a congruence).
    ConstantInterval,
    /// The single constant delay h only: not enough for a gate without an interval argument.
    ConstantPoint,
    /// Every `tau(t)` in `[0, h]` with `tau'(t) <= mu`, and so every constant delay in `[0, h]`.
    Rate {
        /// The rate bound the theorem was proven for.
        mu: f64,
    },
    /// Every measurable `tau(t)` in `[0, h]`, and so every constant delay in `[0, h]`.
    Any,
}

impl Coverage {
    /// True when a certificate of this coverage at h proves stability for every delay of
    /// `class` bounded by h.
    pub fn covers(self, class: DelayClass) -> bool {
        match (self, class) {
            (Coverage::ConstantPoint, _) => false,
            (Coverage::Any, _) => true,
            (Coverage::ConstantInterval, DelayClass::Constant) => true,
            (Coverage::ConstantInterval, _) => false,
            (Coverage::Rate { .. }, DelayClass::Constant) => true,
            (Coverage::Rate { mu }, DelayClass::Rate { mu: asked }) => asked <= mu,
            (Coverage::Rate { .. }, DelayClass::Any) => false,
        }
    }

    /// A sentence for reports and text output.
    pub fn describe(self, h: f64) -> String {
        match self {
            Coverage::ConstantInterval => format!("every constant delay in [0, {h}] s"),
            Coverage::ConstantPoint => format!("the single constant delay {h} s"),
            Coverage::Rate { mu } => {
                format!("every delay tau(t) in [0, {h}] s with tau'(t) <= {mu}")
            }
            Coverage::Any => format!("every time-varying delay tau(t) in [0, {h}] s"),
        }
    }
}

/// A candidate certificate returned by a criterion's SDP: the solver's claim, not yet a proof.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The delay h it is for.
    pub delay: f64,
    /// The unknown matrices.
    pub unknowns: Unknowns,
    /// The solver's strictness margin t of the criterion's normalised problem.
    pub margin: f64,
}

/// The answer of one SDP solve of a criterion at a delay.
#[derive(Clone, Debug)]
pub enum SolveOutcome {
    /// Strictly feasible (by the solver's account); the candidate still has to be proven.
    Feasible(Solution),
    /// Not strictly feasible; `margin` is the solver's best margin when known.
    Infeasible {
        /// Best margin of the normalised problem, when the solver has one.
        margin: Option<f64>,
        /// Why, in words.
        detail: String,
    },
    /// The solver could not decide (almost solved, iteration limit, numerical error).
    Inconclusive {
        /// Why, in words, naming the criterion but not the delay (the caller reports the delay
        /// with the outcome).
        detail: String,
    },
    /// The problem was refused before it was built or solved (too large for the memory limit).
    Refused {
        /// The size, the estimate and the limit, in words.
        detail: String,
    },
}

/// A stability theorem with its SDP, its exact conditions, its coverage and its citation.
///
/// Implementations must be deterministic: the same system, delay and attempt give the same
/// outcome (reports are reproducible).
pub trait Criterion: Send + Sync {
    /// The spec that selects it on the command line and names it in reports (`eq66`).
    fn spec(&self) -> String;
    /// The theorem and equation it implements.
    fn citation(&self) -> &'static str;
    /// Which delays a proven certificate at h covers.
    fn coverage(&self) -> Coverage;
    /// Solves the criterion's SDP at `delay > 0`. `attempt` counts retries after an
    /// inconclusive solve (0 first); a criterion may tighten its solver settings on retries.
    fn solve(&self, sys: &DelaySystem, delay: f64, attempt: usize) -> SolveOutcome;
    /// How many attempts [`Criterion::solve`] gets while it stays inconclusive. Default 2.
    fn attempts(&self) -> usize {
        2
    }
    /// The exact conditions that prove the certificate `unknowns` for `sys` at `delay`.
    /// A certificate of the wrong shape is a [`ShapeError`]; a certificate whose conditions are
    /// not positive definite is not an error here (the proof fails).
    fn conditions(
        &self,
        sys: &ExactSystem,
        delay: f64,
        unknowns: &Unknowns,
    ) -> Result<Vec<Condition>, ShapeError>;
    /// The settings it runs with, for the report.
    fn settings(&self) -> serde_json::Value;

    /// Proves the certificate `unknowns` for `sys` at `delay` in exact arithmetic
    /// ([`crate::proof::prove_conditions`] on [`Criterion::conditions`]).
    fn prove(
        &self,
        sys: &DelaySystem,
        delay: f64,
        unknowns: &Unknowns,
    ) -> Result<ProofOutcome, VerifyError> {
        prove_conditions(&|x| self.conditions(x, delay, unknowns), sys, delay)
    }

    /// Proves the certificate `unknowns` for the mode block of every eigenvalue in `disk`
    /// ([`crate::proof::mode_disk`]).
    fn prove_mode_disk(
        &self,
        disk: &ModeDisk,
        delay: f64,
        unknowns: &Unknowns,
    ) -> Result<ProofOutcome, VerifyError> {
        prove_mode_disk(
            &|x| self.conditions(x, delay, unknowns),
            &self.spec(),
            disk,
            delay,
        )
    }
}

/// Solver options shared by the SDP-based criteria (each criterion documents its defaults).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SdpOptions {
    /// Smallest accepted strictness margin of the normalised problem (`--strictness`); `None`:
    /// the criterion's default.
    pub threshold: Option<f64>,
    /// Forward the solver's iteration log to stderr (`--verbose`).
    pub verbose: bool,
    /// Refuse an SDP whose estimated memory exceeds this many bytes (`--max-memory`).
    pub max_memory: Option<u64>,
    /// Cut every solve at this instant (`--time-limit`); not a setting of the result.
    #[serde(skip)]
    pub deadline: Option<std::time::Instant>,
    /// Stop a solve in progress when this flag is set (Ctrl-C); not a setting of the result.
    #[serde(skip)]
    pub interrupt: Option<sdp::Interrupt>,
}

/// What a criterion is built from: the user's solver options and the delay class asked for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BuildContext {
    /// Solver options.
    pub sdp: SdpOptions,
    /// The delay class the certificate must cover.
    pub delay_class: DelayClass,
}

/// A criterion spec that cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum CriterionError {
    /// No criterion of that name is registered.
    Unknown {
        /// The spec given.
        spec: String,
        /// The accepted forms (`eq66`, `bessel-legendre:N`).
        accepted: Vec<String>,
    },
    /// The name is known but its argument is not (`bessel-legendre:x`).
    Argument {
        /// The spec given.
        spec: String,
        /// What is wrong and the accepted values.
        message: String,
    },
}

impl fmt::Display for CriterionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CriterionError::Unknown { spec, accepted } => write!(
                f,
                "unknown criterion `{spec}`; accepted: {}",
                accepted.join(", ")
            ),
            CriterionError::Argument { spec, message } => write!(f, "`{spec}`: {message}"),
        }
    }
}

impl std::error::Error for CriterionError {}

/// A criterion's constructor: the text after `name:` (or `""`) and the run's context.
pub type BuildFn = fn(&str, &BuildContext) -> Result<Box<dyn Criterion>, CriterionError>;

/// How a criterion is found by name: its name, the form of its spec, a one-line summary and
/// its constructor (which receives the text after `name:`, or `""`).
#[derive(Clone, Copy)]
pub struct Registration {
    /// The name before any `:` (`eq66`, `bessel-legendre`).
    pub name: &'static str,
    /// The spec's form for messages and `--help` (`bessel-legendre:N`).
    pub usage: &'static str,
    /// One line for `--help`.
    pub summary: &'static str,
    /// Builds the criterion from the spec's argument and the context.
    pub build: BuildFn,
}

/// The criteria a run can use, by name.
#[derive(Clone)]
pub struct Registry {
    entries: Vec<Registration>,
}

impl Registry {
    /// Every criterion delaycert ships. Adding one is one line here plus its module.
    pub fn builtin() -> Registry {
        let mut r = Registry {
            entries: Vec::new(),
        };
        r.register(eq66::REGISTRATION);
        r.register(jensen::REGISTRATION);
        r.register(wirtinger::REGISTRATION);
        r.register(bessel_legendre::REGISTRATION);
        r
    }

    /// Adds (or replaces, by name) a criterion.
    pub fn register(&mut self, entry: Registration) {
        self.entries.retain(|e| e.name != entry.name);
        self.entries.push(entry);
    }

    /// The registrations, in registration order.
    pub fn entries(&self) -> &[Registration] {
        &self.entries
    }

    /// Builds the criterion a spec names (`name` or `name:argument`).
    pub fn build(
        &self,
        spec: &str,
        context: &BuildContext,
    ) -> Result<Box<dyn Criterion>, CriterionError> {
        let (name, arg) = spec.split_once(':').unwrap_or((spec, ""));
        match self.entries.iter().find(|e| e.name == name) {
            Some(e) => (e.build)(arg, context),
            None => Err(CriterionError::Unknown {
                spec: spec.to_string(),
                accepted: self.entries.iter().map(|e| e.usage.to_string()).collect(),
            }),
        }
    }
}

impl Default for Registry {
    fn default() -> Self {
        Registry::builtin()
    }
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list()
            .entries(self.entries.iter().map(|e| e.usage))
            .finish()
    }
}

#[cfg(test)]
mod mode_disk_tests;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_of_each_class() {
        use DelayClass as D;
        assert!(Coverage::ConstantInterval.covers(D::Constant));
        assert!(!Coverage::ConstantInterval.covers(D::Any));
        assert!(!Coverage::ConstantPoint.covers(D::Constant));
        assert!(Coverage::Rate { mu: 0.5 }.covers(D::Rate { mu: 0.3 }));
        assert!(!Coverage::Rate { mu: 0.5 }.covers(D::Rate { mu: 0.6 }));
        assert!(Coverage::Rate { mu: 0.5 }.covers(D::Constant));
        assert!(!Coverage::Rate { mu: 0.5 }.covers(D::Any));
        assert!(Coverage::Any.covers(D::Rate { mu: 0.99 }) && Coverage::Any.covers(D::Any));
    }

    #[test]
    fn delay_class_parses_and_round_trips() {
        for s in ["constant", "rate:0.5", "rate:0", "any"] {
            let c: DelayClass = s.parse().unwrap();
            assert_eq!(c.to_string(), s);
            let j = serde_json::to_string(&c).unwrap();
            assert_eq!(serde_json::from_str::<DelayClass>(&j).unwrap(), c);
        }
        for bad in ["rate:1.5", "rate:1", "rate:-0.1", "rate:x", "sometimes"] {
            let e = bad.parse::<DelayClass>().unwrap_err();
            assert!(e.contains("accepted: constant, rate:MU"), "{bad}: {e}");
        }
    }

    #[test]
    fn unknown_spec_names_the_accepted_ones() {
        let err = Registry::builtin()
            .build("razumikhin", &BuildContext::default())
            .err()
            .expect("no such criterion");
        assert_eq!(
            err.to_string(),
            "unknown criterion `razumikhin`; accepted: eq66, jensen[:any|:rate:MU], \
             wirtinger[:any|:rate:MU], bessel-legendre:N"
        );
        let ok = Registry::builtin().build("eq66", &BuildContext::default());
        assert_eq!(ok.map(|c| c.spec()).ok().as_deref(), Some("eq66"));
    }
}
