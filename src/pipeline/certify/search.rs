//! Step 3 of a certify run: the criterion (one, or the ladder), the blocks too large for any
//! LMI refused before their SDP is built, and the search over the blocks with every candidate
//! proven in exact arithmetic.

use std::sync::atomic::Ordering;
use std::time::Instant;

use super::CertifyRequest;
use crate::criteria::block_search::{
    certify_blocks, certify_blocks_from, likely_binding, BlockTask, BlocksCertification,
};
use crate::criteria::ksection::ProbeResult;
use crate::criteria::proven_search::{probe_as, Refusal, Stop};
use crate::criteria::{BuildContext, Criterion, CriterionError, Registry};
use crate::model::Plant;
use crate::pipeline::choice::CriterionChoice;
use crate::pipeline::decomposed;
use crate::pipeline::ladder::{self, Ladder};
use crate::pipeline::{PipelineError, Progress, ProgressEvent};
use crate::structure::{Block, DecomposeMode, Decomposition, Part, Structure};

/// The criterion a request asks for, built and checked against the delay class.
pub enum Chosen {
    /// One criterion.
    Single(Box<dyn Criterion>),
    /// The ladder (`best`).
    Ladder,
}

/// Builds the requested criterion; refuses an unknown spec (naming the accepted ones), `none`
/// (certify needs a criterion) and a criterion that does not cover the delay class (naming the
/// ones that do).
pub fn choose(
    request: &CertifyRequest,
    registry: &Registry,
    context: &BuildContext,
) -> Result<Chosen, PipelineError> {
    let spec =
        match &request.criterion {
            CriterionChoice::Best => return Ok(Chosen::Ladder),
            CriterionChoice::MarginOnly => return Err(PipelineError::request(
                "--criterion",
                "`none` computes no certificate; certify needs a criterion (for the exact margin \
                 alone run `delaycert margin`)",
            )),
            CriterionChoice::Spec(s) => s,
        };
    let criterion = registry.build(spec, context).map_err(|e| {
        let e = match e {
            CriterionError::Unknown { spec, mut accepted } => {
                accepted.push(ladder::BEST.into());
                CriterionError::Unknown { spec, accepted }
            }
            other => other,
        };
        PipelineError::request("--criterion", e.to_string())
    })?;
    if !criterion.coverage().covers(request.delay_class) {
        return Err(PipelineError::request(
            "--delay-class",
            format!(
                "criterion `{}` proves {}, not delays of class `{}`; criteria for that class: {}",
                criterion.spec(),
                criterion
                    .coverage()
                    .describe(1.0)
                    .replace("[0, 1] s", "[0, h]")
                    .replace("1 s", "h"),
                request.delay_class,
                criteria_for(registry, context).join(", ")
            ),
        ));
    }
    Ok(Chosen::Single(criterion))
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

/// The split the search runs on, for naming blocks in messages.
#[derive(Clone, Copy)]
pub struct Split<'a> {
    /// The certificate's blocks.
    pub decomposition: &'a Decomposition,
    /// The exact split.
    pub structure: &'a Structure,
    /// The fleet or general system.
    pub plant: &'a Plant,
}

impl Split<'_> {
    fn describe(&self, b: &Block) -> String {
        decomposed::describe(b, self.structure, self.plant)
    }
}

/// Refuses, before any SDP is built, a block too large for any LMI the memory limit allows
/// (`limit`: bytes per solve).
pub fn refuse_too_large(
    request: &CertifyRequest,
    split: Split,
    limit: Option<u64>,
) -> Result<(), PipelineError> {
    let Some(limit) = limit else {
        return Ok(());
    };
    let Some((k, b)) = split
        .decomposition
        .blocks
        .iter()
        .enumerate()
        .filter(|(_, b)| full_lmi_memory(b.dim()).1 > limit as f64)
        .max_by_key(|(_, b)| b.dim())
    else {
        return Ok(());
    };
    let (curve, floor) = full_lmi_memory(b.dim());
    Err(PipelineError::Resource {
        what: "--max-memory".into(),
        message: format!(
            "block {k} ({}): one LMI over {} states needs an estimated {} of memory (eq. 66's \
             measured peak, 169 MiB at 31 states and 10.3 GiB at 81, extrapolated) and at \
             least {} whatever its structure, above the limit of {} for one solve \
             (--max-memory divided by the {} solves run at once, --parallel); {}",
            split.describe(b),
            b.dim(),
            sdp::format_bytes(curve as u64),
            sdp::format_bytes(floor as u64),
            sdp::format_bytes(limit),
            request.search.parallel,
            too_large_advice(request, matches!(b.part, Part::Component { .. })),
        ),
    })
}

