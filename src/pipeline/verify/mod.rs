//! Re-proving a report without the solver, and tying it to the fleet it claims to be about.
//!
//! Three layers, each said plainly in the run:
//! 1. **the certificate** ([`crate::verify::prove`]): for every block, the criterion named in the
//!    report forms its conditions exactly from the stored E, F, delay and unknowns, and each is
//!    proven positive definite in big-integer arithmetic;
//! 2. **the binding to the input**: the topology file (the report's `input.path`, or
//!    `--topology`) is read again, its sha256 compared, E and F rebuilt with the report's
//!    formulation and gain overrides and compared entry by entry with the certificate's; the
//!    `system` summary's sizes are checked. Without the file, only layer 1 (and 3) is proven,
//!    and the run says so;
//! 3. **the claims**: the certified delay is a number not above the certificate's delay, the
//!    certificate covers the delay class the report claims, the requirement outcome and the
//!    verdict follow from them. Fields that are measurements, not proofs (the exact margin, the
//!    cross-checks, the search trace, timings) are listed as informational.

use super::{load, GainOverrides, LoadRequest, PinningOverride, PipelineError};
use crate::criteria::{BuildContext, Registry};
use crate::report::v1::{self, REPORT_SCHEMA_V1};
use crate::report::{BlockCertificate, Certificate, Report, Verdict, REPORT_SCHEMA};
use crate::verify::{
    check_delay, prove, system_from_rows, unknowns_from_rows, Proof, ProofOutcome, VerifyError,
};

/// What to verify.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VerifyRequest {
    /// The report file.
    pub report: String,
    /// Prove the certificate at this delay instead of its own (a certificate valid at h is
    /// valid at every smaller delay for an interval criterion).
    pub at: Option<f64>,
    /// The topology file to bind the certificate to (default: the report's `input.path`).
    pub topology: Option<String>,
}

/// How far the certificate was tied to a fleet.
#[derive(Clone, Debug, PartialEq)]
pub enum Binding {
    /// The input file was read, its sha256 matched, and E, F rebuilt from it equal the
    /// certificate's.
    Bound {
        /// The topology file.
        path: String,
    },
    /// Not tied to any input: only the certificate's internal consistency is proven.
    Unbound {
        /// Why (file not found, report without an input).
        reason: String,
    },
}

/// The answer of `verify`.
#[derive(Clone, Debug, PartialEq)]
pub enum VerifyOutcome {
    /// Every block's certificate is proven, and every claim checked holds.
    Valid {
        /// The delay proven (the smallest block delay, or `--at`).
        delay: f64,
        /// The smallest proven margin over the blocks.
        margin: f64,
        /// One proof per block.
        proofs: Vec<Proof>,
    },
    /// The report does not prove what it claims; `reason` names the field or block.
    Rejected {
        /// The delay that was checked.
        delay: f64,
        /// Why, in words.
        reason: String,
    },
}

impl VerifyOutcome {
    /// True when valid.
    pub fn is_valid(&self) -> bool {
        matches!(self, VerifyOutcome::Valid { .. })
    }
}

/// What `verify` found.
#[derive(Clone, Debug, PartialEq)]
pub enum VerifyRun {
    /// The report holds no certificate (nothing was certified): nothing to prove.
    NoCertificate {
        /// The report's verdict.
        verdict: String,
        /// The report's certified delay.
        certified_delay: f64,
    },
    /// A certificate was checked.
    Checked {
        /// The outcome.
        outcome: VerifyOutcome,
        /// The binding to the input.
        binding: Binding,
        /// What the certificate covers, in words (from the criterion, not the report).
        coverage: String,
        /// Report fields that are measurements, not proven by `verify`.
        informational: Vec<&'static str>,
    },
}

/// Fields of a report that `verify` does not prove (documented in docs/formats.md).
pub const INFORMATIONAL: &[&str] = &[
    "tool",
    "exact",
    "conservatism",
    "crosscheck",
    "search",
    "settings.search",
    "settings.criterion",
    "settings.simulation",
    "settings.allow_inconsistent_spacing",
    "system.laplacian_eigenvalues",
    "system.spectral_abscissa",
    "certificate.blocks[].margin",
    "timing_ms",
];

/// What a report says about how its system was built: enough to rebuild E and F.
struct BuildSpec {
    formulation: crate::model::Formulation,
    overrides: GainOverrides,
    allow_inconsistent_spacing: bool,
    ships: usize,
    state_dim: usize,
    /// The stated requirement and `--require-delay` (version 2 reports only).
    requirement: Option<(Option<f64>, Option<f64>)>,
}

