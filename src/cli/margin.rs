//! `delaycert margin`: the exact delay margin of the closed loop (or of a general delay system),
//! every imaginary-axis crossing up to `--max-delay` with its direction, the stability
//! intervals of the delay, and with `--at S` the rightmost characteristic roots at that delay.
//! The numbers come from [`delaycert::spectral`]; this file only parses flags and prints.

use std::fmt::Write as _;
use std::process::ExitCode;

use serde::Serialize;

use super::CliError;
use delaycert::model::topology::{load_with, LoadOptions};
use delaycert::model::{Formulation, Plant};
use delaycert::spectral::{
    self, ConfirmedBy, DelayMargin, MarginAnalysis, MarginSettings, SpectralError,
};

/// Crossings listed one per line in text output.
const CROSSING_ROWS: usize = 60;

/// What `margin` prints on stdout.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MarginFormat {
    /// For a person.
    #[default]
    Text,
    /// Only JSON on stdout; diagnostics on stderr.
    Json,
}

/// Which closed-loop coordinates to analyse.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MarginFormulation {
    /// Disagreement coordinates (the translation root s = 0 removed): what is certified.
    #[default]
    Reduced,
    /// The paper's literal eq. 54 (E + F singular: s = 0 is a root at every delay).
    Paper,
}

/// Arguments of `delaycert margin`.
#[derive(clap::Args, Debug)]
pub struct MarginArgs {
    /// Input file.
    pub file: String,
    /// Also compute the rightmost characteristic roots at this delay (seconds).
    #[arg(long, value_name = "S")]
    pub at: Option<f64>,
    /// How many rightmost roots to show with --at.
    #[arg(long, value_name = "N", default_value_t = 6)]
    pub roots: usize,
    /// Horizon (seconds) for the list of crossings and the stability intervals.
    #[arg(long, value_name = "S", default_value_t = 20.0)]
    pub max_delay: f64,
    /// Output format (json: only JSON on stdout).
    #[arg(long, value_enum, default_value_t = MarginFormat::Text)]
    pub format: MarginFormat,
    /// Closed-loop coordinates.
    #[arg(long, value_enum, default_value_t = MarginFormulation::Reduced)]
    pub formulation: MarginFormulation,
    /// Accept a `formation.spacing` that no positions reproduce (least-squares positions are used).
    #[arg(long)]
    pub allow_inconsistent_spacing: bool,
    /// Draw the stability chart (rightmost roots against the delay up to --max-delay) as SVG here.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<String>,
    /// Draw the stability chart as PNG here.
    #[arg(long, value_name = "FILE")]
    pub png: Option<String>,
    /// Delays sampled by the chart (plus every crossing).
    #[arg(long, value_name = "N", default_value_t = 41)]
    pub chart_points: usize,
}

/// A spectral error as the command's error: bad arguments are usage errors (exit 2), the rest
/// numerically inconclusive (exit 3); the message names the file.
fn spectral_err(file: &str) -> impl Fn(SpectralError) -> CliError + '_ {
    move |e| match e {
        SpectralError::InvalidArgument(m) => CliError::Usage(format!("{file}: {m}")),
        other => CliError::Spectral(SpectralError::Context {
            file: file.to_string(),
            source: Box::new(other),
        }),
    }
}

/// Runs `delaycert margin`.
pub fn run(args: &MarginArgs) -> Result<ExitCode, CliError> {
    if !(args.max_delay.is_finite() && args.max_delay > 0.0) {
        return Err(CliError::Usage(format!(
            "--max-delay {}: must be a positive number of seconds",
            args.max_delay
        )));
    }
    if let Some(at) = args.at {
        if !(at.is_finite() && at >= 0.0) {
            return Err(CliError::Usage(format!(
                "--at {at}: must be a delay in seconds, >= 0"
            )));
        }
    }
    let options = LoadOptions {
        allow_inconsistent_spacing: args.allow_inconsistent_spacing,
    };
    let topology = load_with(&args.file, &options)?;
    let formulation = match args.formulation {
        MarginFormulation::Reduced => Formulation::Reduced,
        MarginFormulation::Paper => Formulation::Paper,
    };
    let settings = MarginSettings {
        max_delay: args.max_delay,
        ..MarginSettings::default()
    };
    // A fleet's dense E and F are formed only for --at or a chart (the margin needs only the blocks).
    let chart = args.svg.is_some() || args.png.is_some();
    let sys = match (&topology.plant, args.at) {
        (Plant::Fleet(_), None) if !chart => None,
        _ => Some(topology.system(formulation)?),
    };
    let analysis = match (&topology.plant, &sys) {
        (Plant::Fleet(fleet), None) => spectral::fleet_margin(fleet, formulation, &settings),
        (plant, Some(sys)) => spectral::exact_margin(plant, sys, &settings),
        (plant @ Plant::General(own), None) => spectral::exact_margin(plant, own, &settings),
    }
    .map_err(spectral_err(&args.file))?;
    if args.svg.is_some() || args.png.is_some() {
        let title = format!("{}: stability against the delay", topology.name);
        let Some(sys) = &sys else {
            return Err(CliError::Usage("the stability chart needs E and F".into()));
        };
        super::plots::stability_chart(
            &title,
            sys,
            &analysis,
            args.chart_points,
            &args.file,
            args.svg.as_deref(),
            args.png.as_deref(),
        )?;
    }
    let roots = match (args.at, &sys) {
        (Some(at), Some(sys)) => Some((
            at,
            spectral::rightmost_roots(sys, at, args.roots).map_err(spectral_err(&args.file))?,
        )),
        _ => None,
    };
    let shown_formulation = match &topology.plant {
        Plant::Fleet(_) => formulation.as_str(),
        Plant::General(_) => Formulation::General.as_str(),
    };
    match args.format {
        MarginFormat::Json => {
            let v = MarginJson {
                name: &topology.name,
                formulation: shown_formulation,
                state_dim: analysis.states,
                analysis: &analysis,
                at: roots.as_ref().map(|(at, _)| *at),
                rightmost_roots: roots
                    .as_ref()
                    .map(|(_, r)| r.iter().map(|z| [z.re, z.im]).collect()),
            };
            let text = serde_json::to_string_pretty(&v).map_err(|e| {
                CliError::Usage(format!(
                    "the margin of {} cannot be written as JSON: {e}",
                    args.file
                ))
            })?;
            outln!("{text}");
        }
        _ => out!(
            "{}",
            text(
                &topology.name,
                &args.file,
                shown_formulation,
                analysis.states,
                &analysis,
                roots.as_ref()
            )
        ),
    }
    Ok(ExitCode::from(super::error::EXIT_OK))
}

