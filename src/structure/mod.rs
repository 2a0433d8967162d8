//! Structure before solving (docs/math.md section 4a): a fleet is split, exactly, into many
//! small delay systems whose characteristic functions multiply to the fleet's, so that the
//! exact margin, the delay-free stability decision and (next) the certificates are computed per
//! block.
//!
//! The chain is file -> fleet -> [`components`] -> [`modes`] -> [`blocks`]:
//!
//! - **Invariance.** A change of state basis `W` maps `(E, F)` to `(W^-1 E W, W^-1 F W)`: the
//!   characteristic function and the delay margin are unchanged, and eq. 66 holds for one iff it
//!   holds for the other (a congruence of its matrix). The component permutation is such a `W`,
//!   exact.
//! - **Lemma 1 (compression).** If `E`, `F` are block upper triangular in the same partition and
//!   block `k` spans an invariant subspace, eq. 66 at `h` for `(E, F)` implies it for
//!   `(E_k, F_k)`. So a certificate of the fleet is one of every sink block, and a sink block
//!   that fails bounds the fleet ([`Factor::sink`]).
//! - **Lemma 2 (composition).** If every diagonal block is strictly feasible at `h`, so is the
//!   whole block-triangular system. So the minimum over blocks of their certified delays is a
//!   sound certificate for the fleet; for the exact margin, the characteristic function is the
//!   product over blocks, so the margin is exactly the minimum over blocks.
//! - **Modal theorem.** With `B_C = b I`, `L_CC = U T U^T` (real Schur form) puts the component's
//!   block in block-triangular form with one block per eigenvalue of `L_CC`; Schur reordering
//!   brings any eigenvalue first, so Lemmas 1 and 2 make the modes exact.
//!
//! [`Structure`] is what the rest of the crate consumes: the components (for a fleet) and the
//! blocks, each a small [`crate::model::DelaySystem`] with what it stands for. The eigenvalue
//! estimates of `L_CC` are floating point ([`modes`]); the rigorous enclosures a proof rests on
//! are [`enclosure`], and [`decompose`] builds a certificate's blocks from them.

pub mod circulant;
pub mod components;
pub mod decompose;
pub mod eigen;
pub mod enclosure;
pub mod factors;
pub mod modes;
pub mod proven;

use std::fmt;

pub use components::Component;
pub use decompose::{decompose, Block, DecomposeMode, Decomposition, Part};
pub use eigen::EigenError;
pub use factors::{Factor, FactorKind};
pub use modes::{Eigenvalue, Spectrum, SpectrumMethod};

use crate::model::graph::name_list;
use crate::model::{DelaySystem, Fleet, Formulation};
use crate::stop::Stop;

/// Why a structure could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum StructureError {
    /// The graph has not exactly one source component, so it has no directed spanning tree (a
    /// validated fleet never gets here); the ships of each source component (0-based).
    NotOneSource {
        /// The source components' ships.
        sources: Vec<Vec<usize>>,
    },
    /// An eigenvalue computation failed.
    Eigen(EigenError),
    /// The run was interrupted or reached its deadline while the structure was built.
    Stopped(EigenError),
}

impl StructureError {
    /// True when the structure was not built because the run must stop (an interrupt or the
    /// time limit), not because of the input.
    pub fn is_stopped(&self) -> bool {
        matches!(self, StructureError::Stopped(_))
    }
}

