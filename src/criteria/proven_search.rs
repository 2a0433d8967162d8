//! Certification of one delay system by one criterion: the delay search of [`super::ksection`]
//! driven by [`Criterion::solve`], where every candidate certificate is proven by the solver-free
//! check of [`crate::proof`] before it counts.
//!
//! A solver status is not a certificate (docs/math.md section 7: with a 1e-10 strictness margin
//! and trusting only "solved", a bisection accepted a delay above the exact margin). Here a probe
//! is `Proven` only when the returned unknowns pass [`crate::proof::prove`] in exact arithmetic,
//! so the certified delay cannot exceed what the matrices really prove, whatever the solver does.

use super::ksection::{largest_certified_delay, ProbeResult, SearchOutcome, SearchSettings};
use super::{Criterion, Solution, SolveOutcome};
use crate::conditions::Unknowns;
use crate::model::DelaySystem;
use crate::proof::mode_disk::ModeDisk;
use crate::proof::{Proof, ProofOutcome, VerifyError};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// When a run must stop early: a deadline (`--time-limit`) and an interrupt flag (set on SIGINT).
/// A stopped search keeps every certificate it has already proven.
#[derive(Clone, Debug, Default)]
pub struct Stop {
    /// Stop when this instant has passed.
    pub deadline: Option<Instant>,
    /// Stop when this flag is set.
    pub flag: Option<Arc<AtomicBool>>,
}

impl Stop {
    /// Never stops.
    pub fn never() -> Stop {
        Stop::default()
    }

    /// True when the run must stop now.
    pub fn now(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
            || self
                .flag
                .as_ref()
                .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Seconds left before the deadline (infinite without one).
    pub fn remaining(&self) -> f64 {
        self.deadline.map_or(f64::INFINITY, |d| {
            d.saturating_duration_since(Instant::now()).as_secs_f64()
        })
    }
}

/// A certificate together with its independent proof.
#[derive(Clone, Debug)]
pub struct ProvenCertificate {
    /// The unknowns and the delay, as the solver returned them.
    pub solution: Solution,
    /// The exact proof of those values.
    pub proof: Proof,
}

/// A candidate the solver called feasible but the exact check rejected (kept for the report).
#[derive(Clone, Debug)]
pub struct Rejection {
    /// Delay probed.
    pub delay: f64,
    /// Why the proof failed.
    pub reason: String,
}

/// The result of [`certify`].
#[derive(Clone, Debug)]
pub struct Certification {
    /// The criterion's spec.
    pub criterion: String,
    /// The bracket, probes and trace.
    pub search: SearchOutcome,
    /// The certificate at `search.lower` (None when nothing was certified).
    pub certificate: Option<ProvenCertificate>,
    /// Solver claims that the exact check refused.
    pub rejections: Vec<Rejection>,
    /// Probes refused before solving (too large for the memory limit).
    pub refused: Vec<Refusal>,
}

/// A probe refused before it was solved (too large for the memory limit).
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// Delay probed.
    pub delay: f64,
    /// The size, the estimate and the limit, in words.
    pub reason: String,
}

/// What the probes of one search found besides its bracket: the best proven certificate, the
/// solver claims the proof refused and the problems refused before solving. Probes may run on
/// several threads at once (k-section); the caller keeps it behind a lock.
#[derive(Clone, Debug, Default)]
pub struct Findings {
    best: Option<ProvenCertificate>,
    rejections: Vec<Rejection>,
    refused: Vec<Refusal>,
}

impl Findings {
    /// Keeps what `probe` (at delay `tau`) found: its certificate if it proves a larger delay
    /// than the best so far, its rejection, its refusal.
    pub fn record(&mut self, tau: f64, probe: Probe) {
        if let Some(c) = probe.certificate {
            if self
                .best
                .as_ref()
                .is_none_or(|b| b.solution.delay < c.solution.delay)
            {
                self.best = Some(c);
            }
        }
        self.rejections.extend(probe.rejection);
        if let Some(reason) = probe.refused {
            self.refused.push(Refusal { delay: tau, reason });
        }
    }

    /// The certification of `criterion` with the search `search`, its lists sorted by delay
    /// (threads finish in any order; the report stays deterministic).
    pub fn into_certification(mut self, criterion: String, search: SearchOutcome) -> Certification {
        self.rejections.sort_by(|a, b| a.delay.total_cmp(&b.delay));
        self.refused.sort_by(|a, b| a.delay.total_cmp(&b.delay));
        Certification {
            criterion,
            search,
            certificate: self.best,
            rejections: self.rejections,
            refused: self.refused,
        }
    }
}

