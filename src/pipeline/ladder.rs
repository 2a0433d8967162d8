//! `--criterion best`: climb a ladder of criteria of growing strength for the requested delay
//! class until the certified delay reaches [`TARGET_RATIO`] (0.9995) of the exact delay margin or
//! the time budget runs out, and keep the strongest proven certificate.
//!
//! The rungs ([`rungs`]) are, for constant delays, the Wirtinger-based criterion (Bessel-Legendre
//! order 1; the Jensen-based order 0 is left out: it costs as much and never proves more) and
//! the Bessel-Legendre orders 2 to [`MAX_ORDER`]; for `any` and `rate:MU`, the Jensen-based and
//! the Wirtinger-based time-varying criteria. Each rung proves at least what the one below it
//! proves (the lower rung's unknowns, padded with zero blocks, are feasible for the higher one:
//! docs/math.md section 4b), so each rung's search starts from the best delay proven so far
//! (delays at or below it are not probed again) and first probes the **goal**
//! `GOAL_RATIO * tau*` directly: when that is proven the ladder stops after one solve; otherwise
//! the rung's delay is bracketed between the floor and the goal to the search tolerance. When
//! the exact margin is unknown or infinite there is no goal, every rung is searched as usual and
//! the ladder stops at the first rung that proves `--max-delay`.
//!
//! Every certificate is proven in exact arithmetic ([`crate::criteria::proven_search::probe`]), so the
//! ladder can only choose among proofs. The budget is a hard limit: every solve of the climb gets
//! the budget's end as its time limit, so a solve in progress when it runs out is stopped (and
//! decides nothing); the climb then keeps its strongest proof. The run's `--time-limit` and
//! Ctrl-C stop it the same way. A report made with a budget depends on the machine's speed (a
//! slower machine may stop lower); everything else in it stays deterministic.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::criteria::bessel_legendre::MAX_ORDER;
use crate::criteria::ksection::{
    largest_certified_delay, ProbeResult, SearchOutcome, SearchSettings,
};
use crate::criteria::proven_search::{probe, Certification, Findings, KnownBound, Probe, Stop};
use crate::criteria::{BuildContext, Coverage, Criterion, CriterionError, DelayClass, Registry};
use crate::model::DelaySystem;

use super::{Progress, ProgressEvent};

/// The criterion spec that asks for the ladder.
pub const BEST: &str = "best";

/// The ladder stops once the certified delay reaches this fraction of the exact margin.
///
/// The issue asked for 0.999 and, on the classic example, for at least 6.1700 s (0.99958 of
/// the exact 6.1725814 s). Bessel-Legendre order 2 certifies 6.1689 s there (0.99940): a 0.999
/// stop would end on it, below the second target. 0.9995 meets both, and costs one rung more
/// only where order 2 is between 0.999 and 0.9995 of the margin.
pub const TARGET_RATIO: f64 = 0.9995;

/// The first delay each rung probes, as a fraction of the exact margin: above the target, so
/// that a rung that proves it meets the target with one solve, and far enough below 1 for the
/// solver's strictness margin.
pub const GOAL_RATIO: f64 = 0.9999;

/// Default time budget of the ladder, seconds (`--budget`).
pub const DEFAULT_BUDGET: f64 = 60.0;

/// The rungs for a delay class, weakest first.
pub fn rungs(class: DelayClass) -> Vec<String> {
    match class {
        DelayClass::Constant => std::iter::once("wirtinger".to_string())
            .chain((2..=MAX_ORDER).map(|n| format!("bessel-legendre:{n}")))
            .collect(),
        c => vec![format!("jensen:{c}"), format!("wirtinger:{c}")],
    }
}

/// How a rung ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RungEnd {
    /// The goal was proven: the ladder stops here.
    ReachedTarget,
    /// Bracketed to the search tolerance (or the search's own limits).
    Searched,
    /// The budget ran out during the rung's search.
    Budget,
    /// Not started: the budget had run out.
    NotStarted,
    /// Its SDP was refused by `--max-memory` before it was built: the ladder stops, since every
    /// higher rung is larger.
    TooLarge,
    /// The run's time limit or an interrupt (Ctrl-C) stopped it.
    Stopped,
    /// Not started: the run was stopped (time limit, interrupt).
    NotStartedStopped,
}