/// The JSON printed by `margin --format json`: the docs/formats.md `margin` object plus what was
/// analysed and, with `--at`, the rightmost roots.
#[derive(Serialize)]
struct MarginJson<'a> {
    name: &'a str,
    formulation: &'static str,
    state_dim: usize,
    #[serde(flatten)]
    analysis: &'a MarginAnalysis,
    #[serde(skip_serializing_if = "Option::is_none")]
    at: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rightmost_roots: Option<Vec<[f64; 2]>>,
}

/// A delay or frequency with 10 decimals in the usual range, else with an exponent (a margin of
/// 2.4e300 s is not printed as 300 digits).
fn num(x: f64) -> String {
    if x == 0.0 || (1e-4..1e7).contains(&x.abs()) {
        format!("{x:.10}")
    } else {
        format!("{x:.10e}")
    }
}

fn text(
    name: &str,
    path: &str,
    formulation: &str,
    dim: usize,
    a: &MarginAnalysis,
    roots: Option<&(f64, Vec<num_complex::Complex64>)>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{name} ({path}): {formulation} formulation, {dim} states, {} method ({})",
        a.method.as_str(),
        a.method_reason
    );
    let _ = writeln!(
        s,
        "delay-free (tau = 0): {} by {} (spectral abscissa of E + F: {:.6e})",
        if a.delay_free_stable {
            "stable"
        } else {
            "NOT stable"
        },
        a.delay_free_stability.detail(),
        a.spectral_abscissa
    );
    match a.delay_margin {
        DelayMargin::Finite(t) => {
            let _ = writeln!(
                s,
                "exact delay margin: {} s (roots +-j{} rad/s reach the imaginary axis)",
                num(t),
                num(a.crossing_frequency.unwrap_or(f64::NAN))
            );
            if let Some(b) = &a.limiting_block {
                let _ = writeln!(s, "set by {b}");
            }
            if let Some(c) = &a.confirmation {
                let by = match c.by {
                    ConfirmedBy::RightmostRoots => "the rightmost roots",
                    ConfirmedBy::CrossingRoot => "the crossing root",
                };
                let _ = writeln!(
                    s,
                    "confirmed by {by}: real part {:.3e} just below, {:.3e} just above the margin",
                    c.abscissa_below, c.abscissa_above
                );
            }
        }
        DelayMargin::Infinite => {
            let _ = writeln!(s, "exact delay margin: infinite (no root ever reaches the imaginary axis: stable for every constant delay)");
        }
        DelayMargin::Unstable => {
            let _ = writeln!(s, "exact delay margin: none (unstable without delay)");
        }
    }
    if a.crossings.is_empty() {
        let _ = writeln!(s, "crossings up to {} s: none", a.max_delay);
    } else {
        let _ = writeln!(s, "crossings up to {} s:", a.max_delay);
        for c in a.crossings.iter().take(CROSSING_ROWS) {
            let mult = if c.multiplicity > 1 {
                format!("  (x{} root pairs)", c.multiplicity)
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                "  tau = {} s   omega = {} rad/s   {}{mult}",
                num(c.delay),
                num(c.frequency),
                c.direction.as_str()
            );
        }
        if a.crossings.len() > CROSSING_ROWS {
            let _ = writeln!(
                s,
                "  ... {} more crossings (use --format json for all)",
                a.crossings.len() - CROSSING_ROWS
            );
        }
    }
    if a.stability_intervals.is_empty() {
        let _ = writeln!(s, "stable for no delay in [0, {}] s", a.max_delay);
    } else {
        let parts: Vec<String> = a
            .stability_intervals
            .iter()
            .map(|&(lo, hi)| {
                let open_lo = if lo == 0.0 { "[" } else { "(" };
                let close = if hi >= a.max_delay && !a.crossings.iter().any(|c| c.delay == hi) {
                    "]"
                } else {
                    ")"
                };
                format!("{open_lo}{}, {}{close}", num(lo), num(hi))
            })
            .collect();
        let _ = writeln!(
            s,
            "stable for tau in {} (horizon {} s)",
            parts.join(" U "),
            a.max_delay
        );
    }
    for n in &a.notes {
        let _ = writeln!(s, "note: {n}");
    }
    if let Some((at, r)) = roots {
        let _ = writeln!(s, "rightmost characteristic roots at tau = {at} s:");
        for z in r {
            let _ = writeln!(s, "  {:+.10} {:+.10} j", z.re, z.im);
        }
    }
    s
}
