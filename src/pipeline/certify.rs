//! The product's main job and the CI gate: load the fleet, compute the exact delay margin, search
//! for the largest delay a criterion certifies (every candidate proven in exact arithmetic),
//! cross-check by simulation at the certified delay and at 1.05 x the exact margin, and decide
//! the verdict against the requirement.
//!
//! [`certify`] returns a typed [`CertifyRun`]; [`Report::from_run`] turns it into the JSON report
//! (docs/formats.md). Nothing here prints: progress goes through the callback.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::decomposed::{self, Planned};
use super::ladder::{self, Ladder};
use super::verdict::{self, VerdictFacts};
use super::{load, LoadRequest, Loaded, PipelineError, Progress, ProgressEvent};
use crate::criteria::block_search::{
    certify_blocks, certify_blocks_from, likely_binding, BlocksCertification,
};
use crate::criteria::ksection::{ProbeResult, SearchSettings};
use crate::criteria::proven_search::{probe_as, KnownBound, Refusal, Stop};
use crate::criteria::{BuildContext, Coverage, CriterionError, DelayClass, Registry, SdpOptions};
use crate::model::{DelaySystem, Formulation, Plant};
use crate::report::{
    self, BlockCertificate, Certificate, CrossCheck, ExactInfo, InputInfo, MarginValue, Report,
    Requirement, Rows, SearchInfo, Settings, SystemSummary, Timing, ToolInfo, Verdict,
};
use crate::simulate::{simulate_system, SystemRunOptions};
use crate::spectral::stability::DelayFreeStability;
use crate::spectral::summary::analyse_split;
use crate::spectral::{self, DelayMargin, MarginAnalysis, MarginSettings};
use crate::structure::{decompose, DecomposeMode, Decomposition, Structure};