impl RungEnd {
    /// A word for tables.
    pub fn as_str(self) -> &'static str {
        match self {
            RungEnd::ReachedTarget => "reached the target",
            RungEnd::Searched => "searched",
            RungEnd::Budget => "stopped by the budget",
            RungEnd::NotStarted => "not started (budget)",
            RungEnd::TooLarge => "too large for --max-memory",
            RungEnd::Stopped => "stopped (time limit or interrupt)",
            RungEnd::NotStartedStopped => "not started (stopped)",
        }
    }
}

/// One rung of a climb.
#[derive(Clone, Debug, PartialEq)]
pub struct Rung {
    /// The criterion's spec (`bessel-legendre:3`).
    pub spec: String,
    /// What its certificates cover.
    pub coverage: Coverage,
    /// The largest delay this rung proved itself (0 when none above the floor it started from).
    pub certified: f64,
    /// The best delay proven by the rungs below when this one started: it was not probed at or
    /// below it (it proves at least as much), so 0 in `certified` means "nothing above it".
    pub floor: f64,
    /// SDP solves it ran.
    pub solves: usize,
    /// Wall time, seconds.
    pub seconds: f64,
    /// How it ended.
    pub end: RungEnd,
}

impl Rung {
    /// A rung the climb did not start (`why`: the budget or a stop).
    fn not_started(criterion: &dyn Criterion, floor: f64, why: Ending) -> Rung {
        Rung {
            spec: criterion.spec(),
            coverage: criterion.coverage(),
            certified: 0.0,
            floor,
            solves: 0,
            seconds: 0.0,
            end: if why == Ending::Stopped {
                RungEnd::NotStartedStopped
            } else {
                RungEnd::NotStarted
            },
        }
    }
}

/// The blocks of a decomposed fleet checked with the kept criterion after the climb (the climb
/// runs on the block with the smallest exact margin only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OtherBlocks {
    /// How many blocks.
    pub blocks: usize,
    /// Their solves.
    pub solves: usize,
    /// Their wall time, seconds.
    pub seconds: f64,
}

/// A finished climb, for reports and renderers.
#[derive(Clone, Debug, PartialEq)]
pub struct Ladder {
    /// The delay class climbed for.
    pub class: DelayClass,
    /// The exact delay margin the ratios refer to (None when unknown or infinite).
    pub exact: Option<f64>,
    /// [`TARGET_RATIO`].
    pub target_ratio: f64,
    /// The budget, seconds.
    pub budget: f64,
    /// Every rung, in order (including those not started).
    pub rungs: Vec<Rung>,
    /// Index of the rung whose certificate is kept (None when nothing was certified).
    pub best: Option<usize>,
    /// The other blocks, checked with the kept criterion (None undecomposed).
    pub others: Option<OtherBlocks>,
    /// Wall time of the climb and of the other blocks' checks, seconds.
    pub seconds: f64,
}

impl Ladder {
    /// Certified / exact for a rung (None without a finite exact margin).
    pub fn ratio(&self, rung: &Rung) -> Option<f64> {
        self.exact.map(|t| rung.certified / t)
    }

    /// Every solve of the run's search: the rungs' and the other blocks'.
    pub fn solves(&self) -> usize {
        self.rungs.iter().map(|r| r.solves).sum::<usize>() + self.others.map_or(0, |o| o.solves)
    }

    /// The best certified delay (0 when none).
    pub fn certified(&self) -> f64 {
        self.best.map_or(0.0, |i| self.rungs[i].certified)
    }

    /// True when the best certified delay reaches the target.
    pub fn reached_target(&self) -> bool {
        self.exact
            .is_some_and(|t| self.certified() >= self.target_ratio * t)
    }

    /// The report's `settings.criterion` for `--criterion best`: the ladder's settings, each
    /// rung's outcome (no wall times: reports stay deterministic apart from `timing_ms`), and
    /// the kept rung's own settings.
    pub fn settings_json(&self, kept: serde_json::Value) -> serde_json::Value {
        let rungs: Vec<serde_json::Value> = self
            .rungs
            .iter()
            .map(|r| {
                serde_json::json!({
                    "criterion": r.spec,
                    "certified_delay": r.certified,
                    "solves": r.solves,
                    "end": r.end.as_str(),
                })
            })
            .collect();
        serde_json::json!({
            "requested": BEST,
            "target_ratio": self.target_ratio,
            "goal_ratio": GOAL_RATIO,
            "budget_s": self.budget,
            "ladder": rungs,
            "kept": self.best.map(|i| self.rungs[i].spec.clone()),
            "kept_settings": kept,
            "other_blocks": self.others.map(|o| serde_json::json!({
                "blocks": o.blocks,
                "solves": o.solves,
            })),
        })
    }
}