/// The first probe the solver's own memory estimate refused, as the run's error.
pub fn refused_error(
    request: &CertifyRequest,
    split: Split,
    certification: &BlocksCertification,
) -> Result<(), PipelineError> {
    let Some((k, Refusal { reason, .. })) = certification
        .blocks
        .iter()
        .enumerate()
        .find_map(|(k, b)| b.refused.first().map(|r| (k, r)))
    else {
        return Ok(());
    };
    let block = &split.decomposition.blocks[k];
    let which = if split.decomposition.blocks.len() > 1 || block.part != Part::Full {
        format!("block {k} ({}): ", split.describe(block))
    } else {
        String::new()
    };
    Err(PipelineError::Resource {
        what: "--max-memory".into(),
        message: format!(
            "{which}{reason} (the limit of one solve is --max-memory divided by the {} solves run \
             at once, --parallel). To go on: {}",
            request.search.parallel,
            too_large_advice(request, matches!(block.part, Part::Component { .. }))
        ),
    })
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

/// The search's result.
pub struct Searched {
    /// The criterion whose certificates are kept.
    pub criterion: Box<dyn Criterion>,
    /// Every block's search and certificate.
    pub certification: BlocksCertification,
    /// The ladder, for `best`.
    pub ladder: Option<Ladder>,
    /// Why the search stopped early, when it did.
    pub stopped: Option<String>,
    /// Wall time, milliseconds.
    pub ms: f64,
}

/// What a search is given.
#[derive(Clone, Copy)]
pub struct SearchInput<'a> {
    /// The request.
    pub request: &'a CertifyRequest,
    /// Where criteria are found (the ladder builds its rungs).
    pub registry: &'a Registry,
    /// The solver options with the run's limits.
    pub context: &'a BuildContext,
    /// The run's time limit and interrupt.
    pub stop: &'a Stop,
}

/// Searches every block with the chosen criterion (or climbs the ladder on the block with the
/// smallest exact margin, then checks the others with the rung it kept).
pub fn search(
    input: &SearchInput,
    chosen: Chosen,
    tasks: &[BlockTask],
    progress: Progress,
) -> Result<Searched, PipelineError> {
    let t = Instant::now();
    let on_probe = |block: usize, count: usize, delay: f64, r: &ProbeResult| {
        progress(&ProgressEvent::Solve {
            count,
            block,
            delay,
            outcome: r.describe(),
        });
    };
    let Found {
        criterion,
        certification,
        ladder,
    } = match chosen {
        Chosen::Single(criterion) => Found {
            certification: certify_blocks(
                tasks,
                criterion.as_ref(),
                &input.request.search,
                input.stop,
                &on_probe,
            ),
            criterion,
            ladder: None,
        },
        Chosen::Ladder => climb(input, tasks, &on_probe, progress)?,
    };
    let stopped = certification.stopped().then(|| stop_reason(input));
    Ok(Searched {
        criterion,
        certification,
        ladder,
        stopped,
        ms: t.elapsed().as_secs_f64() * 1e3,
    })
}

/// Why a stopped search stopped, in words.
fn stop_reason(input: &SearchInput) -> String {
    let interrupted = input
        .stop
        .flag
        .as_ref()
        .is_some_and(|f| f.load(Ordering::Relaxed));
    if interrupted {
        "interrupted (SIGINT)".to_string()
    } else {
        format!(
            "time limit of {} s reached",
            input.request.time_limit.unwrap_or(0.0)
        )
    }
}

/// What a search found: the kept criterion, every block's certification, the ladder.
struct Found {
    criterion: Box<dyn Criterion>,
    certification: BlocksCertification,
    ladder: Option<Ladder>,
}

type OnProbe<'a> = &'a (dyn Fn(usize, usize, f64, &ProbeResult) + Sync);

/// `--criterion best`: the ladder climbs on the block with the smallest exact margin (its
/// margin is the fleet's); the other blocks are then checked with the criterion it kept. The
/// run's solves are the whole ladder's and the other blocks' (the report's `search.solves`, the
/// certified line and the ladder table say the same).
fn climb(
    input: &SearchInput,
    tasks: &[BlockTask],
    on_probe: OnProbe,
    progress: Progress,
) -> Result<Found, PipelineError> {
    let Some(f) = likely_binding(tasks) else {
        return Err(PipelineError::request(
            "input",
            "the system has no state to certify",
        ));
    };
    let first = &tasks[f];
    let climb = ladder::climb_with(
        &|c, tau| probe_as(first.system, c, tau, &first.target),
        &ladder::ClimbSettings {
            registry: input.registry,
            context: input.context,
            bound: first.bound,
            search: &input.request.search,
            budget: input.request.budget,
            stop: input.stop,
        },
        progress,
    )
    .map_err(|e| PipelineError::request("--criterion", e.to_string()))?;
    let mut ladder = climb.ladder;
    let kept = climb.certification;
    let mut c = if tasks.len() == 1 {
        BlocksCertification::single(kept)
    } else {
        let t = Instant::now();
        let climbed = kept.search.probes;
        let c = certify_blocks_from(
            tasks,
            climb.criterion.as_ref(),
            &input.request.search,
            input.stop,
            &|_, _| kept.clone(),
            on_probe,
        );
        let others = ladder::OtherBlocks {
            blocks: tasks.len() - 1,
            solves: c.solves.saturating_sub(climbed),
            seconds: t.elapsed().as_secs_f64(),
        };
        ladder.seconds += others.seconds;
        ladder.others = Some(others);
        c
    };
    c.solves = ladder.solves();
    Ok(Found {
        criterion: climb.criterion,
        certification: c,
        ladder: Some(ladder),
    })
}
