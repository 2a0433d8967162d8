//! The fleet model: topology files, their validation, and the delayed closed loop
//! `w' = E w + F w(t - tau)` (paper eqs. 47, 52, 54; docs/math.md sections 1-3).
//!
//! Reading a file: [`topology`] reads and hashes it and assembles the sections, each checked by
//! its own module ([`file`](mod@file) for the JSON layout, [`sections`], [`graph_forms`],
//! [`formation`], [`general`], [`fleet`]); [`limits`] documents what a file may contain.
//!
//! Everything downstream (certificate, exact margin, simulation) consumes the types defined
//! here: [`Topology`] (what a file says, validated), [`Fleet`] (ships, graph, gains, formation)
//! and [`DelaySystem`] (E and F in a chosen [`Formulation`]).

pub mod closed_loop;
pub mod error;
pub mod examples;
pub mod file;
pub mod fleet;
pub mod formation;
pub mod general;
pub mod generators;
pub mod graph;
pub mod graph_forms;
pub mod json;
pub mod limits;
pub mod scenario;
pub mod sections;
pub mod topology;

pub use error::ModelError;
pub use scenario::Scenario;

use faer::Mat;

/// Which coordinates E and F are written in (docs/math.md sections 2-3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Formulation {
    /// Disagreement coordinates relative to a reference ship: `2n - 1` states when pinned,
    /// `2n - 2` when unpinned. The default; certifiable.
    #[default]
    Reduced,
    /// The paper's literal eq. 54 (`2n` states). `E + F` is singular (`L 1 = 0`), so eq. 66 is
    /// infeasible at every delay; kept so users can see why.
    Paper,
    /// A general system given directly as `system: {E, F}` in the file.
    General,
}

impl Formulation {
    /// The name used in files, reports and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Formulation::Reduced => "reduced",
            Formulation::Paper => "paper",
            Formulation::General => "general",
        }
    }
}

/// The linear retarded delay system `w'(t) = E w(t) + F w(t - tau)` with one constant delay.
#[derive(Clone, Debug)]
pub struct DelaySystem {
    /// Coefficient of the undelayed state.
    pub e: Mat<f64>,
    /// Coefficient of the delayed state.
    pub f: Mat<f64>,
    /// The coordinates these matrices are written in.
    pub formulation: Formulation,
}

impl DelaySystem {
    /// State dimension N (E and F are N x N).
    pub fn dim(&self) -> usize {
        self.e.nrows()
    }
}

/// A validated fleet: the ships, the communication graph, the controller gains of eq. 47 and
/// the desired formation.
#[derive(Clone, Debug)]
pub struct Fleet {
    /// Ship names (default `ship1..shipN`).
    pub names: Vec<String>,
    /// Adjacency `a_ij >= 0` (`a_ij > 0`: ship i receives from ship j), zero diagonal.
    pub adjacency: Mat<f64>,
    /// Laplacian `L = D - A`.
    pub laplacian: Mat<f64>,
    /// Position-coupling gain `eta1 > 0`.
    pub eta1: f64,
    /// Velocity-coupling gain `eta2 > 0`.
    pub eta2: f64,
    /// Pinning gains `b_i >= 0` (`b_i > 0`: ship i tracks the reference velocity).
    pub pinning: Vec<f64>,
    /// Desired position of each ship relative to the formation centre, metres, if given.
    pub offsets: Option<Vec<[f64; 2]>>,
}

impl Fleet {
    /// Number of ships n.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True when the fleet has no ships (never the case for a validated fleet).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// True when some ship is pinned (`b_i > 0`), i.e. the reduced system has `2n - 1` states.
    pub fn is_pinned(&self) -> bool {
        self.pinning.iter().any(|&b| b > 0.0)
    }
}

/// What the file describes: a fleet under the consensus controller, or a general delay system.
#[derive(Clone, Debug)]
pub enum Plant {
    /// A formation of ships (the product's main case).
    Fleet(Fleet),
    /// `system: {E, F}` given directly (benchmarks, textbook examples).
    General(DelaySystem),
}

/// A topology file, read and validated.
#[derive(Clone, Debug)]
pub struct Topology {
    /// `name` field (defaults to the file stem).
    pub name: String,
    /// `description` field, if any.
    pub description: Option<String>,
    /// The path it was read from, as given.
    pub path: String,
    /// sha256 of the file's bytes, lowercase hex.
    pub sha256: String,
    /// The fleet or general system.
    pub plant: Plant,
    /// `delay.required`, seconds.
    pub required_delay: Option<f64>,
    /// The simulation scenario (defaults filled in).
    pub scenario: Scenario,
}
