//! `delaycert certify`: arguments -> [`CertifyRequest`], then the run rendered as text, JSON (the
//! report) or JUnit, and the report written atomically. The job itself is
//! [`delaycert::pipeline::certify`].

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::process::ExitCode;

use super::args::{GainArgs, LoadArgs};
use super::error::{EXIT_INCONCLUSIVE, EXIT_NO, EXIT_OK};
use super::{emit, note, CliError};
use delaycert::criteria::ksection::SearchSettings;
use delaycert::criteria::{DelayClass, Registry, SdpOptions};
use delaycert::model::{Formulation, Plant};
use delaycert::pipeline::certify::CertifyRun;
use delaycert::pipeline::{self, CertifyRequest, ProgressEvent};
use delaycert::report::{Report, Verdict};
use delaycert::spectral::{DelayFreeStability, DelayMargin};

/// What `certify` prints on stdout.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CertifyFormat {
    /// For a person.
    #[default]
    Text,
    /// The report only (diagnostics on stderr).
    Json,
    /// JUnit XML for CI servers: one test case per requirement.
    Junit,
}

/// Arguments of `delaycert certify`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Exit codes: 0 certified (and the requirement met), 1 not certified or requirement \
not met, 2 bad input or usage, 3 numerically inconclusive or a failed soundness check."
)]
pub struct CertifyArgs {
    #[command(flatten)]
    pub load: LoadArgs,
    #[command(flatten)]
    pub gains: GainArgs,
    /// Stability criterion: eq66 (the paper's eq. 66, default), jensen, wirtinger,
    /// bessel-legendre:N (N = 0..8), or best (the ladder of criteria for the delay class, until
    /// 0.9995 of the exact margin or --budget).
    #[arg(long, value_name = "NAME", default_value = "eq66")]
    pub criterion: String,
    /// Time budget of --criterion best, seconds (checked before each SDP solve).
    #[arg(
        long,
        value_name = "S",
        default_value_t = delaycert::pipeline::ladder::DEFAULT_BUDGET,
        allow_negative_numbers = true
    )]
    pub budget: f64,
    /// Delays the certificate must cover: constant (every constant delay in [0, h]), rate:MU
    /// (every tau(t) in [0, h] with tau' <= MU < 1) or any (every time-varying tau(t) in [0, h]).
    #[arg(long, value_name = "CLASS", default_value = "constant")]
    pub delay_class: String,
    /// Required delay in seconds: exit 1 unless the certified delay reaches it (overrides
    /// `delay.required` in the file).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub require_delay: Option<f64>,
    /// Bisection tolerance in seconds (absolute; relative for delays under 1 s).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1e-4,
        allow_negative_numbers = true
    )]
    pub tolerance: f64,
    /// Write the JSON report here (atomically: a temporary file in the same folder, then renamed).
    #[arg(long, value_name = "PATH")]
    pub report: Option<String>,
    /// Output on stdout: text for a person, json (the report only), junit (XML for CI servers).
    #[arg(long, value_enum, default_value_t = CertifyFormat::Text)]
    pub format: CertifyFormat,
    /// Largest delay searched when the exact margin is infinite, seconds.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 100.0,
        allow_negative_numbers = true
    )]
    pub max_delay: f64,
    /// Skip the simulation cross-check.
    #[arg(long)]
    pub no_simulation: bool,
    /// Smallest solver margin t (of the criterion's normalised problem) accepted as a candidate
    /// certificate; every candidate is then proven in exact arithmetic, so this trades solves for
    /// reach, never soundness (default: the criterion's, 1e-9 for eq66).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub strictness: Option<f64>,
    /// SDP solves run at once in each bracketing round (k-section); 1 is plain bisection.
    #[arg(long, value_name = "K", default_value_t = 2)]
    pub parallel: usize,
    /// Stop the search after this many seconds and report the best certificate proven so far
    /// (the verdict says the search stopped). Ctrl-C does the same; a second Ctrl-C aborts.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub time_limit: Option<f64>,
    /// Largest memory one job may use, e.g. 4G, 512M, 2GiB or bytes (default: half the memory
    /// available at start). An SDP estimated beyond it (divided by --parallel) is refused before
    /// it is built, with its size and estimate.
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
    /// How far the system is split before solving: auto (strongly connected components, then
    /// Laplacian modes within components pinned alike: eq. 66's supremum in small SDPs), components
    /// (components only, each whole) or none (one full LMI over the whole closed loop).
    #[arg(long, value_name = "HOW", default_value = "auto")]
    pub decompose: delaycert::structure::DecomposeMode,
    /// Show the SDP solver's log on stderr.
    #[arg(long)]
    pub verbose: bool,
    /// Print one line per SDP solve on stderr (default: only when stderr is a terminal and the
    /// format is text).
    #[arg(long)]
    pub progress: bool,
}