impl Certification {
    /// The largest proven delay, 0 when none.
    pub fn certified_delay(&self) -> f64 {
        self.certificate.as_ref().map_or(0.0, |c| c.solution.delay)
    }
}

/// What is known about the delays the system really tolerates, before any solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KnownBound {
    /// The exact delay margin: no sound certificate reaches it, so it closes the bracket.
    ExactMargin(f64),
    /// Stable for every delay, or not computed: the search doubles up to `max_delay`.
    Unbounded,
    /// `E + F` is not Hurwitz: no Lyapunov-Krasovskii certificate exists at any delay.
    DelayFreeUnstable,
}

/// What a probe's exact proof covers: the block's own `(E, F)`, or every mode block whose
/// Laplacian eigenvalue lies in a disk ([`crate::proof::mode_disk`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Target {
    /// The system as given.
    #[default]
    System,
    /// Every mode block with its eigenvalue in the disk (the system solved is the centre's).
    Mode(ModeDisk),
}

impl Target {
    /// The exact proof of `unknowns` for this target.
    pub fn prove(
        &self,
        criterion: &dyn Criterion,
        sys: &DelaySystem,
        delay: f64,
        unknowns: &Unknowns,
    ) -> Result<ProofOutcome, VerifyError> {
        match self {
            Target::System => criterion.prove(sys, delay, unknowns),
            Target::Mode(m) => criterion.prove_mode_disk(m, delay, unknowns),
        }
    }
}

/// One solve-and-prove of the criterion at a delay, as the search sees it, with the
/// certificate it produced if any. Public so that a caller searching over several blocks (the
/// decomposition) probes blocks one delay at a time.
#[derive(Clone, Debug)]
pub struct Probe {
    /// The search's view.
    pub result: ProbeResult,
    /// The proven certificate, when the probe certified.
    pub certificate: Option<ProvenCertificate>,
    /// A refused solver claim, if any.
    pub rejection: Option<Rejection>,
    /// The reason the problem was refused before solving, if it was.
    pub refused: Option<String>,
}

/// Searches for the largest delay that `criterion` certifies for `sys`.
///
/// With [`KnownBound::ExactMargin`] the search never probes at or above the margin. With
/// [`KnownBound::DelayFreeUnstable`] it returns at once with nothing certified (every
/// Lyapunov-Krasovskii certificate implies that `E + F` is Hurwitz).
pub fn certify(
    sys: &DelaySystem,
    criterion: &dyn Criterion,
    bound: KnownBound,
    settings: &SearchSettings,
    stop: &Stop,
    progress: &(dyn Fn(usize, f64, &ProbeResult) + Sync),
) -> Certification {
    certify_as(
        sys,
        criterion,
        bound,
        settings,
        stop,
        &Target::System,
        progress,
    )
}

/// [`certify`] with every candidate proven for `target` (a mode block over its eigenvalue disk).
pub fn certify_as(
    sys: &DelaySystem,
    criterion: &dyn Criterion,
    bound: KnownBound,
    settings: &SearchSettings,
    stop: &Stop,
    target: &Target,
    progress: &(dyn Fn(usize, f64, &ProbeResult) + Sync),
) -> Certification {
    let found = Mutex::new(Findings::default());
    let count = AtomicUsize::new(0);
    let run = |tau: f64| -> ProbeResult {
        if stop.now() {
            return ProbeResult::Stopped;
        }
        let p = probe_as(sys, criterion, tau, target);
        if stop.now() && p.certificate.is_none() {
            // The solve was cut short (or finished after the deadline without a proof).
            return ProbeResult::Stopped;
        }
        let result = p.result.clone();
        found
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .record(tau, p);
        progress(count.fetch_add(1, Ordering::Relaxed) + 1, tau, &result);
        result
    };
    let search = match bound {
        KnownBound::ExactMargin(m) => largest_certified_delay(Some(m), settings, run),
        KnownBound::Unbounded => largest_certified_delay(None, settings, run),
        KnownBound::DelayFreeUnstable => SearchOutcome::settled_at_zero(),
    };
    found
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_certification(criterion.spec(), search)
}

/// One probe: solve (retrying while inconclusive, up to the criterion's attempts), then prove.
pub fn probe(sys: &DelaySystem, criterion: &dyn Criterion, tau: f64) -> Probe {
    probe_as(sys, criterion, tau, &Target::System)
}

