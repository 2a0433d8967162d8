//! `delaycert sweep`: arguments -> [`SweepRequest`], the run rendered as text, JSON or JUnit, and
//! the gain map written as JSON, CSV, SVG and PNG. Also the output stage shared with `merge`
//! ([`Outputs`], [`finish`]): the `--must-pass` gate, the files and the exit code. The job is
//! [`delaycert::pipeline::sweep`].

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use super::args::LoadArgs;
use super::error::{EXIT_INCONCLUSIVE, EXIT_NO, EXIT_OK};
use super::plots::{check_outputs, plot_error, write_atomically, write_figure, Output};
use super::{emit, note, CliError};
use delaycert::criteria::ksection::SearchSettings;
use delaycert::criteria::{DelayClass, Registry, SdpOptions};
use delaycert::pipeline::sweep::{self as job, Gain, Grid, Shard, SweepRequest};
use delaycert::pipeline::{CertifyRequest, ProgressEvent};
use delaycert::plot::gain_map::GainMap;
use delaycert::report::sweep::MARGIN_ONLY;
use delaycert::report::sweep::{Axis, Cell, SweepReport};
use delaycert::report::{MarginValue, Verdict};

/// What `sweep` and `merge` print on stdout.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SweepFormat {
    /// For a person: counts, the best cell, a character map of the grid, the gate.
    #[default]
    Text,
    /// The gain map (the same JSON as --output).
    Json,
    /// JUnit XML: one test case per cell that must pass (needs --must-pass).
    Junit,
}

/// When to show progress on stderr.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ProgressMode {
    /// A progress bar when stderr is a terminal, nothing otherwise.
    #[default]
    Auto,
    /// A bar on a terminal, else a line every 5 % (for batch logs).
    Always,
    /// Nothing.
    Never,
}

/// Output flags shared by `sweep` and `merge`.
#[derive(clap::Args, Debug, Clone)]
pub struct Outputs {
    /// Write the gain map (JSON, docs/formats.md section 11) here.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<String>,
    /// Write one line per cell (CSV) here.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<String>,
    /// Draw the gain map (certified delay, exact margin, ratio) as SVG here.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<String>,
    /// Draw the gain map as PNG here (rendered with an embedded font).
    #[arg(long, value_name = "FILE")]
    pub png: Option<String>,
    /// Output on stdout.
    #[arg(long, value_enum, default_value_t = SweepFormat::Text)]
    pub format: SweepFormat,
    /// Cells that must meet the requirement (the gate; exit 1 if one does not): `all`, a point
    /// `eta1=X,eta2=Y`, or a region `eta1=A:B,eta2=C:D` (an omitted gain: every value; pinning=
    /// too). Repeat for several.
    #[arg(long, value_name = "REGION")]
    pub must_pass: Vec<String>,
}

impl Outputs {
    /// The output files given, with their flags.
    pub fn files(&self) -> Vec<Output<'_>> {
        [
            ("--output", &self.output),
            ("--csv", &self.csv),
            ("--svg", &self.svg),
            ("--png", &self.png),
        ]
        .into_iter()
        .filter_map(|(f, p)| p.as_deref().map(|p| (f, p)))
        .collect()
    }
}

