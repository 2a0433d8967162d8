//! The JSON report of a certify run (docs/formats.md section 3): [`Report::from_run`].

use super::CertifyRun;
use crate::pipeline::decomposed;
use crate::report::{
    self, BlockCertificate, Certificate, ExactInfo, InputInfo, MarginValue, Report, Rows,
    SearchInfo, Settings, ToolInfo,
};
use crate::spectral::DelayMargin;

fn rows(m: &faer::Mat<f64>) -> Rows {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// The certificate section: every block's proven certificate, when every block has one.
fn certificate(run: &CertifyRun) -> Option<Certificate> {
    let c = &run.certification;
    c.complete().then(|| Certificate {
        criterion: run.criterion.spec.clone(),
        coverage: run.criterion.coverage,
        delay: c.certified,
        blocks: c
            .blocks
            .iter()
            .zip(&run.decomposition.blocks)
            .enumerate()
            .filter_map(|(k, (b, block))| {
                let pc = b.certificate.as_ref()?;
                Some(BlockCertificate {
                    block: k,
                    part: decomposed::report_part(&block.part),
                    delay: pc.solution.delay,
                    E: rows(&block.system.e),
                    F: rows(&block.system.f),
                    unknowns: pc
                        .solution
                        .unknowns
                        .iter()
                        .map(|(k, v)| (k.clone(), rows(v)))
                        .collect(),
                    margin: pc.solution.margin,
                    proven_margin: Some(pc.proof.margin),
                })
            })
            .collect(),
    })
}

/// The exact-margin section.
fn exact(run: &CertifyRun) -> ExactInfo {
    match run.margin.analysis() {
        Some(m) => ExactInfo {
            delay_margin: match m.delay_margin {
                DelayMargin::Finite(t) => MarginValue::Finite(t),
                DelayMargin::Infinite => MarginValue::Infinite,
                DelayMargin::Unstable => MarginValue::None,
            },
            crossing_frequency: m.crossing_frequency,
        },
        None => ExactInfo {
            delay_margin: MarginValue::None,
            crossing_frequency: None,
        },
    }
}

/// The search section: the binding block's bracket, the run's solves, every undecided and
/// refused probe.
fn search(run: &CertifyRun) -> SearchInfo {
    let c = &run.certification;
    let (lower, upper) = run.bracket();
    SearchInfo {
        lower,
        upper,
        tolerance: run.request.search.tolerance,
        solves: c.solves,
        undecided: c
            .blocks
            .iter()
            .flat_map(|b| b.search.inconclusive.iter().map(|(t, _)| *t))
            .collect(),
        refused: c
            .blocks
            .iter()
            .flat_map(|b| b.rejections.iter().map(|r| r.delay))
            .collect(),
        stopped: run.stopped.clone(),
    }
}

/// The settings section: everything that decides the result.
fn settings(run: &CertifyRun) -> Settings {
    let o = &run.request.load.overrides;
    let overrides = (!o.is_empty()).then(|| {
        let pinning = match &run.loaded.topology.plant {
            crate::model::Plant::Fleet(f) if o.pinning.is_some() => Some(f.pinning.clone()),
            _ => None,
        };
        report::Overrides {
            eta1: o.eta1,
            eta2: o.eta2,
            pinning,
        }
    });
    Settings {
        formulation: run.loaded.system.formulation,
        search: run.request.search.clone(),
        criterion: run.criterion.settings.clone(),
        require_delay: run.request.require_delay,
        simulation: run.request.simulate,
        allow_inconsistent_spacing: run.request.load.allow_inconsistent_spacing,
        overrides,
        decompose: run.request.decompose,
    }
}

impl Report {
    /// The JSON report of a certify run (docs/formats.md).
    pub fn from_run(run: &CertifyRun) -> Report {
        let certified = run.certification.certified;
        let conservatism = match run.margin.delay_margin() {
            Some(DelayMargin::Finite(t)) if run.summary.delay_free_stable => Some(certified / t),
            _ => None,
        };
        Report {
            schema: report::REPORT_SCHEMA.into(),
            tool: ToolInfo {
                name: "delaycert".into(),
                version: env!("CARGO_PKG_VERSION").into(),
            },
            input: InputInfo {
                path: run.request.load.path.clone(),
                sha256: run.loaded.topology.sha256.clone(),
            },
            system: run.summary.clone(),
            criterion: run.criterion.spec.clone(),
            citation: run.criterion.citation.clone(),
            delay_class: run.request.delay_class,
            certified_delay: certified,
            search: search(run),
            certificate: certificate(run),
            exact: exact(run),
            conservatism,
            crosscheck: run.crosschecks.clone(),
            requirement: run.requirement.clone(),
            verdict: run.verdict,
            settings: settings(run),
            decomposition: Some(decomposed::report_section(
                &run.decomposition,
                &run.structure,
                &run.loaded.topology.plant,
                run.certification.binding,
            )),
            timing_ms: run.timing.clone(),
        }
    }
}
