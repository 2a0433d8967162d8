//! Serde types of the JSON delaycert writes (docs/formats.md): the report `delaycert.report/2`
//! that `certify` writes and `verify` reads, the `system` object shared with `inspect`, and the
//! previous schema [`v1`], which `verify` still reads. Types only, no logic.
#![allow(non_snake_case)] // E, F are the paper's names.

pub mod sweep;
pub mod v1;

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::criteria::ksection::SearchSettings;
use crate::criteria::{Coverage, DelayClass};
use crate::model::Formulation;
use crate::structure::DecomposeMode;

pub use crate::spectral::summary::SystemSummary;

/// Schema tag of the report this version writes.
pub const REPORT_SCHEMA: &str = "delaycert.report/2";

/// A dense matrix as rows of numbers (JSON `[[...], ...]`).
pub type Rows = Vec<Vec<f64>>;

/// The tool that wrote a report.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ToolInfo {
    /// Always `delaycert`.
    pub name: String,
    /// Crate version.
    pub version: String,
}

/// The input a report was computed from.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InputInfo {
    /// Path as given on the command line.
    pub path: String,
    /// sha256 of the file's bytes, lowercase hex.
    pub sha256: String,
}

/// How the largest certifiable delay was bracketed.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SearchInfo {
    /// Largest delay proven (the certified delay).
    pub lower: f64,
    /// Smallest delay not certified, or the exact margin when that closed the bracket.
    pub upper: f64,
    /// Bisection tolerance, seconds.
    pub tolerance: f64,
    /// Number of SDP solves.
    pub solves: usize,
    /// Delays where the solver stayed undecided after its retries (treated as not certified).
    #[serde(default)]
    pub undecided: Vec<f64>,
    /// Delays where the solver claimed feasibility but the exact check refused the matrices.
    #[serde(default)]
    pub refused: Vec<f64>,
    /// Why the search stopped before its bracket closed (`--time-limit`, an interrupt); null
    /// when it ran to the end. The certified delay is then still proven, but a longer search
    /// might certify more.
    #[serde(default)]
    pub stopped: Option<String>,
}

/// What a block of a certificate stands for (docs/math.md section 4a).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum BlockKind {
    /// The whole system, undecomposed (`--decompose none`, or a system that does not split).
    Full,
    /// A strongly connected component of the fleet, certified whole (its ships are not pinned
    /// alike, or its eigenvalues cannot be enclosed separately). `component` indexes
    /// `decomposition.components`.
    Component {
        /// The component.
        component: usize,
    },
    /// The pinned root component's consensus velocity `q' = -eta2 b q` (1 state, F = 0).
    Velocity {
        /// The component.
        component: usize,
        /// Its common pinning gain.
        b: f64,
    },
    /// The modes of a component pinned alike whose eigenvalues `mu` of `L_CC` lie in the disk
    /// `|mu - center| <= radius`: the certificate is proven for every such `mu` (a real block
    /// when `center` is real and the disk holds only real eigenvalues, else the 4-state block of
    /// a complex pair).
    Mode {
        /// The component.
        component: usize,
        /// Its common pinning gain.
        b: f64,
        /// Centre of the disk, `[re, im]`.
        center: [f64; 2],
        /// Radius of the disk (0: exactly the centre).
        radius: f64,
        /// Every eigenvalue in the disk is real: the 2-state block of a real mode (else the
        /// 4-state block of a complex pair, proven for every `mu` in the disk).
        real: bool,
        /// Eigenvalues of `L_CC` in the disk, with multiplicity (a complex pair counts once: its
        /// conjugate is covered by the same 4-state block).
        count: usize,
    },
    /// A strongly connected set of states of a general system (0-based state indices).
    States {
        /// The states.
        states: Vec<usize>,
    },
}

/// One block's certificate: everything `verify` needs to prove it without a solver.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BlockCertificate {
    /// Index of the block (0 for an undecomposed system).
    pub block: usize,
    /// What the block stands for (`{"kind": "full"}`, `{"kind": "mode", ...}`).
    pub part: BlockKind,
    /// The delay h this certificate was computed at (it covers what `coverage` says up to h).
    pub delay: f64,
    /// E of the block's `w' = E w + F w(t - tau)`.
    pub E: Rows,
    /// F of the block.
    pub F: Rows,
    /// The criterion's unknowns by name (eq. 66: `P`, `Q`, `R`).
    pub unknowns: BTreeMap<String, Rows>,
    /// Strictness margin the solver reported for its normalised problem.
    pub margin: f64,
    /// Rigorous lower bound of the smallest eigenvalue of every condition, proven in exact
    /// arithmetic when the report was written.
    pub proven_margin: Option<f64>,
}

