//! The product's main job and the CI gate: load the fleet, compute the exact delay margin, search
//! for the largest delay a criterion certifies (every candidate proven in exact arithmetic),
//! cross-check by simulation at the certified delay and at 1.05 x the exact margin, and decide
//! the verdict against the requirement.
//!
//! [`certify`] returns a typed [`CertifyRun`]; [`Report::from_run`] turns it into the JSON report
//! (docs/formats.md). Nothing here prints: progress goes through the callback.
//!
//! [`certify_with`] reads as its steps: [`analysis`] (the exact split, the decision at
//! `tau = 0`, the exact margin), the decomposition and each block's bracket, [`search`] (the
//! criterion or the ladder, every candidate proven), [`checks`] (soundness and simulations),
//! then [`crate::pipeline::verdict`]; [`report`] writes the JSON report.

pub mod analysis;
pub mod checks;
mod report;
pub mod search;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::choice::CriterionChoice;
use super::decomposed::{self, Planned};
use super::ladder::{self, Ladder};
use super::verdict::{self, VerdictFacts};
use super::{load, LoadRequest, Loaded, PipelineError, Progress, ProgressEvent};
use crate::criteria::block_search::BlocksCertification;
use crate::criteria::ksection::SearchSettings;
use crate::criteria::proven_search::{KnownBound, Stop};
use crate::criteria::{BuildContext, Coverage, DelayClass, Registry, SdpOptions};
use crate::model::Plant;
use crate::report::{CrossCheck, Requirement, SystemSummary, Timing, Verdict};
use crate::spectral::stability::DelayFreeStability;
use crate::spectral::{DelayMargin, MarginAnalysis};
use crate::structure::{decompose, DecomposeMode, Decomposition, Structure};

/// What to certify and how.
#[derive(Clone, Debug, PartialEq)]
pub struct CertifyRequest {
    /// The input and its overrides.
    pub load: LoadRequest,
    /// The criterion (a spec resolved by the registry, or the ladder).
    pub criterion: CriterionChoice,
    /// The delays the certificate must cover.
    pub delay_class: DelayClass,
    /// Solver options for the criterion.
    pub sdp: SdpOptions,
    /// The delay search.
    pub search: SearchSettings,
    /// The required delay; overrides the file's `delay.required` when given.
    pub require_delay: Option<f64>,
    /// Run the simulation cross-checks.
    pub simulate: bool,
    /// Stop the search after this many seconds and keep what is proven (`--time-limit`).
    pub time_limit: Option<f64>,
    /// Time budget of `--criterion best`, seconds (ignored by a single criterion).
    pub budget: f64,
    /// How far the system is split before solving (`--decompose`, default `auto`).
    pub decompose: DecomposeMode,
}

impl CertifyRequest {
    /// A request for `path` with every default (eq. 66, constant delays, cross-checks on).
    pub fn new(path: impl Into<String>) -> CertifyRequest {
        CertifyRequest {
            load: LoadRequest::new(path),
            criterion: CriterionChoice::default(),
            delay_class: DelayClass::Constant,
            sdp: SdpOptions::default(),
            search: SearchSettings::default(),
            require_delay: None,
            simulate: true,
            time_limit: None,
            budget: ladder::DEFAULT_BUDGET,
            decompose: DecomposeMode::Auto,
        }
    }
}

/// The exact delay margin, or why it could not be computed.
#[derive(Clone, Debug)]
pub enum MarginOutcome {
    /// The analysis.
    Computed(Box<MarginAnalysis>),
    /// The computation failed; the search is then bracketed by `max_delay`.
    Failed(String),
}

impl MarginOutcome {
    /// The analysis, when computed.
    pub fn analysis(&self) -> Option<&MarginAnalysis> {
        match self {
            MarginOutcome::Computed(m) => Some(m),
            MarginOutcome::Failed(_) => None,
        }
    }

    /// The delay margin, when computed.
    pub fn delay_margin(&self) -> Option<DelayMargin> {
        self.analysis().map(|m| m.delay_margin)
    }
}

/// The criterion a run used, as reports and renderers show it.
#[derive(Clone, Debug, PartialEq)]
pub struct CriterionInfo {
    /// Its spec.
    pub spec: String,
    /// Its theorem.
    pub citation: String,
    /// What its certificates cover.
    pub coverage: Coverage,
    /// Its settings.
    pub settings: serde_json::Value,
}