impl fmt::Display for StructureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StructureError::NotOneSource { sources } => write!(
                f,
                "the communication graph has {} groups of ships that hear nobody outside their group, so it has no directed spanning tree; add links so that one ship's information reaches every ship",
                sources.len()
            ),
            StructureError::Eigen(e) | StructureError::Stopped(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for StructureError {}

impl From<EigenError> for StructureError {
    fn from(e: EigenError) -> Self {
        if e.is_halt() {
            StructureError::Stopped(e)
        } else {
            StructureError::Eigen(e)
        }
    }
}

/// A fleet (or general system) split into components and blocks.
#[derive(Clone, Debug)]
pub struct Structure {
    /// The coordinates the blocks are in: `Reduced` or `Paper` for a fleet, `General` for a
    /// general system.
    pub formulation: Formulation,
    /// Number of ships (0 for a general system).
    pub ships: usize,
    /// The strongly connected components in topological order (empty for a general system).
    pub components: Vec<Component>,
    /// The diagonal blocks; their characteristic functions (each to the power of its
    /// multiplicity) multiply to the system's.
    pub factors: Vec<Factor>,
}

impl Structure {
    /// The structure of `fleet`'s closed loop in `formulation` (`General` is taken as `Reduced`,
    /// as [`crate::model::closed_loop::closed_loop`] does).
    pub fn of_fleet(fleet: &Fleet, formulation: Formulation) -> Result<Structure, StructureError> {
        Structure::of_fleet_until(fleet, formulation, &Stop::never())
    }

    /// [`Structure::of_fleet`], stopped when `halt` fires: [`StructureError::Stopped`] within
    /// [`crate::stop::POLL`] of an interrupt or the deadline, whatever the phase
    /// (the bounded eigensolvers check it while they wait, the rest between components).
    pub fn of_fleet_until(
        fleet: &Fleet,
        formulation: Formulation,
        halt: &Stop,
    ) -> Result<Structure, StructureError> {
        let formulation = match formulation {
            Formulation::Paper => Formulation::Paper,
            _ => Formulation::Reduced,
        };
        let components = components::components_until(fleet, halt)?;
        let mut out = Vec::new();
        for c in &components {
            factors::component_factors(fleet, c, formulation, &mut out);
        }
        Ok(Structure {
            formulation,
            ships: fleet.len(),
            components,
            factors: out,
        })
    }

    /// The structure of a general delay system: the strongly connected components of its state
    /// graph, each a full block.
    pub fn of_system(sys: &DelaySystem) -> Structure {
        let comps = components::state_components(sys);
        Structure {
            formulation: Formulation::General,
            ships: 0,
            components: Vec::new(),
            factors: factors::state_factors(sys, &comps),
        }
    }

    /// Total number of states, `sum_k dim_k x multiplicity_k`: the state dimension of the
    /// closed loop the structure splits.
    pub fn states(&self) -> usize {
        self.factors.iter().map(|b| b.dim() * b.multiplicity).sum()
    }

    /// Number of modes: the eigenvalues of the mode blocks counted with multiplicity (a complex
    /// pair counts twice); the velocity block is not a mode.
    pub fn mode_count(&self) -> usize {
        self.factors
            .iter()
            .map(|b| match &b.kind {
                FactorKind::Mode { mu, .. } => b.multiplicity * if mu.im == 0.0 { 1 } else { 2 },
                _ => 0,
            })
            .sum()
    }

    /// Every proven eigenvalue of the fleet's Laplacian (the union of the components' spectra),
    /// repeated by multiplicity; a component without proven eigenvalues contributes none (see
    /// [`Structure::unenclosed`]).
    pub fn laplacian_eigenvalues(&self) -> Vec<num_complex::Complex64> {
        self.components
            .iter()
            .flat_map(|c| c.spectrum.all())
            .collect()
    }

    /// The components whose eigenvalues no proven enclosure separates, with why.
    pub fn unenclosed(&self) -> Vec<(usize, &str)> {
        self.components
            .iter()
            .filter_map(|c| c.spectrum.unproven.as_deref().map(|w| (c.index, w)))
            .collect()
    }

    /// `component 2 (3 ships: a, b, c)` for messages (at most 8 names, then `...`).
    pub fn describe_component(&self, k: usize, names: &[String]) -> String {
        match self.components.get(k) {
            Some(c) => {
                let shown = &c.ships[..c.len().min(8)];
                let more = if c.len() > 8 { ", ..." } else { "" };
                let list = if names.len() >= self.ships {
                    name_list(names, shown)
                } else {
                    let s: Vec<String> = shown.iter().map(|i| format!("ship {}", i + 1)).collect();
                    s.join(", ")
                };
                format!(
                    "component {} ({} {}: {list}{more})",
                    k + 1,
                    c.len(),
                    if c.len() == 1 { "ship" } else { "ships" },
                )
            }
            None => format!("block {}", k + 1),
        }
    }
}

#[cfg(test)]
mod tests;
