//! `delaycert simulate FILE --delay S`: integrates the closed-loop formation of a topology file
//! under delay (the `scenario` section, or defaults) and prints the formation error,
//! convergence time and measured decay rate; `--csv` and `--svg` write the time series and plots.
//!
//! Exit code: 0 when the formation converges (verdict `converged`, `settled` or `decaying`), 1
//! when it diverges (a valid "no"), 2 for bad input, 3 when the run is inconclusive (see
//! `delaycert::simulate::verdict`). A general `system: {E, F}` file is simulated as the delay
//! system itself (decay rate of `|w(t)|`).

use std::process::ExitCode;

use super::error::{EXIT_INCONCLUSIVE, EXIT_NO, EXIT_OK};
use super::CliError;
use delaycert::format::short;
use delaycert::model::scenario::{DelayProfileSpec, ModelKind, PROFILE_SYNTAX};
use delaycert::model::topology::{load_with, LoadOptions};
use delaycert::model::Plant;
use delaycert::simulate::Verdict;
use delaycert::simulate::{self, SimOutcome, SimSettings, Spacing, SystemRunOptions};

/// What `simulate` prints on stdout.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SimulateFormat {
    /// For a person.
    #[default]
    Text,
    /// Only JSON on stdout; diagnostics on stderr.
    Json,
}

/// Fleet model on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelArg {
    /// Double integrator per axis: exactly the certified system.
    Linear,
    /// Unicycle with speed and heading responses (paper eqs. 30, 33, 48-51).
    Ship,
}

/// Arguments of `delaycert simulate`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Delay profiles (--delay-profile): constant (the --delay value on every link); \
fixed:S; uniform:A:B:T (one random delay in [A, B], redrawn every T s; the paper's Case II is \
uniform:0.7:1.2:1); sine:MEAN:AMP:PERIOD; per-link:A:B (each link its own constant delay in [A, B]) \
or per-link:A:B:T (each link redrawn every T s); loss:P[:T] (packets every T s, default 0.1, after \
the --delay value, each lost with probability P, last packet held); sawtooth:H:PERIOD \
(tau(t) = H frac(t / PERIOD), from 0 to H in every period; H = PERIOD is sampling, tau = t - t_k); \
switching:LO:HI:DWELL[:SEED] (one delay for all links, redrawn uniformly in [LO, HI] every DWELL \
s, from its own SEED, default --seed). Random profiles use --seed.\n\
Step: at most --step (default 0.05 s), the fastest time scale of the closed loop and the shortest \
delay. Horizon: --duration, else the file's, else 200 s, extended until the verdict is decided \
(within the work cap). Runs beyond the work cap (6e7 units of steps x (states + links), stated in \
integration steps) or beyond 5e5 recorded ship-samples (--csv, --svg) are refused \
with the count, the cap and what fits.\n\
Verdicts: converged (error below --threshold at the end, and decaying), settled (the relative \
motion stopped with a permanent error: inconsistent spacings), decaying (stable, still above the \
threshold at the end), diverging (the error grows exponentially), inconclusive (the integration \
is not resolved, or the run cannot tell a slow divergence from a transient).\n\
Exit codes: 0 converged, settled or decaying (the formation converges), 1 diverging, 2 bad input \
or usage, 3 inconclusive."
)]
pub struct SimulateArgs {
    /// Input file.
    pub file: String,
    /// Constant communication delay, s (the nominal delay of the `constant` and `loss` profiles).
    #[arg(long, value_name = "S")]
    pub delay: Option<f64>,
    /// Fleet model (default: the scenario's, else linear).
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// Delay profile (see below; default: the scenario's, else constant).
    #[arg(long, value_name = "SPEC")]
    pub delay_profile: Option<String>,
    /// Seed of the random delay profiles (default: the scenario's, else 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Simulated time, s (default: the scenario's, else 200 s extended until the verdict is
    /// decided).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Largest integration step, s (default: the scenario's, else 0.05; the run may take a
    /// shorter one, never longer than the shortest delay).
    #[arg(long, value_name = "S")]
    pub step: Option<f64>,
    /// Formation error below which the fleet counts as converged, m (default 0.1).
    #[arg(long, value_name = "M")]
    pub threshold: Option<f64>,
    /// Write the sampled time series as CSV.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<String>,
    /// Write trajectory and error plots as SVG.
    #[arg(long, value_name = "PATH")]
    pub svg: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = SimulateFormat::Text)]
    pub format: SimulateFormat,
    /// Accept an inconsistent `formation.spacing`; the controller then acts on the printed
    /// spacings, and the fleet settles with a permanent formation error.
    #[arg(long)]
    pub allow_inconsistent_spacing: bool,
}