/// [`probe`] with the candidate proven for `target`.
pub fn probe_as(sys: &DelaySystem, criterion: &dyn Criterion, tau: f64, target: &Target) -> Probe {
    let mut outcome = criterion.solve(sys, tau, 0);
    let mut attempt = 1;
    while matches!(outcome, SolveOutcome::Inconclusive { .. }) && attempt < criterion.attempts() {
        outcome = criterion.solve(sys, tau, attempt);
        attempt += 1;
    }
    let plain = |result: ProbeResult| Probe {
        result,
        certificate: None,
        rejection: None,
        refused: None,
    };
    match outcome {
        SolveOutcome::Feasible(sol) => {
            let refused = |reason: String| Probe {
                result: ProbeResult::NotCertified { margin: None },
                certificate: None,
                rejection: Some(Rejection { delay: tau, reason }),
                refused: None,
            };
            match target.prove(criterion, sys, tau, &sol.unknowns) {
                Ok(ProofOutcome::Proven(proof)) => Probe {
                    result: ProbeResult::Proven {
                        margin: sol.margin.max(f64::MIN_POSITIVE),
                    },
                    certificate: Some(ProvenCertificate {
                        solution: sol,
                        proof,
                    }),
                    rejection: None,
                    refused: None,
                },
                Ok(ProofOutcome::Failed { reason, .. }) => refused(reason),
                Err(e) => refused(e.to_string()),
            }
        }
        SolveOutcome::Infeasible { margin, .. } => plain(ProbeResult::NotCertified {
            margin: margin.map(|m| m.min(0.0)),
        }),
        // The probe's delay travels with its result (search trace, progress, report): the
        // detail does not repeat it.
        SolveOutcome::Inconclusive { detail } => plain(ProbeResult::Inconclusive { detail }),
        SolveOutcome::Refused { detail } => Probe {
            refused: Some(detail.clone()),
            ..plain(ProbeResult::Inconclusive { detail })
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::criteria::eq66::Eq66;
    use crate::model::Formulation;
    use faer::mat;

    fn classic() -> DelaySystem {
        DelaySystem {
            e: mat![[-2.0, 0.0], [0.0, -0.9]],
            f: mat![[-1.0, 0.0], [-1.0, -1.0]],
            formulation: Formulation::General,
        }
    }

    /// Classic example (docs/math.md section 7): an independent CVXPY + Clarabel bisection certified
    /// about 0.998 with eq. 66; the exact margin is arccos(-0.9) / sqrt(0.19) = 6.1725813712.
    #[test]
    fn classic_example_certifies_about_0_998_with_a_proven_certificate() {
        let c = certify(
            &classic(),
            &Eq66::default(),
            KnownBound::ExactMargin(6.1725813712),
            &SearchSettings::default(),
            &Stop::never(),
            &|_, _, _| {},
        );
        let h = c.certified_delay();
        assert!(
            (0.995..0.9985).contains(&h),
            "certified {h}, trace {:?}",
            c.search.trace
        );
        assert!(c.search.converged);
        assert!(c.search.upper - c.search.lower <= 1e-4);
        let cert = c.certificate.as_ref().unwrap();
        assert!(cert.proof.margin > 0.0);
        assert_eq!(cert.solution.delay, c.search.lower);
        assert!(c.rejections.is_empty(), "{:?}", c.rejections);
    }

    #[test]
    fn the_same_answer_without_the_exact_margin() {
        let s = SearchSettings {
            tolerance: 1e-3,
            ..SearchSettings::default()
        };
        let with = certify(
            &classic(),
            &Eq66::default(),
            KnownBound::ExactMargin(6.1725813712),
            &s,
            &Stop::never(),
            &|_, _, _| {},
        );
        let without = certify(
            &classic(),
            &Eq66::default(),
            KnownBound::Unbounded,
            &s,
            &Stop::never(),
            &|_, _, _| {},
        );
        assert!((with.certified_delay() - without.certified_delay()).abs() <= 2e-3);
    }

    #[test]
    fn delay_free_unstable_costs_no_solve() {
        let c = certify(
            &classic(),
            &Eq66::default(),
            KnownBound::DelayFreeUnstable,
            &SearchSettings::default(),
            &Stop::never(),
            &|_, _, _| {},
        );
        assert_eq!(c.search.probes, 0);
        assert_eq!(c.certified_delay(), 0.0);
    }
}