/// The result of [`climb`]: the ladder and the rung whose certificate is kept.
pub struct Climb {
    /// The ladder.
    pub ladder: Ladder,
    /// The kept rung's criterion (the strongest tried when nothing was certified).
    pub criterion: Box<dyn Criterion>,
    /// Its search and certificate.
    pub certification: Certification,
}

/// One solve-and-prove of a criterion at a delay: [`crate::criteria::proven_search::probe`] on one
/// system, or, for a decomposed fleet, on every block at once (a caller's closure).
pub type Prober<'a> = &'a (dyn Fn(&dyn Criterion, f64) -> Probe + Sync);

/// What a climb is given besides the probe.
#[derive(Clone, Copy)]
pub struct ClimbSettings<'a> {
    /// Where the rungs' criteria are found.
    pub registry: &'a Registry,
    /// The user's solver options and the delay class.
    pub context: &'a BuildContext,
    /// What is known of the exact margin (the goal is a fraction of it).
    pub bound: KnownBound,
    /// Each rung's bracketing search.
    pub search: &'a SearchSettings,
    /// Seconds the climb may take (`--budget`): a hard limit, a solve in progress when it runs
    /// out is stopped (Clarabel's time limit).
    pub budget: f64,
    /// The run's time limit and interrupt (`--time-limit`, Ctrl-C): the climb stops at once and
    /// keeps its strongest proof.
    pub stop: &'a Stop,
}

/// Climbs the ladder of `context.delay_class` for `sys` (module doc). `budget` is in seconds.
pub fn climb(
    sys: &DelaySystem,
    settings: &ClimbSettings,
    progress: Progress,
) -> Result<Climb, CriterionError> {
    climb_with(
        &|c: &dyn Criterion, tau: f64| probe(sys, c, tau),
        settings,
        progress,
    )
}

/// Why a climb stops before its last rung.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ending {
    /// Keep climbing.
    No,
    /// The budget ran out.
    Budget,
    /// The run's time limit or an interrupt.
    Stopped,
}

/// The rungs climbed so far and the certificate kept.
struct Climbed {
    rungs: Vec<Rung>,
    /// The best delay proven so far (the next rung starts above it).
    floor: f64,
    kept: Option<(usize, Box<dyn Criterion>, Certification)>,
    /// The last rung that proved nothing above the floor (reported when none did).
    last: Option<(Box<dyn Criterion>, Certification)>,
    stopped: bool,
}

impl Climbed {
    /// Records one rung's search; true when the climb ends there (the target reached, a rung
    /// too large for the memory limit, `max_delay` proven without an exact margin, or nothing
    /// certifiable at all).
    fn record(
        &mut self,
        criterion: Box<dyn Criterion>,
        (certification, end): (Certification, RungEnd),
        settings: &ClimbSettings,
        seconds: f64,
    ) -> bool {
        self.stopped |= end == RungEnd::Stopped;
        let certified = certification.certified_delay();
        // A rung refused for memory ends the climb: the rungs above it are larger still.
        let too_large = !certification.refused.is_empty();
        let end = if too_large { RungEnd::TooLarge } else { end };
        self.rungs.push(Rung {
            spec: criterion.spec(),
            coverage: criterion.coverage(),
            certified,
            floor: self.floor,
            solves: certification.search.probes,
            seconds,
            end,
        });
        let exact = exact_of(settings.bound);
        let done = end == RungEnd::ReachedTarget
            || too_large
            || exact.is_some_and(|t| certified >= TARGET_RATIO * t)
            || (exact.is_none() && certified >= settings.search.max_delay)
            || settings.bound == KnownBound::DelayFreeUnstable;
        if certified > self.floor {
            self.floor = certified;
            self.kept = Some((self.rungs.len() - 1, criterion, certification));
        } else {
            self.last = Some((criterion, certification));
        }
        done
    }
}

fn exact_of(bound: KnownBound) -> Option<f64> {
    match bound {
        KnownBound::ExactMargin(t) => Some(t),
        _ => None,
    }
}