/// Arguments of `delaycert sweep`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Exit codes: 0 the map is computed (and every --must-pass cell passes), \
1 a --must-pass cell misses the requirement, 2 bad input or usage, 3 a --must-pass cell is \
inconclusive, the sweep was interrupted, or a soundness check failed."
)]
pub struct SweepArgs {
    #[command(flatten)]
    pub load: LoadArgs,
    /// eta1 values: A:B:N (N values from A to B), log:A:B:N, or one value (default: the file's).
    #[arg(long, value_name = "A:B:N", allow_hyphen_values = true)]
    pub eta1: Option<String>,
    /// eta2 values, as --eta1.
    #[arg(long, value_name = "C:D:M", allow_hyphen_values = true)]
    pub eta2: Option<String>,
    /// Uniform pinning gain of every ship, as --eta1 (default: the file's pinning).
    #[arg(long, value_name = "A:B:K", allow_hyphen_values = true)]
    pub pinning: Option<String>,
    /// Stability criterion of every cell (as certify), or `none` for the exact margin only.
    #[arg(long, value_name = "NAME", default_value = "eq66")]
    pub criterion: String,
    /// Delays the certificates must cover: constant, rate:MU or any (as certify).
    #[arg(long, value_name = "CLASS", default_value = "constant")]
    pub delay_class: String,
    /// How far every cell's system is split before solving: auto, components or none (as
    /// certify).
    #[arg(long, value_name = "HOW", default_value = "auto")]
    pub decompose: delaycert::structure::DecomposeMode,
    /// Required delay in seconds (overrides `delay.required` in the file).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub require_delay: Option<f64>,
    #[command(flatten)]
    pub out: Outputs,
    /// Report the cell with the largest certified delay and refine it by a compass search
    /// inside the grid's box.
    #[arg(long)]
    pub best: bool,
    /// Run only shard K of N (K from 0; cells i with i mod N = K) and write a part for `merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Allow a grid of more than 1,000,000 cells.
    #[arg(long)]
    pub force: bool,
    /// Cells computed at once (default: every core).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Progress on stderr.
    #[arg(long, value_enum, default_value_t = ProgressMode::Auto)]
    pub progress: ProgressMode,
    /// With --criterion none: confirm every margin by the rightmost roots (as certify does; about
    /// 30x slower).
    #[arg(long)]
    pub confirm_margin: bool,
    /// Bisection tolerance of every cell's search, seconds (as certify).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1e-4,
        allow_negative_numbers = true
    )]
    pub tolerance: f64,
    /// Largest delay searched when a cell's exact margin is infinite, seconds (as certify).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 100.0,
        allow_negative_numbers = true
    )]
    pub max_delay: f64,
    /// Smallest solver margin accepted as a candidate certificate (as certify).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub strictness: Option<f64>,
    /// SDP solves per bracketing round inside each cell (default 1, plain bisection: the cells
    /// already fill the cores). A cell equals `certify --parallel K --no-simulation`.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub parallel: usize,
    /// Largest memory the sweep may use, shared by the solves running at once (as certify).
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
}

impl SweepArgs {
    /// The format whose output must stay well-formed even on an error.
    pub fn structured_format(&self) -> Option<SweepFormat> {
        (self.out.format != SweepFormat::Text).then_some(self.out.format)
    }
}

/// The memory limit of one solve: `--max-memory` (or half the memory available) divided by the
/// solves running at once.
pub fn solve_memory(
    max_memory: Option<&str>,
    jobs: usize,
    parallel: usize,
) -> Result<u64, CliError> {
    use delaycert::resources::{default_job_limit, parse_size, MachineMemory};
    let total = match max_memory {
        Some(text) => {
            parse_size("--max-memory", text).map_err(|e| CliError::Usage(e.to_string()))?
        }
        None => default_job_limit(MachineMemory::detect().as_ref()).bytes,
    };
    Ok(total / (jobs.max(1) * parallel.max(1)) as u64)
}

fn axis(gain: Gain, text: Option<&str>, default: Option<f64>) -> Result<Option<Axis>, CliError> {
    match (text, default) {
        (Some(t), _) => Ok(Some(Axis::parse(gain, t)?)),
        (None, Some(v)) => Ok(Some(Axis::single(v))),
        (None, None) => Ok(None),
    }
}

/// The file's gains, to fill an axis that is not swept (read once, before the sweep).
fn file_gains(args: &SweepArgs) -> Result<(f64, f64), CliError> {
    use delaycert::model::topology::{load_with, LoadOptions};
    use delaycert::model::Plant;
    let t = load_with(
        &args.load.file,
        &LoadOptions {
            allow_inconsistent_spacing: args.load.allow_inconsistent_spacing,
        },
    )?;
    match &t.plant {
        Plant::Fleet(f) => Ok((f.eta1, f.eta2)),
        Plant::General(_) => Err(CliError::Usage(format!(
            "sweep varies the controller gains of a fleet, but {} gives a general `system: {{E, F}}` \
             with no gains; sweep a fleet file (ships, graph, controller)",
            args.load.file
        ))),
    }
}