/// The raw `formation.spacing` of the file, if any (eq. 47's `d_ij` as printed).
fn raw_spacing(path: &str) -> Result<Option<Spacing>, CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Io {
        path: path.into(),
        source,
    })?;
    let v: serde_json::Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(_) => return Ok(None), // the loader already accepted it; nothing more to read
    };
    let Some(sp) = v.get("formation").and_then(|f| f.get("spacing")) else {
        return Ok(None);
    };
    let rows = |k: &str| -> Option<Vec<Vec<f64>>> {
        sp.get(k)?
            .as_array()?
            .iter()
            .map(|r| r.as_array()?.iter().map(|x| x.as_f64()).collect())
            .collect()
    };
    Ok(match (rows("x"), rows("y")) {
        (Some(x), Some(y)) => Some(Spacing { x, y }),
        _ => None,
    })
}

fn exit_code(v: Verdict) -> ExitCode {
    ExitCode::from(match v {
        Verdict::Converged | Verdict::Settled | Verdict::Decaying => EXIT_OK,
        Verdict::Diverging => EXIT_NO,
        Verdict::Inconclusive => EXIT_INCONCLUSIVE,
    })
}

fn text_summary(path: &str, o: &SimOutcome) -> String {
    let mut s = String::new();
    let opt = |v: Option<f64>| {
        v.map_or("not within the run".to_string(), |t| {
            format!("{} s", short(t))
        })
    };
    s.push_str(&format!(
        "{path}: {} model, delay {} s ({}), seed {}, {} s simulated, step {} s ({})\n",
        o.model,
        short(o.delay),
        o.profile,
        o.seed,
        short(o.duration),
        short(o.step),
        o.step_bound
    ));
    let errors = format!(
        "formation error {} m -> {} m (max {} m)",
        short(o.initial_error),
        short(o.final_error),
        short(o.max_error)
    );
    let headline = match o.verdict {
        Verdict::Converged => format!(
            "CONVERGED: {errors}, below {} m from {} on",
            short(o.threshold),
            opt(o.convergence_time)
        ),
        Verdict::Settled => format!("SETTLED with a permanent error: {errors}"),
        Verdict::Decaying => format!(
            "DECAYING (stable, not yet below {} m after {} s{}): {errors}",
            short(o.threshold),
            short(o.duration),
            o.predicted_convergence_time
                .map_or(String::new(), |t| format!(
                    "; expected below it at about {} s",
                    short(t)
                ))
        ),
        Verdict::Diverging => format!("DIVERGING: {errors}"),
        Verdict::Inconclusive => format!("INCONCLUSIVE: {errors}"),
    };
    s.push_str(&format!("  {headline}\n  why: {}\n", o.reason));
    if let Some(r) = &o.rightmost_root {
        s.push_str(&format!(
            "  rightmost characteristic root {} {} {}i 1/s (multiplicity {})\n",
            short(r.re),
            if r.im < 0.0 { "-" } else { "+" },
            short(r.im.abs()),
            r.multiplicity
        ));
    }
    s.push_str(&format!(
        "  convergence time (error < {} m for good): {}; settling time (within 5% of final): {}\n",
        short(o.threshold),
        opt(o.convergence_time),
        opt(o.settling_time)
    ));
    s.push_str(&format!(
        "  decay rate of the error envelope {} 1/s (+- {}); of the velocity disagreement {} 1/s\n",
        short(o.decay_rate),
        short(o.rate_stderr),
        short(o.velocity_decay_rate)
    ));
    s.push_str(&format!(
        "  final velocity disagreement {} m/s, heading disagreement {} rad, lowest speed {} m/s\n",
        short(o.velocity_disagreement),
        short(o.heading_disagreement),
        short(o.min_speed)
    ));
    for n in &o.notes {
        s.push_str(&format!("  note: {n}\n"));
    }
    s.push_str("  ship        final error (m)   max error (m)\n");
    for sh in &o.ships {
        s.push_str(&format!(
            "  {:<10}  {:>15.4}  {:>14.4}\n",
            sh.name, sh.final_error, sh.max_error
        ));
    }
    s
}