impl CertifyArgs {
    /// The format whose output must stay well-formed even on an error.
    pub fn structured_format(&self) -> Option<CertifyFormat> {
        (self.format != CertifyFormat::Text).then_some(self.format)
    }

    /// `--max-memory`, or the machine's default job limit.
    fn memory_limit(&self) -> Result<u64, CliError> {
        use delaycert::resources::{default_job_limit, parse_size, MachineMemory};
        match &self.max_memory {
            Some(text) => {
                parse_size("--max-memory", text).map_err(|e| CliError::Usage(e.to_string()))
            }
            None => Ok(default_job_limit(MachineMemory::detect().as_ref()).bytes),
        }
    }

    fn request(&self) -> Result<CertifyRequest, CliError> {
        let delay_class: DelayClass = self
            .delay_class
            .parse()
            .map_err(|e| CliError::Usage(format!("--delay-class {e}")))?;
        Ok(CertifyRequest {
            load: self.load.request(&self.gains)?,
            criterion: self.criterion.clone(),
            delay_class,
            sdp: SdpOptions {
                threshold: self.strictness,
                verbose: self.verbose,
                max_memory: Some(self.memory_limit()? / self.parallel.max(1) as u64),
                ..SdpOptions::default()
            },
            search: SearchSettings {
                tolerance: self.tolerance,
                max_delay: self.max_delay,
                parallel: self.parallel,
                ..SearchSettings::default()
            },
            require_delay: self.require_delay,
            simulate: !self.no_simulation,
            time_limit: self.time_limit,
            budget: self.budget,
            decompose: self.decompose,
        })
    }
}

/// Runs `delaycert certify`.
pub fn run(args: &CertifyArgs) -> Result<ExitCode, CliError> {
    let request = args.request()?;
    if let Some(path) = &args.report {
        check_report_path(path, &args.load.file)?;
    }
    let show_progress =
        args.progress || (args.format == CertifyFormat::Text && std::io::stderr().is_terminal());
    let progress = |e: &ProgressEvent| {
        if !show_progress {
            return;
        }
        match e {
            ProgressEvent::Solve {
                count,
                delay,
                outcome,
                ..
            } => note(&format!(
                "  solve {count:>2}: delay {delay:.6} s ... {outcome}"
            )),
            ProgressEvent::Stage(s) => note(&format!("  {s}")),
            ProgressEvent::Fraction { .. } => {}
        }
    };
    let interrupt = super::interrupt_flag();
    let run =
        pipeline::certify::certify_with(&request, &Registry::builtin(), &progress, interrupt)?;
    let report = Report::from_run(&run);
    let json = serde_json::to_string_pretty(&report).map_err(|e| {
        CliError::Usage(format!(
            "the report could not be serialised ({e}); please report this"
        ))
    })?;
    if let pipeline::certify::MarginOutcome::Failed(why) = &run.margin {
        note(&format!(
            "warning: exact delay margin not computed ({why}); the search is bracketed by --max-delay instead"
        ));
    }
    match args.format {
        CertifyFormat::Json => emit(&format!("{json}\n"))?,
        CertifyFormat::Junit => emit(&junit(&run, &report))?,
        CertifyFormat::Text => emit(&text(&run, &report, args.report.as_deref()))?,
    }
    if let Some(path) = &args.report {
        super::output::write_atomically("--report", path, format!("{json}\n").as_bytes())?;
    }
    if !run.soundness.is_empty() {
        for s in &run.soundness {
            note(&format!(
                "error: SOUNDNESS CHECK FAILED: {s}. This is a bug in delaycert; please report it with this input."
            ));
        }
        return Ok(ExitCode::from(EXIT_INCONCLUSIVE));
    }
    Ok(ExitCode::from(match run.verdict {
        Verdict::Certified => EXIT_OK,
        Verdict::Inconclusive => EXIT_INCONCLUSIVE,
        Verdict::NotCertified | Verdict::RequirementNotMet => EXIT_NO,
    }))
}

