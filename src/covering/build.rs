//! The search for a covering: breadth-first refinement of the root rectangle, each level's
//! boxes proven in parallel (rayon), an unproven box halved along the side that contributes
//! more to its bound (docs/math.md section 5b). Every decision is a pure function of the box, so
//! the tree does not depend on the number of threads.
//!
//! The leaves are proven by the same [`prove_box`] the checker runs, but the covering is only a
//! candidate until [`super::check_covering`] has re-derived everything from its geometry.

use std::sync::atomic::Ordering;
use std::time::Instant;

use faer::Mat;
use rayon::prelude::*;

use super::boxproof::{prove_box, Prepared, Workspace};
use super::chart::Chart;
use super::family::{Family, ModeFamily};
use super::tree::{Node, Rect};
use super::{check_delay, Covering, CoveringFailure, CoveringSettings};
use crate::structure::eigen::eig_real;

/// Deepest refinement: 60 halvings a side exhaust binary64 well before.
const MAX_DEPTH: u32 = 120;
/// From this depth on, a box whose bound would stay at 1 or above however small it became
/// (`BoxBound::fixed`: an inverse that failed, a residual near 1, or the variation over an
/// eigenvalue disk) ends the search: halving cannot help near that centre.
const HOPELESS_DEPTH: u32 = 12;

/// Searches a covering proving `w' = E w + F w(t - tau)` stable for every constant delay in
/// `[0, h]` (module documentation of [`super`]).
pub fn build_covering(
    e: &Mat<f64>,
    f: &Mat<f64>,
    h: f64,
    settings: &CoveringSettings,
) -> Result<Covering, CoveringFailure> {
    build_family_covering(&Family::single(e, f), h, settings)
}

/// Searches one covering for a mode block and every eigenvalue in its disk.
pub fn build_mode_covering(
    mode: &ModeFamily,
    h: f64,
    settings: &CoveringSettings,
) -> Result<Covering, CoveringFailure> {
    let fam = mode
        .family()
        .map_err(|e| CoveringFailure::Invalid(e.to_string()))?;
    build_family_covering(&fam, h, settings)
}

/// Searches one covering for every member of a family.
pub fn build_family_covering(
    fam: &Family,
    h: f64,
    settings: &CoveringSettings,
) -> Result<Covering, CoveringFailure> {
    check_delay(h).map_err(CoveringFailure::Invalid)?;
    fam.validate()
        .map_err(|e| CoveringFailure::Invalid(e.to_string()))?;
    floating_hurwitz(fam)?;
    let omega = fam.omega_bound();
    if !(omega.is_finite() && omega > 0.0) {
        return Err(CoveringFailure::Invalid(format!(
            "the frequency bound |E| + |F| = {omega} is not a positive finite number"
        )));
    }
    let search = Search {
        prepared: Prepared::new(fam),
        chart: settings.chart,
        h,
        root: settings.chart.root(omega, h),
        disk: fam.radius > 0.0 && !fam.directions.is_empty(),
        settings,
    };
    let nodes = in_pool(settings.threads, || search.run())?;
    Ok(Covering {
        chart: settings.chart,
        omega,
        h,
        nodes,
    })
}

/// The builder refuses at once when `E0 + F0` is clearly not Hurwitz (the checker decides
/// exactly; this only saves a search that could not count).
fn floating_hurwitz(fam: &Family) -> Result<(), CoveringFailure> {
    let a = &fam.e + &fam.f;
    let abscissa = eig_real(&a, "E + F")
        .map_err(|e| CoveringFailure::Invalid(e.to_string()))?
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if abscissa >= 0.0 {
        return Err(CoveringFailure::NotHurwitz(format!(
            "E + F is not Hurwitz (spectral abscissa {abscissa:.4e}): the system is not stable \
             without delay, and a frequency covering proves nothing then"
        )));
    }
    Ok(())
}

/// Runs `f` on rayon's global pool (`threads == 0`) or on a pool of its own.
fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    if threads == 0 {
        return f();
    }
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(f),
        Err(_) => f(),
    }
}

