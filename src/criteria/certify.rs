//! Certification: the delay search of [`super::search`] driven by a criterion, where every
//! candidate certificate is proven by the solver-free check of [`crate::verify`] before it counts.
//!
//! A solver status is not a certificate (math.md section 7: with a 1e-10 strictness margin and
//! trusting only "solved", a bisection accepted a delay above the exact margin). Here a probe is
//! `Proven` only when the returned P, Q, R pass `verify` in exact arithmetic, so the certified
//! delay cannot exceed what the matrices really prove, whatever the solver does.

use super::eq66::{self, Eq66Outcome, Eq66Settings, Eq66Solution};
use super::search::{largest_certified_delay, ProbeResult, SearchOutcome, SearchSettings};
use crate::model::DelaySystem;
use crate::verify::{verify_matrices, VerifyOutcome};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The stability criteria delaycert knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Criterion {
    /// Tao et al. (2025), eq. 66.
    #[default]
    Eq66,
}

impl Criterion {
    /// Name used in reports and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Criterion::Eq66 => "eq66",
        }
    }
}

/// Settings of a certification run.
#[derive(Clone, Debug)]
pub struct CertifySettings {
    /// The bracket search.
    pub search: SearchSettings,
    /// One eq. 66 solve.
    pub eq66: Eq66Settings,
    /// Retries with tightened solver settings after an inconclusive solve. Default 1.
    pub retries: usize,
}

impl Default for CertifySettings {
    fn default() -> Self {
        CertifySettings {
            search: SearchSettings::default(),
            eq66: Eq66Settings::default(),
            retries: 1,
        }
    }
}

impl CertifySettings {
    /// The settings as JSON, for the report's `settings` field.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "search": {
                "tolerance": self.search.tolerance,
                "max_delay": self.search.max_delay,
                "initial_guess": self.search.initial_guess,
                "max_probes": self.search.max_probes,
                "min_delay": self.search.min_delay,
                "parallel": self.search.parallel,
            },
            "eq66": self.eq66.to_json(),
            "retries": self.retries,
        })
    }
}

/// A certificate together with its independent proof.
#[derive(Clone, Debug)]
pub struct ProvenCertificate {
    /// P, Q, R and the delay, as the solver returned them.
    pub solution: Eq66Solution,
    /// The exact check of those values.
    pub proof: VerifyOutcome,
}

/// A candidate the solver called feasible but `verify` rejected (kept for the report).
#[derive(Clone, Debug)]
pub struct Rejection {
    /// Delay probed.
    pub delay: f64,
    /// Why verify rejected it.
    pub reason: String,
}

