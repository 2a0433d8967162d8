//! The split a certificate is proven over (docs/math.md section 4a): which small delay systems
//! `certify` solves an SDP for, and what each stands for.
//!
//! The exact split of [`super::Structure`] has one block per floating-point eigenvalue of a
//! component pinned alike; a proof cannot rest on floating-point eigenvalues. The certificate's
//! split therefore takes the modes from the rigorous enclosures of
//! [`super::enclosure::enclose`] instead, and certifies a component whole where there are none:
//!
//! - `auto` (the default): components first (an exact permutation); within a component pinned
//!   alike (`B_C = b I`), one [`Part::Mode`] block per enclosure disk (the certificate is
//!   proven for every eigenvalue in the disk), plus, for the pinned root, the consensus velocity
//!   `q' = -eta2 b q` ([`Part::Velocity`]); a component whose ships are not pinned alike, or
//!   whose eigenvalues `enclose` does not separate ([`super::enclosure::Enclosure::Whole`]), is
//!   one [`Part::Component`] block of its own size (the root in the reduced coordinates of
//!   docs/math.md section 3). A general `system: {E, F}` is split into the strongly connected
//!   components of its state graph ([`Part::States`]).
//! - `components`: the components only, each whole, no modal split.
//! - `none`: one [`Part::Full`] block, the whole closed loop (the single full LMI).
//!
//! **Why the minimum over blocks is sound (Lemma 2, composition).** In the component order and
//! the (Schur) modal basis the closed loop is block triangular with these diagonal blocks, the
//! change of basis being a similarity (an exact permutation for the components). A certificate
//! of block k at `h_k` proves block k stable for every delay of the criterion's class in
//! `[0, h_k]`; a block-triangular system whose diagonal blocks are all stable for a delay is
//! stable for it (for constant delays its characteristic function is the product of the
//! blocks'; for time-varying ones it is a cascade of exponentially stable systems, each driven
//! by an exponentially decaying input), and by Lemma 2 eq. 66 itself then holds for the whole
//! at `h = min_k h_k`. So the fleet's certified delay is `min_k h_k`.
//!
//! **When it is exact (Lemma 1, compression).** A block spanning an invariant subspace (a sink
//! component: no ship outside it listens to it; or any mode of a fleet pinned alike, by Schur
//! reordering) receives a certificate from every certificate of the whole. So when the binding
//! block is such a block, no certificate of the whole fleet reaches further than it: the
//! minimum is the criterion's true supremum for the fleet, not only a sound lower bound.

use std::fmt;
use std::str::FromStr;

use num_complex::Complex64 as C64;
use serde::{Deserialize, Serialize};

use super::components::Component;
use super::enclosure::{enclose, Disk, Enclosure};
use super::factors::{component_system, disk_system};
use super::{FactorKind, Structure};
use crate::model::{DelaySystem, Fleet, Formulation};

/// How far `certify` splits the system before solving (`--decompose`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DecomposeMode {
    /// Components, then modes within the components pinned alike (one per enclosure disk).
    #[default]
    Auto,
    /// The components only, each certified whole.
    Components,
    /// No split: one full LMI over the whole closed loop.
    None,
}

impl DecomposeMode {
    /// `auto`, `components` or `none`.
    pub fn as_str(self) -> &'static str {
        match self {
            DecomposeMode::Auto => "auto",
            DecomposeMode::Components => "components",
            DecomposeMode::None => "none",
        }
    }
}

impl fmt::Display for DecomposeMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for DecomposeMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(DecomposeMode::Auto),
            "components" => Ok(DecomposeMode::Components),
            "none" => Ok(DecomposeMode::None),
            other => Err(format!(
                "`{other}` is not a decomposition; use auto (components, then modes), components \
                 (components only) or none (one full LMI)"
            )),
        }
    }
}

