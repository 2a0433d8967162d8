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

mod evaluate;
mod grid;
mod refine;

pub use evaluate::exact_margin;
use evaluate::{cell_of, in_cell, not_a_fleet, Evaluator, Sample};
pub use grid::{grid_info, grid_of, CellGains, Gain, Grid, Shard, MAX_CELLS, MAX_CELLS_UNFORCED};
use refine::refine;
pub use refine::{
    best_cell, refine_report, REFINE_MAX_EVALUATIONS, REFINE_METHOD, REFINE_MIN_STEP,
};

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::choice::CriterionChoice;
use super::ladder::{rungs, BEST, GOAL_RATIO, TARGET_RATIO};
use super::{
    load, CertifyRequest, GainOverrides, LoadRequest, PipelineError, Progress, ProgressEvent,
};
use crate::criteria::{BuildContext, Registry};
use crate::model::Plant;
use crate::report::sweep::MARGIN_ONLY;
use crate::report::sweep::{
    Cell, FileGains, ShardInfo, SweepReport, SweepSettings, SweepSummary, SWEEP_SCHEMA,
};
use crate::report::{InputInfo, MarginValue, ToolInfo, Verdict};
use crate::spectral::MarginSettings;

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
        self.base.criterion == CriterionChoice::MarginOnly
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
        request.base.criterion = CriterionChoice::from(s.criterion.as_str());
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
    let spec = match &request.base.criterion {
        CriterionChoice::MarginOnly => {
            return Ok((MARGIN_ONLY.into(), None, serde_json::Value::Null))
        }
        // Every cell climbs the ladder; the map records the ladder's own settings (each cell's
        // kept rung is in its `criterion`).
        CriterionChoice::Best => return Ok((
            BEST.into(),
            Some(
                "the ladder of criteria of `--criterion best` (each cell names the rung it kept)"
                    .into(),
            ),
            serde_json::json!({
                "requested": BEST,
                "target_ratio": TARGET_RATIO,
                "goal_ratio": GOAL_RATIO,
                "budget_s": request.base.budget,
                "rungs": rungs(request.base.delay_class),
            }),
        )),
        CriterionChoice::Spec(s) => s,
    };
    let context = BuildContext {
        sdp: request.base.sdp.clone(),
        delay_class: request.base.delay_class,
    };
    let c = registry.build(spec, &context).map_err(|e| {
        PipelineError::request(
            "--criterion",
            format!("{e}, `{BEST}` (the ladder) or `{MARGIN_ONLY}` (the exact margin only)"),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::sweep::Axis;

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