/// `--report` must not be the input file (it would be overwritten by the report).
fn check_report_path(report: &str, input: &str) -> Result<(), CliError> {
    super::output::check_outputs(&[("--report", report)], &[input])
}

/// `x` rounded down to `digits` decimals: a printed certified delay never overstates the proof.
pub fn down(x: f64, digits: usize) -> String {
    let scale = 10f64.powi(digits as i32);
    let mut v = (x * scale).floor() / scale;
    // floor of a binary product can land one unit above the true value's decimal expansion.
    while v > x {
        v -= 1.0 / scale;
    }
    format!("{v:.digits$}")
}

/// The one-line gate message (also the JUnit failure message): the comparison is exact, and
/// enough digits are printed to show the difference.
fn gate_line(certified: f64, required: f64, met: bool) -> String {
    let mut d = 4;
    // Print enough digits that the rounded-down certified delay and the requirement differ
    // when they are different numbers.
    while d < 15 && certified != required && down(certified, d) == format!("{required:.d$}") {
        d += 1;
    }
    if met {
        format!(
            "PASS: certified delay {} s meets the required {required:.d$} s (spare {} s)",
            down(certified, d),
            down(certified - required, d)
        )
    } else {
        let short = required - certified;
        let pct = 100.0 * short / required;
        let pct = if pct < 0.1 {
            format!("{pct:.1e}%")
        } else {
            format!("{pct:.1}%")
        };
        let short = if short < 1e-3 {
            format!("{short:.3e}")
        } else {
            format!("{short:.4}")
        };
        format!(
            "FAIL: certified delay {} s is below the required {required:.d$} s (short by {short} s, {pct})",
            down(certified, d)
        )
    }
}