/// A report read from disk, in the current schema whatever version it was written in.
struct Read {
    /// How E and F were built, or why that is not known.
    spec: Result<BuildSpec, String>,
    report: Option<Report>,
    certificate: Option<Certificate>,
    input: crate::report::InputInfo,
    certified_delay: f64,
    verdict: String,
}

fn parse_error(path: &str, message: String) -> PipelineError {
    PipelineError::Verify(VerifyError::Parse {
        path: path.to_string(),
        message,
    })
}

fn read(path: &str, text: &str) -> Result<Read, PipelineError> {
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

/// Runs the verify job.
pub fn verify(request: &VerifyRequest, registry: &Registry) -> Result<VerifyRun, PipelineError> {
    let path = request.report.as_str();
    let bytes = std::fs::read(path).map_err(|source| PipelineError::Io {
        what: "report".into(),
        path: path.to_string(),
        source,
    })?;
    verify_bytes(request, &bytes, registry)
}

/// [`verify`] of a report already in memory (`request.report` names it in messages and is not
/// read). Used by the fuzz target and the mutation tests.
pub fn verify_bytes(
    request: &VerifyRequest,
    bytes: &[u8],
    registry: &Registry,
) -> Result<VerifyRun, PipelineError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        parse_error(
            &request.report,
            format!("not UTF-8 text ({e}); expected a JSON report written by `delaycert certify --report`"),
        )
    })?;
    if let Some(at) = request.at {
        check_delay("--at", at).map_err(|_| {
            PipelineError::request(
                format!("--at {at}"),
                "the delay must be a positive finite number of seconds",
            )
        })?;
    }
    let path = request.report.as_str();
    let in_report = |e: VerifyError| {
        PipelineError::Verify(VerifyError::InReport {
            path: path.to_string(),
            source: Box::new(e),
        })
    };
    let read = read(path, text)?;
    let Some(cert) = read.certificate.clone() else {
        return Ok(VerifyRun::NoCertificate {
            verdict: read.verdict,
            certified_delay: read.certified_delay,
        });
    };
    let criterion = registry
        .build(&cert.criterion, &BuildContext::default())
        .map_err(|e| {
            in_report(VerifyError::Malformed(format!(
                "certificate.criterion: {e}"
            )))
        })?;
    check_delay("certificate.delay", cert.delay).map_err(in_report)?;
    if cert.blocks.is_empty() {
        return Err(in_report(VerifyError::Malformed(
            "certificate.blocks is empty; a certificate has at least one block".into(),
        )));
    }

    // 1. The certificate, block by block.
    let mut proofs = Vec::with_capacity(cert.blocks.len());
    let mut systems = Vec::with_capacity(cert.blocks.len());
    let checked_at = request.at.unwrap_or(cert.delay);
    let reject = |reason: String| VerifyOutcome::Rejected {
        delay: checked_at,
        reason,
    };
    let mut outcome = None;
    for (k, b) in cert.blocks.iter().enumerate() {
        let prefix = format!("certificate.blocks[{k}]");
        check_delay(&format!("{prefix}.delay"), b.delay).map_err(in_report)?;
        let sys = system_from_rows(&prefix, &b.E, &b.F).map_err(in_report)?;
        let unknowns = unknowns_from_rows(&format!("{prefix}.unknowns"), &b.unknowns, sys.dim())
            .map_err(in_report)?;
        let at = request.at.unwrap_or(b.delay);
        let proved = prove(criterion.as_ref(), &sys, at, &unknowns);
        systems.push(sys);
        match proved.map_err(|e| in_report(e.within(&format!("{prefix}.unknowns"))))? {
            ProofOutcome::Proven(p) => proofs.push(p),
            ProofOutcome::Failed { reason, .. } => {
                let which = if cert.blocks.len() > 1 {
                    format!("block {k}: ")
                } else {
                    String::new()
                };
                outcome = Some(reject(format!("{which}{reason}")));
                break;
            }
        }
    }

    // 3. The claims (before the binding: they need no file).
    let smallest = cert
        .blocks
        .iter()
        .map(|b| b.delay)
        .fold(f64::INFINITY, f64::min);
    if outcome.is_none() {
        outcome = claims(
            &read,
            &cert,
            smallest,
            criterion.coverage(),
            criterion.citation(),
            request.at,
        )
        .map(reject);
    }
    if outcome.is_none() && request.at.is_none() {
        // A stored proven margin is a lower bound: it must not exceed what the proof gives here
        // (the floating-point choices inside the proof may differ slightly between machines,
        // hence the relative allowance of 1e-6).
        for (k, (b, p)) in cert.blocks.iter().zip(&proofs).enumerate() {
            if let Some(stored) = b.proven_margin {
                if stored > p.margin * (1.0 + 1e-6) {
                    outcome = Some(reject(format!(
                        "certificate.blocks[{k}].proven_margin = {stored:e} exceeds the margin proven here, {:e}",
                        p.margin
                    )));
                    break;
                }
            }
        }
    }

    // 2. The binding to the input file.
    let topology = request
        .topology
        .clone()
        .unwrap_or_else(|| read.input.path.clone());
    let binding = if std::path::Path::new(&topology).is_file() {
        match bind(&topology, &read, &cert, &systems) {
            Ok(()) => Binding::Bound {
                path: topology.clone(),
            },
            Err(reason) if reason.starts_with(V1_UNBOUND) => Binding::Unbound {
                reason: format!("{topology} has the recorded sha256, but {reason}"),
            },
            Err(reason) => {
                if outcome.is_none() {
                    outcome = Some(reject(reason));
                }
                Binding::Unbound {
                    reason: format!("{topology} does not match the report"),
                }
            }
        }
    } else if request.topology.is_some() {
        return Err(PipelineError::Io {
            what: "--topology".into(),
            path: topology,
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        });
    } else {
        Binding::Unbound {
            reason: format!(
                "the input {topology} named in the report is not at hand (pass --topology FILE)"
            ),
        }
    };
    let outcome = outcome.unwrap_or_else(|| {
        let margin = proofs
            .iter()
            .map(|p| p.margin)
            .fold(f64::INFINITY, f64::min);
        VerifyOutcome::Valid {
            delay: request.at.unwrap_or(smallest),
            margin,
            proofs,
        }
    });
    Ok(VerifyRun::Checked {
        coverage: criterion.coverage().describe(checked_at),
        outcome,
        binding,
        informational: INFORMATIONAL.to_vec(),
    })
}