/// Everything a certify run computed.
#[derive(Clone, Debug)]
pub struct CertifyRun {
    /// The request it answers.
    pub request: CertifyRequest,
    /// The input, with overrides applied, and E, F.
    pub loaded: Loaded,
    /// The system's summary (shared with `inspect`).
    pub summary: SystemSummary,
    /// The criterion.
    pub criterion: CriterionInfo,
    /// The exact delay margin.
    pub margin: MarginOutcome,
    /// The decision at `tau = 0`, with how it was made.
    pub delay_free: DelayFreeStability,
    /// The exact split of the closed loop (components, modes).
    pub structure: Structure,
    /// The split the certificate is proven over (one full block with `--decompose none`).
    pub decomposition: Decomposition,
    /// Each block's exact-margin bracket and proof target.
    pub planned: Vec<Planned>,
    /// The search and the proven certificate of every block.
    pub certification: BlocksCertification,
    /// The ladder climbed by `--criterion best` (None for a single criterion).
    pub ladder: Option<Ladder>,
    /// The simulation cross-checks.
    pub crosschecks: Vec<CrossCheck>,
    /// Failed soundness checks: each is a bug in delaycert (exit 3).
    pub soundness: Vec<String>,
    /// The requirement and whether it is met.
    pub requirement: Option<Requirement>,
    /// The answer.
    pub verdict: Verdict,
    /// Wall times.
    pub timing: Timing,
    /// Why the search stopped early, when it did.
    pub stopped: Option<String>,
}

impl CertifyRun {
    /// The largest proven delay, 0 when none.
    pub fn certified_delay(&self) -> f64 {
        self.certification.certified
    }

    /// Solver-undecided probes that could have changed the answer: in each block, below every
    /// delay the solver decided infeasible there (above such a delay nothing is certifiable, by
    /// monotonicity).
    pub fn relevant_undecided(&self) -> Vec<Undecided> {
        let mut out = Vec::new();
        for (block, b) in self.certification.blocks.iter().enumerate() {
            let decided_no = b.search.smallest_decided_infeasible();
            out.extend(
                b.search
                    .inconclusive
                    .iter()
                    .filter(|(t, _)| *t < decided_no)
                    .map(|(t, d)| Undecided {
                        block,
                        delay: *t,
                        detail: d.clone(),
                    }),
            );
        }
        out
    }

    /// The bracket of the binding block: `(lower, upper)`.
    pub fn bracket(&self) -> (f64, f64) {
        let c = &self.certification;
        match c.binding.and_then(|b| c.blocks.get(b)) {
            Some(b) => (c.certified, b.search.upper),
            None => (0.0, 0.0),
        }
    }
}

/// A probe the solver could not decide, in a block where it could have changed the answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Undecided {
    /// The block (index into the decomposition's blocks).
    pub block: usize,
    /// The delay probed.
    pub delay: f64,
    /// The solver's detail.
    pub detail: String,
}

fn round3(x: f64) -> f64 {
    (x * 1e3).round() / 1e3
}

/// Runs the certify job.
pub fn certify(
    request: &CertifyRequest,
    registry: &Registry,
    progress: Progress,
) -> Result<CertifyRun, PipelineError> {
    certify_with(request, registry, progress, None)
}

