//! The exact block-triangular split of a fleet's closed loop (docs/math.md sections 3 and 4a)
//! into small delay systems `(E_k, F_k)` whose characteristic functions multiply to the fleet's.
//!
//! In the component order ([`super::components`]) the error dynamics (*) of docs/math.md
//! section 1 are block lower triangular, one block per component `C`:
//!
//! ```text
//! p_C' = q_C,   q_C' = -eta1 L_CC p_C(t - tau) - eta2 (L_CC + B_C) q_C   (+ upstream terms)
//! ```
//!
//! so `det(s^2 I + s eta2 (L + B) + eta1 e^{-s tau} L)` is the product of the components'
//! determinants (invariance under the permutation; the determinant of a block-triangular
//! matrix). By Lemma 2 (composition) the fleet is as stable as its least stable block; by
//! Lemma 1 (compression) a sink component's block is exact for the fleet.
//!
//! - The root component `R` (the only one with `L_RR` singular) keeps the reduced-coordinate
//!   treatment of section 3: pinned, `2 n_R - 1` states (the translation root `s = 0` removed);
//!   unpinned, `2 n_R - 2` (the double root removed). The reduced coordinates relative to any
//!   ship are similar to each other (section 3, change of basis), so taking them relative to a
//!   root ship makes the whole reduced system block triangular with this root block. In the
//!   paper's literal coordinates the root block keeps its root `s = 0` (`2 n_R` states).
//! - Every other component is the block above, `2 n_C` states, with `L_CC` nonsingular.
//! - Within a component pinned alike (`B_C = b I`) the modal theorem applies to `L_CC`: one
//!   2-state block per real eigenvalue `mu` (`E_mu = [[0, 1], [0, -eta2 (mu + b)]]`,
//!   `F_mu = [[0, 0], [-eta1 mu, 0]]`), one 4-state real block per complex pair (`mu` replaced
//!   by `[[alpha, -beta], [beta, alpha]]`); for the root, the mode `mu = 0` is removed by the
//!   reduced coordinates, leaving (pinned) its velocity part `q' = -eta2 b q`, a 1-state block
//!   with `F = 0`. A one-ship component is one 2-state block (`mu` its in-degree, `b` its
//!   pinning), so a leader-follower tree is all 2-state blocks whatever the pinning.
//! - A component with unequal pinning is one full block of its own size.
//!
//! A general `system: {E, F}` is split the same way by the strongly connected components of
//! its state graph (an exact permutation), each block a full one.

use std::sync::Arc;

use faer::Mat;
use num_complex::Complex64 as C64;

use super::components::Component;
use super::modes::Eigenvalue;
use crate::model::{DelaySystem, Fleet, Formulation};

/// What a block stands for.
#[derive(Clone, Debug, PartialEq)]
pub enum FactorKind {
    /// The pinned root's consensus velocity `q' = -eta2 b q` (1 state, `F = 0`): the part of the
    /// mode `mu = 0` the reduced coordinates keep.
    Velocity {
        /// The common pinning gain of the root component.
        b: f64,
    },
    /// One eigenvalue `mu` of `L_CC` of a component pinned alike: 2 states for a real `mu`, 4 for
    /// a complex pair (`mu` is then the member with positive imaginary part).
    Mode {
        /// The centre of the eigenvalue's proven enclosure (exact when `error` is 0).
        mu: C64,
        /// The component's common pinning gain.
        b: f64,
        /// Proven: the eigenvalues it stands for are within this of `mu` (0 when exact).
        error: f64,
    },
    /// A whole component of the fleet (its ships are not pinned alike).
    Component {
        /// `L_CC` is symmetric (undirected links inside the component).
        symmetric: bool,
    },
    /// A strongly connected set of states of a general system.
    States {
        /// The state indices (0-based) of the block in the original system.
        states: Vec<usize>,
    },
}

