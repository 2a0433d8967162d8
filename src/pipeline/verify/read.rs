//! Reading a report for `verify`: the current schema `delaycert.report/2` as it is, and the
//! previous `delaycert.report/1` ([`crate::report::v1`]) converted to it (one undecomposed eq. 66
//! block), with what is needed to rebuild E and F from the input (formulation, gain overrides,
//! sizes, the requirement). A field that does not parse is named with its path.

use super::super::{GainOverrides, PinningOverride, PipelineError};
use crate::proof::VerifyError;
use crate::report::v1::{self, REPORT_SCHEMA_V1};
use crate::report::{BlockCertificate, Certificate, Report, REPORT_SCHEMA};

/// What a report says about how its system was built: enough to rebuild E and F.
pub(super) struct BuildSpec {
    pub formulation: crate::model::Formulation,
    pub overrides: GainOverrides,
    pub allow_inconsistent_spacing: bool,
    pub ships: usize,
    pub state_dim: usize,
    /// The stated requirement and `--require-delay` (version 2 reports only).
    pub requirement: Option<(Option<f64>, Option<f64>)>,
}

/// A report read from disk, in the current schema whatever version it was written in.
pub(super) struct Read {
    /// How E and F were built, or why that is not known.
    pub spec: Result<BuildSpec, String>,
    /// The whole report (version 2 only).
    pub report: Option<Report>,
    pub certificate: Option<Certificate>,
    pub input: crate::report::InputInfo,
    pub certified_delay: f64,
    pub verdict: String,
    /// Read from a `delaycert.report/1` file: its one certificate's fields sit at the top level
    /// of `certificate` (`certificate.E`, `certificate.P`), and messages name them so.
    pub v1: bool,
}

impl Read {
    /// Where block `k`'s fields are in the file: `certificate.blocks[k]`, or `certificate` in a
    /// version 1 report.
    pub fn block_field(&self, k: usize) -> String {
        if self.v1 {
            "certificate".into()
        } else {
            format!("certificate.blocks[{k}]")
        }
    }

    /// Where block `k`'s unknowns are in the file: `certificate.blocks[k].unknowns`, or
    /// `certificate` in a version 1 report.
    pub fn unknowns_field(&self, k: usize) -> String {
        if self.v1 {
            "certificate".into()
        } else {
            format!("certificate.blocks[{k}].unknowns")
        }
    }
}

pub(super) fn parse_error(path: &str, message: String) -> PipelineError {
    PipelineError::Verify(VerifyError::Parse {
        path: path.to_string(),
        message,
    })
}

pub(super) fn read(path: &str, text: &str) -> Result<Read, PipelineError> {
    let doc: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        parse_error(
            path,
            format!(
                "not valid JSON ({e}); expected a report written by `delaycert certify --report`"
            ),
        )
    })?;
    let schema = doc.get("schema").and_then(|s| s.as_str());
    let typed = |what: &str, e: serde_path_to_error::Error<serde_json::Error>| {
        let field = e.path().to_string();
        let inner = e.into_inner();
        parse_error(
            path,
            format!("field `{field}`: {inner} (a {what} report; do not edit it by hand)"),
        )
    };
    match schema {
        Some(REPORT_SCHEMA) => {
            let r: Report = serde_path_to_error::deserialize(doc)
                .map_err(|e| typed("delaycert.report/2", e))?;
            let o = r.settings.overrides.as_ref();
            let spec = BuildSpec {
                formulation: r.settings.formulation,
                overrides: GainOverrides {
                    eta1: o.and_then(|o| o.eta1),
                    eta2: o.and_then(|o| o.eta2),
                    pinning: o
                        .and_then(|o| o.pinning.clone())
                        .map(PinningOverride::PerShip),
                },
                allow_inconsistent_spacing: r.settings.allow_inconsistent_spacing,
                ships: r.system.ships,
                state_dim: r.system.state_dim,
                requirement: Some((
                    r.requirement.as_ref().map(|q| q.delay),
                    r.settings.require_delay,
                )),
            };
            Ok(Read {
                spec: Ok(spec),
                certificate: r.certificate.clone(),
                input: r.input.clone(),
                certified_delay: r.certified_delay,
                verdict: r.verdict.as_str().to_string(),
                report: Some(r),
                v1: false,
            })
        }
        Some(REPORT_SCHEMA_V1) => {
            let r: v1::Report = serde_path_to_error::deserialize(doc)
                .map_err(|e| typed("delaycert.report/1", e))?;
            let certified_delay = r.certified_delay.as_f64().ok_or_else(|| {
                parse_error(
                    path,
                    format!(
                        "field `certified_delay` is {}, expected a number",
                        r.certified_delay
                    ),
                )
            })?;
            let spec = v1::build_spec(&r);
            let certificate = r.certificate.map(|c| Certificate {
                criterion: "eq66".into(),
                coverage: crate::criteria::Coverage::ConstantInterval,
                delay: c.delay,
                blocks: vec![BlockCertificate {
                    block: 0,
                    part: crate::report::BlockKind::Full,
                    delay: c.delay,
                    E: c.E,
                    F: c.F,
                    unknowns: [("P", c.P), ("Q", c.Q), ("R", c.R)]
                        .into_iter()
                        .map(|(k, v)| (k.to_string(), v))
                        .collect(),
                    margin: c.margin,
                    proven_margin: c.proven_margin,
                }],
            });
            Ok(Read {
                spec: spec.map(
                    |(formulation, eta1, eta2, pinning, ships, state_dim)| BuildSpec {
                        formulation,
                        overrides: GainOverrides {
                            eta1,
                            eta2,
                            pinning: pinning.map(|p| match p.as_slice() {
                                [b] => PinningOverride::Uniform(*b),
                                _ => PinningOverride::PerShip(p),
                            }),
                        },
                        allow_inconsistent_spacing: false,
                        ships,
                        state_dim,
                        requirement: None,
                    },
                ),
                report: None,
                certificate,
                input: r.input,
                certified_delay,
                verdict: r.verdict.as_str().unwrap_or("missing").to_string(),
                v1: true,
            })
        }
        _ => {
            let found = doc
                .get("schema")
                .map_or("missing".to_string(), |s| s.to_string());
            Err(parse_error(
                path,
                format!("field `schema` is {found}, expected \"{REPORT_SCHEMA}\" (or \"{REPORT_SCHEMA_V1}\")"),
            ))
        }
    }
}
