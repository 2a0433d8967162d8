//! The design map: which gains survive the delay. [`sweep`] runs a grid of controller gains
//! (eta1 x eta2, optionally x a uniform pinning gain) and gives, for every cell, the exact delay
//! margin, the certified delay, their ratio, whether the requirement holds and the binding
//! block, in a [`SweepReport`] (docs/formats.md section 11).
//!
//! Every cell with a criterion is exactly [`super::certify::certify`] with the cell's gains as
//! overrides and the simulation cross-checks off, so a cell's numbers are those of
//! `delaycert certify FILE --eta1 X --eta2 Y [--pinning B] --no-simulation` with the same search
//! settings; only re-reading the file is repeated (29 us for Fig. 2, against seconds for a
//! search), and its sha256 is checked against the first read. With `--criterion none` a cell is
//! only the exact margin, computed from the topology loaded once, by the same margin function
//! as `certify`'s ([`exact_margin`], the one place that chooses the method).
//!
//! Cells run in parallel on a rayon pool; each cell is deterministic, so the report does not
//! depend on the number of threads or on the shard ([`Shard`]: cell `i` belongs to shard
//! `i mod N`, which spreads cheap and expensive regions of the grid evenly). With
//! `refine_best`, the best cell is refined by a compass search ([`refine`]).

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::certify::certify_with;
use super::{
    load, no_progress, CertifyRequest, GainOverrides, LoadRequest, Loaded, PinningOverride,
    PipelineError, Progress, ProgressEvent,
};
use crate::criteria::{BuildContext, Registry};
use crate::model::{DelaySystem, Plant, Topology};
use crate::report::sweep::MARGIN_ONLY;
use crate::report::sweep::{
    Axis, Best, BestBy, Cell, FileGains, GridInfo, Refined, ShardInfo, Spacing, SweepReport,
    SweepSettings, SweepSummary, SWEEP_SCHEMA,
};
use crate::report::{InputInfo, MarginValue, ToolInfo, Verdict};
use crate::spectral::{self, DelayMargin, MarginAnalysis, MarginSettings, SpectralError};

/// Grids larger than this need `force` (`--force`).
pub const MAX_CELLS_UNFORCED: u64 = 1_000_000;

/// No grid may be larger than this, forced or not: its cells would not fit in memory.
pub const MAX_CELLS: u64 = 100_000_000;

/// The name of the local search of [`refine`].
pub const REFINE_METHOD: &str = "compass search";

/// The exact delay margin of a topology's plant: the one call of the margin in the sweep (the
/// spectral engineer's `spectral::exact_margin(plant, sys, settings)` replaces the body).
pub fn exact_margin(
    plant: &Plant,
    sys: &DelaySystem,
    settings: &MarginSettings,
) -> Result<MarginAnalysis, SpectralError> {
    spectral::exact_margin(plant, sys, settings)
}

/// Which gain an axis sweeps: names the flag in messages and sets the admissible values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gain {
    /// `--eta1` (> 0).
    Eta1,
    /// `--eta2` (> 0).
    Eta2,
    /// `--pinning` (>= 0).
    Pinning,
}

impl Gain {
    /// The flag (`--eta1`).
    pub fn flag(self) -> &'static str {
        match self {
            Gain::Eta1 => "--eta1",
            Gain::Eta2 => "--eta2",
            Gain::Pinning => "--pinning",
        }
    }
}

const AXIS_FORMS: &str =
    "expected A:B:N (N values from A to B), log:A:B:N (log spacing) or one value X";

impl Axis {
    /// One value.
    pub fn single(x: f64) -> Axis {
        Axis {
            from: x,
            to: x,
            count: 1,
            spacing: Spacing::Linear,
        }
    }

    /// Parses `A:B:N`, `log:A:B:N` or `X` for `gain`, and validates it ([`Axis::validate`]).
    pub fn parse(gain: Gain, text: &str) -> Result<Axis, PipelineError> {
        let flag = gain.flag();
        let bad = |why: String| PipelineError::request(format!("{flag} {text}"), why);
        let t = text.trim();
        let (spacing, body) = match t.strip_prefix("log:") {
            Some(rest) => (Spacing::Log, rest),
            None => (Spacing::Linear, t),
        };
        let parts: Vec<&str> = body.split(':').collect();
        let number = |s: &str, what: &str| -> Result<f64, PipelineError> {
            s.trim()
                .parse::<f64>()
                .map_err(|_| bad(format!("{what} `{s}` is not a number; {AXIS_FORMS}")))
        };
        let axis = match parts.as_slice() {
            [x] if spacing == Spacing::Linear && !x.trim().is_empty() => {
                Axis::single(number(x, "the value")?)
            }
            [a, b, n] => {
                let count = n.trim().parse::<usize>().map_err(|_| {
                    bad(format!(
                        "the count N = `{n}` is not a whole number; {AXIS_FORMS}"
                    ))
                })?;
                Axis {
                    from: number(a, "the start A")?,
                    to: number(b, "the end B")?,
                    count,
                    spacing,
                }
            }
            _ => return Err(bad(AXIS_FORMS.to_string())),
        };
        axis.validate(gain)
            .map_err(|why| PipelineError::request(format!("{flag} {text}"), why))?;
        Ok(axis)
    }