/// One diagonal block of the split.
#[derive(Clone, Debug)]
pub struct Factor {
    /// Position in [`super::Structure::blocks`].
    pub index: usize,
    /// The component it comes from (for a general system: the state component).
    pub component: usize,
    /// The component's ships (empty for a general system), shared by every block of the
    /// component: a 1,000-ship component with 1,000 modes holds its ship list once, not 1,000
    /// times.
    pub ships: Arc<[usize]>,
    /// What it stands for.
    pub kind: FactorKind,
    /// How many identical copies of it the characteristic function contains (a repeated or
    /// defective eigenvalue of `L_CC`).
    pub multiplicity: usize,
    /// Its own delay system `(E_k, F_k)`.
    pub system: DelaySystem,
    /// The component is a sink: no one outside listens to it, so by Lemma 1 a criterion's result
    /// on this block is exact for the fleet (binding-capable), not only sound.
    pub sink: bool,
    /// The block keeps the root `s = 0` of the common translation (the paper's literal
    /// coordinates, docs/math.md section 2): a root at every delay.
    pub translation_root: bool,
}

impl Factor {
    /// Its number of states (one copy).
    pub fn dim(&self) -> usize {
        self.system.dim()
    }
}

fn general(e: Mat<f64>, f: Mat<f64>) -> DelaySystem {
    DelaySystem {
        e,
        f,
        formulation: Formulation::General,
    }
}

/// `E = [[0, I], [0, -eta2 (M + b I)]]`, `F = [[0, 0], [-eta1 M, 0]]` for an `m x m` matrix `M`.
fn second_order(m: &Mat<f64>, damping: &[f64], eta1: f64, eta2: f64) -> DelaySystem {
    let k = m.nrows();
    let e = Mat::from_fn(2 * k, 2 * k, |i, j| match (i < k, j < k) {
        (true, false) => f64::from(j - k == i),
        (false, false) => {
            let d = if i == j { damping[i - k] } else { 0.0 };
            -eta2 * (m[(i - k, j - k)] + d)
        }
        _ => 0.0,
    });
    let f = Mat::from_fn(2 * k, 2 * k, |i, j| {
        if i >= k && j < k {
            -eta1 * m[(i - k, j)]
        } else {
            0.0
        }
    });
    general(e, f)
}

/// The 2-state (real `mu`) or 4-state (complex pair) block of one eigenvalue.
pub fn mode_system(mu: C64, b: f64, eta1: f64, eta2: f64) -> DelaySystem {
    if mu.im == 0.0 {
        second_order(&Mat::from_fn(1, 1, |_, _| mu.re), &[b], eta1, eta2)
    } else {
        let m = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) | (1, 1) => mu.re,
            (0, 1) => -mu.im,
            _ => mu.im,
        });
        second_order(&m, &[b, b], eta1, eta2)
    }
}

/// The block of the modes with eigenvalue in a disk centred at `center`: the 2-state block of
/// [`mode_system`] for a real disk, else the 4-state real block of a complex pair with
/// `mu = center` (built as a pair even when the centre happens to be real), exactly as
/// [`crate::proof::mode_disk`] forms it at the disk's centre.
pub fn disk_system(center: C64, b: f64, real: bool, eta1: f64, eta2: f64) -> DelaySystem {
    if real {
        second_order(&Mat::from_fn(1, 1, |_, _| center.re), &[b], eta1, eta2)
    } else {
        let m = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) | (1, 1) => center.re,
            (0, 1) => -center.im,
            _ => center.im,
        });
        second_order(&m, &[b, b], eta1, eta2)
    }
}

/// A whole component's block: for the root, the reduced coordinates of docs/math.md section 3
/// relative to its first ship (pinned: `2 n_R - 1` states; unpinned: `2 n_R - 2`, none for a
/// single unpinned leader); for any other component `[[0, I], [0, -eta2 (L_CC + B_C)]]`,
/// `[[0, 0], [-eta1 L_CC, 0]]` (`2 n_C` states).
pub fn component_system(fleet: &Fleet, c: &Component) -> DelaySystem {
    if c.root {
        root_reduced(c, fleet.eta1, fleet.eta2)
    } else {
        second_order(&c.laplacian, &c.pinning, fleet.eta1, fleet.eta2)
    }
}

