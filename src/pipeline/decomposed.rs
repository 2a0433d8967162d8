//! The blocks a certify run solves, built from the certificate's split
//! ([`crate::structure::decompose`], docs/math.md section 4a), and what the run says about them:
//! each block's exact-margin bracket and proof target, its description in words, the one-line
//! summary ("6 ships -> 4 components -> 5 modes") and the report's `decomposition` section.
//!
//! A block's exact margin is the smallest of the margins of the exact split's blocks it stands
//! for (the characteristic function of the fleet factorises over them, docs/math.md section 5),
//! so the search of every block is bracketed by its own margin, and the block with the smallest
//! margin is the one bisected first ([`crate::criteria::block_search`]).

use crate::criteria::block_search::BlockTask;
use crate::criteria::proven_search::{KnownBound, Target};
use crate::model::{Fleet, Plant};
use crate::proof::mode_disk::ModeDisk;
use crate::report::{self, ComponentInfo, DecompositionInfo};
use crate::spectral::{DelayMargin, MarginAnalysis};
use crate::structure::{Block, Decomposition, FactorKind, Part, Structure};

/// Ships named in a description before the list is shortened.
const NAMED_SHIPS: usize = 4;

/// One block of the split with its bracket and proof target.
#[derive(Clone, Debug)]
pub struct Planned {
    /// Its exact margin, or that it is unbounded or unstable without delay.
    pub bound: KnownBound,
    /// What its certificate's proof must cover.
    pub target: Target,
}

/// Each block's bracket and target. `analysis` is the exact margin of the same split (None when
/// it failed: every block then takes `fallback`, the whole system's bracket).
pub fn plan(
    decomposition: &Decomposition,
    plant: &Plant,
    analysis: Option<&MarginAnalysis>,
    fallback: KnownBound,
) -> Vec<Planned> {
    decomposition
        .blocks
        .iter()
        .map(|b| Planned {
            bound: match (fallback, analysis) {
                (KnownBound::DelayFreeUnstable, _) => KnownBound::DelayFreeUnstable,
                (_, Some(a)) => block_bound(b, a).unwrap_or(fallback),
                (_, None) => fallback,
            },
            target: target(b, plant),
        })
        .collect()
}

/// The smallest exact margin of the exact blocks `b` stands for (None when it stands for none,
/// or the analysis has no per-block margins).
fn block_bound(b: &Block, a: &MarginAnalysis) -> Option<KnownBound> {
    let margins = b
        .covers
        .iter()
        .map(|&k| a.block_margins.get(k))
        .collect::<Option<Vec<_>>>()?;
    if margins.is_empty() {
        return None;
    }
    if margins.iter().any(|m| **m == DelayMargin::Unstable) {
        return Some(KnownBound::DelayFreeUnstable);
    }
    let finite = margins.iter().filter_map(|m| match m {
        DelayMargin::Finite(t) => Some(*t),
        _ => None,
    });
    Some(
        finite
            .reduce(f64::min)
            .map_or(KnownBound::Unbounded, KnownBound::ExactMargin),
    )
}

fn target(b: &Block, plant: &Plant) -> Target {
    match (&b.part, plant) {
        (Part::Mode { b: pin, disk, .. }, Plant::Fleet(f)) => Target::Mode(ModeDisk {
            eta1: f.eta1,
            eta2: f.eta2,
            b: *pin,
            center: disk.center,
            radius: disk.radius,
            real: disk.real,
        }),
        _ => Target::System,
    }
}

/// The blocks for [`crate::criteria::block_search::certify_blocks`].
pub fn search_blocks<'a>(
    decomposition: &'a Decomposition,
    planned: &[Planned],
) -> Vec<BlockTask<'a>> {
    decomposition
        .blocks
        .iter()
        .zip(planned)
        .map(|(b, p)| BlockTask {
            system: &b.system,
            bound: p.bound,
            target: p.target,
        })
        .collect()
}

/// The report's kind of a block.
pub fn report_part(part: &Part) -> report::BlockKind {
    match part {
        Part::Full => report::BlockKind::Full,
        Part::Component { component } => report::BlockKind::Component {
            component: *component,
        },
        Part::Velocity { component, b } => report::BlockKind::Velocity {
            component: *component,
            b: *b,
        },
        Part::Mode { component, b, disk } => report::BlockKind::Mode {
            component: *component,
            b: *b,
            center: [disk.center.re, disk.center.im],
            radius: disk.radius,
            real: disk.real,
            count: disk.count,
        },
        Part::States { states } => report::BlockKind::States {
            states: states.clone(),
        },
    }
}

/// `{asv5, asv6}`, shortened after a few names.
fn ships_named(st: &Structure, fleet: &Fleet, component: usize) -> String {
    let Some(c) = st.components.get(component) else {
        return format!("component {component}");
    };
    let names: Vec<&str> = c
        .ships
        .iter()
        .take(NAMED_SHIPS)
        .map(|&i| fleet.names.get(i).map_or("?", String::as_str))
        .collect();
    if c.ships.len() > NAMED_SHIPS {
        format!("{{{}, ... ({} ships)}}", names.join(", "), c.ships.len())
    } else {
        format!("{{{}}}", names.join(", "))
    }
}

