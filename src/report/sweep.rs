//! Serde types of the gain map `delaycert.sweep/1` that `sweep` writes (whole or one shard) and
//! `merge` reads and writes (docs/formats.md section 11). Types only, no logic: the job is
//! [`crate::pipeline::sweep`], the merge [`crate::pipeline::merge`].
//!
//! The file holds no wall times, so that a sweep is a pure function of its input, its settings
//! and its grid: the same run on one machine or in N shards merged gives the same bytes.

use serde::{Deserialize, Serialize};

use super::{InputInfo, MarginValue, ToolInfo, Verdict};
use crate::criteria::ksection::SearchSettings;
use crate::criteria::DelayClass;
use crate::model::Formulation;

/// Schema tag of the gain map this version writes.
pub const SWEEP_SCHEMA: &str = "delaycert.sweep/1";

/// The `--criterion` value (and `settings.criterion` in the map) that computes only the exact
/// margin of every cell.
pub const MARGIN_ONLY: &str = "none";

/// How the values of an axis are spaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spacing {
    /// `from + (to - from) i / (count - 1)`.
    Linear,
    /// `from (to / from)^(i / (count - 1))` (`--eta1 log:A:B:N`).
    Log,
}

/// One axis of the grid: `count` values from `from` to `to` (both included).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// First value.
    pub from: f64,
    /// Last value (equal to `from` when `count` is 1).
    pub to: f64,
    /// Number of values, at least 1.
    pub count: usize,
    /// Linear or logarithmic spacing.
    pub spacing: Spacing,
}

/// The grid of gains: every combination of the axes' values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridInfo {
    /// Position-coupling gain.
    pub eta1: Axis,
    /// Velocity-coupling gain.
    pub eta2: Axis,
    /// Uniform pinning gain of every ship; null: the file's pinning in every cell.
    pub pinning: Option<Axis>,
    /// Number of cells of the whole grid (`eta1.count x eta2.count x pinning.count`); cell
    /// `index = i1 + n1 (i2 + n2 ip)`, eta1 varying fastest.
    pub cells: u64,
}

/// A deterministic slice of the grid: the cells whose index is `index` modulo `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardInfo {
    /// 0-based shard number, below `count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

/// The file's own gains (the point the plots mark).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileGains {
    /// `controller.eta1`.
    pub eta1: f64,
    /// `controller.eta2`.
    pub eta2: f64,
    /// `controller.pinning`, one value per ship.
    pub pinning: Vec<f64>,
}

/// Everything the cells' numbers depend on besides the input and the grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSettings {
    /// The criterion's spec, or `none` (exact margin only).
    pub criterion: String,
    /// The criterion's theorem (null for `none`).
    pub citation: Option<String>,
    /// The delays the certificates cover.
    pub delay_class: DelayClass,
    /// Coordinates of E and F.
    pub formulation: Formulation,
    /// The delay search of every cell (as `certify`'s).
    pub search: SearchSettings,
    /// The criterion's own settings (null for `none`).
    pub criterion_settings: serde_json::Value,
    /// `--require-delay`, when given (it overrides the file's `delay.required`).
    pub require_delay: Option<f64>,
    /// `--allow-inconsistent-spacing`.
    pub allow_inconsistent_spacing: bool,
    /// Whether every finite exact margin was confirmed by the rightmost roots just below and
    /// above it (always with a criterion, as `certify` does; `--confirm-margin` with `none`).
    pub margin_confirmed: bool,
    /// `--best`: the best cell is refined by a local search.
    pub refine_best: bool,
    /// `--decompose` of every cell (a map written before the decomposition reads as `none`).
    #[serde(default = "undecomposed")]
    pub decompose: crate::structure::DecomposeMode,
}

fn undecomposed() -> crate::structure::DecomposeMode {
    crate::structure::DecomposeMode::None
}