    /// Checks the axis for `gain`: finite values in the gain's range, N >= 1, a range that is
    /// neither reversed nor empty, positive ends for log spacing. The message says the fix.
    pub fn validate(&self, gain: Gain) -> Result<(), String> {
        let (a, b, n) = (self.from, self.to, self.count);
        if !(a.is_finite() && b.is_finite()) {
            return Err(format!("the ends must be finite numbers, got {a} and {b}"));
        }
        if n == 0 {
            return Err("N = 0 gives no value; give N >= 1 (N = 1: one value)".into());
        }
        if n == 1 && a != b {
            return Err(format!(
                "N = 1 gives one value but the range {a}..{b} has two ends; give the value alone \
                 (e.g. {a}) or N >= 2"
            ));
        }
        if n > 1 && b < a {
            return Err(format!(
                "the range is reversed ({a} > {b}); write it from the smaller to the larger value, \
                 {b}:{a}:{n}"
            ));
        }
        if n > 1 && b == a {
            return Err(format!(
                "the range {a}:{b} is empty (both ends equal) but asks for N = {n} values; widen \
                 it or give the value alone"
            ));
        }
        match gain {
            Gain::Eta1 | Gain::Eta2 if a <= 0.0 => Err(format!(
                "gains must be > 0 (eq. 47 needs a positive coupling gain), but the range starts at {a}"
            )),
            Gain::Pinning if a < 0.0 => Err(format!(
                "pinning gains must be >= 0, but the range starts at {a}"
            )),
            _ if self.spacing == Spacing::Log && a <= 0.0 => Err(format!(
                "log spacing needs a positive start, got {a}; start above 0 or use linear spacing"
            )),
            _ => Ok(()),
        }
    }

    /// The value at fractional position `t` in `[0, count - 1]` (integer `t`: the t-th value;
    /// the ends are exact).
    pub fn value(&self, t: f64) -> f64 {
        if self.count <= 1 || t <= 0.0 {
            return self.from;
        }
        let last = (self.count - 1) as f64;
        if t >= last {
            return self.to;
        }
        let u = t / last;
        match self.spacing {
            Spacing::Linear => self.from + (self.to - self.from) * u,
            Spacing::Log => (self.from.ln() + (self.to.ln() - self.from.ln()) * u).exp(),
        }
    }

    /// Every value, in order.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i as f64)).collect()
    }

    /// `A:B:N` (or `log:A:B:N`, or `X`) as the user would type it.
    pub fn spec(&self) -> String {
        match (self.count, self.spacing) {
            (1, _) => format!("{}", self.from),
            (_, Spacing::Linear) => format!("{}:{}:{}", self.from, self.to, self.count),
            (_, Spacing::Log) => format!("log:{}:{}:{}", self.from, self.to, self.count),
        }
    }
}

/// The grid of gains.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// `--eta1` (the file's value when not swept).
    pub eta1: Axis,
    /// `--eta2` (the file's value when not swept).
    pub eta2: Axis,
    /// `--pinning`: a uniform pinning gain for every ship; `None` keeps the file's pinning.
    pub pinning: Option<Axis>,
}

/// The gains of one cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellGains {
    /// Position-coupling gain.
    pub eta1: f64,
    /// Velocity-coupling gain.
    pub eta2: f64,
    /// Uniform pinning, when swept.
    pub pinning: Option<f64>,
}

impl Grid {
    /// Number of cells, or `None` when the product overflows.
    pub fn cells(&self) -> Option<u64> {
        let p = self.pinning.as_ref().map_or(1, |a| a.count as u64);
        (self.eta1.count as u64)
            .checked_mul(self.eta2.count as u64)?
            .checked_mul(p)
    }

    /// The positions `(i1, i2, ip)` of cell `index` (eta1 fastest).
    pub fn position(&self, index: u64) -> [usize; 3] {
        let n1 = self.eta1.count.max(1) as u64;
        let n2 = self.eta2.count.max(1) as u64;
        [
            (index % n1) as usize,
            ((index / n1) % n2) as usize,
            (index / (n1 * n2)) as usize,
        ]
    }

    /// The gains at fractional positions `t = [t1, t2, tp]`.
    pub fn gains_at(&self, t: [f64; 3]) -> CellGains {
        CellGains {
            eta1: self.eta1.value(t[0]),
            eta2: self.eta2.value(t[1]),
            pinning: self.pinning.as_ref().map(|a| a.value(t[2])),
        }
    }

    /// The gains of cell `index`.
    pub fn gains(&self, index: u64) -> CellGains {
        let [i, j, k] = self.position(index);
        self.gains_at([i as f64, j as f64, k as f64])
    }

    /// The index of the cell at integer positions.
    pub fn index(&self, pos: [usize; 3]) -> u64 {
        let n1 = self.eta1.count as u64;
        let n2 = self.eta2.count as u64;
        pos[0] as u64 + n1 * (pos[1] as u64 + n2 * pos[2] as u64)
    }

    fn counts(&self) -> [usize; 3] {
        [
            self.eta1.count,
            self.eta2.count,
            self.pinning.as_ref().map_or(1, |a| a.count),
        ]
    }
}