/// [`certify`] that also stops, keeping what it has proven, when `interrupt` is set (the
/// binary sets it on SIGINT). The run's steps, in order (docs/formats.md describes what each
/// contributes to the report).
pub fn certify_with(
    request: &CertifyRequest,
    registry: &Registry,
    progress: Progress,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<CertifyRun, PipelineError> {
    validate(request)?;
    let stop = stop_of(request, interrupt);
    let context = context_of(request, &stop);
    let chosen = search::choose(request, registry, &context)?;
    let loaded = load(&request.load)?;
    let analysis = analysis::analyse(&loaded, &stop, progress);
    let plant = &loaded.topology.plant;
    let fleet = match plant {
        Plant::Fleet(f) => Some(f),
        Plant::General(_) => None,
    };
    let decomposition = decompose(
        &analysis.structure,
        fleet,
        &loaded.system,
        request.decompose,
    );
    let planned = decomposed::plan(
        &decomposition,
        plant,
        analysis.margin.analysis(),
        analysis.bound,
    );
    let tasks = decomposed::search_blocks(&decomposition, &planned);
    let split = search::Split {
        decomposition: &decomposition,
        structure: &analysis.structure,
        plant,
    };
    progress(&ProgressEvent::Stage(format!(
        "certifying {} block(s): {}",
        tasks.len(),
        decomposed::summary_line(&decomposition, &analysis.structure)
    )));
    search::refuse_too_large(request, split, request.sdp.max_memory)?;
    let input = search::SearchInput {
        request,
        registry,
        context: &context,
        stop: &stop,
    };
    let searched = search::search(&input, chosen, &tasks, progress)?;
    search::refused_error(request, split, &searched.certification)?;
    let checked = checks::Searched {
        request,
        sys: &loaded.system,
        blocks: checks::Blocks {
            decomposition: &decomposition,
            structure: &analysis.structure,
            plant,
        },
        tasks: &tasks,
        planned: &planned,
        certification: &searched.certification,
        bound: analysis.bound,
        stop: &stop,
    };
    let mut soundness = checks::soundness(&checked);
    let (crosschecks, simulate_ms) = checks::crosscheck(&checked, &mut soundness, progress)?;
    let required = request.require_delay.or(loaded.topology.required_delay);
    let verdict = verdict_of(&searched, &planned, required, &analysis.delay_free);
    drop(tasks);
    Ok(CertifyRun {
        request: request.clone(),
        criterion: criterion_info(&searched),
        summary: analysis.summary,
        margin: analysis.margin,
        delay_free: analysis.delay_free,
        structure: analysis.structure,
        decomposition,
        planned,
        requirement: required.map(|d| Requirement {
            delay: d,
            met: searched.certification.certified >= d,
        }),
        certification: searched.certification,
        ladder: searched.ladder,
        crosschecks,
        soundness,
        verdict,
        timing: Timing {
            certify: round3(searched.ms),
            exact: round3(analysis.ms),
            simulate: round3(simulate_ms),
        },
        stopped: searched.stopped,
        loaded,
    })
}

/// The run's stop: `--time-limit` from now, and the interrupt flag.
fn stop_of(request: &CertifyRequest, interrupt: Option<Arc<AtomicBool>>) -> Stop {
    Stop {
        deadline: request
            .time_limit
            .map(|t| Instant::now() + Duration::from_secs_f64(t)),
        flag: interrupt,
    }
}

/// What criteria are built from: the user's solver options with the run's deadline and
/// interrupt (so that a solve in progress stops), and the delay class.
fn context_of(request: &CertifyRequest, stop: &Stop) -> BuildContext {
    let mut sdp = request.sdp.clone();
    sdp.deadline = stop.deadline;
    sdp.interrupt = stop.flag.clone().map(sdp::Interrupt);
    BuildContext {
        sdp,
        delay_class: request.delay_class,
    }
}

/// The verdict from what the search settled ([`verdict::verdict`]).
fn verdict_of(
    searched: &search::Searched,
    planned: &[Planned],
    required: Option<f64>,
    delay_free: &DelayFreeStability,
) -> Verdict {
    let bounds: Vec<KnownBound> = planned.iter().map(|p| p.bound).collect();
    verdict::verdict(&VerdictFacts::of(
        &searched.certification,
        &bounds,
        required,
        searched.stopped.is_some(),
        matches!(delay_free, DelayFreeStability::Inconclusive { .. }),
    ))
}

/// The kept criterion as reports show it (for the ladder: its settings and every rung).
fn criterion_info(searched: &search::Searched) -> CriterionInfo {
    let c = &searched.criterion;
    CriterionInfo {
        spec: c.spec(),
        citation: c.citation().to_string(),
        coverage: c.coverage(),
        settings: match &searched.ladder {
            Some(l) => l.settings_json(c.settings()),
            None => c.settings(),
        },
    }
}

fn validate(request: &CertifyRequest) -> Result<(), PipelineError> {
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(PipelineError::request(
                what,
                format!("must be a positive number of seconds, got {v}"),
            ))
        }
    };
    positive("--tolerance", request.search.tolerance)?;
    positive("--max-delay", request.search.max_delay)?;
    if !(1..=16).contains(&request.search.parallel) {
        return Err(PipelineError::request(
            "--parallel",
            format!("must be between 1 and 16, got {}", request.search.parallel),
        ));
    }
    if let Some(t) = request.sdp.threshold {
        if !(t.is_finite() && t > 0.0 && t < 1.0) {
            return Err(PipelineError::request(
                "--strictness",
                format!("must be a number in (0, 1), got {t}"),
            ));
        }
    }
    if let Some(t) = request.time_limit {
        if !(t.is_finite() && t > 0.0) {
            return Err(PipelineError::request(
                "--time-limit",
                format!("must be a positive number of seconds, got {t}"),
            ));
        }
    }
    if !(request.budget.is_finite() && request.budget > 0.0) {
        return Err(PipelineError::request(
            "--budget",
            format!(
                "must be a positive number of seconds, got {}",
                request.budget
            ),
        ));
    }
    if let Some(r) = request.require_delay {
        if !(r.is_finite() && r >= 0.0) {
            return Err(PipelineError::request(
                "--require-delay",
                format!("must be a non-negative number of seconds, got {r}"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::Report;

    /// The reproducer `msg-ring60-memory-estimate-below-its-own-measurement.json`: the refusal
    /// for 119 states said "8.5 GiB ... (eq. 66 measured 10.3 GiB at 81 states)". The figures
    /// now pass through the measurements and grow with the size.
    #[test]
    fn the_memory_figures_grow_with_the_size_and_meet_the_measurements() {
        use search::full_lmi_memory;
        const MIB: f64 = 1024.0 * 1024.0;
        let (c31, f31) = full_lmi_memory(31);
        let (c81, _) = full_lmi_memory(81);
        assert!((c31 / (169.0 * MIB) - 1.0).abs() < 1e-9);
        assert!((c81 / (10548.2 * MIB) - 1.0).abs() < 1e-9);
        assert_eq!(f31, c31 / 4.0);
        let mut last = (0.0, 0.0);
        for n in 1..400 {
            let m = full_lmi_memory(n);
            assert!(m.0 > last.0 && m.1 > last.1, "not increasing at {n}");
            last = m;
        }
        let (c119, _) = full_lmi_memory(119);
        assert!(
            c119 > c81,
            "119 states: {c119} below the 81-state measurement {c81}"
        );
    }

    /// The whole job without the command line, on the paper's Fig. 2 fleet (eta1 = 0.73,
    /// eta2 = 1.02, b = 0.8): eq. 66 certifies about 1.77 s (independent CVXPY + Clarabel
    /// reference 1.7698, docs/math.md section 7), the exact margin is about 2.5527 s.
    #[test]
    fn certifies_the_fig2_fleet_without_the_cli() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/topologies/tao2025-fig2.json");
        let mut request = CertifyRequest::new(path);
        request.simulate = false;
        request.require_delay = Some(1.2);
        let events = std::sync::Mutex::new(0usize);
        let run = certify(&request, &Registry::builtin(), &|e| {
            if matches!(e, ProgressEvent::Solve { .. }) {
                *events.lock().unwrap() += 1;
            }
        })
        .expect("certify runs");
        let h = run.certified_delay();
        assert!((1.769..1.7705).contains(&h), "certified {h}");
        let Some(DelayMargin::Finite(t)) = run.margin.delay_margin() else {
            panic!("finite exact margin expected")
        };
        assert!((t - 2.55265).abs() < 1e-4, "exact {t}");
        assert_eq!(run.verdict, Verdict::Certified);
        assert_eq!(run.requirement.as_ref().map(|r| r.met), Some(true));
        assert_eq!(*events.lock().unwrap(), run.certification.solves);
        let report = Report::from_run(&run);
        assert_eq!(report.certified_delay, h);
        // Decomposed (the default): the root's velocity and mode mu = 2, the single-ship
        // components' modes mu = 1 and 2, the last component's mu = 1 and 3.
        let blocks = &report.certificate.as_ref().unwrap().blocks;
        assert_eq!(blocks.len(), 6, "{blocks:?}");
        let d = report
            .decomposition
            .as_ref()
            .expect("decomposition section");
        assert_eq!(d.summary, "6 ships -> 4 components -> 5 modes");
        assert!(
            d.binding_description
                .as_deref()
                .is_some_and(|b| b.starts_with("mode mu = 3") && b.ends_with("{asv5, asv6}")),
            "{:?}",
            d.binding_description
        );
        assert!(d.supremum);

        // The same fleet undecomposed: one full block, the same delay (the decomposition is
        // exact for a fleet pinned alike: docs/math.md section 4a).
        request.decompose = DecomposeMode::None;
        let full = certify(
            &request,
            &Registry::builtin(),
            &crate::pipeline::no_progress,
        )
        .expect("certify runs");
        assert_eq!(full.decomposition.blocks.len(), 1);
        let hf = full.certified_delay();
        assert!((hf - h).abs() <= 2e-4, "full {hf} vs decomposed {h}");
    }

    #[test]
    fn a_criterion_that_does_not_cover_the_class_is_a_request_error() {
        let mut request = CertifyRequest::new("unused.json");
        request.delay_class = DelayClass::Any;
        let err = certify(
            &request,
            &Registry::builtin(),
            &crate::pipeline::no_progress,
        )
        .expect_err("eq66 does not prove time-varying delays");
        assert!(
            err.to_string()
                .starts_with("--delay-class: criterion `eq66` proves every constant delay"),
            "{err}"
        );
    }
}