fn request(args: &SweepArgs) -> Result<SweepRequest, CliError> {
    let delay_class: DelayClass = args
        .delay_class
        .parse()
        .map_err(|e| CliError::Usage(format!("--delay-class {e}")))?;
    if args.eta1.is_none() && args.eta2.is_none() && args.pinning.is_none() {
        return Err(CliError::Usage(
            "sweep needs a grid: give --eta1 A:B:N and/or --eta2 C:D:M (and optionally --pinning \
             A:B:K), e.g. --eta1 0.2:2:40 --eta2 0.2:2:40"
                .into(),
        ));
    }
    // Parse the given axes first, so that a bad range is reported before the file is read.
    let given_eta1 = axis(Gain::Eta1, args.eta1.as_deref(), None)?;
    let given_eta2 = axis(Gain::Eta2, args.eta2.as_deref(), None)?;
    let pinning = axis(Gain::Pinning, args.pinning.as_deref(), None)?;
    let (e1, e2) = file_gains(args)?;
    let grid = Grid {
        eta1: given_eta1.unwrap_or(Axis::single(e1)),
        eta2: given_eta2.unwrap_or(Axis::single(e2)),
        pinning,
    };
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    let jobs = args.jobs.unwrap_or_else(rayon::current_num_threads);
    if jobs == 0 {
        return Err(CliError::Usage("--jobs 0: give at least 1".into()));
    }
    if !(1..=16).contains(&args.parallel) {
        return Err(CliError::Usage(format!(
            "--parallel {}: must be between 1 and 16",
            args.parallel
        )));
    }
    let mut base = CertifyRequest::new(args.load.file.clone());
    base.load = args.load.request(&super::args::GainArgs::default())?;
    base.criterion = args.criterion.clone();
    base.delay_class = delay_class;
    base.decompose = args.decompose;
    base.require_delay = args.require_delay;
    base.simulate = false;
    base.sdp = SdpOptions {
        threshold: args.strictness,
        verbose: false,
        max_memory: Some(solve_memory(
            args.max_memory.as_deref(),
            jobs,
            args.parallel,
        )?),
        ..SdpOptions::default()
    };
    base.search = SearchSettings {
        tolerance: args.tolerance,
        max_delay: args.max_delay,
        parallel: args.parallel,
        ..SearchSettings::default()
    };
    for (flag, v) in [
        ("--tolerance", args.tolerance),
        ("--max-delay", args.max_delay),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::Usage(format!(
                "{flag} {v}: must be a positive number of seconds"
            )));
        }
    }
    Ok(SweepRequest {
        base,
        grid,
        shard,
        refine_best: args.best,
        force: args.force,
        confirm_margin: args.confirm_margin,
        jobs: args.jobs,
    })
}

/// The progress display: an indicatif bar on a terminal, plain lines every 5 % with `always`
/// off a terminal, nothing otherwise.
pub struct ProgressView {
    bar: Option<indicatif::ProgressBar>,
    lines: bool,
    last: AtomicUsize,
}

impl ProgressView {
    /// The view for `mode`.
    pub fn new(mode: ProgressMode, what: &str) -> ProgressView {
        let terminal = std::io::stderr().is_terminal();
        let bar = (mode != ProgressMode::Never && terminal).then(|| {
            let b = indicatif::ProgressBar::new(0);
            b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            let style = indicatif::ProgressStyle::with_template(&format!(
                "{what} [{{bar:40}}] {{pos}}/{{len}}  {{elapsed}} elapsed, about {{eta}} left"
            ))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> ");
            b.set_style(style);
            b
        });
        ProgressView {
            bar,
            lines: mode == ProgressMode::Always && !terminal,
            last: AtomicUsize::new(usize::MAX),
        }
    }