/// `--shard K/N`: the cells whose index is `K` modulo `N` (K is 0-based, as Kubernetes'
/// `JOB_COMPLETION_INDEX` and a Slurm array `--array=0-(N-1)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard number.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `K/N` with `0 <= K < N`.
    pub fn parse(text: &str) -> Result<Shard, PipelineError> {
        let what = format!("--shard {text}");
        let (k, n) = text.split_once('/').ok_or_else(|| {
            PipelineError::request(
                &what,
                "expected K/N (shard K of N, K counted from 0), e.g. 0/4",
            )
        })?;
        let parse = |s: &str, name: &str| {
            s.trim().parse::<usize>().map_err(|_| {
                PipelineError::request(
                    &what,
                    format!("{name} `{s}` is not a whole number; expected K/N, e.g. 0/4"),
                )
            })
        };
        let (index, count) = (parse(k, "K")?, parse(n, "N")?);
        if count == 0 {
            return Err(PipelineError::request(&what, "N = 0 shards; give N >= 1"));
        }
        if index >= count {
            return Err(PipelineError::request(
                &what,
                format!(
                    "shard index {index} is out of range: K counts from 0, so it must be 0 to {} \
                     for N = {count} (a Slurm array --array=0-{} or a Kubernetes Indexed Job of \
                     {count} completions gives exactly these)",
                    count - 1,
                    count - 1
                ),
            ));
        }
        Ok(Shard { index, count })
    }

    /// True when cell `index` belongs to this shard.
    pub fn holds(&self, index: u64) -> bool {
        index % self.count as u64 == self.index as u64
    }
}

/// What to sweep and how.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRequest {
    /// Every setting of a cell's certify run: the input (without gain overrides), the
    /// criterion (or [`MARGIN_ONLY`]), the delay class, the solver options, the search and the
    /// requirement. `simulate` and `time_limit` are ignored (cells never simulate; a sweep has
    /// no time limit).
    pub base: CertifyRequest,
    /// The grid.
    pub grid: Grid,
    /// Run only this shard.
    pub shard: Option<Shard>,
    /// Refine the best cell by a local search ([`refine`]).
    pub refine_best: bool,
    /// Allow more than [`MAX_CELLS_UNFORCED`] cells.
    pub force: bool,
    /// With [`MARGIN_ONLY`]: confirm every margin by the rightmost roots (as `certify` does;
    /// 30x the cost of the margin itself). Always on with a criterion.
    pub confirm_margin: bool,
    /// Threads for the cells (default: every core).
    pub jobs: Option<usize>,
}

impl SweepRequest {
    /// A request for `path` over `grid` with every default (eq. 66, constant delays, bisection
    /// in each cell since the cells already fill the cores).
    pub fn new(path: impl Into<String>, grid: Grid) -> SweepRequest {
        let mut base = CertifyRequest::new(path);
        base.simulate = false;
        base.search.parallel = 1;
        SweepRequest {
            base,
            grid,
            shard: None,
            refine_best: false,
            force: false,
            confirm_margin: false,
            jobs: None,
        }
    }

    fn margin_only(&self) -> bool {
        self.base.criterion == MARGIN_ONLY
    }

    /// The request that computed `report`, reading the input at `path` (for `merge` to refine
    /// the best cell as the unsharded sweep does). The solver threshold is taken from the
    /// criterion's recorded settings; [`refine_report`] checks that the criterion rebuilt from
    /// this request records exactly the same settings.
    pub fn from_report(report: &SweepReport, path: impl Into<String>) -> SweepRequest {
        let s = &report.settings;
        let mut request = SweepRequest::new(path, grid_of(&report.grid));
        request.base.load.formulation = s.formulation;
        request.base.load.allow_inconsistent_spacing = s.allow_inconsistent_spacing;
        request.base.criterion = s.criterion.clone();
        request.base.delay_class = s.delay_class;
        request.base.search = s.search.clone();
        request.base.require_delay = s.require_delay;
        request.base.sdp.threshold = s
            .criterion_settings
            .get("threshold")
            .and_then(|v| v.as_f64());
        request.refine_best = s.refine_best;
        request.base.decompose = s.decompose;
        request.confirm_margin = s.margin_confirmed;
        request
    }
}

/// A finished sweep.
#[derive(Clone, Debug)]
pub struct SweepRun {
    /// The gain map (the file `--output` writes).
    pub report: SweepReport,
    /// Failed soundness checks of cells (a bug in delaycert, exit 3), each naming its cell.
    pub soundness: Vec<String>,
    /// Set when the sweep was interrupted: the cells are incomplete and nothing may be written.
    pub stopped: Option<String>,
    /// Wall time of the cells and of the refinement (kept out of the report).
    pub elapsed: Duration,
    /// Wall time of the refinement alone.
    pub refine_elapsed: Duration,
}

/// What one evaluation of a cell gives, before it is placed in the grid.
#[derive(Clone, Debug, PartialEq)]
struct Sample {
    exact_margin: MarginValue,
    certified_delay: Option<f64>,
    ratio: Option<f64>,
    meets_requirement: Option<bool>,
    binding: Option<String>,
    verdict: Option<Verdict>,
    note: Option<String>,
    soundness: Vec<String>,
    stopped: bool,
}

/// The shared state of every evaluation: the request, the input loaded once and the registry.
struct Evaluator<'a> {
    request: &'a SweepRequest,
    registry: &'a Registry,
    loaded: Loaded,
    interrupt: Option<Arc<AtomicBool>>,
    margin_settings: MarginSettings,
}

