//! Arguments shared by the subcommands that read a topology file, parsed once into the
//! library's [`LoadRequest`] (first stage: raw flags; second stage: the typed request).

use delaycert::criteria::ksection::SearchSettings;
use delaycert::criteria::{DelayClass, SdpOptions};
use delaycert::model::Formulation;
use delaycert::pipeline::choice::CriterionChoice;
use delaycert::pipeline::{CertifyRequest, GainOverrides, LoadRequest, PinningOverride};
use delaycert::structure::DecomposeMode;

use super::CliError;

/// Coordinates of E and F on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FormulationArg {
    /// Disagreement coordinates (docs/math.md section 3): the translation root at s = 0 removed.
    #[default]
    Reduced,
    /// The paper's literal eq. 54: E + F is singular, so nothing can be certified (shown for
    /// reference).
    Paper,
}

impl From<FormulationArg> for Formulation {
    fn from(f: FormulationArg) -> Formulation {
        match f {
            FormulationArg::Reduced => Formulation::Reduced,
            FormulationArg::Paper => Formulation::Paper,
        }
    }
}

/// The topology file and how to read it.
#[derive(clap::Args, Debug, Clone)]
pub struct LoadArgs {
    /// Topology file (JSON, docs/formats.md section 2).
    pub file: String,
    /// Coordinates of E and F.
    #[arg(long, value_enum, default_value_t = FormulationArg::Reduced)]
    pub formulation: FormulationArg,
    /// Accept a `formation.spacing` that no set of positions realises (the formation error then
    /// never vanishes; the delay certificate is unaffected).
    #[arg(long)]
    pub allow_inconsistent_spacing: bool,
}

/// Candidate gains that replace the file's, for trying gains without editing it.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct GainArgs {
    /// Override the position-coupling gain eta1.
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub eta1: Option<f64>,
    /// Override the velocity-coupling gain eta2.
    #[arg(long, value_name = "Y", allow_negative_numbers = true)]
    pub eta2: Option<f64>,
    /// Override the pinning gains: one number for every ship, or a comma-separated list of n.
    #[arg(long, value_name = "B", allow_negative_numbers = true)]
    pub pinning: Option<String>,
}

impl GainArgs {
    /// The overrides, with `--pinning` parsed (its length is checked against the fleet later).
    pub fn overrides(&self) -> Result<GainOverrides, CliError> {
        let pinning = match &self.pinning {
            None => None,
            Some(s) => {
                let values: Result<Vec<f64>, _> =
                    s.split(',').map(|t| t.trim().parse::<f64>()).collect();
                let values = values.map_err(|_| {
                    CliError::Usage(format!(
                        "--pinning {s}: expected one number or a comma-separated list of numbers, one per ship"
                    ))
                })?;
                Some(match values.as_slice() {
                    [b] => PinningOverride::Uniform(*b),
                    _ => PinningOverride::PerShip(values),
                })
            }
        };
        Ok(GainOverrides {
            eta1: self.eta1,
            eta2: self.eta2,
            pinning,
        })
    }
}

impl LoadArgs {
    /// The library's load request, with `gains` applied.
    pub fn request(&self, gains: &GainArgs) -> Result<LoadRequest, CliError> {
        Ok(LoadRequest {
            path: self.file.clone(),
            allow_inconsistent_spacing: self.allow_inconsistent_spacing,
            formulation: self.formulation.into(),
            overrides: gains.overrides()?,
        })
    }
}

/// The flags of the delay search, shared by `certify` and `sweep` (every `sweep` cell is a
/// `certify` run): the criterion, the delay class, the split, the requirement, the search's
/// tolerance and reach, the solver's strictness and memory.
#[derive(clap::Args, Debug, Clone)]
pub struct SolveArgs {
    /// Stability criterion: eq66 (the paper's eq. 66, default), jensen, wirtinger,
    /// bessel-legendre:N (N = 0..8), best (the ladder of criteria for the delay class, until
    /// 0.9995 of the exact margin or --budget), or none (sweep only: the exact margin alone).
    #[arg(long, value_name = "NAME", default_value = "eq66")]
    pub criterion: CriterionChoice,
    /// Time budget of --criterion best, seconds: a hard limit (a solve in progress when it runs
    /// out is stopped; the strongest proof is kept).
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
    pub delay_class: DelayClass,
    /// How far the system is split before solving: auto (strongly connected components, then
    /// Laplacian modes within components pinned alike: eq. 66's supremum in small SDPs), components
    /// (components only, each whole) or none (one full LMI over the whole closed loop).
    #[arg(long, value_name = "HOW", default_value = "auto")]
    pub decompose: DecomposeMode,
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
    /// Largest delay searched when the exact margin is infinite, seconds.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 100.0,
        allow_negative_numbers = true
    )]
    pub max_delay: f64,
    /// Smallest solver margin t (of the criterion's normalised problem) accepted as a candidate
    /// certificate; every candidate is then proven in exact arithmetic, so this trades solves for
    /// reach, never soundness (default: the criterion's, 1e-9).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub strictness: Option<f64>,
    /// SDP solves run at once in each bracketing round (k-section); 1 is plain bisection.
    /// Default 2 for certify; 1 for sweep, whose cells already fill the cores.
    #[arg(long, value_name = "K")]
    pub parallel: Option<usize>,
    /// Largest memory one job may use, e.g. 4G, 512M, 2GiB or bytes (default: half the memory
    /// available at start). An SDP estimated beyond it (divided by the solves running at once)
    /// is refused before it is built, with its size and estimate.
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
}

impl SolveArgs {
    /// `--parallel`, or the command's default; between 1 and 16.
    pub fn parallel_or(&self, default: usize) -> Result<usize, CliError> {
        let k = self.parallel.unwrap_or(default);
        if (1..=16).contains(&k) {
            Ok(k)
        } else {
            Err(CliError::Usage(format!(
                "--parallel {k}: must be between 1 and 16"
            )))
        }
    }

    /// The search settings with `parallel` probes per round.
    pub fn search(&self, parallel: usize) -> SearchSettings {
        SearchSettings {
            tolerance: self.tolerance,
            max_delay: self.max_delay,
            parallel,
            ..SearchSettings::default()
        }
    }

    /// `--max-memory` in bytes, or the machine's default job limit.
    pub fn memory_limit(&self) -> Result<u64, CliError> {
        use delaycert::resources::{default_job_limit, parse_size, MachineMemory};
        match &self.max_memory {
            Some(text) => {
                parse_size("--max-memory", text).map_err(|e| CliError::Usage(e.to_string()))
            }
            None => Ok(default_job_limit(MachineMemory::detect().as_ref()).bytes),
        }
    }

    /// Fills the search part of `request`: criterion, class, split, requirement, budget, the
    /// search with `parallel` probes per round, and the solver options with `memory_per_solve`.
    pub fn apply(&self, request: &mut CertifyRequest, parallel: usize, memory_per_solve: u64) {
        request.criterion = self.criterion.clone();
        request.delay_class = self.delay_class;
        request.decompose = self.decompose;
        request.require_delay = self.require_delay;
        request.budget = self.budget;
        request.search = self.search(parallel);
        request.sdp = SdpOptions {
            threshold: self.strictness,
            max_memory: Some(memory_per_solve),
            ..SdpOptions::default()
        };
    }
}