/// The certificate of the whole system: a criterion, what it covers, one proof per block.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Certificate {
    /// The criterion's spec (`eq66`): `verify` dispatches on it.
    pub criterion: String,
    /// Which delays the certificate covers.
    pub coverage: Coverage,
    /// The certified delay: the smallest of the blocks' delays.
    pub delay: f64,
    /// The blocks' certificates.
    pub blocks: Vec<BlockCertificate>,
}

/// A delay margin in JSON: a number, the string `"inf"` (stable for every delay), or null
/// (unstable without delay, or not computed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MarginValue {
    /// Finite, seconds.
    Finite(f64),
    /// Stable for every constant delay.
    Infinite,
    /// Unstable without delay, or not computed.
    None,
}

impl MarginValue {
    /// The finite value, if any.
    pub fn finite(self) -> Option<f64> {
        match self {
            MarginValue::Finite(t) => Some(t),
            _ => None,
        }
    }
}

impl Serialize for MarginValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            MarginValue::Finite(t) => s.serialize_f64(*t),
            MarginValue::Infinite => s.serialize_str("inf"),
            MarginValue::None => s.serialize_none(),
        }
    }
}

impl<'de> Deserialize<'de> for MarginValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::Null => Ok(MarginValue::None),
            serde_json::Value::String(s) if s == "inf" => Ok(MarginValue::Infinite),
            serde_json::Value::Number(n) => n
                .as_f64()
                .map(MarginValue::Finite)
                .ok_or_else(|| serde::de::Error::custom("delay margin out of range")),
            other => Err(serde::de::Error::custom(format!(
                "expected a number, \"inf\" or null, found {other}"
            ))),
        }
    }
}

/// The exact delay margin (informational in a report: `verify` does not re-prove it).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExactInfo {
    /// Number, `"inf"` or null.
    pub delay_margin: MarginValue,
    /// Frequency of the first crossing, rad/s (null when there is none).
    pub crossing_frequency: Option<f64>,
}

/// One simulation cross-check.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CrossCheck {
    /// `linear` or `ship`.
    pub model: String,
    /// Delay simulated, seconds.
    pub delay: f64,
    /// Whether the formation error decayed.
    pub converged: bool,
    /// Exponential rate fitted to the error envelope, 1/s.
    pub decay_rate: f64,
    /// Real part of the rightmost characteristic root at this delay, 1/s (when computed).
    #[serde(default)]
    pub rightmost_root_real: Option<f64>,
    /// Whether this outcome is what the certificate and margin predict.
    #[serde(default)]
    pub as_expected: Option<bool>,
}

/// The delay requirement of the CI gate.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Requirement {
    /// Required delay, seconds.
    pub delay: f64,
    /// Whether the certified delay reaches it (compared exactly).
    pub met: bool,
}

/// The answer of `certify`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// A positive delay is certified, and the requirement (if any) is met (exit 0).
    Certified,
    /// Nothing is certified (exit 1).
    NotCertified,
    /// A delay is certified but less than required (exit 1).
    RequirementNotMet,
    /// The solver could not decide where it mattered (exit 3).
    Inconclusive,
}

impl Verdict {
    /// The name in reports and text output.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Certified => "certified",
            Verdict::NotCertified => "not-certified",
            Verdict::RequirementNotMet => "requirement-not-met",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Gains that replaced the file's (`--eta1`, `--eta2`, `--pinning`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Overrides {
    /// `--eta1`.
    pub eta1: Option<f64>,
    /// `--eta2`.
    pub eta2: Option<f64>,
    /// `--pinning`, one value per ship.
    pub pinning: Option<Vec<f64>>,
}

