//! Re-proving a report without the solver, and tying it to the fleet it claims to be about
//! (docs/math.md sections 4a and 6).
//!
//! Three layers, each said plainly in the run:
//! 1. **the certificate**, block by block ([`blocks`]): the criterion named in the report forms
//!    its conditions exactly from the stored delay and unknowns, and each is proven positive
//!    definite in big-integer arithmetic. A `mode` block is proven for every eigenvalue `mu` in
//!    its disk ([`crate::proof::mode_disk`]), any other block as the delay system its E and F give
//!    ([`crate::proof::prove`]);
//! 2. **the binding to the input** ([`bind`], [`split`]): the topology file (the report's
//!    `input.path`, or `--topology`) is read again, its sha256 compared, the system rebuilt with
//!    the report's formulation and gain overrides, the `system` summary's sizes checked; a full
//!    block must carry exactly the rebuilt E and F, a decomposed certificate exactly the pieces
//!    of the split rebuilt by exact means (components: a permutation; modes: disks that
//!    independent rigorous enclosures show to contain every eigenvalue), every piece once. By
//!    Lemma 2 (composition) the blocks then prove the whole fleet at the smallest block delay.
//!    Without the file, only layers 1 and 3 are proven, and the run says so;
//! 3. **the claims** ([`claims`]): the certified delay is the smallest block delay, the
//!    certificate covers the delay class the report claims, the requirement outcome and the
//!    verdict follow, the `decomposition` section agrees with the blocks. Fields that are
//!    measurements or descriptions, not proofs (the exact margin, the cross-checks, the search
//!    trace, the decomposition's summary, timings), are listed in [`INFORMATIONAL`].
//!
//! Reports read ([`read`]): `delaycert.report/2` (decomposed or not) and `delaycert.report/1`
//! (one undecomposed eq. 66 block).

mod bind;
mod block_proofs;
mod claims;
mod read;
mod split;

use rayon::prelude::*;

