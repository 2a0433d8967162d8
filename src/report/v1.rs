//! The previous report schema, `delaycert.report/1` (one eq. 66 certificate with fixed fields
//! P, Q, R), kept so that `verify` still reads reports written before version 2
//! (docs/formats.md, schema changes). Only the fields `verify` needs are typed; the rest are
//! accepted as they are.
#![allow(non_snake_case)]

use serde::Deserialize;

use super::Rows;

/// Schema tag of a version 1 report.
pub const REPORT_SCHEMA_V1: &str = "delaycert.report/1";

/// The eq. 66 certificate of a version 1 report.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Certificate {
    /// The delay the certificate was computed at.
    pub delay: f64,
    /// Lyapunov matrix P.
    pub P: Rows,
    /// Krasovskii matrix Q.
    pub Q: Rows,
    /// Krasovskii matrix R.
    pub R: Rows,
    /// E of the system.
    pub E: Rows,
    /// F of the system.
    pub F: Rows,
    /// The solver's margin.
    pub margin: f64,
    /// The proven margin when the report was written.
    #[serde(default)]
    pub proven_margin: Option<f64>,
}

/// The fields of a version 1 report that `verify` reads.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct Report {
    /// `delaycert.report/1`.
    pub schema: String,
    /// The input the report was computed from.
    pub input: super::InputInfo,
    /// The certified delay.
    pub certified_delay: serde_json::Value,
    /// The certificate, or null.
    pub certificate: Option<Certificate>,
    /// The verdict.
    pub verdict: serde_json::Value,
    /// The `system` object (`ships`, `state_dim`, `formulation` as a string).
    #[serde(default)]
    pub system: serde_json::Value,
    /// The `settings` object (`formulation`, `overrides: {eta1, eta2, pinning: "B" or "B1,..."}`).
    #[serde(default)]
    pub settings: serde_json::Value,
}

/// How a version 1 report's system was built: formulation, `--eta1`, `--eta2`, `--pinning`
/// (parsed from its string form), ships and state dimension; or why that cannot be read.
#[allow(clippy::type_complexity)]
pub fn build_spec(
    r: &Report,
) -> Result<
    (
        crate::model::Formulation,
        Option<f64>,
        Option<f64>,
        Option<Vec<f64>>,
        usize,
        usize,
    ),
    String,
> {
    use crate::model::Formulation;
    let formulation = match r.settings.get("formulation") {
        Some(serde_json::Value::String(s)) if s == "reduced" => Formulation::Reduced,
        Some(serde_json::Value::String(s)) if s == "paper" => Formulation::Paper,
        Some(serde_json::Value::String(s)) if s == "general" => Formulation::General,
        other => {
            return Err(format!(
                "settings.formulation is {}, expected \"reduced\", \"paper\" or \"general\"",
                other.map_or("missing".to_string(), |v| v.to_string())
            ))
        }
    };
    let o = r.settings.get("overrides");
    let num = |k: &str| o.and_then(|o| o.get(k)).and_then(|v| v.as_f64());
    let pinning = match o.and_then(|o| o.get("pinning")) {
        None | Some(serde_json::Value::Null) => None,
        Some(serde_json::Value::String(s)) => Some(
            s.split(',')
                .map(|t| t.trim().parse::<f64>())
                .collect::<Result<Vec<f64>, _>>()
                .map_err(|_| {
                    format!(
                        "settings.overrides.pinning \"{s}\" is not a list of numbers (\"B\" or \"B1,...,Bn\")"
                    )
                })?,
        ),
        Some(other) => {
            return Err(format!(
                "settings.overrides.pinning is {other}, expected a string (\"B\" or \"B1,...,Bn\")"
            ))
        }
    };
    let size = |k: &str| {
        r.system
            .get(k)
            .and_then(|v| v.as_u64())
            .map(|v| v as usize)
            .ok_or_else(|| format!("system.{k} is missing"))
    };
    Ok((
        formulation,
        num("eta1"),
        num("eta2"),
        pinning,
        size("ships")?,
        size("state_dim")?,
    ))
}