/// Why a version 1 report may not be bound beyond its sha256.
const V1_UNBOUND: &str = "E and F could not be rebuilt from the report's settings";

/// The claims a report makes about its certificate; the first that does not follow, in words.
fn claims(
    read: &Read,
    cert: &Certificate,
    smallest: f64,
    coverage: crate::criteria::Coverage,
    citation: &str,
    at: Option<f64>,
) -> Option<String> {
    if cert.delay != smallest {
        return Some(format!(
            "certificate.delay = {} but the smallest block delay is {smallest}: the certificate covers only up \
             to its weakest block",
            cert.delay
        ));
    }
    if cert.coverage != coverage {
        return Some(format!(
            "certificate.coverage does not match criterion `{}`: the report claims more (or other) delays than \
             the theorem proves",
            cert.criterion
        ));
    }
    if at.is_none() && read.certified_delay > cert.delay {
        return Some(format!(
            "the report claims certified_delay = {} but its certificate is for delay {}: a certificate only \
             covers delays up to its own",
            read.certified_delay, cert.delay
        ));
    }
    if let Some(k) = cert
        .blocks
        .iter()
        .enumerate()
        .position(|(k, b)| b.block != k)
    {
        return Some(format!(
            "certificate.blocks[{k}].block = {} but it is block {k}: blocks are listed in order",
            cert.blocks[k].block
        ));
    }
    let report = read.report.as_ref()?;
    if read.certified_delay != cert.delay {
        return Some(format!(
            "certified_delay = {} but the certificate is for delay {}: a report states the delay its \
             certificate proves",
            read.certified_delay, cert.delay
        ));
    }
    if report.citation != citation {
        return Some(format!(
            "citation does not match criterion `{}` (expected \"{citation}\")",
            cert.criterion
        ));
    }
    if report.criterion != cert.criterion {
        return Some(format!(
            "criterion = `{}` but the certificate is of `{}`",
            report.criterion, cert.criterion
        ));
    }
    if !coverage.covers(report.delay_class) {
        return Some(format!(
            "delay_class = `{}` but a `{}` certificate proves {}",
            report.delay_class,
            cert.criterion,
            coverage.describe(cert.delay)
        ));
    }
    if !report.system.delay_free_stable {
        return Some(
            "system.delay_free_stable = false, but a valid certificate proves E + F Hurwitz (stable at tau = 0)"
                .into(),
        );
    }
    let certified = report.certified_delay;
    if let Some(req) = &report.requirement {
        let met = certified >= req.delay;
        if req.met != met {
            return Some(format!(
                "requirement.met = {} but the certified delay {certified} s is {} the required {} s",
                req.met,
                if met { "at least" } else { "below" },
                req.delay
            ));
        }
    }
    let met = report.requirement.as_ref().is_none_or(|r| r.met);
    let allowed: &[Verdict] = match (certified > 0.0, met) {
        (true, true) => &[Verdict::Certified],
        (true, false) => &[Verdict::RequirementNotMet, Verdict::Inconclusive],
        (false, _) => &[Verdict::NotCertified, Verdict::Inconclusive],
    };
    if !allowed.contains(&report.verdict) {
        return Some(format!(
            "verdict = `{}` does not follow from the certified delay {certified} s{}; expected {}",
            report.verdict,
            report
                .requirement
                .as_ref()
                .map_or(String::new(), |r| format!(
                    " and the required {} s",
                    r.delay
                )),
            allowed
                .iter()
                .map(|v| v.as_str())
                .collect::<Vec<_>>()
                .join(" or ")
        ));
    }
    None
}