use super::PipelineError;
use crate::criteria::{BuildContext, Registry};
use crate::proof::{check_delay, system_from_rows, unknowns_from_rows, Proof, VerifyError};
use crate::report::BlockKind;
use block_proofs::Names;
use read::{parse_error, read, Read};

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
    /// The input file was read, its sha256 matched, and the system rebuilt from it is the
    /// certificate's (one full block with equal E and F, or the pieces of its exact split).
    Bound {
        /// The topology file.
        path: String,
        /// What was tied, in words ("E and F rebuilt from it equal the certificate's").
        detail: String,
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
        /// What each block stands for, in words (`mode mu = 3 of component 3 {asv5, asv6}`).
        blocks: Vec<String>,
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
    "certificate.blocks[].part.count",
    "decomposition.summary",
    "decomposition.binding_description",
    "decomposition.supremum",
    "decomposition.components[].treatment",
    "decomposition.components[].reason",
    "timing_ms",
];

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

    // The input, when at hand: its gains form the mode blocks proven in layer 1.
    let topology = request
        .topology
        .clone()
        .unwrap_or_else(|| read.input.path.clone());
    let input = if std::path::Path::new(&topology).is_file() {
        Some(bind::rebuild(&topology, &read))
    } else if request.topology.is_some() {
        let what = if std::path::Path::new(&topology).is_dir() {
            "is a directory"
        } else {
            "does not exist"
        };
        return Err(PipelineError::request(
            format!("--topology {topology}"),
            format!(
                "{what}; give the topology file the report was computed from (its input.path is {})",
                read.input.path
            ),
        ));
    } else {
        None
    };
    let rebuilt = input.as_ref().and_then(|i| i.as_ref().ok());
    let names = rebuilt
        .and_then(bind::Input::names)
        .unwrap_or_else(|| reported_names(&read));
    let gains = rebuilt.and_then(bind::Input::gains);

    // 1. The certificate, block by block.
    let mut proofs = Vec::with_capacity(cert.blocks.len());
    let mut systems = Vec::with_capacity(cert.blocks.len());
    let checked_at = request.at.unwrap_or(cert.delay);
    let reject = |reason: String| VerifyOutcome::Rejected {
        delay: checked_at,
        reason,
    };
    // A single full block keeps the plain messages of an undecomposed certificate.
    let named = !(cert.blocks.len() == 1 && cert.blocks[0].part == BlockKind::Full);
    let mut outcome = None;
    for (k, b) in cert.blocks.iter().enumerate() {
        let prefix = read.block_field(k);
        check_delay(&format!("{prefix}.delay"), b.delay).map_err(in_report)?;
        systems.push(system_from_rows(&prefix, &b.E, &b.F).map_err(in_report)?);
    }
    // Every block proven on its own, in parallel (a 1,000-ship fleet has about 1,000 mode
    // blocks), and at the same time the binding to the input file (layer 2, whose enclosures of
    // the components' eigenvalues are the other half of the work). The results are then read in
    // the order a sequential check would report them: the first failing block by index, then the
    // claims, then the binding.
    let prove_all = || -> Vec<Result<Result<Proof, String>, PipelineError>> {
        cert.blocks
            .par_iter()
            .zip(&systems)
            .enumerate()
            .map(|(k, (b, sys))| {
                let unknowns_at = read.unknowns_field(k);
                let unknowns =
                    unknowns_from_rows(&unknowns_at, &b.unknowns, sys.dim()).map_err(in_report)?;
                let at = request.at.unwrap_or(b.delay);
                block_proofs::prove_block(
                    criterion.as_ref(),
                    k,
                    b,
                    sys,
                    &unknowns,
                    at,
                    gains,
                    &names,
                    named,
                )
                .map_err(|e| in_report(e.within(&unknowns_at)))
            })
            .collect()
    };
    // 2. The binding to the input file: `Ok(binding)` or the binding's rejection.
    let bind_input = || -> Result<Binding, String> {
        match &input {
            None => Ok(Binding::Unbound {
                reason: format!(
                    "the input {topology} named in the report is not at hand (pass --topology FILE)"
                ),
            }),
            Some(Err(reason)) if reason.starts_with(bind::V1_UNBOUND) => Ok(Binding::Unbound {
                reason: format!("{topology} has the recorded sha256, but {reason}"),
            }),
            Some(rebuilt) => {
                let section = read.report.as_ref().and_then(|r| r.decomposition.as_ref());
                let formulation = read
                    .spec
                    .as_ref()
                    .map_or(crate::model::Formulation::Reduced, |s| s.formulation);
                match rebuilt {
                    Ok(input) => bind::bind(input, &cert, &systems, section, formulation, &names)
                        .map(|detail| Binding::Bound {
                            path: topology.clone(),
                            detail,
                        }),
                    Err(reason) => Err(reason.clone()),
                }
            }
        }
    };
    let (proved, bound) = rayon::join(prove_all, bind_input);
    for result in proved {
        match result? {
            Ok(p) => proofs.push(p),
            Err(reason) => {
                outcome = Some(reject(reason));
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
        outcome = claims::claims(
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
                    let which = if named {
                        format!(" ({})", names.part(&b.part))
                    } else {
                        String::new()
                    };
                    outcome = Some(reject(format!(
                        "{}.proven_margin = {stored:e} exceeds the margin proven here, {:e}{which}",
                        read.block_field(k),
                        p.margin
                    )));
                    break;
                }
            }
        }
    }

    let binding = match bound {
        Ok(binding) => binding,
        Err(reason) => {
            if outcome.is_none() {
                outcome = Some(reject(reason));
            }
            Binding::Unbound {
                reason: format!("{topology} does not match the report"),
            }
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
            blocks: cert.blocks.iter().map(|b| names.part(&b.part)).collect(),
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

/// The ships of each component as the report lists them (messages of an unbound run).
fn reported_names(read: &Read) -> Names {
    Names {
        components: read
            .report
            .as_ref()
            .and_then(|r| r.decomposition.as_ref())
            .map(|d| d.components.iter().map(|c| c.ships.clone()).collect())
            .unwrap_or_default(),
    }
}
