//! `delaycert merge PARTS...`: reads the parts written by `sweep --shard K/N`, lets
//! [`delaycert::pipeline::merge`] check and join them, refines the best cell when the sweep
//! asked for `--best` (the input file is read again and its sha256 checked), and writes the
//! result with the same outputs as `sweep`. Nothing is written unless every check passes.

use std::process::ExitCode;

use super::plots::check_outputs;
use super::sweep::{finish, solve_memory, Gate, Outputs, SweepFormat};
use super::CliError;
use delaycert::criteria::Registry;
use delaycert::pipeline::choice::CriterionChoice;
use delaycert::pipeline::merge::{merge, Part};
use delaycert::pipeline::sweep::{grid_of, refine_report, SweepRequest};

/// Arguments of `delaycert merge`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Exit codes: 0 merged (and every --must-pass cell passes), 1 a \
--must-pass cell misses the requirement, 2 bad parts or usage (nothing written), 3 a --must-pass \
cell is inconclusive or a soundness check failed."
)]
pub struct MergeArgs {
    /// The parts, one per shard, in any order (`sweep --shard K/N --output PART`).
    #[arg(required = true, value_name = "PARTS")]
    pub parts: Vec<String>,
    #[command(flatten)]
    pub out: Outputs,
    /// The topology file, when the sweep asked for --best and the path recorded in the parts
    /// is not valid here (its sha256 must match the parts').
    #[arg(long, value_name = "FILE")]
    pub input: Option<String>,
    /// Cells computed at once by the --best refinement (default: every core).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Largest memory the refinement may use (as sweep).
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
}

impl MergeArgs {
    /// The format whose output must stay well-formed even on an error.
    pub fn structured_format(&self) -> Option<SweepFormat> {
        (self.out.format != SweepFormat::Text).then_some(self.out.format)
    }
}

/// Runs `delaycert merge`.
pub fn run(args: &MergeArgs) -> Result<ExitCode, CliError> {
    let inputs: Vec<&str> = args.parts.iter().map(String::as_str).collect();
    check_outputs(&args.out.files(), &inputs)?;
    let mut parts = Vec::with_capacity(args.parts.len());
    for path in &args.parts {
        let bytes = std::fs::read(path).map_err(|source| CliError::Io {
            path: format!("merge part {path}"),
            source,
        })?;
        parts.push(Part {
            path: path.clone(),
            bytes,
        });
    }
    let mut report = merge(&parts)?;
    let gate = Gate::parse(
        &args.out,
        &grid_of(&report.grid),
        &CriterionChoice::from(report.settings.criterion.as_str()),
    )?;
    let started = std::time::Instant::now();
    let mut soundness = Vec::new();
    if report.settings.refine_best && report.best.is_some() {
        let path = args
            .input
            .clone()
            .unwrap_or_else(|| report.input.path.clone());
        let mut request = SweepRequest::from_report(&report, path);
        request.jobs = args.jobs;
        let jobs = args.jobs.unwrap_or_else(rayon::current_num_threads);
        request.base.sdp.max_memory = Some(solve_memory(
            args.max_memory.as_deref(),
            jobs,
            request.base.search.parallel,
        )?);
        let interrupt = super::interrupt_flag();
        soundness = refine_report(&mut report, &request, &Registry::builtin(), interrupt)
            .map_err(|e| match e {
                delaycert::pipeline::PipelineError::Model(m) => CliError::Usage(format!(
                    "the sweep asked for --best, so merge refines the best cell and needs the input \
                     file: {m}; pass it with --input FILE"
                )),
                other => other.into(),
            })?;
    }
    let timing = format!(
        "{} parts, {} cells merged{}",
        parts.len(),
        report.cells.len(),
        if report.settings.refine_best {
            format!(
                "; the best cell refined in {:.1} s",
                started.elapsed().as_secs_f64()
            )
        } else {
            String::new()
        }
    );
    finish(&report, &args.out, &gate, &soundness, &timing)
}