impl Evaluator<'_> {
    fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    fn pinning_of(&self, g: &CellGains) -> Option<f64> {
        g.pinning.or_else(|| match &self.loaded.topology.plant {
            Plant::Fleet(f) if f.pinning.iter().all(|&b| b == f.pinning[0]) => {
                f.pinning.first().copied()
            }
            _ => None,
        })
    }

    fn evaluate(&self, g: &CellGains) -> Result<Sample, PipelineError> {
        if self.request.margin_only() {
            self.margin_cell(g)
        } else {
            self.certify_cell(g)
        }
    }

    /// A cell with a criterion: `certify` with the cell's gains.
    fn certify_cell(&self, g: &CellGains) -> Result<Sample, PipelineError> {
        let mut r = self.request.base.clone();
        r.simulate = false;
        r.time_limit = None;
        r.load.overrides = GainOverrides {
            eta1: Some(g.eta1),
            eta2: Some(g.eta2),
            pinning: g.pinning.map(PinningOverride::Uniform),
        };
        let run = certify_with(&r, self.registry, &no_progress, self.interrupt.clone())?;
        if run.loaded.topology.sha256 != self.loaded.topology.sha256 {
            return Err(PipelineError::request(
                "input",
                format!(
                    "{} changed while the sweep was running (sha256 {} at the start, {} now); \
                     keep the file unchanged and run the sweep again",
                    self.request.base.load.path,
                    self.loaded.topology.sha256,
                    run.loaded.topology.sha256
                ),
            ));
        }
        let exact_margin = match run.margin.delay_margin() {
            Some(DelayMargin::Finite(t)) => MarginValue::Finite(t),
            Some(DelayMargin::Infinite) => MarginValue::Infinite,
            Some(DelayMargin::Unstable) | None => MarginValue::None,
        };
        let note = match &run.margin {
            super::certify::MarginOutcome::Failed(why) => {
                Some(format!("exact margin not computed: {why}"))
            }
            _ => None,
        };
        let certified = run.certified_delay();
        let ratio = match (exact_margin, run.summary.delay_free_stable) {
            (MarginValue::Finite(t), true) => Some(certified / t),
            _ => None,
        };
        let binding = match run.certification.binding {
            Some(k) if run.decomposition.blocks.len() > 1 => Some(super::decomposed::describe(
                &run.decomposition.blocks[k],
                &run.structure,
                &run.loaded.topology.plant,
            )),
            _ => None,
        };
        Ok(Sample {
            exact_margin,
            certified_delay: Some(certified),
            ratio,
            meets_requirement: run.requirement.as_ref().map(|q| q.met),
            binding,
            verdict: Some(run.verdict),
            note,
            soundness: run.soundness.clone(),
            stopped: run.stopped.is_some(),
        })
    }

    /// A cell without a criterion: the exact margin of the loaded topology with the cell's gains.
    fn margin_cell(&self, g: &CellGains) -> Result<Sample, PipelineError> {
        let topology = with_gains(&self.loaded.topology, g)?;
        let sys = topology.system(self.request.base.load.formulation)?;
        let (exact_margin, note) = match exact_margin(&topology.plant, &sys, &self.margin_settings)
        {
            Ok(a) => (
                match a.delay_margin {
                    DelayMargin::Finite(t) => MarginValue::Finite(t),
                    DelayMargin::Infinite => MarginValue::Infinite,
                    DelayMargin::Unstable => MarginValue::None,
                },
                None,
            ),
            Err(e) => (
                MarginValue::None,
                Some(format!("exact margin not computed: {e}")),
            ),
        };
        Ok(Sample {
            exact_margin,
            certified_delay: None,
            ratio: None,
            meets_requirement: None,
            binding: None,
            verdict: None,
            note,
            soundness: Vec::new(),
            stopped: false,
        })
    }

    /// What is maximised: the certified delay, or the finite exact margin without a criterion.
    fn objective(&self, s: &Sample) -> Option<f64> {
        if self.request.margin_only() {
            s.exact_margin.finite()
        } else {
            s.certified_delay
        }
    }
}

/// The topology with a cell's gains, as [`super::load`] applies `--eta1/--eta2/--pinning`.
fn with_gains(t: &Topology, g: &CellGains) -> Result<Topology, PipelineError> {
    match &t.plant {
        Plant::Fleet(fleet) => {
            let pinning = g.pinning.map(|b| vec![b; fleet.len()]);
            let fleet = fleet.with_gains(Some(g.eta1), Some(g.eta2), pinning)?;
            Ok(Topology {
                plant: Plant::Fleet(fleet),
                ..t.clone()
            })
        }
        Plant::General(_) => Err(not_a_fleet(&t.path)),
    }
}

fn not_a_fleet(path: &str) -> PipelineError {
    PipelineError::request(
        "sweep",
        format!(
            "varies the controller gains of a fleet, but {path} gives a general `system: {{E, F}}` \
             with no gains; sweep a fleet file (ships, graph, controller)"
        ),
    )
}

fn cell_of(index: u64, g: &CellGains, pinning: Option<f64>, s: &Sample) -> Cell {
    Cell {
        index,
        eta1: g.eta1,
        eta2: g.eta2,
        pinning,
        exact_margin: s.exact_margin,
        certified_delay: s.certified_delay,
        ratio: s.ratio,
        meets_requirement: s.meets_requirement,
        binding: s.binding.clone(),
        verdict: s.verdict,
        note: s.note.clone(),
    }
}

