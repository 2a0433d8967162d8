//! The frequency-domain proof of stability for every constant delay in `[0, h]`: a covering of
//! the frequency-delay region by boxes on which `G(omega, tau) = j omega I - E - F e^{-j omega
//! tau}` is proven nonsingular (D-subdivision; docs/math.md section 5b).
//!
//! **Theorem.** For real `E, F` with `E + F` Hurwitz, if `G(omega, tau)` is nonsingular for
//! every `omega in [0, Omega]` and `tau in [0, h]`, `Omega >= |E| + |F|` in an induced norm, then
//! `w' = E w + F w(t - tau)` is asymptotically stable for every constant delay in `[0, h]`. (The
//! roots move continuously with the delay and can only leave the left half-plane through the
//! imaginary axis; `|omega| > Omega` cannot be a root; `omega < 0` is the mirror image.)
//!
//! A [`Covering`] is a binary tree of splits of `[0, Omega] x [0, Theta]` in a [`Chart`]
//! (phase or delay coordinates) whose leaves are each proven ([`boxproof`]) or proven to lie
//! outside the region. Floating point only chooses (the approximate inverse at a box's centre,
//! where to split); every bound that decides is rounded upward ([`round`], [`cis`]).
//!
//! - [`build_covering`] / [`build_mode_covering`] search for a covering (rayon, limits on boxes
//!   and time);
//! - [`check_covering`] / [`check_mode_covering`] trust nothing in a covering but its geometry:
//!   they recompute the bound `Omega` must reach, the exact proof that `E + F` is Hurwitz, every
//!   box from the tree, and every box's proof, and name the first box that fails;
//! - a [`ModeFamily`] is a mode block for every eigenvalue in a disk: one covering proves them
//!   all (the variation over the disk adds a term linear in its radius).

mod boxproof;
mod build;
mod chart;
mod check;
mod cis;
mod delay_free;
mod family;
mod inverse;
mod round;
mod tree;

#[cfg(test)]
mod tests;

use std::fmt;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

pub use build::{build_covering, build_family_covering, build_mode_covering};
pub use chart::Chart;
pub use check::{check_covering, check_family_covering, check_mode_covering};
pub use family::{Direction, Family, InvalidFamily, ModeFamily};
pub use tree::{Node, Rect};

/// A covering: the chart, the frequency bound and the delay it was built for, and the tree of
/// splits of the root rectangle in pre-order ([`tree`]). The tree is the whole certificate;
/// a checker recomputes every box and every bound from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Covering {
    /// The coordinates of the boxes.
    pub chart: Chart,
    /// Upper end `Omega` of the frequency range (rad/s).
    pub omega: f64,
    /// The delay `h` (s): the covering proves every constant delay in `[0, h]`.
    pub h: f64,
    /// The nodes in pre-order.
    pub nodes: Vec<Node>,
}

impl Covering {
    /// Number of leaves (proven and outside boxes).
    pub fn leaves(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| matches!(n, Node::Leaf | Node::Outside))
            .count()
    }

    /// The nodes packed four to a byte (what a report stores, with [`Covering::nodes`]' length).
    pub fn packed(&self) -> Vec<u8> {
        tree::pack(&self.nodes)
    }

    /// A covering from its packed tree; the length and the padding bits are checked.
    pub fn from_packed(
        chart: Chart,
        omega: f64,
        h: f64,
        bytes: &[u8],
        nodes: usize,
    ) -> Result<Covering, CoveringError> {
        Ok(Covering {
            chart,
            omega,
            h,
            nodes: tree::unpack(bytes, nodes).map_err(CoveringError::Malformed)?,
        })
    }
}

/// How [`build_covering`] searches.
#[derive(Clone, Debug)]
pub struct CoveringSettings {
    /// The coordinates of the boxes (default: phase).
    pub chart: Chart,
    /// The most boxes examined (each node of the tree is one) before giving up.
    pub max_boxes: usize,
    /// Give up at this instant.
    pub deadline: Option<Instant>,
    /// Give up when this becomes true (another thread's decision).
    pub stop: Option<Arc<AtomicBool>>,
    /// Threads: 0 for rayon's global pool, otherwise a pool of this many.
    pub threads: usize,
}

impl Default for CoveringSettings {
    fn default() -> Self {
        CoveringSettings {
            chart: Chart::Phase,
            max_boxes: 4_000_000,
            deadline: None,
            stop: None,
            threads: 0,
        }
    }
}