/// The report of a climb whose every rung was skipped (budget or stop): the first rung,
/// unsearched.
fn unsearched(
    spec: &str,
    context: &BuildContext,
    settings: &ClimbSettings,
    stopped: bool,
) -> Result<(Box<dyn Criterion>, Certification), CriterionError> {
    let c = settings.registry.build(spec, context)?;
    let search = SearchOutcome {
        lower: 0.0,
        upper: exact_of(settings.bound).unwrap_or(settings.search.max_delay),
        probes: 0,
        trace: Vec::new(),
        inconclusive: Vec::new(),
        converged: false,
        stopped,
    };
    let cert = Findings::default().into_certification(c.spec(), search);
    Ok((c, cert))
}

/// [`climb`] with the probe supplied by the caller (the decomposition probes every block).
pub fn climb_with(
    prober: Prober,
    settings: &ClimbSettings,
    progress: Progress,
) -> Result<Climb, CriterionError> {
    let start = Instant::now();
    let budget_end = start + Duration::from_secs_f64(settings.budget.clamp(0.0, 1e9));
    // Every solve of the climb ends by the budget's end (or the run's deadline, if sooner).
    let mut context = settings.context.clone();
    context.sdp.deadline = Some(
        settings
            .stop
            .deadline
            .map_or(budget_end, |d| d.min(budget_end)),
    );
    let halt = || {
        if settings.stop.now() {
            Ending::Stopped
        } else if Instant::now() >= budget_end {
            Ending::Budget
        } else {
            Ending::No
        }
    };
    let exact = exact_of(settings.bound);
    let count = AtomicUsize::new(0);
    let specs = self::rungs(context.delay_class);
    let mut climbed = Climbed {
        rungs: Vec::new(),
        floor: 0.0,
        kept: None,
        last: None,
        stopped: false,
    };
    for spec in &specs {
        let criterion = settings.registry.build(spec, &context)?;
        let rung_start = Instant::now();
        let why = halt();
        if why != Ending::No {
            climbed.stopped |= why == Ending::Stopped;
            let rung = Rung::not_started(criterion.as_ref(), climbed.floor, why);
            climbed.rungs.push(rung);
            continue;
        }
        progress(&ProgressEvent::Stage(format!(
            "ladder: {}",
            criterion.spec()
        )));
        let rung = RungSearch {
            prober,
            criterion: criterion.as_ref(),
            bound: settings.bound,
            settings: settings.search,
            floor: climbed.floor,
            goal: exact.map(|t| GOAL_RATIO * t),
            halt: &halt,
            count: &count,
        };
        let searched = run_rung(&rung, progress);
        let seconds = rung_start.elapsed().as_secs_f64();
        if climbed.record(criterion, searched, settings, seconds) {
            break;
        }
    }
    let stopped = climbed.stopped;
    let (best, criterion, mut certification) = match (climbed.kept, climbed.last) {
        (Some((i, c, cert)), _) => (Some(i), c, cert),
        (None, Some((c, cert))) => (None, c, cert),
        (None, None) => {
            let (c, cert) = unsearched(&specs[0], &context, settings, stopped)?;
            (None, c, cert)
        }
    };
    certification.search.stopped |= stopped;
    // The kept criterion goes on to the other blocks of a decomposed fleet: rebuilt with the
    // run's own limits, not with the climb's budget.
    let criterion = settings
        .registry
        .build(&criterion.spec(), settings.context)?;
    Ok(Climb {
        ladder: Ladder {
            class: context.delay_class,
            exact,
            target_ratio: TARGET_RATIO,
            budget: settings.budget,
            rungs: climbed.rungs,
            best,
            others: None,
            seconds: start.elapsed().as_secs_f64(),
        },
        criterion,
        certification,
    })
}

/// One rung's search, as [`run_rung`] runs it.
struct RungSearch<'a> {
    prober: Prober<'a>,
    criterion: &'a dyn Criterion,
    bound: KnownBound,
    settings: &'a SearchSettings,
    /// The best delay proven by the rungs below (not probed again).
    floor: f64,
    /// The goal probed first (a fraction of the exact margin), when known.
    goal: Option<f64>,
    /// Whether the climb must end now, and why.
    halt: &'a (dyn Fn() -> Ending + Sync),
    /// Solves of the whole climb, for progress lines.
    count: &'a AtomicUsize,
}