/// Checks the request before anything runs: the grid's size, the shard, the criterion.
fn validate(request: &SweepRequest) -> Result<u64, PipelineError> {
    for (gain, axis) in [
        (Gain::Eta1, Some(&request.grid.eta1)),
        (Gain::Eta2, Some(&request.grid.eta2)),
        (Gain::Pinning, request.grid.pinning.as_ref()),
    ] {
        if let Some(a) = axis {
            a.validate(gain).map_err(|why| {
                PipelineError::request(format!("{} {}", gain.flag(), a.spec()), why)
            })?;
        }
    }
    let cells = request
        .grid
        .cells()
        .filter(|&c| c <= MAX_CELLS)
        .ok_or_else(|| {
            PipelineError::request(
                "--eta1/--eta2/--pinning",
                format!(
                "the grid has more than {MAX_CELLS} cells, beyond what one file can hold; sweep a \
                 coarser grid, or several smaller boxes"
            ),
            )
        })?;
    if cells > MAX_CELLS_UNFORCED && !request.force {
        return Err(PipelineError::request(
            "--eta1/--eta2/--pinning",
            format!(
                "the grid has {cells} cells ({} x {}{}), more than {MAX_CELLS_UNFORCED}; pass \
                 --force if you mean it (split it with --shard K/N across machines), or use fewer \
                 values",
                request.grid.eta1.count,
                request.grid.eta2.count,
                request
                    .grid
                    .pinning
                    .as_ref()
                    .map_or(String::new(), |a| format!(" x {}", a.count))
            ),
        ));
    }
    if let Some(s) = request.shard {
        if s.count == 0 || s.index >= s.count {
            return Err(PipelineError::request(
                format!("--shard {}/{}", s.index, s.count),
                "the shard index must be 0 to N-1 for N >= 1 shards",
            ));
        }
    }
    if let Some(j) = request.jobs {
        if j == 0 {
            return Err(PipelineError::request("--jobs", "must be at least 1"));
        }
    }
    if !request.base.load.overrides.is_empty() {
        return Err(PipelineError::request(
            "sweep",
            "the base request must not carry gain overrides: the grid sets the gains",
        ));
    }
    Ok(cells)
}

/// The criterion's spec, citation and settings (null for [`MARGIN_ONLY`]), checked against the
/// delay class before any cell runs.
fn criterion_info(
    request: &SweepRequest,
    registry: &Registry,
) -> Result<(String, Option<String>, serde_json::Value), PipelineError> {
    if request.margin_only() {
        return Ok((MARGIN_ONLY.into(), None, serde_json::Value::Null));
    }
    let context = BuildContext {
        sdp: request.base.sdp.clone(),
        delay_class: request.base.delay_class,
    };
    let c = registry
        .build(&request.base.criterion, &context)
        .map_err(|e| {
            PipelineError::request(
                "--criterion",
                format!("{e} (or `{MARGIN_ONLY}`: the exact margin only)"),
            )
        })?;
    if !c.coverage().covers(request.base.delay_class) {
        return Err(PipelineError::request(
            "--delay-class",
            format!(
                "criterion `{}` proves {}, not delays of class `{}`; choose a criterion for that class",
                c.spec(),
                c.coverage().describe(1.0).replace("[0, 1] s", "[0, h]"),
                request.base.delay_class
            ),
        ));
    }
    Ok((c.spec(), Some(c.citation().to_string()), c.settings()))
}

/// Runs the sweep (or its shard). Progress is reported as [`ProgressEvent::Fraction`] of the
/// cells; `interrupt` (set on SIGINT) stops it, and the run then says so in `stopped`.
pub fn sweep(
    request: &SweepRequest,
    registry: &Registry,
    progress: Progress,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<SweepRun, PipelineError> {
    let total_cells = validate(request)?;
    let (criterion, citation, criterion_settings) = criterion_info(request, registry)?;
    let started = Instant::now();
    let load_request = LoadRequest {
        overrides: GainOverrides::default(),
        ..request.base.load.clone()
    };
    let loaded = load(&load_request)?;
    let Plant::Fleet(fleet) = &loaded.topology.plant else {
        return Err(not_a_fleet(&request.base.load.path));
    };
    let file_gains = FileGains {
        eta1: fleet.eta1,
        eta2: fleet.eta2,
        pinning: fleet.pinning.clone(),
    };
    let required = request
        .base
        .require_delay
        .or(loaded.topology.required_delay);
    let margin_settings = MarginSettings {
        confirm: request.confirm_margin || !request.margin_only(),
        ..MarginSettings::default()
    };
    let eval = Evaluator {
        request,
        registry,
        interrupt,
        margin_settings,
        loaded,
    };
    let indices: Vec<u64> = (0..total_cells)
        .filter(|&i| request.shard.is_none_or(|s| s.holds(i)))
        .collect();
    let done = AtomicUsize::new(0);
    let total = indices.len();
    progress(&ProgressEvent::Fraction { done: 0, total });
    let compute = || -> Result<Vec<Option<(Cell, Sample)>>, PipelineError> {
        indices
            .par_iter()
            .map(|&index| {
                if eval.interrupted() {
                    return Ok(None);
                }
                let g = request.grid.gains(index);
                let s = eval.evaluate(&g).map_err(|e| in_cell(&g, e))?;
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(&ProgressEvent::Fraction { done: d, total });
                Ok(Some((cell_of(index, &g, eval.pinning_of(&g), &s), s)))
            })
            .collect()
    };
    let results = run_in_pool(request.jobs, compute)?;
    let mut soundness = Vec::new();
    let mut stopped = eval.interrupted();
    let mut cells = Vec::with_capacity(results.len());
    for r in results {
        match r {
            Some((cell, s)) => {
                stopped |= s.stopped;
                soundness.extend(s.soundness.iter().map(|m| {
                    format!(
                        "cell {} (eta1 = {}, eta2 = {}): {m}",
                        cell.index, cell.eta1, cell.eta2
                    )
                }));
                cells.push(cell);
            }
            None => stopped = true,
        }
    }
    let settings = SweepSettings {
        criterion,
        citation,
        delay_class: request.base.delay_class,
        formulation: eval.loaded.system.formulation,
        search: request.base.search.clone(),
        criterion_settings,
        require_delay: request.base.require_delay,
        allow_inconsistent_spacing: request.base.load.allow_inconsistent_spacing,
        margin_confirmed: eval.margin_settings.confirm,
        refine_best: request.refine_best,
        decompose: request.base.decompose,
    };
    let mut report = SweepReport {
        schema: SWEEP_SCHEMA.into(),
        tool: ToolInfo {
            name: "delaycert".into(),
            version: env!("CARGO_PKG_VERSION").into(),
        },
        input: InputInfo {
            path: request.base.load.path.clone(),
            sha256: eval.loaded.topology.sha256.clone(),
        },
        name: eval.loaded.topology.name.clone(),
        file_gains,
        required_delay: required,
        grid: grid_info(&request.grid, total_cells),
        settings,
        shard: request.shard.map(|s| ShardInfo {
            index: s.index,
            count: s.count,
        }),
        summary: summarise(&cells),
        cells,
        best: None,
    };
    let mut refine_elapsed = Duration::ZERO;
    if report.shard.is_none() && !stopped {
        report.best = best_cell(&report);
        if request.refine_best {
            let t = Instant::now();
            if let Some(best) = report.best.as_mut() {
                let (refined, stop, notes) = run_in_pool(request.jobs, || {
                    refine(&eval, &request.grid, &report.cells, best)
                })?;
                stopped |= stop;
                soundness.extend(notes);
                best.refined = refined;
            }
            refine_elapsed = t.elapsed();
        }
    }
    Ok(SweepRun {
        report,
        soundness,
        stopped: stopped.then(|| "interrupted (SIGINT)".to_string()),
        elapsed: started.elapsed(),
        refine_elapsed,
    })
}

/// Runs `f` on a pool of `jobs` threads, or on rayon's global pool (every core).
fn run_in_pool<T: Send>(
    jobs: Option<usize>,
    f: impl FnOnce() -> Result<T, PipelineError> + Send,
) -> Result<T, PipelineError> {
    match jobs {
        None => f(),
        Some(j) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(j)
                .build()
                .map_err(|e| {
                    PipelineError::request("--jobs", format!("could not start {j} threads: {e}"))
                })?;
            pool.install(f)
        }
    }
}