/// Runs `delaycert simulate`.
pub fn run(args: &SimulateArgs) -> Result<ExitCode, CliError> {
    let outputs: Vec<super::output::Output> = [("--csv", &args.csv), ("--svg", &args.svg)]
        .into_iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
        .collect();
    super::output::check_outputs(&outputs, &[&args.file])?;
    let topo = load_with(
        &args.file,
        &LoadOptions {
            allow_inconsistent_spacing: args.allow_inconsistent_spacing,
        },
    )?;
    let profile: Option<DelayProfileSpec> = match &args.delay_profile {
        Some(p) => Some(
            p.parse()
                .map_err(|e: String| CliError::Usage(format!("--delay-profile: {e}")))?,
        ),
        None => None,
    };
    if let Some(d) = args.delay {
        if !(d.is_finite() && d >= 0.0) {
            return Err(CliError::Usage(format!(
                "--delay must be a number of seconds >= 0, got {d}"
            )));
        }
    }
    let fleet = match &topo.plant {
        Plant::Fleet(f) => f,
        Plant::General(sys) => {
            let Some(tau) = args.delay else {
                return Err(CliError::Usage(format!(
                    "{}: a general system needs --delay S",
                    args.file
                )));
            };
            let run = simulate::simulate_system(
                sys,
                tau,
                &SystemRunOptions {
                    duration: args.duration,
                    step: args.step,
                    ..Default::default()
                },
            )
            .map_err(|e| e.in_file(&args.file))?;
            match args.format {
                SimulateFormat::Json => outln!("{}", serde_json::to_string_pretty(&run).expect("serialisable")),
                _ => outln!(
                    "{}: general system, delay {} s, {} s simulated, step {} s: {} (decay rate of |w| {} 1/s +- {})",
                    args.file,
                    short(tau),
                    short(run.duration),
                    short(run.step),
                    run.verdict.as_str().to_uppercase(),
                    short(run.decay_rate),
                    short(run.rate_stderr)
                ),
            }
            return Ok(exit_code(run.verdict));
        }
    };
    let scenario = &topo.scenario;
    let effective = profile
        .clone()
        .or_else(|| scenario.delay_profile.clone())
        .unwrap_or(DelayProfileSpec::Constant);
    let needs_nominal = effective.uses_nominal()
        || scenario
            .link_delays
            .iter()
            .any(|l| l.profile.uses_nominal());
    let delay = match args.delay {
        Some(d) => d,
        None if !needs_nominal => 0.0,
        None => {
            return Err(CliError::Usage(format!(
                "give the delay with --delay S (profile `{effective}` uses it), or a profile with its own delays: {PROFILE_SYNTAX}"
            )))
        }
    };
    let spacing = raw_spacing(&args.file)?;
    if spacing.is_some() && args.format != SimulateFormat::Json {
        eprintln!("note: the controller uses the file's formation.spacing as printed (eq. 47's d_ij); errors are measured against the least-squares formation");
    }
    let settings = SimSettings {
        model: args.model.map(|m| match m {
            ModelArg::Linear => ModelKind::Linear,
            ModelArg::Ship => ModelKind::Ship,
        }),
        delay,
        profile,
        seed: args.seed,
        duration: args.duration,
        step: args.step,
        threshold: args.threshold,
        spacing,
        record: args.csv.is_some() || args.svg.is_some(),
    };
    let outcome = simulate::simulate_fleet(fleet, scenario, &settings)?;
    if let Some(series) = &outcome.series {
        if let Some(p) = &args.csv {
            super::output::write_atomically(
                "--csv",
                p,
                simulate::output::csv(series, &fleet.names).as_bytes(),
            )?;
        }
        if let Some(p) = &args.svg {
            let title = format!(
                "{}: {} model, delay {} s ({})",
                topo.name,
                outcome.model,
                short(outcome.delay),
                outcome.profile
            );
            super::output::write_atomically(
                "--svg",
                p,
                simulate::plot::svg(series, &fleet.names, &title).as_bytes(),
            )?;
        }
    }
    match args.format {
        SimulateFormat::Json => outln!(
            "{}",
            serde_json::to_string_pretty(&outcome).expect("serialisable")
        ),
        _ => out!("{}", text_summary(&args.file, &outcome)),
    }
    Ok(exit_code(outcome.verdict))
}