/// Every setting a certify run used.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// Coordinates of E and F.
    pub formulation: Formulation,
    /// The delay search.
    pub search: SearchSettings,
    /// The criterion's own settings (its solver tolerances, thresholds).
    pub criterion: serde_json::Value,
    /// `--require-delay`, when given (it overrides the file's `delay.required`).
    #[serde(default)]
    pub require_delay: Option<f64>,
    /// Whether the simulation cross-checks ran.
    pub simulation: bool,
    /// `--allow-inconsistent-spacing` (needed to load the input again).
    #[serde(default)]
    pub allow_inconsistent_spacing: bool,
    /// Gain overrides, when any.
    #[serde(default)]
    pub overrides: Option<Overrides>,
    /// `--decompose`: how far the system was split before solving (a report written before the
    /// decomposition existed reads as `none`).
    #[serde(default = "undecomposed")]
    pub decompose: DecomposeMode,
}

fn undecomposed() -> DecomposeMode {
    DecomposeMode::None
}

/// How one strongly connected component of the fleet was certified.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ComponentInfo {
    /// Position in the topological order of the condensation (0 is the root).
    pub index: usize,
    /// Its ships, by name.
    pub ships: Vec<String>,
    /// The root component (it listens to no other).
    pub root: bool,
    /// The components it listens to directly.
    pub upstream: Vec<usize>,
    /// The common pinning gain when every ship of the component has the same one, else null.
    pub pinning: Option<f64>,
    /// `modes` (one block per eigenvalue disk, plus the consensus velocity of a pinned root) or
    /// `whole` (one block of the component's own size).
    pub treatment: String,
    /// Why it was certified whole (null when split into modes).
    pub reason: Option<String>,
}

/// The split the certificate is proven over (docs/math.md section 4a).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DecompositionInfo {
    /// `--decompose`.
    pub mode: DecomposeMode,
    /// One line: ships, components, modes, whole blocks.
    pub summary: String,
    /// Per component, in topological order (empty for a general system or `none`).
    pub components: Vec<ComponentInfo>,
    /// Number of blocks certified (`certificate.blocks` holds one per block).
    pub blocks: usize,
    /// The block that sets the certified delay (index into `certificate.blocks`).
    pub binding: Option<usize>,
    /// The binding block in words.
    pub binding_description: Option<String>,
    /// The binding block spans an invariant subspace (a sink component, or a mode of a fleet
    /// pinned alike): by the compression lemma no certificate of the criterion for the whole
    /// fleet reaches further, so the certified delay is the criterion's supremum for the fleet,
    /// not only a lower bound.
    pub supremum: bool,
}

/// Wall times in milliseconds: the only fields that differ between two runs on the same input.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// The certificate's split (the eigenvalue enclosures), the search and the proofs.
    pub certify: f64,
    /// The exact split (components, eigenvalues), the decision at tau = 0 and the exact margin.
    pub exact: f64,
    /// The simulation cross-checks.
    pub simulate: f64,
}

/// The report `delaycert.report/2` (docs/formats.md).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Report {
    /// Always [`REPORT_SCHEMA`].
    pub schema: String,
    /// Who wrote it.
    pub tool: ToolInfo,
    /// What it was computed from.
    pub input: InputInfo,
    /// The system that was certified.
    pub system: SystemSummary,
    /// The criterion's spec (`eq66`).
    pub criterion: String,
    /// The theorem the criterion implements.
    pub citation: String,
    /// The delay class the certificate had to cover.
    pub delay_class: DelayClass,
    /// Largest delay proven; 0 when none.
    pub certified_delay: f64,
    /// Bracket of the search.
    pub search: SearchInfo,
    /// The certificate (null when nothing was certified).
    pub certificate: Option<Certificate>,
    /// Exact delay margin.
    pub exact: ExactInfo,
    /// `certified_delay / exact.delay_margin` (null when the margin is not finite).
    pub conservatism: Option<f64>,
    /// Simulation cross-checks.
    pub crosscheck: Vec<CrossCheck>,
    /// Requirement of the gate, if any.
    pub requirement: Option<Requirement>,
    /// The answer.
    pub verdict: Verdict,
    /// Every setting used.
    pub settings: Settings,
    /// The split the certificate is proven over (null in reports written before it existed).
    #[serde(default)]
    pub decomposition: Option<DecompositionInfo>,
    /// Wall times, milliseconds.
    pub timing_ms: Timing,
}