/// An error of one cell, naming the cell.
fn in_cell(g: &CellGains, e: PipelineError) -> PipelineError {
    let at = match g.pinning {
        Some(b) => format!("eta1 = {}, eta2 = {}, pinning = {b}", g.eta1, g.eta2),
        None => format!("eta1 = {}, eta2 = {}", g.eta1, g.eta2),
    };
    match e {
        PipelineError::Request { what, message } => PipelineError::Request {
            what,
            message: format!("{message} (in the cell {at})"),
        },
        PipelineError::Resource { what, message } => PipelineError::Resource {
            what,
            message: format!("{message} (in the cell {at})"),
        },
        other => other,
    }
}

/// The grid as the report records it.
pub fn grid_info(grid: &Grid, cells: u64) -> GridInfo {
    GridInfo {
        eta1: grid.eta1.clone(),
        eta2: grid.eta2.clone(),
        pinning: grid.pinning.clone(),
        cells,
    }
}

/// The grid a report records.
pub fn grid_of(info: &GridInfo) -> Grid {
    Grid {
        eta1: info.eta1.clone(),
        eta2: info.eta2.clone(),
        pinning: info.pinning.clone(),
    }
}

/// Counts over `cells`.
pub fn summarise(cells: &[Cell]) -> SweepSummary {
    let count = |f: &dyn Fn(&Cell) -> bool| cells.iter().filter(|c| f(c)).count() as u64;
    SweepSummary {
        cells: cells.len() as u64,
        stable: count(&|c| c.exact_margin != MarginValue::None),
        certified: count(&|c| c.certified_delay.is_some_and(|h| h > 0.0)),
        meeting_requirement: count(&|c| c.meets_requirement == Some(true)),
        inconclusive: count(&|c| c.verdict == Some(Verdict::Inconclusive)),
    }
}

/// The cell with the largest certified delay (or, with `--criterion none`, the largest finite
/// exact margin); ties go to the smallest index; `None` when no cell has a positive value.
pub fn best_cell(report: &SweepReport) -> Option<Best> {
    let by = if report.settings.criterion == MARGIN_ONLY {
        BestBy::ExactMargin
    } else {
        BestBy::CertifiedDelay
    };
    let value = |c: &Cell| match by {
        BestBy::CertifiedDelay => c.certified_delay,
        BestBy::ExactMargin => c.exact_margin.finite(),
    };
    let mut best: Option<(&Cell, f64)> = None;
    for c in &report.cells {
        if let Some(v) = value(c).filter(|v| *v > 0.0) {
            if best.is_none_or(|(_, b)| v > b) {
                best = Some((c, v));
            }
        }
    }
    best.map(|(c, v)| Best {
        by,
        index: c.index,
        eta1: c.eta1,
        eta2: c.eta2,
        pinning: c.pinning,
        value: v,
        refined: None,
    })
}

/// Largest number of new cells the refinement computes.
pub const REFINE_MAX_EVALUATIONS: usize = 48;

/// Smallest poll step of the refinement, in grid spacings.
pub const REFINE_MIN_STEP: f64 = 0.125;