    /// Shows `done` of `total`.
    pub fn update(&self, done: usize, total: usize) {
        if let Some(b) = &self.bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
        } else if self.lines && total > 0 {
            let step = done * 20 / total;
            if self.last.swap(step, Ordering::Relaxed) != step {
                note(&format!("sweep: {done}/{total} cells ({}%)", step * 5));
            }
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Runs `delaycert sweep`.
pub fn run(args: &SweepArgs) -> Result<ExitCode, CliError> {
    let request = request(args)?;
    check_outputs(&args.out.files(), &[&args.load.file])?;
    if request.shard.is_some() {
        if args.out.svg.is_some() || args.out.png.is_some() {
            return Err(CliError::Usage(
                "--svg/--png draw the whole grid; a shard holds part of it. Merge the parts and \
                 draw then: delaycert merge part-*.json -o sweep.json --svg map.svg"
                    .into(),
            ));
        }
        if !args.out.must_pass.is_empty() || args.out.format == SweepFormat::Junit {
            return Err(CliError::Usage(
                "--must-pass/--format junit gate the whole grid; a shard holds part of it. Gate the \
                 merged sweep: delaycert merge part-*.json --must-pass ... --format junit"
                    .into(),
            ));
        }
    }
    let gate = Gate::parse(&args.out, &request.grid, &request.base.criterion)?;
    let view = ProgressView::new(args.progress, "sweep");
    let progress = |e: &ProgressEvent| {
        if let ProgressEvent::Fraction { done, total } = e {
            view.update(*done, *total);
        }
    };
    let interrupt = super::interrupt_flag();
    let run = job::sweep(&request, &Registry::builtin(), &progress, interrupt);
    view.finish();
    let run = run?;
    if let Some(why) = &run.stopped {
        note(&format!(
            "error: the sweep stopped early ({why}) after {} of {} cells; nothing was written \
             (a partial map is not a map). Split long sweeps with --shard K/N",
            run.report.cells.len(),
            request.shard.map_or(run.report.grid.cells, |s| run
                .report
                .grid
                .cells
                .div_ceil(s.count as u64))
        ));
        return Ok(ExitCode::from(EXIT_INCONCLUSIVE));
    }
    let jobs = args.jobs.unwrap_or_else(rayon::current_num_threads);
    let timing = format!(
        "{} cells in {:.1} s ({jobs} threads){}",
        run.report.cells.len(),
        run.elapsed.as_secs_f64(),
        if run.refine_elapsed > Duration::ZERO {
            format!(
                ", of which {:.1} s refining the best cell",
                run.refine_elapsed.as_secs_f64()
            )
        } else {
            String::new()
        }
    );
    finish(&run.report, &args.out, &gate, &run.soundness, &timing)
}

/// The cells that must pass (`--must-pass`), resolved against the grid before anything runs.
pub struct Gate {
    specs: Vec<Region>,
}

/// One `--must-pass` region: for each gain, a closed range (a point is a range of one value).
#[derive(Clone, Debug)]
struct Region {
    text: String,
    ranges: [Option<(f64, f64)>; 3],
}

const GAINS: [&str; 3] = ["eta1", "eta2", "pinning"];

impl Gate {
    /// Parses and checks every `--must-pass` against `grid`: each names gains of the grid, each
    /// point is a grid value, each region selects at least one cell.
    pub fn parse(out: &Outputs, grid: &Grid, criterion: &str) -> Result<Gate, CliError> {
        if out.format == SweepFormat::Junit && out.must_pass.is_empty() {
            return Err(CliError::Usage(
                "--format junit gives one test case per cell that must pass: say which with \
                 --must-pass (all, a point eta1=X,eta2=Y, or a region eta1=A:B,eta2=C:D)"
                    .into(),
            ));
        }
        if !out.must_pass.is_empty() && criterion == MARGIN_ONLY {
            return Err(CliError::Usage(format!(
                "--must-pass gates the certified delay, but --criterion {MARGIN_ONLY} certifies \
                 nothing (exact margin only); give a criterion such as eq66"
            )));
        }
        let axes = [Some(&grid.eta1), Some(&grid.eta2), grid.pinning.as_ref()];
        let mut specs = Vec::new();
        for text in &out.must_pass {
            let bad = |why: String| CliError::Usage(format!("--must-pass {text}: {why}"));
            if text.trim() == "all" {
                specs.push(Region {
                    text: text.clone(),
                    ranges: [None; 3],
                });
                continue;
            }
            let mut ranges = [None; 3];
            for part in text.split(',') {
                let (name, value) = part.split_once('=').ok_or_else(|| {
                    bad(format!(
                        "`{part}` is not NAME=VALUE; expected all, eta1=X,eta2=Y or eta1=A:B,eta2=C:D"
                    ))
                })?;
                let name = name.trim();
                let k = GAINS.iter().position(|g| *g == name).ok_or_else(|| {
                    bad(format!(
                        "unknown gain `{name}`; the gains are eta1, eta2 and pinning"
                    ))
                })?;
                let Some(axis) = axes[k] else {
                    return Err(bad(
                        "pinning is not swept (no --pinning A:B:K), so it cannot select cells"
                            .into(),
                    ));
                };
                if ranges[k].is_some() {
                    return Err(bad(format!("{name} is given twice")));
                }
                let num = |s: &str| {
                    s.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| bad(format!("`{s}` is not a number")))
                };
                let range = match value.split_once(':') {
                    Some((a, b)) => {
                        let (a, b) = (num(a)?, num(b)?);
                        if b < a {
                            return Err(bad(format!(
                                "the range {name}={a}:{b} is reversed; write {name}={b}:{a}"
                            )));
                        }
                        (a, b)
                    }
                    None => {
                        let v = num(value)?;
                        let values = axis.values();
                        if !values.iter().any(|g| close(*g, v)) {
                            let mut near: Vec<f64> = values.clone();
                            near.sort_by(|x, y| (x - v).abs().total_cmp(&(y - v).abs()));
                            near.truncate(2);
                            near.sort_by(f64::total_cmp);
                            let near: Vec<String> = near.iter().map(|x| x.to_string()).collect();
                            return Err(bad(format!(
                                "{name} = {v} is not a value of the grid (nearest: {}); give a grid \
                                 value or a range {name}=A:B",
                                near.join(", ")
                            )));
                        }
                        (v, v)
                    }
                };
                ranges[k] = Some(range);
            }
            let region = Region {
                text: text.clone(),
                ranges,
            };
            let cells = grid.cells().unwrap_or(0);
            if !(0..cells).any(|i| region.holds(&grid.gains(i))) {
                return Err(bad("selects no cell of the grid; widen the region".into()));
            }
            specs.push(region);
        }
        Ok(Gate { specs })
    }

    /// True when `--must-pass` was given.
    pub fn active(&self) -> bool {
        !self.specs.is_empty()
    }

    fn selects(&self, c: &Cell) -> bool {
        let g = job::CellGains {
            eta1: c.eta1,
            eta2: c.eta2,
            pinning: c.pinning,
        };
        self.specs.iter().any(|r| r.holds(&g))
    }

    fn describe(&self) -> String {
        self.specs
            .iter()
            .map(|r| r.text.clone())
            .collect::<Vec<_>>()
            .join(" + ")
    }
}

/// Equal up to the rounding of a grid value (a value typed on the command line against one
/// computed as `A + (B - A) i / (N - 1)`).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300)
}

