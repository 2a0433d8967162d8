//! The independent check of a covering (docs/math.md section 5b). It trusts nothing in the
//! covering but its geometry (chart, `Omega`, `h` and the tree):
//!
//! 1. the delay is the one asked for, and `Omega` reaches the bound `|E| + |F|` recomputed here
//!    ([`Family::omega_bound`]);
//! 2. `E + F` is proven Hurwitz in exact arithmetic ([`prove_hurwitz`]);
//! 3. the tree is read into boxes: every split must halve its side strictly, and the tree must
//!    end exactly with its last box, so the boxes tile the root rectangle with no gap (module
//!    [`super::tree`]);
//! 4. every box is proven again ([`prove_box`]), and every box marked outside is checked to lie
//!    above the line `theta = omega h`; the first box that fails is named.

use faer::Mat;
use rayon::prelude::*;

use super::boxproof::{prove_box, Prepared, Workspace};
use super::chart::Chart;
use super::delay_free::prove_hurwitz;
use super::family::{Family, ModeFamily};
use super::tree::{self, LeafBox, Node};
use super::{check_delay, CheckedCovering, Covering, CoveringError};

/// Proves `covering` for `w' = E w + F w(t - tau)` at `h`: on success every constant delay in
/// `[0, h]` is proven stable (module documentation of [`super`]).
pub fn check_covering(
    e: &Mat<f64>,
    f: &Mat<f64>,
    h: f64,
    covering: &Covering,
) -> Result<CheckedCovering, CoveringError> {
    check_family_covering(&Family::single(e, f), h, covering)
}

/// Proves `covering` for a mode block and every eigenvalue in its disk; the family is rebuilt
/// here from the mode's gains and disk.
pub fn check_mode_covering(
    mode: &ModeFamily,
    h: f64,
    covering: &Covering,
) -> Result<CheckedCovering, CoveringError> {
    let fam = mode
        .family()
        .map_err(|e| CoveringError::Invalid(e.to_string()))?;
    check_family_covering(&fam, h, covering)
}

/// Proves `covering` for every member of `fam` at `h`.
pub fn check_family_covering(
    fam: &Family,
    h: f64,
    covering: &Covering,
) -> Result<CheckedCovering, CoveringError> {
    check_delay(h).map_err(CoveringError::Invalid)?;
    fam.validate()
        .map_err(|e| CoveringError::Invalid(e.to_string()))?;
    if covering.h.to_bits() != h.to_bits() {
        return Err(CoveringError::DelayMismatch {
            covering: covering.h,
            h,
        });
    }
    let required = fam.omega_bound();
    if !(covering.omega.is_finite() && covering.omega >= required) {
        return Err(CoveringError::Omega {
            omega: covering.omega,
            required,
        });
    }
    let delay_free = prove_hurwitz(&fam.e, &fam.f).map_err(CoveringError::NotHurwitz)?;
    let chart = covering.chart;
    let root = chart.root(covering.omega, h);
    let leaves = tree::leaves(&covering.nodes, root).map_err(CoveringError::Malformed)?;
    let prepared = Prepared::new(fam);
    let n = prepared.dim();
    let results: Vec<Result<Option<f64>, String>> = leaves
        .par_iter()
        .map_init(
            || Workspace::new(n),
            |w, leaf| check_leaf(chart, h, &prepared, w, leaf),
        )
        .collect();
    let (mut proven, mut outside, mut worst) = (0usize, 0usize, 0.0f64);
    for (index, (leaf, r)) in leaves.iter().zip(results).enumerate() {
        match r {
            Ok(Some(bound)) => {
                proven += 1;
                worst = worst.max(bound);
            }
            Ok(None) => outside += 1,
            Err(reason) => {
                return Err(CoveringError::Box {
                    index,
                    node: leaf.node,
                    rect: leaf.rect,
                    chart,
                    reason,
                })
            }
        }
    }
    Ok(CheckedCovering {
        chart,
        h,
        omega: covering.omega,
        omega_required: required,
        proven,
        outside,
        worst_bound: worst,
        delay_free,
    })
}

/// One leaf: `Some(bound)` for a proven box, `None` for a box checked outside, or the reason.
fn check_leaf(
    chart: Chart,
    h: f64,
    p: &Prepared,
    w: &mut Workspace,
    leaf: &LeafBox,
) -> Result<Option<f64>, String> {
    match leaf.kind {
        Node::Outside => {
            if chart.outside(&leaf.rect, h) {
                Ok(None)
            } else if chart == Chart::Delay {
                Err("it is marked outside, but the delay chart covers its whole rectangle".into())
            } else {
                Err(format!(
                    "it is marked outside, but it reaches the region to cover: theta_lo = {} is not \
                     above omega_hi h = {} * {h}",
                    leaf.rect.second.0, leaf.rect.omega.1
                ))
            }
        }
        _ => {
            let g = chart.geometry(&leaf.rect);
            let b = prove_box(p, w, g.omega_c, g.d_omega, g.z);
            if b.proven() {
                Ok(Some(b.bound))
            } else {
                Err(format!(
                    "the bound of |I - X G| over it is {:.6e}, not below 1 (j omega I - E - z F may \
                     be singular in it)",
                    b.bound
                ))
            }
        }
    }
}