struct Search<'a> {
    prepared: Prepared,
    chart: Chart,
    h: f64,
    root: Rect,
    /// The family has a parameter disk of positive radius.
    disk: bool,
    settings: &'a CoveringSettings,
}

/// A box waiting for its decision: its node, its rectangle, its depth.
struct Pending {
    id: usize,
    rect: Rect,
    depth: u32,
}

enum Decision {
    Proven,
    Outside,
    Split(Node, Rect, Rect),
    Floor,
    Aborted,
}

impl Search<'_> {
    fn aborted(&self) -> bool {
        self.settings
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
            || self.settings.deadline.is_some_and(|d| Instant::now() >= d)
    }

    fn decide(&self, w: &mut Workspace, p: &Pending) -> Decision {
        if self.aborted() {
            return Decision::Aborted;
        }
        if self.chart.outside(&p.rect, self.h) {
            return Decision::Outside;
        }
        let g = self.chart.geometry(&p.rect);
        let b = prove_box(&self.prepared, w, g.omega_c, g.d_omega, g.z);
        if b.proven() {
            return Decision::Proven;
        }
        if p.depth >= MAX_DEPTH
            || (p.depth >= HOPELESS_DEPTH && (b.fixed.is_nan() || b.fixed >= 1.0))
        {
            return Decision::Floor;
        }
        let first = self.chart.split_axis(&g, &b, &p.rect, &self.root);
        let second = if first == Node::SplitOmega {
            Node::SplitSecond
        } else {
            Node::SplitOmega
        };
        for axis in [first, second] {
            if let Some((lo, hi)) = p.rect.split(axis) {
                return Decision::Split(axis, lo, hi);
            }
        }
        Decision::Floor
    }

    /// The tree in pre-order, or why there is none.
    fn run(&self) -> Result<Vec<Node>, CoveringFailure> {
        let n = self.prepared.dim();
        let mut nodes = vec![Node::Leaf];
        let mut children: Vec<usize> = vec![usize::MAX];
        let mut frontier = vec![Pending {
            id: 0,
            rect: self.root,
            depth: 0,
        }];
        while !frontier.is_empty() {
            if nodes.len() > self.settings.max_boxes {
                return Err(CoveringFailure::BoxLimit {
                    limit: self.settings.max_boxes,
                });
            }
            let decisions: Vec<Decision> = frontier
                .par_iter()
                .map_init(|| Workspace::new(n), |w, p| self.decide(w, p))
                .collect();
            let mut next = Vec::new();
            for (p, d) in frontier.iter().zip(decisions) {
                match d {
                    Decision::Proven => nodes[p.id] = Node::Leaf,
                    Decision::Outside => nodes[p.id] = Node::Outside,
                    Decision::Split(axis, lo, hi) => {
                        nodes[p.id] = axis;
                        children[p.id] = nodes.len();
                        for rect in [lo, hi] {
                            next.push(Pending {
                                id: nodes.len(),
                                rect,
                                depth: p.depth + 1,
                            });
                            nodes.push(Node::Leaf);
                            children.push(usize::MAX);
                        }
                    }
                    Decision::Floor => {
                        return Err(CoveringFailure::Singular {
                            rect: p.rect,
                            chart: self.chart,
                            disk: self.disk,
                        })
                    }
                    Decision::Aborted => return Err(self.abort_reason(nodes.len())),
                }
            }
            frontier = next;
        }
        Ok(preorder(&nodes, &children))
    }

    fn abort_reason(&self, examined: usize) -> CoveringFailure {
        if self
            .settings
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
        {
            CoveringFailure::Stopped { examined }
        } else {
            CoveringFailure::Deadline { examined }
        }
    }
}

/// The nodes in pre-order (a split's first child, its subtree, then the second).
fn preorder(nodes: &[Node], children: &[usize]) -> Vec<Node> {
    let mut out = Vec::with_capacity(nodes.len());
    let mut stack = vec![0usize];
    while let Some(id) = stack.pop() {
        out.push(nodes[id]);
        if matches!(nodes[id], Node::SplitOmega | Node::SplitSecond) {
            stack.push(children[id] + 1);
            stack.push(children[id]);
        }
    }
    out
}
