//! Arguments shared by the subcommands that read a topology file, parsed once into the
//! library's [`LoadRequest`] (first stage: raw flags; second stage: the typed request).

use delaycert::model::Formulation;
use delaycert::pipeline::{GainOverrides, LoadRequest, PinningOverride};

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