/// What one block of the certificate's split stands for.
#[derive(Clone, Debug, PartialEq)]
pub enum Part {
    /// The whole closed loop, undecomposed.
    Full,
    /// A component of the fleet certified as one block (its ships not pinned alike, no
    /// separate enclosure of its eigenvalues, or `--decompose components`).
    Component {
        /// The component (index into [`Structure::components`]).
        component: usize,
    },
    /// The pinned root's consensus velocity `q' = -eta2 b q` (1 state, `F = 0`).
    Velocity {
        /// The root component.
        component: usize,
        /// Its pinning gain.
        b: f64,
    },
    /// The modes of a component pinned alike whose eigenvalues lie in `disk`.
    Mode {
        /// The component.
        component: usize,
        /// Its pinning gain.
        b: f64,
        /// The enclosure disk the certificate must cover.
        disk: Disk,
    },
    /// A strongly connected set of states of a general system (0-based).
    States {
        /// The states.
        states: Vec<usize>,
    },
}

impl Part {
    /// The fleet component the block belongs to (None for `Full` and `States`).
    pub fn component(&self) -> Option<usize> {
        match self {
            Part::Component { component }
            | Part::Velocity { component, .. }
            | Part::Mode { component, .. } => Some(*component),
            Part::Full | Part::States { .. } => None,
        }
    }
}

/// One block of the certificate's split.
#[derive(Clone, Debug)]
pub struct Block {
    /// What it stands for.
    pub part: Part,
    /// How many copies of it the characteristic function holds (the eigenvalues in a disk).
    pub multiplicity: usize,
    /// Its own delay system `(E_k, F_k)` (a mode block: at the disk's centre).
    pub system: DelaySystem,
    /// It spans an invariant subspace of the whole (a sink component, or a mode of a fleet
    /// pinned alike): by Lemma 1 its certified delay bounds the fleet's from above, so a binding
    /// block with this property makes the fleet's result exact.
    pub exact_if_binding: bool,
    /// The blocks of the exact split ([`Structure::blocks`]) whose characteristic functions
    /// this block's holds: its exact margin is their minimum.
    pub covers: Vec<usize>,
}

impl Block {
    /// Its number of states (one copy).
    pub fn dim(&self) -> usize {
        self.system.dim()
    }
}

/// How a component was treated.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentPlan {
    /// The component (index into [`Structure::components`]).
    pub component: usize,
    /// Why it is certified whole (None: split into its modes).
    pub whole: Option<String>,
}

/// The certificate's split of a system.
#[derive(Clone, Debug)]
pub struct Decomposition {
    /// The mode asked for.
    pub mode: DecomposeMode,
    /// Per fleet component, in order (empty for a general system or an undecomposed one).
    pub components: Vec<ComponentPlan>,
    /// The blocks, in order: components in topological order, within a component the velocity
    /// block first, then the disks in the order `enclose` gives them.
    pub blocks: Vec<Block>,
}

impl Decomposition {
    /// One full block: the whole closed loop `full`, covering every block of `st`.
    pub fn full(st: &Structure, full: &DelaySystem, mode: DecomposeMode) -> Decomposition {
        Decomposition {
            mode,
            components: Vec::new(),
            blocks: vec![Block {
                part: Part::Full,
                multiplicity: 1,
                system: full.clone(),
                exact_if_binding: true,
                covers: (0..st.factors.len()).collect(),
            }],
        }
    }

    /// State dimension of the split, `sum_k dim_k x multiplicity_k`.
    pub fn states(&self) -> usize {
        self.blocks.iter().map(|b| b.dim() * b.multiplicity).sum()
    }
}

/// The certificate's split of the system whose exact split is `st` (`fleet`: its fleet, None
/// for a general system), `full` its whole closed loop (used by `none`, the paper's literal
/// coordinates, and a system that does not split).
pub fn decompose(
    st: &Structure,
    fleet: Option<&Fleet>,
    full: &DelaySystem,
    mode: DecomposeMode,
) -> Decomposition {
    if mode == DecomposeMode::None || st.formulation == Formulation::Paper {
        // The paper's coordinates keep the translation root s = 0 in the root block: nothing is
        // certifiable at any delay, split or not.
        return Decomposition::full(st, full, mode);
    }
    match fleet {
        Some(fleet) if !st.components.is_empty() => fleet_split(st, fleet, mode),
        _ => {
            if st.factors.len() <= 1 {
                return Decomposition::full(st, full, mode);
            }
            let blocks = st
                .factors
                .iter()
                .map(|b| Block {
                    part: match &b.kind {
                        FactorKind::States { states } => Part::States {
                            states: states.clone(),
                        },
                        _ => Part::Full,
                    },
                    multiplicity: b.multiplicity,
                    system: b.system.clone(),
                    exact_if_binding: b.sink,
                    covers: vec![b.index],
                })
                .collect();
            Decomposition {
                mode,
                components: Vec::new(),
                blocks,
            }
        }
    }
}

