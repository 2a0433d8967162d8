//! One cell of a sweep: the fleet with the cell's gains, certified exactly as `certify`
//! would (or only its exact margin), and the cell's record in the map.

use super::{CellGains, SweepRequest};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::criteria::Registry;
use crate::model::{DelaySystem, Plant, Topology};
use crate::pipeline::certify::certify_with;
use crate::pipeline::{no_progress, GainOverrides, Loaded, PinningOverride, PipelineError};
use crate::report::sweep::Cell;
use crate::report::{MarginValue, Verdict};
use crate::spectral::{self, DelayMargin, MarginAnalysis, MarginSettings, SpectralError};

/// The exact delay margin of a topology's plant: the one call of the margin in the sweep (the
/// spectral engineer's `spectral::exact_margin(plant, sys, settings)` replaces the body).
pub fn exact_margin(
    plant: &Plant,
    sys: &DelaySystem,
    settings: &MarginSettings,
) -> Result<MarginAnalysis, SpectralError> {
    spectral::exact_margin(plant, sys, settings)
}

/// What one evaluation of a cell gives, before it is placed in the grid.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Sample {
    pub(super) exact_margin: MarginValue,
    pub(super) certified_delay: Option<f64>,
    pub(super) ratio: Option<f64>,
    pub(super) meets_requirement: Option<bool>,
    pub(super) binding: Option<String>,
    pub(super) verdict: Option<Verdict>,
    pub(super) note: Option<String>,
    pub(super) soundness: Vec<String>,
    pub(super) stopped: bool,
}

/// The shared state of every evaluation: the request, the input loaded once and the registry.
pub(super) struct Evaluator<'a> {
    pub(super) request: &'a SweepRequest,
    pub(super) registry: &'a Registry,
    pub(super) loaded: Loaded,
    pub(super) interrupt: Option<Arc<AtomicBool>>,
    pub(super) margin_settings: MarginSettings,
}

impl Evaluator<'_> {
    pub(super) fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    pub(super) fn pinning_of(&self, g: &CellGains) -> Option<f64> {
        g.pinning.or_else(|| match &self.loaded.topology.plant {
            Plant::Fleet(f) if f.pinning.iter().all(|&b| b == f.pinning[0]) => {
                f.pinning.first().copied()
            }
            _ => None,
        })
    }

    pub(super) fn evaluate(&self, g: &CellGains) -> Result<Sample, PipelineError> {
        if self.request.margin_only() {
            self.margin_cell(g)
        } else {
            self.certify_cell(g)
        }
    }

    /// A cell with a criterion: `certify` with the cell's gains.
    pub(super) fn certify_cell(&self, g: &CellGains) -> Result<Sample, PipelineError> {
        let mut r = self.request.base.clone();
        r.simulate = false;
        r.time_limit = None;
        r.load.overrides = GainOverrides {
            eta1: Some(g.eta1),
            eta2: Some(g.eta2),
            pinning: g.pinning.map(PinningOverride::Uniform),
        };
        let run = certify_with(&r, self.registry, &no_progress, self.interrupt.clone())?;
        if run.loaded.topology.sha256 != self.loaded.topology.sha256 {
            return Err(PipelineError::request(
                "input",
                format!(
                    "{} changed while the sweep was running (sha256 {} at the start, {} now); \
                     keep the file unchanged and run the sweep again",
                    self.request.base.load.path,
                    self.loaded.topology.sha256,
                    run.loaded.topology.sha256
                ),
            ));
        }
        let exact_margin = match run.margin.delay_margin() {
            Some(DelayMargin::Finite(t)) => MarginValue::Finite(t),
            Some(DelayMargin::Infinite) => MarginValue::Infinite,
            Some(DelayMargin::Unstable) | None => MarginValue::None,
        };
        let note = match &run.margin {
            crate::pipeline::certify::MarginOutcome::Failed(why) => {
                Some(format!("exact margin not computed: {why}"))
            }
            _ => None,
        };
        let certified = run.certified_delay();
        let ratio = match (exact_margin, run.summary.delay_free_stable) {
            (MarginValue::Finite(t), true) => Some(certified / t),
            _ => None,
        };
        let binding = match run.certification.binding {
            Some(k) if run.decomposition.blocks.len() > 1 => {
                Some(crate::pipeline::decomposed::describe(
                    &run.decomposition.blocks[k],
                    &run.structure,
                    &run.loaded.topology.plant,
                ))
            }
            _ => None,
        };
        Ok(Sample {
            exact_margin,
            certified_delay: Some(certified),
            ratio,
            meets_requirement: run.requirement.as_ref().map(|q| q.met),
            binding,
            verdict: Some(run.verdict),
            note,
            soundness: run.soundness.clone(),
            stopped: run.stopped.is_some(),
        })
    }

    /// A cell without a criterion: the exact margin of the loaded topology with the cell's gains.
    pub(super) fn margin_cell(&self, g: &CellGains) -> Result<Sample, PipelineError> {
        let topology = with_gains(&self.loaded.topology, g)?;
        let sys = topology.system(self.request.base.load.formulation)?;
        let (exact_margin, note) = match exact_margin(&topology.plant, &sys, &self.margin_settings)
        {
            Ok(a) => (
                match a.delay_margin {
                    DelayMargin::Finite(t) => MarginValue::Finite(t),
                    DelayMargin::Infinite => MarginValue::Infinite,
                    DelayMargin::Unstable => MarginValue::None,
                },
                None,
            ),
            Err(e) => (
                MarginValue::None,
                Some(format!("exact margin not computed: {e}")),
            ),
        };
        Ok(Sample {
            exact_margin,
            certified_delay: None,
            ratio: None,
            meets_requirement: None,
            binding: None,
            verdict: None,
            note,
            soundness: Vec::new(),
            stopped: false,
        })
    }

    /// What is maximised: the certified delay, or the finite exact margin without a criterion.
    pub(super) fn objective(&self, s: &Sample) -> Option<f64> {
        if self.request.margin_only() {
            s.exact_margin.finite()
        } else {
            s.certified_delay
        }
    }
}