/// Compass search (Kolda, Lewis & Torczon, SIAM Review 45(3), 2003) from the best cell, inside
/// the grid's box.
///
/// The certified delay is the result of a bisection to a tolerance: a step function of the
/// gains at that scale, with no usable gradient, and each evaluation is a whole certification.
/// A pattern search needs only comparisons, stays in the box by skipping polls outside it,
/// polls its 2d points at once (in parallel), and its first polls are the best cell's grid
/// neighbours, which cost nothing. It is deterministic, so a merged sweep refines to the same
/// point as the unsharded one.
///
/// Coordinates are fractional grid positions (the axis's own spacing, linear or log); the poll
/// step starts at one grid spacing, a poll is accepted when it improves by more than the
/// search tolerance, otherwise the step halves, down to [`REFINE_MIN_STEP`] or after
/// [`REFINE_MAX_EVALUATIONS`] evaluations. Returns the refined point, whether it was stopped,
/// and soundness failures.
fn refine(
    eval: &Evaluator,
    grid: &Grid,
    cells: &[Cell],
    best: &Best,
) -> Result<(Option<Refined>, bool, Vec<String>), PipelineError> {
    let counts = grid.counts();
    let dims: Vec<usize> = (0..3).filter(|&d| counts[d] > 1).collect();
    if dims.is_empty() {
        return Ok((None, false, Vec::new()));
    }
    let pos = grid.position(best.index);
    let mut x = [pos[0] as f64, pos[1] as f64, pos[2] as f64];
    let on_grid: HashMap<u64, &Cell> = cells.iter().map(|c| (c.index, c)).collect();
    let key = |t: &[f64; 3]| t.map(f64::to_bits);
    let mut cache: HashMap<[u64; 3], Sample> = HashMap::new();
    let sample_of_cell = |c: &Cell| Sample {
        exact_margin: c.exact_margin,
        certified_delay: c.certified_delay,
        ratio: c.ratio,
        meets_requirement: c.meets_requirement,
        binding: c.binding.clone(),
        verdict: c.verdict,
        note: c.note.clone(),
        soundness: Vec::new(),
        stopped: false,
    };
    let Some(start) = on_grid.get(&best.index) else {
        return Ok((None, false, Vec::new()));
    };
    cache.insert(key(&x), sample_of_cell(start));
    let mut fx = best.value;
    let mut step = 1.0;
    let mut evaluations = 0usize;
    let mut soundness = Vec::new();
    let tol = eval.request.base.search.tolerance;
    let mut polled = step;
    while step >= REFINE_MIN_STEP && evaluations < REFINE_MAX_EVALUATIONS {
        polled = step;
        let mut polls = Vec::new();
        for &d in &dims {
            for sign in [-1.0, 1.0] {
                let mut t = x;
                t[d] += sign * step;
                if t[d] >= 0.0 && t[d] <= (counts[d] - 1) as f64 {
                    polls.push(t);
                }
            }
        }
        // Grid points are known; the rest is computed in parallel.
        let mut todo = Vec::new();
        for t in &polls {
            if cache.contains_key(&key(t)) {
                continue;
            }
            let integral = t.iter().all(|v| v.fract() == 0.0);
            let cell = integral
                .then(|| grid.index([t[0] as usize, t[1] as usize, t[2] as usize]))
                .and_then(|i| on_grid.get(&i));
            match cell {
                Some(c) => {
                    cache.insert(key(t), sample_of_cell(c));
                }
                None => todo.push(*t),
            }
        }
        todo.truncate(REFINE_MAX_EVALUATIONS - evaluations);
        let computed: Vec<([f64; 3], Sample)> = todo
            .par_iter()
            .map(|t| {
                let g = grid.gains_at(*t);
                eval.evaluate(&g)
                    .map(|s| (*t, s))
                    .map_err(|e| in_cell(&g, e))
            })
            .collect::<Result<_, _>>()?;
        evaluations += computed.len();
        for (t, s) in computed {
            if s.stopped || eval.interrupted() {
                return Ok((None, true, soundness));
            }
            let g = grid.gains_at(t);
            soundness.extend(
                s.soundness
                    .iter()
                    .map(|m| format!("refinement at eta1 = {}, eta2 = {}: {m}", g.eta1, g.eta2)),
            );
            cache.insert(key(&t), s);
        }
        let mut moved = false;
        let threshold = fx + tol * fx.min(1.0);
        let mut best_poll: Option<([f64; 3], f64)> = None;
        for t in &polls {
            if let Some(v) = cache.get(&key(t)).and_then(|s| eval.objective(s)) {
                if v > threshold && best_poll.is_none_or(|(_, b)| v > b) {
                    best_poll = Some((*t, v));
                }
            }
        }
        if let Some((t, v)) = best_poll {
            x = t;
            fx = v;
            moved = true;
        }
        if !moved {
            step /= 2.0;
        }
    }
    let s = &cache[&key(&x)];
    let g = grid.gains_at(x);
    Ok((
        Some(Refined {
            method: REFINE_METHOD.into(),
            evaluations,
            step: polled,
            eta1: g.eta1,
            eta2: g.eta2,
            pinning: eval.pinning_of(&g),
            exact_margin: s.exact_margin,
            certified_delay: s.certified_delay,
            ratio: s.ratio,
            meets_requirement: s.meets_requirement,
            binding: s.binding.clone(),
            verdict: s.verdict,
        }),
        false,
        soundness,
    ))
}