/// Ties the certificate to the topology file: sha256, then E and F rebuilt with the report's
/// settings equal to the certificate's, then the summary's sizes.
fn bind(
    topology: &str,
    read: &Read,
    cert: &Certificate,
    systems: &[crate::model::DelaySystem],
) -> Result<(), String> {
    let bytes = std::fs::read(topology).map_err(|e| format!("{topology}: {e}"))?;
    let sha = sha256_hex(&bytes);
    if sha != read.input.sha256 {
        return Err(format!(
            "input.sha256 is {} but {topology} has sha256 {sha}: the file changed since the report was written, \
             or the report was edited",
            short(&read.input.sha256)
        ));
    }
    let spec = read
        .spec
        .as_ref()
        .map_err(|why| format!("{V1_UNBOUND} ({why})"))?;
    let request = LoadRequest {
        path: topology.to_string(),
        allow_inconsistent_spacing: spec.allow_inconsistent_spacing,
        formulation: spec.formulation,
        overrides: spec.overrides.clone(),
    };
    let loaded =
        load(&request).map_err(|e| format!("rebuilding the system from the input failed: {e}"))?;
    let sys = &loaded.system;
    if spec.state_dim != sys.dim() {
        return Err(format!(
            "system.state_dim = {} but {topology} in {} coordinates gives {} states",
            spec.state_dim,
            sys.formulation.as_str(),
            sys.dim()
        ));
    }
    let ships = match &loaded.topology.plant {
        crate::model::Plant::Fleet(f) => f.len(),
        crate::model::Plant::General(_) => 0,
    };
    if spec.ships != ships {
        return Err(format!(
            "system.ships = {} but {topology} has {ships}",
            spec.ships
        ));
    }
    if let Some(report) = &read.report {
        if report.system.formulation != sys.formulation {
            return Err(format!(
                "system.formulation = {} but settings.formulation builds {}",
                report.system.formulation.as_str(),
                sys.formulation.as_str()
            ));
        }
    }
    if let Some((stated, flag)) = spec.requirement {
        let required = flag.or(loaded.topology.required_delay);
        if stated != required {
            let show = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{v} s"));
            return Err(format!(
                "requirement.delay is {} but the input's delay.required and settings.require_delay give {}",
                show(stated),
                show(required)
            ));
        }
    }
    // An undecomposed certificate: one block, the whole system.
    if cert.blocks.len() != 1 {
        return Err(format!(
            "the certificate has {} blocks, but this version of verify rebuilds only undecomposed systems",
            cert.blocks.len()
        ));
    }
    let Some(stored) = systems.first() else {
        return Err("certificate.blocks[0] could not be read".into());
    };
    for (name, a, b) in [("E", &stored.e, &sys.e), ("F", &stored.f, &sys.f)] {
        if a.nrows() != b.nrows() || a.ncols() != b.ncols() {
            return Err(format!(
                "certificate.blocks[0].{name} is {} x {}, but the system rebuilt from {topology} is {} x {}",
                a.nrows(),
                a.ncols(),
                b.nrows(),
                b.ncols()
            ));
        }
        for i in 0..a.nrows() {
            for j in 0..a.ncols() {
                if a[(i, j)] != b[(i, j)] {
                    return Err(format!(
                        "certificate.blocks[0].{name}[{i}][{j}] = {} but the system rebuilt from {topology} has {}: \
                         the certificate is not about this fleet",
                        a[(i, j)],
                        b[(i, j)]
                    ));
                }
            }
        }
    }
    Ok(())
}

fn short(sha: &str) -> String {
    match sha.get(..16) {
        Some(head) if sha.len() > 16 => format!("{head}..."),
        _ => format!("\"{sha}\""),
    }
}

/// sha256 of bytes, lowercase hex (as `input.sha256`).
fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