fn fleet_split(st: &Structure, fleet: &Fleet, mode: DecomposeMode) -> Decomposition {
    // The exact split's blocks of each component (one pass: O(blocks)).
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); st.components.len()];
    for b in &st.factors {
        if let Some(m) = members.get_mut(b.component) {
            m.push(b.index);
        }
    }
    // With every ship pinned alike, the Schur form of the whole Laplacian brings any mode first
    // (the modal theorem), so every mode block is exact when binding, not only sink ones.
    let fleet_alike = fleet.pinning.iter().all(|&b| b == fleet.pinning[0]);
    let mut components = Vec::with_capacity(st.components.len());
    let mut blocks = Vec::new();
    for c in &st.components {
        let own = &members[c.index];
        let split = match (mode, c.pinned_alike) {
            (DecomposeMode::Components, _) => Err("--decompose components".to_string()),
            (_, None) => Err("its ships are not pinned alike".to_string()),
            (_, Some(b)) => match enclose(c) {
                Enclosure::Disks(disks) => Ok((b, disks)),
                Enclosure::Whole { reason } => Err(reason),
            },
        };
        match split {
            Ok((b, disks)) => {
                components.push(ComponentPlan {
                    component: c.index,
                    whole: None,
                });
                mode_blocks(st, fleet, c, own, b, &disks, fleet_alike, &mut blocks);
            }
            Err(reason) => {
                components.push(ComponentPlan {
                    component: c.index,
                    whole: Some(reason),
                });
                let system = component_system(fleet, c);
                if system.dim() > 0 {
                    blocks.push(Block {
                        part: Part::Component { component: c.index },
                        multiplicity: 1,
                        system,
                        exact_if_binding: c.sink,
                        covers: own.clone(),
                    });
                }
            }
        }
    }
    Decomposition {
        mode,
        components,
        blocks,
    }
}

/// The velocity block (pinned root) and one block per disk of a component pinned alike with
/// gain `b`; the exact split's blocks `own` of the component are assigned to the disk holding
/// their eigenvalue (the nearest one, should rounding put one just outside).
#[allow(clippy::too_many_arguments)]
fn mode_blocks(
    st: &Structure,
    fleet: &Fleet,
    c: &Component,
    own: &[usize],
    b: f64,
    disks: &[Disk],
    fleet_alike: bool,
    out: &mut Vec<Block>,
) {
    let exact = c.sink || fleet_alike;
    let mut velocity = Vec::new();
    let mut per_disk: Vec<Vec<usize>> = vec![Vec::new(); disks.len()];
    for &k in own {
        match st.factors[k].kind {
            FactorKind::Velocity { .. } => velocity.push(k),
            FactorKind::Mode { mu, .. } => {
                if let Some(d) = nearest(disks, mu) {
                    per_disk[d].push(k);
                }
            }
            _ => {}
        }
    }
    if c.root && b > 0.0 {
        let system = component_velocity(fleet, b);
        out.push(Block {
            part: Part::Velocity {
                component: c.index,
                b,
            },
            multiplicity: 1,
            system,
            exact_if_binding: exact,
            covers: velocity,
        });
    }
    for (disk, covers) in disks.iter().zip(per_disk) {
        out.push(Block {
            part: Part::Mode {
                component: c.index,
                b,
                disk: *disk,
            },
            multiplicity: disk.count,
            system: disk_system(disk.center, b, disk.real, fleet.eta1, fleet.eta2),
            exact_if_binding: exact,
            covers,
        });
    }
}

fn component_velocity(fleet: &Fleet, b: f64) -> DelaySystem {
    DelaySystem {
        e: faer::Mat::from_fn(1, 1, |_, _| -fleet.eta2 * b),
        f: faer::Mat::zeros(1, 1),
        formulation: Formulation::General,
    }
}

/// The disk holding `mu` (or the one it is nearest to, measured from the disk's edge).
fn nearest(disks: &[Disk], mu: C64) -> Option<usize> {
    disks
        .iter()
        .enumerate()
        .map(|(i, d)| (i, (mu - d.center).norm() - d.radius))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests;