fn text(run: &CertifyRun, r: &Report, report_path: Option<&str>) -> String {
    let mut s = String::new();
    let sys = &r.system;
    let _ = writeln!(
        s,
        "delaycert certify {}  ({})",
        r.input.path, run.loaded.topology.name
    );
    let what = if sys.ships > 0 {
        format!("{} ships, ", sys.ships)
    } else {
        "general system, ".into()
    };
    let _ = writeln!(
        s,
        "  system       {what}{} coordinates, N = {} states; E + F {} (spectral abscissa {:.4})",
        sys.formulation.as_str(),
        sys.state_dim,
        match &run.delay_free {
            _ if sys.delay_free_stable => "Hurwitz".to_string(),
            DelayFreeStability::Inconclusive { reason } => format!("stability undecided: {reason}"),
            _ => "NOT Hurwitz".to_string(),
        },
        sys.spectral_abscissa
    );
    if let Plant::Fleet(f) = &run.loaded.topology.plant {
        let uniform = f.pinning.iter().all(|&b| b == f.pinning[0]);
        let pin = if uniform {
            format!("{} (every ship)", f.pinning[0])
        } else {
            let list: Vec<String> = f.pinning.iter().take(12).map(|b| b.to_string()).collect();
            let more = if f.len() > 12 {
                format!(", ... ({} ships)", f.len())
            } else {
                String::new()
            };
            format!("[{}{more}]", list.join(", "))
        };
        let _ = writeln!(
            s,
            "  gains        eta1 = {}, eta2 = {}, pinning {pin}",
            f.eta1, f.eta2
        );
    }
    if let Some(d) = &r.decomposition {
        let binding = match (&d.binding_description, d.blocks > 1) {
            (Some(b), true) => format!(
                "; binding: {b}{}",
                if d.supremum {
                    " (eq. 66's supremum for the fleet: the binding block is invariant)"
                        .replace("eq. 66", &criterion_name(&run.criterion.spec))
                } else {
                    String::new()
                }
            ),
            _ => String::new(),
        };
        let _ = writeln!(s, "  structure    {}{binding}", d.summary);
    }
    let c = &run.certification;
    let proven = c
        .blocks
        .iter()
        .filter_map(|b| b.certificate.as_ref().map(|pc| pc.proof.margin))
        .fold(f64::INFINITY, f64::min);
    if c.complete() {
        let h = down(r.certified_delay, 4);
        let _ = writeln!(
            s,
            "  certified    {h} s  ({} holds for {}; bracket [{}, {:.6}], {}; proven in exact arithmetic, margin {:.3e})",
            criterion_name(&run.criterion.spec),
            run.criterion.coverage.describe(h.parse().unwrap_or(r.certified_delay)),
            down(r.search.lower, 6),
            r.search.upper,
            solves(r.search.solves),
            proven
        );
    } else {
        let _ = writeln!(s, "  certified    none  ({})", solves(r.search.solves));
    }
    if let Some(l) = &run.ladder {
        s.push_str(&ladder_text(l));
    }
    if sys.formulation == Formulation::Paper {
        let _ = writeln!(
            s,
            "               the paper's literal eq. 54 has E + F singular (L 1 = 0: translating the whole formation is an\n               equilibrium), so eq. 66 is infeasible at every delay; certify in reduced coordinates instead."
        );
    }
    match run
        .margin
        .analysis()
        .map(|m| (m.delay_margin, m.crossing_frequency))
    {
        Some((DelayMargin::Finite(t), w)) => {
            let _ = writeln!(
                s,
                "  exact        {t:.4} s  (first crossing at {:.4} rad/s); conservatism certified / exact = {}",
                w.unwrap_or(f64::NAN),
                down(r.conservatism.unwrap_or(0.0), 4)
            );
        }
        Some((DelayMargin::Infinite, _)) => {
            let _ = writeln!(
                s,
                "  exact        stable for every constant delay (no crossing of the imaginary axis)"
            );
        }
        Some((DelayMargin::Unstable, _)) => {
            let _ = writeln!(
                s,
                "  exact        unstable without delay (E + F not Hurwitz): no delay is tolerated"
            );
        }
        None if !sys.delay_free_stable => {
            let _ = writeln!(
                s,
                "  exact        unstable without delay (E + F not Hurwitz): no delay is tolerated"
            );
        }
        None => {
            let _ = writeln!(s, "  exact        not computed");
        }
    }
    for x in &r.crosscheck {
        let root = x
            .rightmost_root_real
            .map_or(String::new(), |v| format!(", rightmost root {v:+.4e} 1/s"));
        let _ = writeln!(
            s,
            "  simulation   {}delay {} s: {} (measured rate {:+.4e} 1/s{root}){}",
            x.model
                .strip_prefix("linear, ")
                .map_or(String::new(), |b| format!("{b}, ")),
            down(x.delay, 4),
            if x.converged { "converges" } else { "diverges" },
            x.decay_rate,
            if x.as_expected == Some(false) {
                "  UNEXPECTED"
            } else {
                ""
            }
        );
    }
    let many = c.blocks.len() > 1;
    let block_tag = |k: usize| {
        if many {
            format!("block {k}: ")
        } else {
            String::new()
        }
    };
    for (k, b) in c.blocks.iter().enumerate() {
        for rej in &b.rejections {
            let _ = writeln!(
                s,
                "  note         {}solver claim at {:.6} s refused by the exact check: {}",
                block_tag(k),
                rej.delay,
                rej.reason
            );
        }
    }
    if let Some(req) = &r.requirement {
        let _ = writeln!(
            s,
            "  requirement  {}",
            gate_line(r.certified_delay, req.delay, req.met)
        );
    }
    for (k, b) in c.blocks.iter().enumerate() {
        let decided_no = b.search.smallest_decided_infeasible();
        for (t, d) in &b.search.inconclusive {
            if *t > decided_no {
                let _ = writeln!(
                    s,
                    "  undecided    {}at {t:.6} s, above {decided_no:.6} s where the criterion was decided infeasible: no effect",
                    block_tag(k)
                );
            } else {
                let _ = writeln!(s, "{}", undecided_line(&block_tag(k), *t, d));
            }
        }
    }
    if let Some(why) = &r.search.stopped {
        let _ = writeln!(
            s,
            "  stopped      the search stopped early ({why}): the certified delay is proven, but a longer search might certify more"
        );
    }
    let _ = writeln!(s, "  verdict      {}", r.verdict);
    let _ = writeln!(
        s,
        "  report       {}",
        report_path.map_or("not written (pass --report PATH)".to_string(), |p| format!(
            "{p} (re-check: delaycert verify {p})"
        ))
    );
    s
}