/// One cell of the grid: its gains and what is known of them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cell {
    /// Position in the whole grid (see [`GridInfo::cells`]).
    pub index: u64,
    /// Position-coupling gain.
    pub eta1: f64,
    /// Velocity-coupling gain.
    pub eta2: f64,
    /// The uniform pinning gain of the cell (swept, or the file's when every ship has the same);
    /// null when the file pins its ships differently and pinning is not swept.
    pub pinning: Option<f64>,
    /// The exact delay margin: seconds, `"inf"`, or null (unstable without delay, or not
    /// computed: see `note`).
    pub exact_margin: MarginValue,
    /// The largest proven delay (0 when none); null with `--criterion none`.
    pub certified_delay: Option<f64>,
    /// `certified_delay / exact_margin` when both are finite; null otherwise.
    pub ratio: Option<f64>,
    /// Whether the certified delay reaches the required delay; null without a requirement or a
    /// criterion.
    pub meets_requirement: Option<bool>,
    /// The block whose certified delay sets the cell's, in words (`mode mu = 3 of component
    /// {asv5, asv6}`), when the system splits into blocks; null for a single block.
    pub binding: Option<String>,
    /// The cell's verdict as `certify` would give it; null with `--criterion none`.
    pub verdict: Option<Verdict>,
    /// Why a number is missing (the exact margin could not be computed), or null.
    pub note: Option<String>,
}

/// What "best" maximises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BestBy {
    /// The certified delay (a criterion was given).
    CertifiedDelay,
    /// The finite exact margin (`--criterion none`).
    ExactMargin,
}

/// The best cell and, with `--best`, the local search from it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Best {
    /// What is maximised.
    pub by: BestBy,
    /// Index of the best cell (ties: the smallest index).
    pub index: u64,
    /// Its eta1.
    pub eta1: f64,
    /// Its eta2.
    pub eta2: f64,
    /// Its pinning (as in [`Cell::pinning`]).
    pub pinning: Option<f64>,
    /// Its value of `by`, seconds.
    pub value: f64,
    /// The local search from it (`--best`), or null.
    pub refined: Option<Refined>,
}

/// The result of the local search from the best cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refined {
    /// The method (`compass search`).
    pub method: String,
    /// Cells computed by the search (grid cells it visits are not computed again).
    pub evaluations: usize,
    /// The last poll step, in grid spacings (the resolution of the refined point).
    pub step: f64,
    /// Position-coupling gain.
    pub eta1: f64,
    /// Velocity-coupling gain.
    pub eta2: f64,
    /// Pinning (as in [`Cell::pinning`]).
    pub pinning: Option<f64>,
    /// As in [`Cell::exact_margin`].
    pub exact_margin: MarginValue,
    /// As in [`Cell::certified_delay`].
    pub certified_delay: Option<f64>,
    /// As in [`Cell::ratio`].
    pub ratio: Option<f64>,
    /// As in [`Cell::meets_requirement`].
    pub meets_requirement: Option<bool>,
    /// As in [`Cell::binding`].
    pub binding: Option<String>,
    /// As in [`Cell::verdict`].
    pub verdict: Option<Verdict>,
}

/// Counts over the cells of the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSummary {
    /// Cells in the file.
    pub cells: u64,
    /// Cells stable without delay with a computed margin.
    pub stable: u64,
    /// Cells with a positive certified delay.
    pub certified: u64,
    /// Cells meeting the requirement.
    pub meeting_requirement: u64,
    /// Cells whose verdict is inconclusive.
    pub inconclusive: u64,
}

/// The gain map: `sweep --output`, one shard of it (`--shard`), or `merge`'s result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepReport {
    /// [`SWEEP_SCHEMA`].
    pub schema: String,
    /// The tool that wrote it.
    pub tool: ToolInfo,
    /// The topology file (sha256 of its bytes).
    pub input: InputInfo,
    /// The topology's name.
    pub name: String,
    /// The file's own gains.
    pub file_gains: FileGains,
    /// The requirement the cells are judged against (`--require-delay` or the file's), seconds.
    pub required_delay: Option<f64>,
    /// The grid.
    pub grid: GridInfo,
    /// The settings.
    pub settings: SweepSettings,
    /// The shard this file holds, or null for the whole grid.
    pub shard: Option<ShardInfo>,
    /// The cells, by increasing index.
    pub cells: Vec<Cell>,
    /// The best cell of the whole grid (null in a shard, and when no cell has a positive value).
    pub best: Option<Best>,
    /// Counts over `cells`.
    pub summary: SweepSummary,
}
