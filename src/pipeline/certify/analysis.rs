//! Steps 1 and 2 of a certify run: the exact split of the closed loop (components, modes),
//! built once, and everything exact that comes from it: the `system` summary, the decision of
//! stability at `tau = 0`, the exact delay margin of every block.

use std::time::Instant;

use super::MarginOutcome;
use crate::criteria::proven_search::KnownBound;
use crate::model::{DelaySystem, Plant};
use crate::pipeline::{Loaded, Progress, ProgressEvent};
use crate::report::SystemSummary;
use crate::spectral::stability::DelayFreeStability;
use crate::spectral::summary::analyse_split;
use crate::spectral::{self, DelayMargin, MarginSettings};
use crate::stop::Stop;
use crate::structure::Structure;

/// What is known exactly before any solve.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The exact split (one full block when the split failed).
    pub structure: Structure,
    /// The report's `system` object.
    pub summary: SystemSummary,
    /// The decision at `tau = 0`.
    pub delay_free: DelayFreeStability,
    /// The exact delay margin of every block, or why it failed.
    pub margin: MarginOutcome,
    /// What the search may assume of the whole: the exact margin closes its bracket.
    pub bound: KnownBound,
    /// Wall time of the split and the margin, milliseconds.
    pub ms: f64,
}

/// The exact split, the summary, the decision at `tau = 0` and the exact margin of `loaded`.
/// Stopped (`--time-limit`, Ctrl-C) during the split, it falls back to the cheap split by state
/// components and skips the margin, so that the run ends at once with nothing certified.
pub fn analyse(loaded: &Loaded, stop: &Stop, progress: Progress) -> Analysis {
    let sys = &loaded.system;
    let plant = &loaded.topology.plant;
    progress(&ProgressEvent::Stage("structure".into()));
    let t0 = Instant::now();
    let structure = match plant {
        Plant::Fleet(fleet) => Structure::of_fleet_until(fleet, sys.formulation, stop),
        Plant::General(_) => Ok(Structure::of_system(sys)),
    };
    // No split (an eigenvalue iteration failed): the whole closed loop as one block.
    let structure = structure.unwrap_or_else(|_| Structure::of_system(sys));
    let (summary, delay_free) = match analyse_split(&loaded.topology, structure.clone()) {
        Ok(a) => (a.summary, a.delay_free),
        Err(e) => (
            unsplit_summary(plant, sys),
            DelayFreeStability::Inconclusive {
                reason: e.to_string(),
            },
        ),
    };
    progress(&ProgressEvent::Stage("exact delay margin".into()));
    let margin = if stop.now() {
        MarginOutcome::Failed("stopped before the exact margin (time limit or interrupt)".into())
    } else {
        match spectral::exact_margin_of_split(plant, &structure, &MarginSettings::default()) {
            Ok(m) => MarginOutcome::Computed(Box::new(m)),
            Err(e) => MarginOutcome::Failed(e.to_string()),
        }
    };
    let bound = match (&delay_free, margin.delay_margin()) {
        (DelayFreeStability::Unstable { .. }, _) => KnownBound::DelayFreeUnstable,
        (_, Some(DelayMargin::Finite(t))) => KnownBound::ExactMargin(t),
        (_, Some(DelayMargin::Unstable)) => KnownBound::DelayFreeUnstable,
        (_, Some(DelayMargin::Infinite) | None) => KnownBound::Unbounded,
    };
    Analysis {
        structure,
        summary,
        delay_free,
        margin,
        bound,
        ms: t0.elapsed().as_secs_f64() * 1e3,
    }
}

/// The `system` object when the split failed: sizes only, stability unknown.
fn unsplit_summary(plant: &Plant, sys: &DelaySystem) -> SystemSummary {
    SystemSummary {
        ships: match plant {
            Plant::Fleet(f) => f.len(),
            Plant::General(_) => 0,
        },
        state_dim: sys.dim(),
        formulation: sys.formulation,
        laplacian_eigenvalues: Vec::new(),
        delay_free_stable: false,
        spectral_abscissa: f64::NAN,
    }
}
