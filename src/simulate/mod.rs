//! Closed-loop simulation under delay: a DDE integrator ([`dde`], RK4 with a cubic Hermite
//! history); the fleet models behind one trait ([`fleet_model`]): the linear double integrator
//! ([`linear`], docs/math.md section 1) and the nonlinear ship model of the paper ([`ship`], eqs. 30,
//! 33, 48-51, docs/math.md section 8), both driven by the consensus law of eq. 47 ([`coupling`]); the
//! `scenario` section of a topology file ([`scenario`], with [`reference`](mod@reference) motions and
//! [`delay_profile`] syntax) and the delay of each link over time ([`profiles`]); metrics
//! ([`metrics`]); CSV and SVG output ([`output`], [`plot`]).
//!
//! Two entry points: [`simulate_system`] runs `w' = E w + F w(t - tau)` and measures its decay
//! rate (the cross-check of `certify`); [`simulate_fleet`] runs a fleet under a scenario and
//! measures formation error, convergence time and rates (`delaycert simulate`).
//!
//! Dependencies flow one way: the shared types live in leaf modules ([`error`], [`settings`],
//! [`outcome`], [`scenario`] and what it names); this file only declares and re-exports.

pub mod coupling;
pub mod dde;
pub mod error;
pub mod fleet;
pub mod fleet_model;
pub mod linear;
pub mod metrics;
pub mod outcome;
pub mod output;
pub mod plot;
pub mod profiles;
pub mod settings;
pub mod ship;
pub mod system;
pub mod verdict;

pub use error::{Quantity, Setting, SimError};
pub use fleet::{rightmost_root, simulate_fleet};
pub use fleet_model::{FleetModel, ShipStart};
pub use outcome::{Series, ShipSummary, SimOutcome};
pub use settings::{SimSettings, Spacing};
pub use system::{simulate_system, SystemRun, SystemRunOptions};
pub use verdict::{RootInfo, Verdict};