/// The topology with a cell's gains, as [`super::load`] applies `--eta1/--eta2/--pinning`.
pub(super) fn with_gains(t: &Topology, g: &CellGains) -> Result<Topology, PipelineError> {
    match &t.plant {
        Plant::Fleet(fleet) => {
            let pinning = g.pinning.map(|b| vec![b; fleet.len()]);
            let fleet = fleet.with_gains(Some(g.eta1), Some(g.eta2), pinning)?;
            Ok(Topology {
                plant: Plant::Fleet(fleet),
                ..t.clone()
            })
        }
        Plant::General(_) => Err(not_a_fleet(&t.path)),
    }
}

pub(super) fn not_a_fleet(path: &str) -> PipelineError {
    PipelineError::request(
        "sweep",
        format!(
            "varies the controller gains of a fleet, but {path} gives a general `system: {{E, F}}` \
             with no gains; sweep a fleet file (ships, graph, controller)"
        ),
    )
}

pub(super) fn cell_of(index: u64, g: &CellGains, pinning: Option<f64>, s: &Sample) -> Cell {
    Cell {
        index,
        eta1: g.eta1,
        eta2: g.eta2,
        pinning,
        exact_margin: s.exact_margin,
        certified_delay: s.certified_delay,
        ratio: s.ratio,
        meets_requirement: s.meets_requirement,
        binding: s.binding.clone(),
        verdict: s.verdict,
        note: s.note.clone(),
    }
}

/// An error of one cell, naming the cell.
pub(super) fn in_cell(g: &CellGains, e: PipelineError) -> PipelineError {
    let at = match g.pinning {
        Some(b) => format!("eta1 = {}, eta2 = {}, pinning = {b}", g.eta1, g.eta2),
        None => format!("eta1 = {}, eta2 = {}", g.eta1, g.eta2),
    };
    match e {
        PipelineError::Request { what, message } => PipelineError::Request {
            what,
            message: format!("{message} (in the cell {at})"),
        },
        PipelineError::Resource { what, message } => PipelineError::Resource {
            what,
            message: format!("{message} (in the cell {at})"),
        },
        other => other,
    }
}