impl Region {
    fn holds(&self, g: &job::CellGains) -> bool {
        let values = [Some(g.eta1), Some(g.eta2), g.pinning];
        self.ranges.iter().zip(values).all(|(r, v)| match (r, v) {
            (None, _) => true,
            (Some((a, b)), Some(v)) => (v >= *a && v <= *b) || close(v, *a) || close(v, *b),
            (Some(_), None) => false,
        })
    }
}

/// A cell's outcome at the gate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    Pass,
    Fail,
    Inconclusive,
}

fn outcome(c: &Cell) -> Outcome {
    match (c.verdict, c.meets_requirement, c.certified_delay) {
        (Some(Verdict::Inconclusive), _, _) => Outcome::Inconclusive,
        (_, Some(met), _) => {
            if met {
                Outcome::Pass
            } else {
                Outcome::Fail
            }
        }
        (_, None, Some(h)) if h > 0.0 => Outcome::Pass,
        _ => Outcome::Fail,
    }
}

/// Writes the files, prints stdout in the chosen format and returns the exit code (shared by
/// `sweep` and `merge`).
pub fn finish(
    report: &SweepReport,
    out: &Outputs,
    gate: &Gate,
    soundness: &[String],
    timing: &str,
) -> Result<ExitCode, CliError> {
    let json = format!(
        "{}\n",
        serde_json::to_string_pretty(report).map_err(|e| CliError::Usage(format!(
            "the gain map could not be serialised ({e}); please report this"
        )))?
    );
    // Draw before writing anything, so that a figure that cannot be drawn writes no file.
    let figure = if out.svg.is_some() || out.png.is_some() {
        let flag = if out.svg.is_some() { "--svg" } else { "--png" };
        let map = GainMap::from_report(report).map_err(|e| plot_error(flag, e))?;
        let (svg, _) = delaycert::plot::gain_map::render(&map).map_err(|e| plot_error(flag, e))?;
        Some(svg)
    } else {
        None
    };
    if let Some(p) = &out.output {
        write_atomically("--output", p, json.as_bytes())?;
    }
    if let Some(p) = &out.csv {
        write_atomically("--csv", p, csv(report).as_bytes())?;
    }
    if let Some(svg) = &figure {
        write_figure(svg, out.svg.as_deref(), out.png.as_deref())?;
    }
    let gated: Vec<(&Cell, Outcome)> = if gate.active() {
        report
            .cells
            .iter()
            .filter(|c| gate.selects(c))
            .map(|c| (c, outcome(c)))
            .collect()
    } else {
        Vec::new()
    };
    match out.format {
        SweepFormat::Json => emit(&json)?,
        SweepFormat::Junit => emit(&junit(report, &gated))?,
        SweepFormat::Text => emit(&text(report, out, gate, &gated, timing))?,
    }
    if !soundness.is_empty() {
        for s in soundness {
            note(&format!(
                "error: SOUNDNESS CHECK FAILED: {s}. This is a bug in delaycert; please report it \
                 with this input."
            ));
        }
        return Ok(ExitCode::from(EXIT_INCONCLUSIVE));
    }
    let code = if gated.iter().any(|(_, o)| *o == Outcome::Fail) {
        EXIT_NO
    } else if gated.iter().any(|(_, o)| *o == Outcome::Inconclusive) {
        EXIT_INCONCLUSIVE
    } else {
        EXIT_OK
    };
    Ok(ExitCode::from(code))
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| v.to_string())
}