/// The ladder of `--criterion best`: one line per rung (criterion, certified delay rounded down,
/// ratio to the exact margin, solves, time, how it ended).
fn ladder_text(l: &delaycert::pipeline::ladder::Ladder) -> String {
    let mut s = String::new();
    let target = match l.exact {
        Some(_) => format!("target {} x exact", l.target_ratio),
        None => "no finite exact margin, no target".into(),
    };
    let _ = writeln!(
        s,
        "  ladder       best for {} delays: {target}, budget {} s",
        l.class, l.budget
    );
    let _ = writeln!(
        s,
        "               {:<20} {:>12} {:>8} {:>7} {:>8}",
        "criterion", "certified", "ratio", "solves", "time"
    );
    for (i, rung) in l.rungs.iter().enumerate() {
        let (certified, ratio) = if rung.certified > 0.0 {
            (
                format!("{} s", down(rung.certified, 4)),
                l.ratio(rung).map_or("-".to_string(), |r| down(r, 4)),
            )
        } else {
            ("-  ".to_string(), "-".to_string())
        };
        let mut end = rung.end.as_str().to_string();
        if rung.certified <= 0.0 && rung.floor > 0.0 && rung.solves > 0 {
            end = format!("{end}: nothing proven above {} s", down(rung.floor, 4));
        }
        let kept = if l.best == Some(i) { "  (kept)" } else { "" };
        let _ = writeln!(
            s,
            "               {:<20} {:>12} {:>8} {:>7} {:>6.2} s  {end}{kept}",
            rung.spec, certified, ratio, rung.solves, rung.seconds,
        );
    }
    if let Some(o) = l.others {
        let kept = l
            .best
            .map_or("the strongest rung", |i| l.rungs[i].spec.as_str());
        let _ = writeln!(
            s,
            "               the other {} blocks with {kept}: {}, {:.2} s",
            o.blocks,
            solves(o.solves),
            o.seconds
        );
    }
    let _ = writeln!(
        s,
        "               in all: {}, {:.2} s",
        solves(l.solves()),
        l.seconds
    );
    s
}

/// `eq66` -> `eq. 66` in prose.
/// "1 solve", "25 solves".
fn solves(n: usize) -> String {
    if n == 1 {
        "1 solve".into()
    } else {
        format!("{n} solves")
    }
}

