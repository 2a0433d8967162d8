//! The strongly connected components of the communication graph, in topological order
//! (upstream first), as an exact permutation of the ships (docs/math.md section 4a,
//! "Components").
//!
//! Ordering the ships component by component makes `L` (and so `E`, `F` of the closed loop)
//! block lower triangular: a ship only receives from its own component or from upstream ones.
//! A permutation involves no rounding. For each component `C` this module keeps its ships,
//! `L_CC` (the rows and columns of `L` for `C`: the component's own Laplacian plus, on the
//! diagonal, the in-degree from upstream ships), `B_C`, whether it is the root (the source of
//! the condensation: the spanning-tree roots), whether it is a sink (no ship outside listens to
//! it: by Lemma 1 its block is then exact for the fleet, not only sound) and whether its ships
//! are pinned alike (`B_C = b I` exactly, so the modal theorem applies to it).
//!
//! The components themselves come from the one SCC routine of the crate,
//! [`crate::model::graph::components`] (Kosaraju), which numbers them in topological order.

use faer::Mat;

use super::enclosure::Proven;
use super::modes::{from_proven, proven_or_reason, Spectrum};
use super::StructureError;
use crate::model::graph;
use crate::model::{DelaySystem, Fleet};
use crate::stop::Stop;

/// One strongly connected component of the communication graph.
#[derive(Clone, Debug)]
pub struct Component {
    /// Position in the topological order (0 is the root).
    pub index: usize,
    /// Its ships (0-based, ascending).
    pub ships: Vec<usize>,
    /// `L_CC`: the rows and columns of the fleet's Laplacian for these ships (exact copies).
    pub laplacian: Mat<f64>,
    /// `B_C`: the pinning gains of these ships.
    pub pinning: Vec<f64>,
    /// The source of the condensation: it receives from no other component.
    pub root: bool,
    /// A sink of the condensation: no ship outside it receives from it.
    pub sink: bool,
    /// `Some(b)` when every ship of the component has exactly the same pinning gain `b`.
    pub pinned_alike: Option<f64>,
    /// The components it receives from directly, ascending.
    pub upstream: Vec<usize>,
    /// The proven enclosure of the eigenvalues of `L_CC`, computed once and shared by the
    /// modes, the certificate's disks and `verify`'s coverage check; `Err`: why there is none
    /// (the component is then one whole block everywhere).
    pub proven: Result<Proven, String>,
    /// The eigenvalues of `L_CC` (for the root: the exact 0 of the translation and the others),
    /// the groups of `proven`.
    pub spectrum: Spectrum,
}

impl Component {
    /// Number of ships.
    pub fn len(&self) -> usize {
        self.ships.len()
    }

    /// True for a component without ships (never built).
    pub fn is_empty(&self) -> bool {
        self.ships.is_empty()
    }

    /// True when `L_CC` equals its transpose exactly (the component's links are undirected).
    pub fn is_symmetric(&self) -> bool {
        super::eigen::is_symmetric(&self.laplacian)
    }
}

/// The components of `fleet` in topological order (upstream first), each with the eigenvalues
/// of its `L_CC`. Errors when the graph has not exactly one source component (a validated
/// fleet always has one: its spanning-tree roots).
pub fn components(fleet: &Fleet) -> Result<Vec<Component>, StructureError> {
    components_until(fleet, &Stop::never())
}