fn margin_text(m: MarginValue) -> String {
    match m {
        MarginValue::Finite(t) => t.to_string(),
        MarginValue::Infinite => "inf".into(),
        MarginValue::None => String::new(),
    }
}

/// One line per cell: `index,eta1,eta2,pinning,exact_margin,certified_delay,ratio,
/// meets_requirement,binding,verdict` (empty for null, `inf` for an infinite margin; numbers
/// round-trip).
pub fn csv(r: &SweepReport) -> String {
    let mut s = String::from(
        "index,eta1,eta2,pinning,exact_margin,certified_delay,ratio,meets_requirement,binding,verdict\n",
    );
    for c in &r.cells {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            c.index,
            c.eta1,
            c.eta2,
            opt(c.pinning),
            margin_text(c.exact_margin),
            opt(c.certified_delay),
            opt(c.ratio),
            c.meets_requirement.map_or(String::new(), |b| b.to_string()),
            c.binding.as_deref().map_or(String::new(), csv_text),
            c.verdict.map_or(String::new(), |v| v.to_string()),
        );
    }
    s
}

/// A CSV field: quoted (quotes doubled) when it holds a comma, a quote or a line break.
fn csv_text(t: &str) -> String {
    if t.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", t.replace('"', "\"\""))
    } else {
        t.to_string()
    }
}

fn gains(c_eta1: f64, c_eta2: f64, pinning: Option<f64>, swept: bool) -> String {
    match pinning {
        Some(b) if swept => format!("eta1 = {c_eta1}, eta2 = {c_eta2}, pinning = {b}"),
        _ => format!("eta1 = {c_eta1}, eta2 = {c_eta2}"),
    }
}

/// The character map of one pinning slice: eta2 up, eta1 to the right.
fn char_map(r: &SweepReport, slice: usize) -> Vec<String> {
    let (n1, n2) = (r.grid.eta1.count, r.grid.eta2.count);
    let margin_only = r.settings.criterion == MARGIN_ONLY;
    let mut rows = Vec::new();
    let values = r.grid.eta2.values();
    for j in (0..n2).rev() {
        let mut line = format!("{:>9} |", delaycert::plot::short(values[j], 4));
        for i in 0..n1 {
            let k = slice * n1 * n2 + j * n1 + i;
            let Some(c) = r.cells.get(k) else {
                line.push(' ');
                continue;
            };
            let ch = if margin_only {
                match (c.exact_margin, r.required_delay) {
                    (MarginValue::None, _) => 'x',
                    (MarginValue::Infinite, _) => 'o',
                    (MarginValue::Finite(t), Some(req)) if t >= req => '#',
                    (MarginValue::Finite(_), Some(_)) => '.',
                    (MarginValue::Finite(_), None) => '#',
                }
            } else {
                match (c.verdict, c.meets_requirement, c.certified_delay) {
                    (Some(Verdict::Inconclusive), _, _) => '?',
                    _ if c.exact_margin == MarginValue::None
                        && c.certified_delay.is_none_or(|h| h <= 0.0) =>
                    {
                        'x'
                    }
                    (_, Some(true), _) => '#',
                    (_, _, Some(h)) if h > 0.0 => '+',
                    _ => '.',
                }
            };
            line.push(ch);
        }
        rows.push(line);
    }
    let values = r.grid.eta1.values();
    rows.push(format!("{:>9} +{}", "eta2", "-".repeat(n1)));
    rows.push(format!(
        "{:>11}{} .. {} (eta1)",
        "",
        delaycert::plot::short(values[0], 4),
        delaycert::plot::short(values[n1 - 1], 4)
    ));
    rows
}

