//! `delaycert verify REPORT`: arguments -> [`VerifyRequest`], then the run rendered as text or
//! JSON. The job is [`delaycert::pipeline::verify`]: the certificate re-proven in exact
//! arithmetic without the SDP solver, tied to the input file when it is at hand. Exit 0 valid,
//! 1 rejected, 2 malformed or unreadable report.

use std::fmt::Write as _;
use std::process::ExitCode;

use serde::Serialize;

use super::error::{EXIT_NO, EXIT_OK};
use super::{emit, CliError};
use delaycert::criteria::Registry;
use delaycert::pipeline::verify::{Binding, VerifyRun};
use delaycert::pipeline::{self, VerifyOutcome, VerifyRequest};

/// What `verify` prints on stdout.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum VerifyFormat {
    /// For a person.
    #[default]
    Text,
    /// `{valid, delay, proven_margin, failed, bound_to, informational}` only.
    Json,
}

/// Arguments of `delaycert verify`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Exit codes: 0 valid, 1 rejected (or the report holds no certificate), 2 bad \
input or usage (a malformed or unreadable report, a --topology file that does not exist)."
)]
pub struct VerifyArgs {
    /// Report written by `delaycert certify --report` (schema delaycert.report/2, or /1).
    #[arg(value_name = "REPORT")]
    pub file: String,
    /// Check the same certificate at this delay, seconds (default: the certificate's own delay;
    /// an eq. 66 certificate valid at h is valid at every smaller delay).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub at: Option<f64>,
    /// The topology file to tie the certificate to (default: the report's `input.path`).
    #[arg(long, value_name = "FILE")]
    pub topology: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = VerifyFormat::Text)]
    pub format: VerifyFormat,
}

/// The JSON of `verify --format json` (docs/formats.md).
#[derive(Serialize)]
struct Json<'a> {
    valid: bool,
    delay: f64,
    proven_margin: Option<f64>,
    failed: Option<&'a str>,
    bound_to: Option<&'a str>,
    unbound_reason: Option<&'a str>,
    informational: &'a [&'static str],
}

/// Runs `delaycert verify`.
pub fn run(args: &VerifyArgs) -> Result<ExitCode, CliError> {
    let request = VerifyRequest {
        report: args.file.clone(),
        at: args.at,
        topology: args.topology.clone(),
    };
    let run = pipeline::verify(&request, &Registry::builtin())?;
    let (outcome, binding, coverage, informational) = match &run {
        VerifyRun::NoCertificate {
            verdict,
            certified_delay,
        } => {
            let msg = format!(
                "the report contains no certificate (verdict: {verdict}, certified_delay = {certified_delay}): nothing to verify"
            );
            let rejected = VerifyOutcome::Rejected {
                delay: args.at.unwrap_or(0.0),
                reason: msg,
            };
            return render(args, &rejected, None, "", &[]);
        }
        VerifyRun::Checked {
            outcome,
            binding,
            coverage,
            informational,
        } => (outcome, binding, coverage, informational),
    };
    render(args, outcome, Some(binding), coverage, informational)
}

fn render(
    args: &VerifyArgs,
    outcome: &VerifyOutcome,
    binding: Option<&Binding>,
    coverage: &str,
    informational: &[&'static str],
) -> Result<ExitCode, CliError> {
    let path = args.file.as_str();
    let (bound_to, detail, unbound) = match binding {
        Some(Binding::Bound { path, detail }) => (Some(path.as_str()), detail.as_str(), None),
        Some(Binding::Unbound { reason }) => (None, "", Some(reason.as_str())),
        None => (None, "", None),
    };
    let text = match args.format {
        VerifyFormat::Json => {
            let (valid, delay, margin, failed) = match outcome {
                VerifyOutcome::Valid { delay, margin, .. } => (true, *delay, Some(*margin), None),
                VerifyOutcome::Rejected { delay, reason } => {
                    (false, *delay, None, Some(reason.as_str()))
                }
            };
            let j = Json {
                valid,
                delay,
                proven_margin: margin,
                failed,
                bound_to,
                unbound_reason: unbound,
                informational,
            };
            format!("{}\n", serde_json::to_string_pretty(&j).unwrap_or_default())
        }
        VerifyFormat::Text => {
            let mut s = String::new();
            match outcome {
                VerifyOutcome::Valid {
                    delay,
                    margin,
                    proofs,
                    blocks,
                } => {
                    let _ = writeln!(
                        s,
                        "{path}: certificate VALID at tau = {delay} s (proven in exact arithmetic, no solver)"
                    );
                    block_lines(&mut s, proofs, blocks);
                    let _ = writeln!(s, "  proven margin: {margin:.6e}");
                    let _ = writeln!(s, "  stability is proven for {coverage}");
                    match (bound_to, unbound) {
                        (Some(t), _) => {
                            let _ = writeln!(s, "  bound to {t}: sha256 matches, and {detail}");
                        }
                        (None, Some(why)) => {
                            let split = if proofs.len() > 1 {
                                " (each block's conditions, mode blocks over their disks; not that the blocks make up \
                                 the fleet)"
                            } else {
                                ""
                            };
                            let _ = writeln!(
                                s,
                                "  NOT bound to a fleet: {why}; only the certificate's internal consistency is proven{split}"
                            );
                        }
                        _ => {}
                    }
                    if !informational.is_empty() {
                        let _ = writeln!(
                            s,
                            "  informational, not proven: {}",
                            informational.join(", ")
                        );
                    }
                }
                VerifyOutcome::Rejected { delay, reason } => {
                    let _ = writeln!(s, "{path}: certificate REJECTED at tau = {delay} s");
                    let _ = writeln!(s, "  {reason}");
                }
            }
            s
        }
    };
    emit(&text)?;
    Ok(ExitCode::from(if outcome.is_valid() {
        EXIT_OK
    } else {
        EXIT_NO
    }))
}

/// Blocks listed one per line up to this many; beyond, the weakest ones.
const LISTED_BLOCKS: usize = 12;

/// One line per block (`block 5 (mode mu = 3 of component 3 {asv5, asv6}): P >= ...`): every
/// block of a small certificate, the ones with the smallest margins of a large one.
fn block_lines(s: &mut String, proofs: &[delaycert::proof::Proof], blocks: &[String]) {
    let line = |s: &mut String, k: usize, p: &delaycert::proof::Proof| {
        let bounds: Vec<String> = p
            .bounds
            .iter()
            .map(|b| {
                if b.negative {
                    format!("{} <= -{:.6e} I", b.name, b.lower)
                } else {
                    format!("{} >= {:.6e} I", b.name, b.lower)
                }
            })
            .collect();
        let which = match (proofs.len() > 1, blocks.get(k)) {
            (true, Some(what)) => format!("block {k} ({what}): "),
            (true, None) => format!("block {k}: "),
            (false, _) => String::new(),
        };
        let _ = writeln!(s, "  {which}{}", bounds.join(",  "));
    };
    if proofs.len() <= LISTED_BLOCKS {
        for (k, p) in proofs.iter().enumerate() {
            line(s, k, p);
        }
        return;
    }
    let mut order: Vec<usize> = (0..proofs.len()).collect();
    order.sort_by(|&a, &b| proofs[a].margin.total_cmp(&proofs[b].margin));
    let shown = 3;
    let _ = writeln!(
        s,
        "  {} blocks, each proven; the {shown} with the smallest margins:",
        proofs.len()
    );
    for &k in order.iter().take(shown) {
        line(s, k, &proofs[k]);
    }
}