/// [`components`], stopped when `halt` fires ([`StructureError::Stopped`]). An eigensolver that
/// fails otherwise leaves its component without proven eigenvalues (certified whole), not the
/// fleet without a structure.
pub fn components_until(fleet: &Fleet, halt: &Stop) -> Result<Vec<Component>, StructureError> {
    let n = fleet.len();
    let out = graph::listeners(&fleet.adjacency);
    let (comp, count) = canonical_order(&out, graph::components(&out));
    let mut ships: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (i, &c) in comp.iter().enumerate() {
        ships[c].push(i);
    }
    let mut upstream: Vec<Vec<usize>> = vec![Vec::new(); count];
    let mut sink = vec![true; count];
    for (j, ls) in out.iter().enumerate() {
        for &i in ls {
            let (cj, ci) = (comp[j], comp[i]);
            if cj != ci {
                upstream[ci].push(cj);
                sink[cj] = false;
            }
        }
    }
    for u in &mut upstream {
        u.sort_unstable();
        u.dedup();
    }
    let sources: Vec<usize> = (0..count).filter(|&c| upstream[c].is_empty()).collect();
    if sources.len() != 1 || sources[0] != 0 {
        return Err(StructureError::NotOneSource {
            sources: sources.iter().map(|&c| ships[c].clone()).collect(),
        });
    }
    let mut out_components = Vec::with_capacity(count);
    for c in 0..count {
        if let Err(why) = halt.check() {
            return Err(StructureError::Stopped(super::eigen::EigenError::Stopped {
                matrix: "the components of the graph".into(),
                size: n,
                why,
            }));
        }
        let s = &ships[c];
        let laplacian = Mat::from_fn(s.len(), s.len(), |a, b| fleet.laplacian[(s[a], s[b])]);
        let pinning: Vec<f64> = s.iter().map(|&i| fleet.pinning[i]).collect();
        let pinned_alike = pinning
            .iter()
            .all(|&b| b == pinning[0])
            .then_some(pinning[0]);
        debug_assert!(s.iter().all(|&i| i < n));
        let proven = proven_or_reason(&laplacian, c == 0, halt)?;
        let spectrum = from_proven(&proven, c == 0);
        out_components.push(Component {
            index: c,
            ships: s.clone(),
            laplacian,
            pinning,
            root: c == 0,
            sink: sink[c],
            pinned_alike,
            upstream: std::mem::take(&mut upstream[c]),
            proven,
            spectrum,
        });
    }
    Ok(out_components)
}

/// Renumbers components into the topological order that, among the ready components, always
/// takes the one with the lowest ship first (Kahn's algorithm on the condensation): upstream
/// first, and otherwise in ship order, so the numbering does not depend on the search order.
fn canonical_order(out: &[Vec<usize>], (comp, count): (Vec<usize>, usize)) -> (Vec<usize>, usize) {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let mut lowest = vec![usize::MAX; count];
    for (i, &c) in comp.iter().enumerate() {
        lowest[c] = lowest[c].min(i);
    }
    let mut succ: Vec<Vec<usize>> = vec![Vec::new(); count];
    let mut indegree = vec![0usize; count];
    for (j, ls) in out.iter().enumerate() {
        for &i in ls {
            let (a, b) = (comp[j], comp[i]);
            if a != b {
                succ[a].push(b);
            }
        }
    }
    for s in &mut succ {
        s.sort_unstable();
        s.dedup();
        for &b in s.iter() {
            indegree[b] += 1;
        }
    }
    let mut ready: BinaryHeap<Reverse<(usize, usize)>> = (0..count)
        .filter(|&c| indegree[c] == 0)
        .map(|c| Reverse((lowest[c], c)))
        .collect();
    let mut new_id = vec![usize::MAX; count];
    let mut next = 0;
    while let Some(Reverse((_, c))) = ready.pop() {
        new_id[c] = next;
        next += 1;
        for &b in &succ[c] {
            indegree[b] -= 1;
            if indegree[b] == 0 {
                ready.push(Reverse((lowest[b], b)));
            }
        }
    }
    (comp.iter().map(|&c| new_id[c]).collect(), count)
}

/// The exact permutation that orders the ships component by component: ship `order[k]` comes
/// `k`-th. In that order `L` is block lower triangular.
pub fn permutation(components: &[Component]) -> Vec<usize> {
    components
        .iter()
        .flat_map(|c| c.ships.iter().copied())
        .collect()
}

/// Strongly connected components of the state graph of a general delay system (an edge
/// `j -> i` when `E[i][j]` or `F[i][j]` is nonzero: state `j` drives state `i`), in topological
/// order, each with whether it is a sink. In that order `E` and `F` are block lower triangular
/// with the same partition, so `det(s I - E - F e^{-s tau})` is the product of the diagonal
/// blocks' determinants.
pub(crate) fn state_components(sys: &DelaySystem) -> Vec<(Vec<usize>, bool)> {
    let n = sys.dim();
    let out: Vec<Vec<usize>> = (0..n)
        .map(|j| {
            (0..n)
                .filter(|&i| i != j && (sys.e[(i, j)] != 0.0 || sys.f[(i, j)] != 0.0))
                .collect()
        })
        .collect();
    let (comp, count) = graph::components(&out);
    let mut states: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (i, &c) in comp.iter().enumerate() {
        states[c].push(i);
    }
    let mut sink = vec![true; count];
    for (j, ls) in out.iter().enumerate() {
        for &i in ls {
            if comp[i] != comp[j] {
                sink[comp[j]] = false;
            }
        }
    }
    states.into_iter().zip(sink).collect()
}