fn short(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// A block in words: "mode mu = 3 of component {asv5, asv6}".
pub fn describe(b: &Block, st: &Structure, plant: &Plant) -> String {
    let fleet = match plant {
        Plant::Fleet(f) => Some(f),
        Plant::General(_) => None,
    };
    let of = |c: usize| match fleet {
        Some(f) => ships_named(st, f, c),
        None => format!("component {c}"),
    };
    match &b.part {
        Part::Full => format!("the whole closed loop ({} states)", b.dim()),
        Part::Component { component } => {
            format!("component {} whole ({} states)", of(*component), b.dim())
        }
        Part::Velocity { component, .. } => {
            format!("consensus velocity of component {}", of(*component))
        }
        Part::Mode {
            component, disk, ..
        } => {
            let mu = if disk.real || disk.center.im == 0.0 {
                short(disk.center.re)
            } else {
                format!(
                    "{} +/- {}i",
                    short(disk.center.re),
                    short(disk.center.im.abs())
                )
            };
            let within = if disk.radius > 0.0 {
                format!(" (within {:.1e})", disk.radius)
            } else {
                String::new()
            };
            let times = if disk.count > 1 {
                format!(" (x{})", disk.count)
            } else {
                String::new()
            };
            format!(
                "mode mu = {mu}{within}{times} of component {}",
                of(*component)
            )
        }
        Part::States { states } => {
            let shown: Vec<String> = states.iter().take(8).map(|s| s.to_string()).collect();
            let more = if states.len() > 8 { ", ..." } else { "" };
            format!("states {{{}{more}}}", shown.join(", "))
        }
    }
}

/// "6 ships -> 4 components -> 5 modes" (plus whole components, with their states).
pub fn summary_line(d: &Decomposition, st: &Structure) -> String {
    let whole: Vec<&Block> = d
        .blocks
        .iter()
        .filter(|b| matches!(b.part, Part::Component { .. }))
        .collect();
    // Eigenvalues certified by mode blocks, from the exact split (a complex pair counts twice):
    // a disk's own count treats a real eigenvalue in a complex disk as a pair.
    let modes: usize = d
        .blocks
        .iter()
        .filter(|b| matches!(b.part, Part::Mode { .. }))
        .flat_map(|b| b.covers.iter())
        .filter_map(|&k| st.factors.get(k))
        .map(|e| match e.kind {
            FactorKind::Mode { mu, .. } => e.multiplicity * if mu.im == 0.0 { 1 } else { 2 },
            _ => 0,
        })
        .sum();
    let plural =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    if st.components.is_empty() {
        return match d.blocks.as_slice() {
            [b] if b.part == Part::Full => {
                format!("not split: one full block of {} states", b.dim())
            }
            blocks => format!(
                "{} states -> {}",
                d.states(),
                plural(blocks.len(), "block", "blocks")
            ),
        };
    }
    if let [b] = d.blocks.as_slice() {
        if b.part == Part::Full {
            return format!(
                "{} -> not split (--decompose {}): one full block of {} states",
                plural(st.ships, "ship", "ships"),
                d.mode,
                b.dim()
            );
        }
    }
    let mut s = format!(
        "{} -> {}",
        plural(st.ships, "ship", "ships"),
        plural(st.components.len(), "component", "components")
    );
    if modes > 0 {
        s += &format!(" -> {}", plural(modes, "mode", "modes"));
    }
    if !whole.is_empty() {
        let states: usize = whole.iter().map(|b| b.dim()).sum();
        s += &format!(
            "{}{} certified whole ({states} states)",
            if modes > 0 { ", " } else { " -> " },
            plural(whole.len(), "component", "components")
        );
    }
    s
}

/// The report's `decomposition` section.
pub fn report_section(
    d: &Decomposition,
    st: &Structure,
    plant: &Plant,
    binding: Option<usize>,
) -> DecompositionInfo {
    let components = match plant {
        Plant::Fleet(fleet) => st
            .components
            .iter()
            .map(|c| {
                let plan = d.components.iter().find(|p| p.component == c.index);
                ComponentInfo {
                    index: c.index,
                    ships: c
                        .ships
                        .iter()
                        .map(|&i| fleet.names.get(i).cloned().unwrap_or_default())
                        .collect(),
                    root: c.root,
                    upstream: c.upstream.clone(),
                    pinning: c.pinned_alike,
                    treatment: match plan.map(|p| p.whole.is_some()) {
                        Some(false) => "modes".into(),
                        _ => "whole".into(),
                    },
                    reason: match plan {
                        Some(p) => p.whole.clone(),
                        None => Some(format!("--decompose {}", d.mode)),
                    },
                }
            })
            .collect(),
        Plant::General(_) => Vec::new(),
    };
    let bound = binding.and_then(|k| d.blocks.get(k));
    DecompositionInfo {
        mode: d.mode,
        summary: summary_line(d, st),
        components,
        blocks: d.blocks.len(),
        binding,
        binding_description: bound.map(|b| describe(b, st, plant)),
        supremum: bound.is_some_and(|b| b.exact_if_binding),
    }
}