/// The result of [`certify`].
#[derive(Clone, Debug)]
pub struct Certification {
    /// Which criterion.
    pub criterion: Criterion,
    /// The bracket, probes and trace.
    pub search: SearchOutcome,
    /// The certificate at `search.lower` (None when nothing was certified).
    pub certificate: Option<ProvenCertificate>,
    /// Solver claims that the exact check refused.
    pub rejections: Vec<Rejection>,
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

/// Searches for the largest delay that `criterion` certifies for `sys`.
///
/// With [`KnownBound::ExactMargin`] the search never probes at or above the margin. With
/// [`KnownBound::DelayFreeUnstable`] it returns at once with nothing certified (every
/// certificate of eq. 66 implies that `E + F` is Hurwitz, math.md section 4).
pub fn certify(
    sys: &DelaySystem,
    criterion: Criterion,
    bound: KnownBound,
    settings: &CertifySettings,
) -> Certification {
    certify_with_progress(sys, criterion, bound, settings, &|_, _, _| {})
}

/// [`certify`], calling `progress(probe_number, delay, result)` after every probe (for a
/// progress display on long runs).
pub fn certify_with_progress(
    sys: &DelaySystem,
    criterion: Criterion,
    bound: KnownBound,
    settings: &CertifySettings,
    progress: &(dyn Fn(usize, f64, &ProbeResult) + Sync),
) -> Certification {
    let Criterion::Eq66 = criterion;
    // Probes may run on several threads at once (k-section): shared state behind a lock.
    let found: Mutex<(Option<ProvenCertificate>, Vec<Rejection>)> = Mutex::new((None, Vec::new()));
    let count = AtomicUsize::new(0);
    let probe = |tau: f64| -> ProbeResult {
        let (r, proven, rejection) = probe_once(sys, tau, settings);
        {
            let mut guard = found.lock().expect("probe state");
            if let Some(p) = proven {
                if guard
                    .0
                    .as_ref()
                    .is_none_or(|b| b.solution.delay < p.solution.delay)
                {
                    guard.0 = Some(p);
                }
            }
            guard.1.extend(rejection);
        }
        progress(count.fetch_add(1, Ordering::Relaxed) + 1, tau, &r);
        r
    };
    let search = match bound {
        KnownBound::ExactMargin(m) => largest_certified_delay(Some(m), &settings.search, probe),
        KnownBound::Unbounded => largest_certified_delay(None, &settings.search, probe),
        KnownBound::DelayFreeUnstable => SearchOutcome {
            lower: 0.0,
            upper: 0.0,
            probes: 0,
            trace: Vec::new(),
            inconclusive: Vec::new(),
            converged: true,
        },
    };
    let (certificate, mut rejections) = found.into_inner().expect("probe state");
    // Threads finish in any order; keep the report deterministic.
    rejections.sort_by(|a, b| a.delay.total_cmp(&b.delay));
    Certification {
        criterion,
        search,
        certificate,
        rejections,
    }
}

/// One probe: solve (retrying with tightened settings while inconclusive), then prove. Returns
/// the search's view, the proven certificate if any, and a refused solver claim if any.
fn probe_once(
    sys: &DelaySystem,
    tau: f64,
    settings: &CertifySettings,
) -> (ProbeResult, Option<ProvenCertificate>, Option<Rejection>) {
    let mut s = settings.eq66.clone();
    let mut outcome = eq66::solve(sys, tau, &s);
    let mut tries = 0;
    while matches!(outcome, Eq66Outcome::Inconclusive { .. }) && tries < settings.retries {
        s = s.tightened();
        outcome = eq66::solve(sys, tau, &s);
        tries += 1;
    }
    match outcome {
        Eq66Outcome::Feasible(sol) => {
            let (e, f) = (sys.e.as_ref(), sys.f.as_ref());
            let proof = verify_matrices(e, f, tau, sol.p.as_ref(), sol.q.as_ref(), sol.r.as_ref());
            let refused = |reason: String| {
                let r = Rejection { delay: tau, reason };
                (ProbeResult::NotCertified { margin: None }, None, Some(r))
            };
            match proof {
                Ok(p) if p.valid => {
                    let margin = (sol.margin - s.threshold).max(f64::MIN_POSITIVE);
                    let cert = ProvenCertificate {
                        solution: sol,
                        proof: p,
                    };
                    (ProbeResult::Proven { margin }, Some(cert), None)
                }
                Ok(p) => refused(p.failed.unwrap_or_else(|| "rejected".into())),
                Err(e) => refused(e.to_string()),
            }
        }
        Eq66Outcome::Infeasible { margin, .. } => {
            let margin = margin.map(|m| (m - s.threshold).min(0.0));
            (ProbeResult::NotCertified { margin }, None, None)
        }
        Eq66Outcome::Inconclusive { detail } => {
            let detail = format!("at delay {tau}: {detail}");
            (ProbeResult::Inconclusive { detail }, None, None)
        }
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

    /// Classic example (math.md section 7): an independent CVXPY + Clarabel bisection certified
    /// about 0.998 with eq. 66; the exact margin is arccos(-0.9) / sqrt(0.19) = 6.1725813712.
    #[test]
    fn classic_example_certifies_about_0_998_with_a_proven_certificate() {
        let c = certify(
            &classic(),
            Criterion::Eq66,
            KnownBound::ExactMargin(6.1725813712),
            &CertifySettings::default(),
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
        assert!(cert.proof.valid && cert.proof.proven_margin.unwrap() > 0.0);
        assert_eq!(cert.solution.delay, c.search.lower);
        assert!(c.rejections.is_empty(), "{:?}", c.rejections);
    }

    #[test]
    fn the_same_answer_without_the_exact_margin() {
        let mut s = CertifySettings::default();
        s.search.tolerance = 1e-3;
        let with = certify(
            &classic(),
            Criterion::Eq66,
            KnownBound::ExactMargin(6.1725813712),
            &s,
        );
        let without = certify(&classic(), Criterion::Eq66, KnownBound::Unbounded, &s);
        assert!((with.certified_delay() - without.certified_delay()).abs() <= 2e-3);
    }

    #[test]
    fn delay_free_unstable_costs_no_solve() {
        let c = certify(
            &classic(),
            Criterion::Eq66,
            KnownBound::DelayFreeUnstable,
            &CertifySettings::default(),
        );
        assert_eq!(c.search.probes, 0);
        assert_eq!(c.certified_delay(), 0.0);
    }
}