/// What to certify and how.
#[derive(Clone, Debug, PartialEq)]
pub struct CertifyRequest {
    /// The input and its overrides.
    pub load: LoadRequest,
    /// The criterion's spec (`eq66`), resolved by the registry, or [`ladder::BEST`] for the
    /// ladder of criteria.
    pub criterion: String,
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
            criterion: "eq66".into(),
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
    /// monotonicity). Each is `(block, delay, detail)`.
    pub fn relevant_undecided(&self) -> Vec<(usize, f64, String)> {
        undecided(&self.certification, f64::INFINITY)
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

/// Undecided probes at or below `limit` that could have changed a block's answer.
fn undecided(c: &BlocksCertification, limit: f64) -> Vec<(usize, f64, String)> {
    let mut out = Vec::new();
    for (k, b) in c.blocks.iter().enumerate() {
        let decided_no = b.search.smallest_decided_infeasible();
        out.extend(
            b.search
                .inconclusive
                .iter()
                .filter(|(t, _)| *t <= limit && *t < decided_no)
                .map(|(t, d)| (k, *t, d.clone())),
        );
    }
    out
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
/// binary sets it on SIGINT).
pub fn certify_with(
    request: &CertifyRequest,
    registry: &Registry,
    progress: Progress,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<CertifyRun, PipelineError> {
    validate(request)?;
    let started = Instant::now();
    let stop = Stop {
        deadline: request
            .time_limit
            .map(|t| started + Duration::from_secs_f64(t)),
        flag: interrupt,
    };
    let mut sdp = request.sdp.clone();
    sdp.deadline = stop.deadline;
    sdp.interrupt = stop.flag.clone().map(sdp::Interrupt);
    let context = BuildContext {
        sdp,
        delay_class: request.delay_class,
    };
    let best = request.criterion == ladder::BEST;
    let single = if best {
        None
    } else {
        Some(registry.build(&request.criterion, &context).map_err(|e| {
            let e = match e {
                CriterionError::Unknown { spec, mut accepted } => {
                    accepted.push(ladder::BEST.into());
                    CriterionError::Unknown { spec, accepted }
                }
                other => other,
            };
            PipelineError::request("--criterion", e.to_string())
        })?)
    };
    if let Some(criterion) = single
        .as_ref()
        .filter(|c| !c.coverage().covers(request.delay_class))
    {
        let coverage = criterion.coverage();
        return Err(PipelineError::request(
            "--delay-class",
            format!(
                "criterion `{}` proves {}, not delays of class `{}`; criteria for that class: {}",
                criterion.spec(),
                coverage
                    .describe(1.0)
                    .replace("[0, 1] s", "[0, h]")
                    .replace("1 s", "h"),
                request.delay_class,
                criteria_for(registry, &context).join(", ")
            ),
        ));
    }
    let loaded = load(&request.load)?;
    let sys = &loaded.system;
    let plant = &loaded.topology.plant;

    // 1. The exact split (components, modes), built once: the summary, the decision at tau = 0,
    // the exact delay margin and the certificate's blocks all come from it.
    progress(&ProgressEvent::Stage("structure".into()));
    let t0 = Instant::now();
    let structure = match plant {
        Plant::Fleet(fleet) => Structure::of_fleet(fleet, sys.formulation),
        Plant::General(_) => Ok(Structure::of_system(sys)),
    };
    let structure = match structure {
        Ok(st) => st,
        // No split (an eigenvalue iteration failed): the whole closed loop as one block.
        Err(_) => Structure::of_system(sys),
    };
    let (summary, delay_free) = match analyse_split(&loaded.topology, structure.clone()) {
        Ok(a) => (a.summary, a.delay_free),
        Err(e) => (
            unsplit_summary(plant, sys),
            DelayFreeStability::Inconclusive {
                reason: e.to_string(),
            },
        ),
    };

    // 2. The exact delay margin: each block's bracket and the soundness reference.
    progress(&ProgressEvent::Stage("exact delay margin".into()));
    let margin_settings = MarginSettings::default();
    let margin = spectral::exact_margin_of_split(plant, &structure, &margin_settings);
    let exact_ms = ms(t0);
    let margin = match margin {
        Ok(m) => MarginOutcome::Computed(Box::new(m)),
        Err(e) => MarginOutcome::Failed(e.to_string()),
    };
    let bound = match (&delay_free, margin.delay_margin()) {
        (DelayFreeStability::Unstable { .. }, _) => KnownBound::DelayFreeUnstable,
        (_, Some(DelayMargin::Finite(t))) => KnownBound::ExactMargin(t),
        (_, Some(DelayMargin::Unstable)) => KnownBound::DelayFreeUnstable,
        (_, Some(DelayMargin::Infinite) | None) => KnownBound::Unbounded,
    };

    // 3. The search over the blocks, every candidate proven in exact arithmetic.
    let t1 = Instant::now();
    let fleet = match plant {
        Plant::Fleet(f) => Some(f),
        Plant::General(_) => None,
    };
    let decomposition = decompose(&structure, fleet, sys, request.decompose);
    let planned = decomposed::plan(&decomposition, plant, margin.analysis(), bound);
    let block_list = decomposed::search_blocks(&decomposition, &planned);
    progress(&ProgressEvent::Stage(format!(
        "certifying {} block(s): {}",
        block_list.len(),
        decomposed::summary_line(&decomposition, &structure)
    )));
    // Blocks too large for any LMI the memory limit allows, refused before their SDP is built.
    if let Some(limit) = request.sdp.max_memory {
        if let Some((k, b)) = decomposition
            .blocks
            .iter()
            .enumerate()
            .filter(|(_, b)| full_lmi_memory(b.dim()).1 > limit as f64)
            .max_by_key(|(_, b)| b.dim())
        {
            let (curve, floor) = full_lmi_memory(b.dim());
            return Err(PipelineError::Resource {
                what: "--max-memory".into(),
                message: format!(
                    "block {k} ({}): one LMI over {} states needs an estimated {} of memory (eq. 66's \
                     measured peak, 169 MiB at 31 states and 10.3 GiB at 81, extrapolated) and at \
                     least {} whatever its structure, above the limit of {} for \
                     one solve (--max-memory divided by the {} solves run at once, --parallel); {}",
                    decomposed::describe(b, &structure, plant),
                    b.dim(),
                    sdp::format_bytes(curve as u64),
                    sdp::format_bytes(floor as u64),
                    sdp::format_bytes(limit),
                    request.search.parallel,
                    too_large_advice(request, matches!(b.part, crate::structure::Part::Component { .. })),
                ),
            });
        }
    }
    let on_probe = |block: usize, count: usize, delay: f64, r: &ProbeResult| {
        progress(&ProgressEvent::Solve {
            count,
            block,
            delay,
            outcome: r.describe(),
        });
    };
    let (criterion, certification, ladder) = match single {
        Some(criterion) => {
            let c = certify_blocks(
                &block_list,
                criterion.as_ref(),
                &request.search,
                &stop,
                &on_probe,
            );
            (criterion, c, None)
        }
        None => {
            // The ladder climbs on the block with the smallest exact margin (its margin is the
            // fleet's); the other blocks are then checked with the criterion it kept.
            let Some(f) = likely_binding(&block_list) else {
                return Err(PipelineError::request(
                    "input",
                    "the system has no state to certify",
                ));
            };
            let first = &block_list[f];
            let climb = ladder::climb_with(
                &|c, tau| probe_as(first.system, c, tau, &first.target),
                &ladder::ClimbSettings {
                    registry,
                    context: &context,
                    bound: first.bound,
                    search: &request.search,
                    budget: request.budget,
                    stop: &stop,
                },
                progress,
            )
            .map_err(|e| PipelineError::request("--criterion", e.to_string()))?;
            let mut ladder = climb.ladder;
            let kept = climb.certification;
            let mut c = if block_list.len() == 1 {
                BlocksCertification::single(kept)
            } else {
                let t = Instant::now();
                let climbed = kept.search.probes;
                let c = certify_blocks_from(
                    &block_list,
                    climb.criterion.as_ref(),
                    &request.search,
                    &stop,
                    &|_, _| kept.clone(),
                    &on_probe,
                );
                let others = ladder::OtherBlocks {
                    blocks: block_list.len() - 1,
                    solves: c.solves.saturating_sub(climbed),
                    seconds: t.elapsed().as_secs_f64(),
                };
                ladder.seconds += others.seconds;
                ladder.others = Some(others);
                c
            };
            // The run's solves are the whole ladder's and the other blocks' (the report's
            // `search.solves`, the certified line and the ladder table say the same).
            c.solves = ladder.solves();
            (climb.criterion, c, Some(ladder))
        }
    };
    let coverage = criterion.coverage();
    let stopped = certification.stopped().then(|| {
        if stop
            .flag
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
        {
            "interrupted (SIGINT)".to_string()
        } else {
            format!(
                "time limit of {} s reached",
                request.time_limit.unwrap_or(0.0)
            )
        }
    });
    let certify_ms = ms(t1);
    let certified = certification.certified;
    if let Some((k, Refusal { reason: why, .. })) = certification
        .blocks
        .iter()
        .enumerate()
        .find_map(|(k, b)| b.refused.first().map(|r| (k, r)))
    {
        let block = &decomposition.blocks[k];
        let which = if decomposition.blocks.len() > 1 || block.part != crate::structure::Part::Full
        {
            format!(
                "block {k} ({}): ",
                decomposed::describe(block, &structure, plant)
            )
        } else {
            String::new()
        };
        return Err(PipelineError::Resource {
            what: "--max-memory".into(),
            message: format!(
                "{which}{why} (the limit of one solve is --max-memory divided by the {} solves run \
                 at once, --parallel). To go on: {}",
                request.search.parallel,
                too_large_advice(request, matches!(block.part, crate::structure::Part::Component { .. }))
            ),
        });
    }

    // 4. Soundness: no block, and not the whole, certified beyond its exact margin.
    let mut soundness = Vec::new();
    if let KnownBound::ExactMargin(t) = bound {
        if certified > t {
            soundness.push(format!(
                "certified delay {certified} s exceeds the exact delay margin {t} s"
            ));
        }
    }
    for (k, (c, p)) in certification.blocks.iter().zip(&planned).enumerate() {
        if let KnownBound::ExactMargin(t) = p.bound {
            let h = c.certified_delay();
            if h > t {
                soundness.push(format!(
                    "block {k} ({}) certified at {h} s, beyond its exact delay margin {t} s",
                    decomposed::describe(&decomposition.blocks[k], &structure, plant)
                ));
            }
        }
    }

    // 5. Simulation cross-checks. Undecomposed: the whole closed loop. Decomposed: the blocks
    // that decide the answer (the binding one at the certified delay, the one with the smallest
    // exact margin just beyond that margin), 2 or 4 states for a mode: the whole loop of the Fig. 2
    // fleet costs 0.9 s to simulate against 25 ms for its two blocks, and a dense simulation of
    // thousands of states more than the whole certificate. That the blocks compose to the closed
    // loop is tested apart (the characteristic functions multiply to the whole's).
    let t2 = Instant::now();
    let mut crosschecks = Vec::new();
    if request.simulate && sys.formulation != Formulation::Paper {
        let whole = decomposition.blocks.len() <= 1;
        let mut check = |system: &DelaySystem,
                         model: String,
                         delay: f64,
                         expect_converge: bool|
         -> Result<(), PipelineError> {
            progress(&ProgressEvent::Stage(format!(
                "simulating {model} at {delay} s"
            )));
            let root = spectral::rightmost_roots(system, delay, 1)
                .ok()
                .and_then(|r| r.first().map(|z| z.re));
            let opts = SystemRunOptions {
                expected_rate: root,
                ..SystemRunOptions::default()
            };
            let run = simulate_system(system, delay, &opts)?;
            if expect_converge && !run.converged {
                soundness.push(format!(
                    "the {model} diverges at the certified delay {delay} s (measured rate {:+.3e} 1/s)",
                    run.decay_rate
                ));
            }
            crosschecks.push(CrossCheck {
                model,
                delay,
                converged: run.converged,
                decay_rate: run.decay_rate,
                rightmost_root_real: root,
                as_expected: Some(run.converged == expect_converge),
            });
            Ok(())
        };
        let block_model = |k: usize| {
            format!(
                "linear, block {k}: {}",
                decomposed::describe(&decomposition.blocks[k], &structure, plant)
            )
        };
        if certified > 0.0 {
            match certification.binding {
                Some(k) if !whole => check(
                    &decomposition.blocks[k].system,
                    block_model(k),
                    certified,
                    true,
                )?,
                _ => check(sys, "linear".into(), certified, true)?,
            }
        }
        if let KnownBound::ExactMargin(t) = bound {
            match likely_binding(&block_list) {
                Some(k) if !whole => check(
                    &decomposition.blocks[k].system,
                    block_model(k),
                    1.05 * t,
                    false,
                )?,
                _ => check(sys, "linear".into(), 1.05 * t, false)?,
            }
        }
    }
    let simulate_ms = ms(t2);

    // 6. The requirement and the verdict.
    let required = request.require_delay.or(loaded.topology.required_delay);
    let requirement = required.map(|d| Requirement {
        delay: d,
        met: certified >= d,
    });
    let bounds: Vec<KnownBound> = planned.iter().map(|p| p.bound).collect();
    let verdict = verdict::verdict(&VerdictFacts::of(
        &certification,
        &bounds,
        required,
        stopped.is_some(),
        matches!(delay_free, DelayFreeStability::Inconclusive { .. }),
    ));
    Ok(CertifyRun {
        request: request.clone(),
        criterion: CriterionInfo {
            spec: criterion.spec(),
            citation: criterion.citation().to_string(),
            coverage,
            settings: match &ladder {
                Some(l) => l.settings_json(criterion.settings()),
                None => criterion.settings(),
            },
        },
        summary,
        margin,
        delay_free,
        structure,
        decomposition,
        planned,
        certification,
        ladder,
        crosschecks,
        soundness,
        requirement,
        verdict,
        timing: Timing {
            certify: round3(certify_ms),
            exact: round3(exact_ms),
            simulate: round3(simulate_ms),
        },
        stopped,
        loaded,
    })
}

/// The registered criteria (and `best`) whose certificates cover the context's delay class, by
/// name (or usage, when the name needs an argument), for error messages.
fn criteria_for(registry: &Registry, context: &BuildContext) -> Vec<String> {
    let mut out: Vec<String> = registry
        .entries()
        .iter()
        .filter_map(|e| {
            let (c, shown) = match registry.build(e.name, context) {
                Ok(c) => (c, e.name.to_string()),
                Err(_) => (
                    registry.build(&format!("{}:0", e.name), context).ok()?,
                    e.usage.to_string(),
                ),
            };
            c.coverage().covers(context.delay_class).then_some(shown)
        })
        .collect();
    out.push(ladder::BEST.into());
    out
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

/// eq. 66's measured peak memory (`sdp/README.md`, faer KKT, chordal decomposition on): 169.0 MiB
/// at 31 states and 10,548 MiB at 81, the two ends of the measured table.
const MEASURED_PEAK: [(f64, f64); 2] = [(31.0, 169.0 * MIB), (81.0, 10548.2 * MIB)];
const MIB: f64 = 1024.0 * 1024.0;

/// The memory a full Lyapunov-Krasovskii LMI over `n` states takes, bytes: `(curve, floor)`.
/// `curve` is eq. 66's measured peak extrapolated through the two measured ends as a power of
/// `n` (exponent 4.3 from those points; the unknowns grow as `n^2`, the KKT factor as their
/// square); `floor` is a quarter of it, a lower bound for any structure and any criterion (every
/// other criterion is larger than eq. 66 at the same size; a quarter allows for sparser systems
/// than the measured rings). Both grow with `n`, so a larger block never gets a smaller figure.
/// Checked before a problem is even built: building the SDP of a 2,000-state block alone took
/// minutes and gigabytes before the solver's own estimate could refuse it.
pub fn full_lmi_memory(n: usize) -> (f64, f64) {
    let [(n0, m0), (n1, m1)] = MEASURED_PEAK;
    let exponent = (m1 / m0).ln() / (n1 / n0).ln();
    let curve = m0 * (n as f64 / n0).powf(exponent);
    (curve, curve / 4.0)
}

/// What to do when a block is too large for one LMI, for the refusal message.
fn too_large_advice(request: &CertifyRequest, whole: bool) -> String {
    if request.decompose != DecomposeMode::Auto {
        "certify with --decompose auto (the default) so that the fleet splits into small blocks, \
         fewer ships, or ask only for the exact margin (`delaycert margin`)"
            .into()
    } else if whole {
        "this strongly connected component is certified whole because its ships are pinned \
         unequally: pin them alike (it then splits into its Laplacian modes), split it into \
         smaller components, or ask only for the exact margin (`delaycert margin`)"
            .into()
    } else {
        "use fewer ships, or ask only for the exact margin (`delaycert margin`)".into()
    }
}

/// The `system` object when the split failed: sizes only, stability unknown.
fn unsplit_summary(plant: &Plant, sys: &DelaySystem) -> SystemSummary {
    SystemSummary {
        ships: match plant {
            Plant::Fleet(f) => f.len(),
            Plant::General(_) => 0,
        },
        state_dim: sys.dim(),
        formulation: sys.formulation,
        laplacian_eigenvalues: Vec::new(),
        delay_free_stable: false,
        spectral_abscissa: f64::NAN,
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn round3(x: f64) -> f64 {
    (x * 1e3).round() / 1e3
}

fn rows(m: &faer::Mat<f64>) -> Rows {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

impl Report {
    /// The JSON report of a certify run (docs/formats.md).
    pub fn from_run(run: &CertifyRun) -> Report {
        let c = &run.certification;
        let sys = &run.loaded.system;
        let plant = &run.loaded.topology.plant;
        let certified = c.certified;
        let certificate = c.complete().then(|| Certificate {
            criterion: run.criterion.spec.clone(),
            coverage: run.criterion.coverage,
            delay: certified,
            blocks: c
                .blocks
                .iter()
                .zip(&run.decomposition.blocks)
                .enumerate()
                .filter_map(|(k, (b, block))| {
                    let pc = b.certificate.as_ref()?;
                    Some(BlockCertificate {
                        block: k,
                        part: decomposed::report_part(&block.part),
                        delay: pc.solution.delay,
                        E: rows(&block.system.e),
                        F: rows(&block.system.f),
                        unknowns: pc
                            .solution
                            .unknowns
                            .iter()
                            .map(|(k, v)| (k.clone(), rows(v)))
                            .collect(),
                        margin: pc.solution.margin,
                        proven_margin: Some(pc.proof.margin),
                    })
                })
                .collect(),
        });
        let (lower, upper) = run.bracket();
        let exact = match run.margin.analysis() {
            Some(m) => ExactInfo {
                delay_margin: match m.delay_margin {
                    DelayMargin::Finite(t) => MarginValue::Finite(t),
                    DelayMargin::Infinite => MarginValue::Infinite,
                    DelayMargin::Unstable => MarginValue::None,
                },
                crossing_frequency: m.crossing_frequency,
            },
            None => ExactInfo {
                delay_margin: MarginValue::None,
                crossing_frequency: None,
            },
        };
        let conservatism = match run.margin.delay_margin() {
            Some(DelayMargin::Finite(t)) if run.summary.delay_free_stable => Some(certified / t),
            _ => None,
        };
        let o = &run.request.load.overrides;
        let overrides = (!o.is_empty()).then(|| {
            let pinning = match &run.loaded.topology.plant {
                Plant::Fleet(f) if o.pinning.is_some() => Some(f.pinning.clone()),
                _ => None,
            };
            report::Overrides {
                eta1: o.eta1,
                eta2: o.eta2,
                pinning,
            }
        });
        Report {
            schema: report::REPORT_SCHEMA.into(),
            tool: ToolInfo {
                name: "delaycert".into(),
                version: env!("CARGO_PKG_VERSION").into(),
            },
            input: InputInfo {
                path: run.request.load.path.clone(),
                sha256: run.loaded.topology.sha256.clone(),
            },
            system: run.summary.clone(),
            criterion: run.criterion.spec.clone(),
            citation: run.criterion.citation.clone(),
            delay_class: run.request.delay_class,
            certified_delay: certified,
            search: SearchInfo {
                lower,
                upper,
                tolerance: run.request.search.tolerance,
                solves: c.solves,
                undecided: c
                    .blocks
                    .iter()
                    .flat_map(|b| b.search.inconclusive.iter().map(|(t, _)| *t))
                    .collect(),
                refused: c
                    .blocks
                    .iter()
                    .flat_map(|b| b.rejections.iter().map(|r| r.delay))
                    .collect(),
                stopped: run.stopped.clone(),
            },
            certificate,
            exact,
            conservatism,
            crosscheck: run.crosschecks.clone(),
            requirement: run.requirement.clone(),
            verdict: run.verdict,
            settings: Settings {
                formulation: sys.formulation,
                search: run.request.search.clone(),
                criterion: run.criterion.settings.clone(),
                require_delay: run.request.require_delay,
                simulation: run.request.simulate,
                allow_inconsistent_spacing: run.request.load.allow_inconsistent_spacing,
                overrides,
                decompose: run.request.decompose,
            },
            decomposition: Some(decomposed::report_section(
                &run.decomposition,
                &run.structure,
                plant,
                c.binding,
            )),
            timing_ms: run.timing.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reproducer `msg-ring60-memory-estimate-below-its-own-measurement.json`: the refusal
    /// for 119 states said "8.5 GiB ... (eq. 66 measured 10.3 GiB at 81 states)". The figures
    /// now pass through the measurements and grow with the size.
    #[test]
    fn the_memory_figures_grow_with_the_size_and_meet_the_measurements() {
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