impl RungSearch<'_> {
    /// One probe of the rung at `tau`: proven by a lower rung at or below the floor, stopped
    /// (and `halted` set) when the climb must end before or during the solve, else solved and
    /// proven, its findings kept in `found`.
    fn probe(
        &self,
        tau: f64,
        found: &Mutex<Findings>,
        halted: &Mutex<Ending>,
        progress: Progress,
    ) -> ProbeResult {
        if tau <= self.floor {
            return ProbeResult::Proven { margin: 0.0 };
        }
        let halt = |why: Ending| {
            *halted.lock().unwrap_or_else(|e| e.into_inner()) = why;
            ProbeResult::Stopped
        };
        let why = (self.halt)();
        if why != Ending::No {
            return halt(why);
        }
        let p = (self.prober)(self.criterion, tau);
        let why = (self.halt)();
        if why != Ending::No && p.certificate.is_none() {
            // The solve was cut by the budget or the stop: it decided nothing.
            return halt(why);
        }
        let result = p.result.clone();
        found
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .record(tau, p);
        let n = self.count.fetch_add(1, Ordering::Relaxed) + 1;
        progress(&ProgressEvent::Solve {
            count: n,
            block: 0,
            delay: tau,
            outcome: format!("{}: {}", self.criterion.spec(), result.describe()),
        });
        result
    }
}

/// One rung: the goal first, then the bracket between the floor and the goal. Probes at or
/// below the floor are not solved (the floor is proven by a lower rung, and this rung proves at
/// least as much); they, and probes the budget or a stop cut, are left out of the returned
/// search.
fn run_rung(r: &RungSearch, progress: Progress) -> (Certification, RungEnd) {
    if r.bound == KnownBound::DelayFreeUnstable {
        // E + F is not Hurwitz: no Lyapunov-Krasovskii certificate exists; nothing is solved.
        let c = Findings::default()
            .into_certification(r.criterion.spec(), SearchOutcome::settled_at_zero());
        return (c, RungEnd::Searched);
    }
    let found = Mutex::new(Findings::default());
    let halted = Mutex::new(Ending::No);
    let run = |tau: f64| r.probe(tau, &found, &halted, progress);
    let mut trace = Vec::new();
    let mut reached = None;
    let mut goal_undecided = None;
    if let Some(g) = r.goal.filter(|g| *g > r.floor) {
        let result = run(g);
        match &result {
            ProbeResult::Proven { .. } => reached = Some(g),
            ProbeResult::Inconclusive { detail } => goal_undecided = Some((g, detail.clone())),
            _ => {}
        }
        trace.push((g, result));
    }
    let mut search = match reached {
        Some(g) => SearchOutcome {
            lower: g,
            upper: bound_value(r.bound, r.settings),
            probes: 1,
            trace: Vec::new(),
            inconclusive: Vec::new(),
            converged: false,
            stopped: false,
        },
        None if *halted.lock().unwrap_or_else(|e| e.into_inner()) != Ending::No => SearchOutcome {
            lower: 0.0,
            upper: bound_value(r.bound, r.settings),
            probes: 0,
            trace: Vec::new(),
            inconclusive: Vec::new(),
            converged: false,
            stopped: true,
        },
        None => largest_certified_delay(
            r.goal.or(match r.bound {
                KnownBound::ExactMargin(t) => Some(t),
                _ => None,
            }),
            r.settings,
            run,
        ),
    };
    // The goal probe first, then the search's own probes; drop the unsolved ones.
    trace.append(&mut search.trace);
    trace.retain(|(t, res)| *t > r.floor && *res != ProbeResult::Stopped);
    search.inconclusive.retain(|(t, _)| *t > r.floor);
    if let Some(u) = goal_undecided {
        search.inconclusive.insert(0, u);
    }
    search.probes = trace.len();
    search.trace = trace;
    let halted = *halted.lock().unwrap_or_else(|e| e.into_inner());
    let mut c = found
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_certification(r.criterion.spec(), search);
    // The bracket is this rung's own: its lower end its own proof (not the floor it started
    // from), its upper end the smallest delay it solved and did not prove (not a probe the
    // budget stopped), else the goal or the exact margin.
    c.search.lower = c.certificate.as_ref().map_or(0.0, |c| c.solution.delay);
    let lower = c.search.lower;
    c.search.upper = c
        .search
        .trace
        .iter()
        .filter(|(t, res)| *t > lower && !matches!(res, ProbeResult::Proven { .. }))
        .map(|(t, _)| *t)
        .fold(bound_value(r.bound, r.settings), f64::min);
    if halted != Ending::No {
        c.search.converged = false;
    }
    c.search.stopped = halted == Ending::Stopped;
    let end = match (reached, halted) {
        (Some(_), _) => RungEnd::ReachedTarget,
        (None, Ending::Budget) => RungEnd::Budget,
        (None, Ending::Stopped) => RungEnd::Stopped,
        (None, Ending::No) => RungEnd::Searched,
    };
    (c, end)
}