/// Why no covering was found. A failure is not a proof of instability, except as the messages
/// say: boxes that cannot be proven at any size mark a root on the imaginary axis (or within
/// rounding of it) at a delay in `[0, h]`.
#[derive(Clone, Debug, PartialEq)]
pub enum CoveringFailure {
    /// The system or the delay is not valid input.
    Invalid(String),
    /// `E + F` is not Hurwitz by a floating-point test (the theorem needs it).
    NotHurwitz(String),
    /// A box could not be proven and cannot be split further: `G` is singular, or singular
    /// within rounding, in it.
    Singular {
        /// The box.
        rect: Rect,
        /// Its coordinates.
        chart: Chart,
        /// The covering was for a family with an eigenvalue disk of positive radius (whose
        /// variation may be what cannot be bounded below 1).
        disk: bool,
    },
    /// Too many boxes.
    BoxLimit {
        /// The limit.
        limit: usize,
    },
    /// The deadline passed.
    Deadline {
        /// Boxes examined until then.
        examined: usize,
    },
    /// Stopped from outside.
    Stopped {
        /// Boxes examined until then.
        examined: usize,
    },
}

impl fmt::Display for CoveringFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoveringFailure::Invalid(m) => write!(f, "{m}"),
            CoveringFailure::NotHurwitz(m) => write!(f, "{m}"),
            CoveringFailure::Singular { rect, chart, disk } => write!(
                f,
                "the box omega x {} = {} cannot be proven at any size: j omega I - E - F e^(-j omega \
                 tau) is singular, or singular within rounding, in it{}; certify a smaller delay \
                 (the exact margin bounds every certificate)",
                chart.second_name(),
                tree::describe(rect),
                if *disk {
                    " for some eigenvalue of the disk, or the disk is too wide for one covering at \
                     this delay"
                } else {
                    ", so a characteristic root is on (or within rounding of) the imaginary axis \
                     at a delay in [0, h]"
                }
            ),
            CoveringFailure::BoxLimit { limit } => write!(
                f,
                "no covering within {limit} boxes; raise the limit, or certify a delay further \
                 below the exact margin (boxes shrink near a crossing)"
            ),
            CoveringFailure::Deadline { examined } => write!(
                f,
                "the time limit passed after {examined} boxes; allow more time or certify a \
                 smaller delay"
            ),
            CoveringFailure::Stopped { examined } => {
                write!(f, "stopped after {examined} boxes")
            }
        }
    }
}

impl std::error::Error for CoveringFailure {}

/// Why a covering is not a proof.
#[derive(Clone, Debug, PartialEq)]
pub enum CoveringError {
    /// The system or the delay is not valid input.
    Invalid(String),
    /// `E + F` is not proven Hurwitz, exactly.
    NotHurwitz(String),
    /// The covering was built for another delay.
    DelayMismatch {
        /// The covering's delay.
        covering: f64,
        /// The delay asked for.
        h: f64,
    },
    /// The covering's frequency range stops short of the bound beyond which no root can lie.
    Omega {
        /// The covering's `Omega`.
        omega: f64,
        /// The bound it must reach, recomputed.
        required: f64,
    },
    /// The tree does not describe a covering of the root rectangle.
    Malformed(String),
    /// A leaf is not proven.
    Box {
        /// Its position among the leaves (pre-order, 0-based).
        index: usize,
        /// Its node in the tree (pre-order, 0-based).
        node: usize,
        /// The box.
        rect: Rect,
        /// Its coordinates.
        chart: Chart,
        /// Why, in words.
        reason: String,
    },
}

impl fmt::Display for CoveringError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoveringError::Invalid(m) | CoveringError::NotHurwitz(m) => write!(f, "{m}"),
            CoveringError::DelayMismatch { covering, h } => write!(
                f,
                "the covering was built for h = {covering} s, not for h = {h} s; a covering proves \
                 only the delay it was built for"
            ),
            CoveringError::Omega { omega, required } => write!(
                f,
                "the covering stops at Omega = {omega} rad/s, below {required} rad/s (|E| + |F|, \
                 recomputed): a root j omega above its end would not be excluded"
            ),
            CoveringError::Malformed(m) => write!(f, "the covering's tree is malformed: {m}"),
            CoveringError::Box {
                index,
                node,
                rect,
                chart,
                reason,
            } => write!(
                f,
                "box {index} (node {node}), omega x {} = {}, is not proven: {reason}",
                chart.second_name(),
                tree::describe(rect)
            ),
        }
    }
}

impl std::error::Error for CoveringError {}

/// What a checked covering proves, with the numbers the check recomputed.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedCovering {
    /// The coordinates of the boxes.
    pub chart: Chart,
    /// Every constant delay in `[0, h]` is proven stable.
    pub h: f64,
    /// The covering's `Omega`.
    pub omega: f64,
    /// The bound `Omega` had to reach (recomputed).
    pub omega_required: f64,
    /// Boxes proven.
    pub proven: usize,
    /// Boxes checked to lie outside the region.
    pub outside: usize,
    /// The largest proven bound of `|I - X G|` over any box (below 1).
    pub worst_bound: f64,
    /// How `E + F` was proven Hurwitz.
    pub delay_free: String,
}

/// A positive finite delay, or the reason.
fn check_delay(h: f64) -> Result<(), String> {
    if h.is_finite() && h > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "the delay h = {h} must be a positive finite number of seconds"
        ))
    }
}