fn criterion_name(spec: &str) -> String {
    match spec {
        "eq66" => "eq. 66".into(),
        other => other.into(),
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// One JUnit test case: its name, its properties, and its failure (kind, message) if any.
struct Case {
    name: String,
    properties: Vec<(&'static str, String)>,
    failure: Option<(&'static str, String)>,
}

/// JUnit XML: one test case per requirement (plus one for the soundness cross-checks), named
/// after the criterion and the delay class, with the numbers as properties.
fn junit(run: &CertifyRun, r: &Report) -> String {
    let name = xml_escape(&run.loaded.topology.name);
    let secs = r.timing_ms.certify / 1e3;
    let what = match run.ladder {
        Some(_) => format!("best: {}, {} delays", r.criterion, r.delay_class),
        None => format!("{}, {} delays", r.criterion, r.delay_class),
    };
    let properties = vec![
        ("certified_delay", r.certified_delay.to_string()),
        (
            "exact_margin",
            match r.exact.delay_margin {
                delaycert::report::MarginValue::Finite(t) => t.to_string(),
                delaycert::report::MarginValue::Infinite => "inf".into(),
                delaycert::report::MarginValue::None => "none".into(),
            },
        ),
        ("criterion", r.criterion.clone()),
        ("delay_class", r.delay_class.to_string()),
        ("verdict", r.verdict.to_string()),
    ];
    let mut cases = Vec::new();
    let undecided = run.relevant_undecided();
    let main = match (&r.requirement, r.verdict) {
        (_, Verdict::Inconclusive) => Case {
            name: format!("certified delay ({what})"),
            properties: properties.clone(),
            failure: Some((
                "inconclusive",
                format!(
                    "the SDP solver could not decide {}",
                    undecided
                        .iter()
                        .map(|(k, t, d)| format!("block {k} at {t} s: {d}"))
                        .collect::<Vec<_>>()
                        .join("; ")
                ),
            )),
        },
        (Some(req), _) => Case {
            name: format!("certified delay >= {} s ({what})", req.delay),
            properties: properties.clone(),
            failure: (!req.met).then(|| {
                (
                    "requirement-not-met",
                    gate_line(r.certified_delay, req.delay, req.met),
                )
            }),
        },
        (None, _) => Case {
            name: format!("certified delay > 0 s ({what})"),
            properties: properties.clone(),
            failure: (r.certified_delay <= 0.0)
                .then(|| ("not-certified", "no delay certified".to_string())),
        },
    };
    cases.push(main);
    if !run.soundness.is_empty() {
        cases.push(Case {
            name: "soundness cross-checks".into(),
            properties: Vec::new(),
            failure: Some(("soundness", run.soundness.join("; "))),
        });
    }
    suite(&name, secs, &cases, None)
}

/// A JUnit document for `cases` (or one `<error>` case when `error` is given).
fn suite(name: &str, secs: f64, cases: &[Case], error: Option<&str>) -> String {
    let mut s = String::new();
    let failures = cases.iter().filter(|c| c.failure.is_some()).count();
    let errors = usize::from(error.is_some());
    let tests = cases.len() + errors;
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<testsuites name="delaycert" tests="{tests}" failures="{failures}" errors="{errors}">"#
    );
    let _ = writeln!(
        s,
        r#"  <testsuite name="delaycert.certify.{name}" tests="{tests}" failures="{failures}" errors="{errors}" time="{secs:.3}">"#
    );
    for c in cases {
        let _ = writeln!(
            s,
            r#"    <testcase classname="delaycert.{name}" name="{}" time="{secs:.3}">"#,
            xml_escape(&c.name)
        );
        if !c.properties.is_empty() {
            let _ = writeln!(s, "      <properties>");
            for (k, v) in &c.properties {
                let _ = writeln!(
                    s,
                    r#"        <property name="{k}" value="{}"/>"#,
                    xml_escape(v)
                );
            }
            let _ = writeln!(s, "      </properties>");
        }
        if let Some((kind, msg)) = &c.failure {
            let _ = writeln!(
                s,
                r#"      <failure type="{kind}" message="{}"/>"#,
                xml_escape(msg)
            );
        }
        let _ = writeln!(s, "    </testcase>");
    }
    if let Some(msg) = error {
        let _ = writeln!(
            s,
            r#"    <testcase classname="delaycert.{name}" name="certify" time="0.000">"#
        );
        let _ = writeln!(
            s,
            r#"      <error type="bad-input" message="{}"/>"#,
            xml_escape(msg)
        );
        let _ = writeln!(s, "    </testcase>");
    }
    let _ = writeln!(s, "  </testsuite>");
    let _ = writeln!(s, "</testsuites>");
    s
}

/// What stdout carries when `certify --format junit|json` ends with an error: a well-formed
/// JUnit document with one `<error>` test case, or `{"error": ...}`.
pub fn error_output(format: CertifyFormat, message: &str) -> String {
    match format {
        CertifyFormat::Junit => suite("input", 0.0, &[], Some(message)),
        CertifyFormat::Json | CertifyFormat::Text => {
            let v = serde_json::json!({ "error": message });
            format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
        }
    }
}

/// The line of a probe the solver could not decide below the smallest delay decided
/// infeasible: `tag` names the block (or is empty), `t` is the probe's delay and `detail` the
/// criterion's words.
fn undecided_line(tag: &str, t: f64, detail: &str) -> String {
    format!(
        "  undecided    {tag}the solver could not decide at {} s (treated as not certified): {detail}",
        delaycert::format::short(t)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undecided_probe_line_says_the_delay_once_in_short_form() {
        // Regression: the line read "the solver could not decide at 0.000005 s (treated as not
        // certified): at delay 0.000004802783406988554: Bessel-Legendre order 8 at h =
        // 0.000004802783406988554: solver stopped ...": the delay three times, twice in 19 digits.
        let t = 0.000004802783406988554;
        let sys = delaycert::model::DelaySystem {
            e: faer::mat![[-2.0, 0.0], [0.0, -0.9]],
            f: faer::mat![[-1.0, 0.0], [-1.0, -1.0]],
            formulation: Formulation::General,
        };
        let settings = delaycert::criteria::settings::LmiSettings {
            max_iter: 1,
            ..delaycert::criteria::settings::LmiSettings::lkf()
        };
        let bl = delaycert::criteria::bessel_legendre::BesselLegendre::new(
            8,
            delaycert::criteria::bessel_legendre::Family::Hierarchy,
            settings,
        );
        let probe = delaycert::criteria::proven_search::probe(&sys, &bl, t);
        let delaycert::criteria::ksection::ProbeResult::Inconclusive { detail } = &probe.result
        else {
            panic!("one solver iteration cannot decide: {:?}", probe.result);
        };
        let line = undecided_line("block 5: ", t, detail);
        assert!(
            line.starts_with("  undecided    block 5: the solver could not decide at 4.803e-6 s (treated as not certified): Bessel-Legendre order 8"),
            "{line}"
        );
        assert_eq!(line.matches("4.80").count(), 1, "{line}");
        assert!(!line.contains("0.000004802783406988554"), "{line}");
        assert!(line.contains("solver"), "{line}");
    }

    #[test]
    fn printed_delays_are_rounded_down() {
        assert_eq!(down(1.7698538, 4), "1.7698");
        assert_eq!(down(1.76989, 4), "1.7698");
        assert_eq!(down(0.99999, 4), "0.9999");
        assert_eq!(down(2.0, 4), "2.0000");
    }

    #[test]
    fn gate_line_shows_the_difference_when_rounding_would_hide_it() {
        // Regression: certified 1.7698538 s against a required 1.7699 s printed
        // "FAIL: certified delay 1.7699 s is below the required 1.7699 s".
        let line = gate_line(1.7698538, 1.7699, false);
        assert!(
            line.starts_with("FAIL: certified delay 1.7698 s is below the required 1.7699 s"),
            "{line}"
        );
        // Equal at four decimals once rounded down: more digits until the difference shows.
        let close = gate_line(1.76992, 1.76994, false);
        assert!(
            close.starts_with("FAIL: certified delay 1.76992 s is below the required 1.76994 s"),
            "{close}"
        );
        let pass = gate_line(1.7698538, 1.7698, true);
        assert!(
            pass.starts_with("PASS: certified delay 1.76985 s meets the required 1.76980 s"),
            "{pass}"
        );
        assert!(gate_line(1.2, 1.2, true).starts_with("PASS: certified delay 1.2000 s"));
    }
}