fn bound_value(bound: KnownBound, settings: &SearchSettings) -> f64 {
    match bound {
        KnownBound::ExactMargin(t) => t,
        _ => settings.max_delay,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Formulation;
    use faer::mat;

    #[test]
    fn rungs_grow_in_strength_and_cover_their_class() {
        let registry = Registry::builtin();
        for class in [
            DelayClass::Constant,
            DelayClass::Any,
            DelayClass::Rate { mu: 0.25 },
        ] {
            let specs = rungs(class);
            assert!(specs.len() >= 2, "{class}");
            let ctx = BuildContext {
                delay_class: class,
                ..BuildContext::default()
            };
            for s in &specs {
                let c = registry.build(s, &ctx).unwrap();
                assert_eq!(&c.spec(), s);
                assert!(c.coverage().covers(class), "{s} for {class}");
            }
        }
        assert_eq!(rungs(DelayClass::Constant)[0], "wirtinger");
        assert_eq!(
            rungs(DelayClass::Constant).last().map(String::as_str),
            Some("bessel-legendre:8")
        );
        assert_eq!(
            rungs(DelayClass::Any),
            vec!["jensen:any".to_string(), "wirtinger:any".to_string()]
        );
    }

    /// A system unstable without delay costs no solve on any rung.
    #[test]
    fn delay_free_unstable_climbs_nothing() {
        let sys = DelaySystem {
            e: mat![[0.0, 1.0], [-2.0, 0.1]],
            f: mat![[0.0, 0.0], [1.0, 0.0]],
            formulation: Formulation::General,
        };
        let climb = climb(
            &sys,
            &ClimbSettings {
                registry: &Registry::builtin(),
                context: &BuildContext::default(),
                bound: KnownBound::DelayFreeUnstable,
                search: &SearchSettings::default(),
                budget: DEFAULT_BUDGET,
                stop: &Stop::never(),
            },
            &crate::pipeline::no_progress,
        )
        .unwrap();
        assert_eq!(climb.ladder.rungs.len(), 1);
        assert_eq!(climb.ladder.rungs[0].solves, 0);
        assert_eq!(climb.ladder.best, None);
        assert_eq!(climb.certification.certified_delay(), 0.0);
        assert!(!climb.ladder.reached_target());
    }

    /// With a budget already spent, no rung starts and nothing is certified (and nothing is
    /// reported as undecided: a budget is not a solver failure).
    #[test]
    fn a_spent_budget_starts_no_rung() {
        let sys = DelaySystem {
            e: mat![[-2.0, 0.0], [0.0, -0.9]],
            f: mat![[-1.0, 0.0], [-1.0, -1.0]],
            formulation: Formulation::General,
        };
        let climb = climb(
            &sys,
            &ClimbSettings {
                registry: &Registry::builtin(),
                context: &BuildContext::default(),
                bound: KnownBound::ExactMargin(6.1725813712),
                search: &SearchSettings::default(),
                budget: 0.0,
                stop: &Stop::never(),
            },
            &crate::pipeline::no_progress,
        )
        .unwrap();
        assert!(climb
            .ladder
            .rungs
            .iter()
            .all(|r| r.end == RungEnd::NotStarted && r.solves == 0));
        assert_eq!(climb.certification.search.probes, 0);
        assert!(climb.certification.search.inconclusive.is_empty());
        assert_eq!(climb.criterion.spec(), "wirtinger");
        let json = climb.ladder.settings_json(serde_json::Value::Null);
        assert_eq!(json["requested"], "best");
        assert_eq!(json["kept"], serde_json::Value::Null);
        assert_eq!(json["ladder"][0]["end"], "not started (budget)");
    }
}