/// The root component's block when its ships are not pinned alike, in the reduced coordinates
/// of docs/math.md section 3 relative to its first ship (pinned: `2 n_R - 1` states).
fn root_reduced(c: &Component, eta1: f64, eta2: f64) -> DelaySystem {
    let sub = sub_fleet(c, eta1, eta2);
    let mut s = crate::model::closed_loop::closed_loop(&sub, Formulation::Reduced);
    s.formulation = Formulation::General;
    s
}

/// The component as a fleet of its own (for the root: `L_RR` is its Laplacian), unvalidated.
fn sub_fleet(c: &Component, eta1: f64, eta2: f64) -> Fleet {
    let n = c.len();
    Fleet {
        names: (0..n).map(|i| format!("ship{}", c.ships[i] + 1)).collect(),
        adjacency: Mat::from_fn(n, n, |i, j| if i == j { 0.0 } else { -c.laplacian[(i, j)] }),
        laplacian: c.laplacian.clone(),
        eta1,
        eta2,
        pinning: c.pinning.clone(),
        offsets: None,
    }
}

/// The blocks of one component of `fleet` in `formulation` (`Reduced` or `Paper`), appended
/// to `out`.
pub(crate) fn component_factors(
    fleet: &Fleet,
    c: &Component,
    formulation: Formulation,
    out: &mut Vec<Factor>,
) {
    let (eta1, eta2) = (fleet.eta1, fleet.eta2);
    let paper = formulation == Formulation::Paper;
    let ships: Arc<[usize]> = Arc::from(c.ships.as_slice());
    let mut push =
        |kind: FactorKind, multiplicity: usize, system: DelaySystem, translation: bool| {
            out.push(Factor {
                index: out.len(),
                component: c.index,
                ships: Arc::clone(&ships),
                kind,
                multiplicity,
                system,
                sink: c.sink,
                translation_root: translation,
            })
        };
    // A component pinned alike splits into its modes only where its eigenvalues are proven
    // (the same groups its certificate's disks come from); otherwise it is one whole block.
    match c.pinned_alike.filter(|_| c.proven.is_ok()) {
        Some(b) => {
            if c.root {
                if paper {
                    // The mode mu = 0 keeps its root s = 0: s^2 + eta2 b s.
                    let mu = C64::new(0.0, 0.0);
                    push(
                        FactorKind::Mode { mu, b, error: 0.0 },
                        1,
                        mode_system(mu, b, eta1, eta2),
                        true,
                    );
                } else if b > 0.0 {
                    let sys = general(Mat::from_fn(1, 1, |_, _| -eta2 * b), Mat::zeros(1, 1));
                    push(FactorKind::Velocity { b }, 1, sys, false);
                }
            }
            for &Eigenvalue {
                value,
                multiplicity,
                error,
            } in &c.spectrum.eigenvalues
            {
                push(
                    FactorKind::Mode {
                        mu: value,
                        b,
                        error,
                    },
                    multiplicity,
                    mode_system(value, b, eta1, eta2),
                    false,
                );
            }
        }
        None => {
            let symmetric = c.is_symmetric();
            let kind = FactorKind::Component { symmetric };
            if c.root && !paper {
                push(kind, 1, root_reduced(c, eta1, eta2), false);
            } else {
                push(
                    kind,
                    1,
                    second_order(&c.laplacian, &c.pinning, eta1, eta2),
                    c.root,
                );
            }
        }
    }
}

/// The diagonal blocks `E[C, C]`, `F[C, C]` of a general system in the order of its state
/// components.
pub(crate) fn state_factors(sys: &DelaySystem, components: &[(Vec<usize>, bool)]) -> Vec<Factor> {
    components
        .iter()
        .enumerate()
        .map(|(k, (states, sink))| {
            let m = states.len();
            let e = Mat::from_fn(m, m, |i, j| sys.e[(states[i], states[j])]);
            let f = Mat::from_fn(m, m, |i, j| sys.f[(states[i], states[j])]);
            Factor {
                index: k,
                component: k,
                ships: Arc::from(Vec::new()),
                kind: FactorKind::States {
                    states: states.clone(),
                },
                multiplicity: 1,
                system: general(e, f),
                sink: *sink,
                translation_root: false,
            }
        })
        .collect()
}