/// Refines the best cell of a complete report (a merged sweep whose settings ask for it): loads
/// the input again (its sha256 must match), and runs the same search as the unsharded sweep.
pub fn refine_report(
    report: &mut SweepReport,
    request: &SweepRequest,
    registry: &Registry,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<Vec<String>, PipelineError> {
    let (_, _, criterion_settings) = criterion_info(request, registry)?;
    if criterion_settings != report.settings.criterion_settings {
        return Err(PipelineError::request(
            "merge",
            format!(
                "the criterion `{}` built here records the settings {criterion_settings} but the \
                 parts record {}; refine with the delaycert that computed the parts, or run the \
                 sweep unsharded with --best",
                report.settings.criterion, report.settings.criterion_settings
            ),
        ));
    }
    let loaded = load(&LoadRequest {
        overrides: GainOverrides::default(),
        ..request.base.load.clone()
    })?;
    if loaded.topology.sha256 != report.input.sha256 {
        return Err(PipelineError::request(
            "--input",
            format!(
                "{} has sha256 {} but the parts were computed from a file with sha256 {}; give \
                 the same input file",
                request.base.load.path, loaded.topology.sha256, report.input.sha256
            ),
        ));
    }
    let margin_settings = MarginSettings {
        confirm: report.settings.margin_confirmed,
        ..MarginSettings::default()
    };
    let eval = Evaluator {
        request,
        registry,
        interrupt,
        margin_settings,
        loaded,
    };
    let Some(best) = report.best.as_mut() else {
        return Ok(Vec::new());
    };
    let (refined, stopped, notes) = run_in_pool(request.jobs, || {
        refine(&eval, &request.grid, &report.cells, best)
    })?;
    if stopped {
        return Err(PipelineError::request(
            "merge",
            "interrupted during the refinement of the best cell; nothing written",
        ));
    }
    best.refined = refined;
    Ok(notes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(text: &str) -> Result<Axis, String> {
        Axis::parse(Gain::Eta1, text).map_err(|e| e.to_string())
    }

    #[test]
    fn axes_parse_and_keep_their_ends_exact() {
        let a = axis("0.1:0.7:4").unwrap();
        assert_eq!(a.values().len(), 4);
        assert_eq!(a.values()[0], 0.1);
        assert_eq!(a.values()[3], 0.7);
        let l = axis("log:0.01:100:5").unwrap();
        let v = l.values();
        assert_eq!((v[0], v[4]), (0.01, 100.0));
        assert!((v[2] - 1.0).abs() < 1e-12, "{v:?}");
        assert_eq!(axis("0.73").unwrap(), Axis::single(0.73));
        assert_eq!(axis("0.73:0.73:1").unwrap(), Axis::single(0.73));
        assert_eq!(axis("log:0.5:2:3").unwrap().spec(), "log:0.5:2:3");
    }

    #[test]
    fn bad_axes_name_the_flag_and_the_fix() {
        for (text, expect) in [
            ("1:0.5:4", "reversed"),
            ("1:1:4", "empty"),
            ("0.1:1:0", "N = 0"),
            ("0.1:1:1", "N = 1 gives one value"),
            ("0:1:3", "must be > 0"),
            ("log:0:1:3", "must be > 0"),
            ("a:1:3", "`a` is not a number"),
            ("0.1:1:x", "not a whole number"),
            ("0.1:1", "expected A:B:N"),
            ("", "expected A:B:N"),
            ("nan:1:3", "finite"),
        ] {
            let e = axis(text).unwrap_err();
            assert!(e.starts_with(&format!("--eta1 {text}: ")), "{text}: {e}");
            assert!(e.contains(expect), "{text}: {e}");
        }
        let e = Axis::parse(Gain::Pinning, "log:0:1:3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("log spacing needs a positive start"), "{e}");
        assert!(Axis::parse(Gain::Pinning, "0:1:3").is_ok());
    }

    #[test]
    fn shards_partition_the_grid() {
        let shards: Vec<Shard> = (0..4)
            .map(|k| Shard::parse(&format!("{k}/4")).unwrap())
            .collect();
        for i in 0..101u64 {
            assert_eq!(shards.iter().filter(|s| s.holds(i)).count(), 1);
        }
        for (text, expect) in [
            ("4/4", "out of range"),
            ("1/0", "N = 0"),
            ("-1/4", "not a whole number"),
            ("2", "expected K/N"),
        ] {
            let e = Shard::parse(text).unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("--shard {text}: ")) && e.contains(expect),
                "{e}"
            );
        }
    }

    #[test]
    fn cell_index_and_position_round_trip() {
        let grid = Grid {
            eta1: axis("0.1:1:3").unwrap(),
            eta2: axis("0.1:1:4").unwrap(),
            pinning: Some(Axis::parse(Gain::Pinning, "0:1:2").unwrap()),
        };
        assert_eq!(grid.cells(), Some(24));
        for i in 0..24 {
            assert_eq!(grid.index(grid.position(i)), i);
        }
        assert_eq!(grid.position(5), [2, 1, 0]);
        let g = grid.gains(23);
        assert_eq!((g.eta1, g.eta2, g.pinning), (1.0, 1.0, Some(1.0)));
    }

    #[test]
    fn a_grid_over_a_million_cells_needs_force() {
        let grid = Grid {
            eta1: axis("0.1:1:1001").unwrap(),
            eta2: axis("0.1:1:1000").unwrap(),
            pinning: None,
        };
        let mut r = SweepRequest::new("unused.json", grid);
        let e = validate(&r).unwrap_err().to_string();
        assert!(e.contains("1001000 cells") && e.contains("--force"), "{e}");
        r.force = true;
        assert_eq!(validate(&r).unwrap(), 1_001_000);
        r.grid.pinning = Some(Axis::parse(Gain::Pinning, "0:1:1000").unwrap());
        assert!(validate(&r)
            .unwrap_err()
            .to_string()
            .contains("more than 100000000"));
    }
}