fn text(
    r: &SweepReport,
    out: &Outputs,
    gate: &Gate,
    gated: &[(&Cell, Outcome)],
    timing: &str,
) -> String {
    let mut s = String::new();
    let margin_only = r.settings.criterion == MARGIN_ONLY;
    let swept_pinning = r.grid.pinning.is_some();
    let _ = writeln!(s, "delaycert sweep {}  ({})", r.input.path, r.name);
    let pin = match &r.grid.pinning {
        Some(a) => format!(" x pinning {}", a.spec()),
        None => String::new(),
    };
    let _ = writeln!(
        s,
        "  grid         eta1 {} x eta2 {}{pin} = {} cells{}",
        r.grid.eta1.spec(),
        r.grid.eta2.spec(),
        r.grid.cells,
        match r.shard {
            Some(sh) => format!(
                "; this is shard {}/{} ({} cells)",
                sh.index,
                sh.count,
                r.cells.len()
            ),
            None => String::new(),
        }
    );
    if margin_only {
        let _ = writeln!(
            s,
            "  criterion    none: the exact delay margin only{}",
            if r.settings.margin_confirmed {
                ", each confirmed by the rightmost roots"
            } else {
                ""
            }
        );
    } else {
        let _ = writeln!(
            s,
            "  criterion    {} ({} delays), search tolerance {} s, {} solve{} per round in each cell",
            r.settings.criterion,
            r.settings.delay_class,
            r.settings.search.tolerance,
            r.settings.search.parallel,
            if r.settings.search.parallel == 1 { "" } else { "s" }
        );
    }
    match r.required_delay {
        Some(d) => {
            let from = if r.settings.require_delay.is_some() {
                "--require-delay"
            } else {
                "the file"
            };
            let _ = writeln!(s, "  requirement  {d} s (from {from})");
        }
        None => {
            let _ = writeln!(s, "  requirement  none (give --require-delay S)");
        }
    }
    let m = &r.summary;
    if margin_only {
        let _ = writeln!(
            s,
            "  cells        {}: {} stable without delay",
            m.cells, m.stable
        );
    } else {
        let _ = writeln!(
            s,
            "  cells        {}: {} stable without delay, {} certified, {} meet the requirement, {} inconclusive",
            m.cells, m.stable, m.certified, m.meeting_requirement, m.inconclusive
        );
    }
    if let Some(b) = &r.best {
        let cell = r.cells.iter().find(|c| c.index == b.index);
        let detail = match cell {
            Some(c) if !margin_only => format!(
                "certified {} s (exact {}, ratio {})",
                super::certify::down(b.value, 4),
                match c.exact_margin {
                    MarginValue::Finite(t) => format!("{t:.4} s"),
                    MarginValue::Infinite => "inf".into(),
                    MarginValue::None => "not computed".into(),
                },
                c.ratio.map_or("-".into(), |x| format!("{x:.3}"))
            ),
            _ => format!("exact margin {:.4} s", b.value),
        };
        let _ = writeln!(
            s,
            "  best         {}: {detail}",
            gains(b.eta1, b.eta2, b.pinning, swept_pinning)
        );
        if let Some(f) = &b.refined {
            let value = if margin_only {
                f.exact_margin
                    .finite()
                    .map_or("-".into(), |t| format!("exact margin {t:.4} s"))
            } else {
                f.certified_delay.map_or("-".into(), |h| {
                    format!("certified {} s", super::certify::down(h, 4))
                })
            };
            let _ = writeln!(
                s,
                "  refined      {}: {value} ({}, {} cells computed, final step {} grid spacing)",
                gains(f.eta1, f.eta2, f.pinning, swept_pinning),
                f.method,
                f.evaluations,
                f.step
            );
        }
    } else if r.shard.is_none() {
        let _ = writeln!(
            s,
            "  best         none: no cell has a positive {}",
            if margin_only {
                "finite margin"
            } else {
                "certified delay"
            }
        );
    }
    if r.shard.is_none() && r.grid.eta1.count <= 80 && r.grid.eta2.count <= 60 {
        let legend = if margin_only {
            "# exact margin >= required, . below, o infinite, x unstable without delay"
        } else {
            "# meets the requirement, + certified below it, . not certified, ? inconclusive, x unstable"
        };
        let slices = r.grid.pinning.as_ref().map_or(1, |a| a.count);
        let pins = r.grid.pinning.as_ref().map(|a| a.values());
        for k in 0..slices.min(4) {
            let title = match &pins {
                Some(p) => format!("pinning {}: ", p[k]),
                None => String::new(),
            };
            let _ = writeln!(s, "  map          {title}{legend}");
            for line in char_map(r, k) {
                let _ = writeln!(s, "               {line}");
            }
        }
    }
    if gate.active() {
        let failed: Vec<&(&Cell, Outcome)> =
            gated.iter().filter(|(_, o)| *o != Outcome::Pass).collect();
        let req = r
            .required_delay
            .map_or("a certified delay > 0 s".to_string(), |d| {
                format!("the required {d} s")
            });
        if failed.is_empty() {
            let _ = writeln!(
                s,
                "  gate         PASS: all {} cells of {} meet {req}",
                gated.len(),
                gate.describe()
            );
        } else {
            let _ = writeln!(
                s,
                "  gate         FAIL: {} of {} cells of {} do not meet {req}:",
                failed.len(),
                gated.len(),
                gate.describe()
            );
            for (c, o) in failed.iter().take(10) {
                let _ = writeln!(
                    s,
                    "               {}: {}",
                    gains(c.eta1, c.eta2, c.pinning, swept_pinning),
                    match o {
                        Outcome::Inconclusive => "inconclusive".to_string(),
                        _ => format!(
                            "certified {} s",
                            super::certify::down(c.certified_delay.unwrap_or(0.0), 4)
                        ),
                    }
                );
            }
            if failed.len() > 10 {
                let _ = writeln!(
                    s,
                    "               ... and {} more (see --csv)",
                    failed.len() - 10
                );
            }
        }
    }
    let files: Vec<String> = out.files().iter().map(|(_, p)| p.to_string()).collect();
    let _ = writeln!(
        s,
        "  written      {}",
        if files.is_empty() {
            "nothing (pass --output, --csv, --svg or --png)".to_string()
        } else {
            files.join(", ")
        }
    );
    if r.shard.is_some() {
        let _ = writeln!(
            s,
            "  next         merge every shard: delaycert merge PARTS... -o sweep.json"
        );
    }
    let _ = writeln!(s, "  time         {timing}");
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// JUnit XML: one test case per cell that must pass.
fn junit(r: &SweepReport, gated: &[(&Cell, Outcome)]) -> String {
    let name = xml_escape(&r.name);
    let failures = gated.iter().filter(|(_, o)| *o != Outcome::Pass).count();
    let swept_pinning = r.grid.pinning.is_some();
    let what = format!(
        "{}, {} delays",
        r.settings.criterion, r.settings.delay_class
    );
    let goal = r
        .required_delay
        .map_or("certified delay > 0 s".to_string(), |d| {
            format!("certified delay >= {d} s")
        });
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<testsuites name="delaycert" tests="{}" failures="{failures}" errors="0">"#,
        gated.len()
    );
    let _ = writeln!(
        s,
        r#"  <testsuite name="delaycert.sweep.{name}" tests="{}" failures="{failures}" errors="0">"#,
        gated.len()
    );
    for (c, o) in gated {
        let case = format!(
            "{}: {goal} ({what})",
            gains(c.eta1, c.eta2, c.pinning, swept_pinning)
        );
        let _ = writeln!(
            s,
            r#"    <testcase classname="delaycert.sweep.{name}" name="{}">"#,
            xml_escape(&case)
        );
        let _ = writeln!(s, "      <properties>");
        for (k, v) in [
            ("index", c.index.to_string()),
            ("certified_delay", opt(c.certified_delay)),
            ("exact_margin", margin_text(c.exact_margin)),
            ("ratio", opt(c.ratio)),
            (
                "verdict",
                c.verdict.map_or(String::new(), |v| v.to_string()),
            ),
        ] {
            let _ = writeln!(
                s,
                r#"        <property name="{k}" value="{}"/>"#,
                xml_escape(&v)
            );
        }
        let _ = writeln!(s, "      </properties>");
        let h = super::certify::down(c.certified_delay.unwrap_or(0.0), 4);
        match o {
            Outcome::Pass => {}
            Outcome::Inconclusive => {
                let _ = writeln!(
                    s,
                    r#"      <failure type="inconclusive" message="the SDP solver could not decide this cell (certified {h} s so far)"/>"#
                );
            }
            Outcome::Fail => {
                let msg = match r.required_delay {
                    Some(d) => format!("certified delay {h} s is below the required {d} s"),
                    None => "no delay certified".to_string(),
                };
                let _ = writeln!(
                    s,
                    r#"      <failure type="requirement-not-met" message="{}"/>"#,
                    xml_escape(&msg)
                );
            }
        }
        let _ = writeln!(s, "    </testcase>");
    }
    let _ = writeln!(s, "  </testsuite>");
    let _ = writeln!(s, "</testsuites>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_values_match_typed_values() {
        assert!(close(0.1 + 0.2, 0.3));
        assert!(!close(0.3, 0.31));
    }
}
