//! The types of the `scenario` section (what a fleet simulation runs), their defaults, and the
//! range checks of [`Scenario::validate`]. Reading them from JSON is `parse`'s job.

use super::delay_profile::DelayProfileSpec;
use super::error::ScenarioError;
use super::model_kind::ModelKind;
use super::reference::Reference;
use super::ship_params::ShipParams;
use crate::format::short;

/// Initial state of one ship.
#[derive(Clone, Debug, PartialEq)]
pub struct InitialState {
    /// Position `[x, y]`, metres.
    pub position: [f64; 2],
    /// Speed over ground, m/s (default 0).
    pub speed: f64,
    /// Heading, radians (0 = +x axis, counter-clockwise; default 0).
    pub heading: f64,
}

fn default_duration() -> f64 {
    200.0
}
fn default_step() -> f64 {
    0.05
}
fn default_threshold() -> f64 {
    0.1
}
fn default_sample_interval() -> f64 {
    0.1
}
fn default_seed() -> u64 {
    1
}

/// A ship named in `link_delays`: its name from `ships` or its 1-based index.
#[derive(Clone, Debug, PartialEq)]
pub enum ShipRef {
    /// 1-based index.
    Index(usize),
    /// Name from `ships`.
    Name(String),
}

impl ShipRef {
    /// Resolves to a 0-based index against the fleet's names.
    pub fn resolve(&self, names: &[String]) -> Option<usize> {
        match self {
            ShipRef::Index(i) => (*i >= 1 && *i <= names.len()).then(|| i - 1),
            ShipRef::Name(s) => names.iter().position(|n| n == s),
        }
    }
}

impl std::fmt::Display for ShipRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShipRef::Index(i) => write!(f, "ship number {i}"),
            ShipRef::Name(s) => write!(f, "ship `{s}`"),
        }
    }
}

/// One link with its own delay profile.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkDelay {
    /// The sending ship.
    pub from: ShipRef,
    /// The receiving ship.
    pub to: ShipRef,
    /// Profile, `--delay-profile` syntax.
    pub profile: DelayProfileSpec,
}

/// The whole scenario, defaults filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// One initial state per ship; `None` means the default spread-out start.
    pub initial: Option<Vec<InitialState>>,
    /// Reference motion.
    pub reference: Reference,
    /// Simulated time, seconds (default 200).
    pub duration: f64,
    /// Whether the file gave `duration`. When it did not (and no `--duration` is given), a
    /// fleet run whose verdict is still open after `duration` goes on until it is decided or
    /// reaches the work cap (see `fleet`).
    pub duration_given: bool,
    /// Fleet model (default `linear`; `--model` overrides).
    pub model: ModelKind,
    /// Delay profile (default `constant`; `--delay-profile` overrides).
    pub delay_profile: Option<DelayProfileSpec>,
    /// Links with their own profile.
    pub link_delays: Vec<LinkDelay>,
    /// Seed of the random profiles (default 1; `--seed` overrides).
    pub seed: u64,
    /// Largest integration step, s (default 0.05; the run may take a shorter one, see
    /// `fleet`).
    pub step: f64,
    /// Formation error below which the fleet counts as converged, m (default 0.1).
    pub threshold: f64,
    /// Spacing of the recorded time series (CSV, plots), s (default 0.1).
    pub sample_interval: f64,
    /// Ship-model parameters and limits.
    pub ship: ShipParams,
    /// The file the scenario was read from (errors name it), when there is one.
    pub source: Option<String>,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            initial: None,
            reference: Reference::default(),
            duration: default_duration(),
            duration_given: false,
            model: ModelKind::Linear,
            delay_profile: None,
            link_delays: Vec::new(),
            seed: default_seed(),
            step: default_step(),
            threshold: default_threshold(),
            sample_interval: default_sample_interval(),
            ship: ShipParams::default(),
            source: None,
        }
    }
}

fn err(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::invalid(field, message)
}

fn positive(field: &str, v: f64, what: &str) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(
            field,
            format!("is {}; give a positive number of {what}", short(v)),
        ))
    }
}

impl Scenario {
    /// Checks ranges and sizes for a fleet of `ships` ships (a general system has none and
    /// ignores the scenario). The length of a run is checked by the simulation itself, against
    /// its work cap.
    pub fn validate(&self, ships: usize) -> Result<(), ScenarioError> {
        if let Some(init) = &self.initial {
            if ships > 0 && init.len() != ships {
                return Err(err(
                    "scenario.initial",
                    format!(
                        "has {} initial states but the graph has {} ships; give one per ship, in the order of `ships`",
                        init.len(),
                        ships
                    ),
                ));
            }
            for (i, s) in init.iter().enumerate() {
                for (name, v) in [
                    ("position[0]", s.position[0]),
                    ("position[1]", s.position[1]),
                    ("speed", s.speed),
                    ("heading", s.heading),
                ] {
                    if !v.is_finite() {
                        return Err(err(
                            format!("scenario.initial[{i}].{name}"),
                            "must be a finite number",
                        ));
                    }
                }
            }
        }
        positive("scenario.duration", self.duration, "seconds")?;
        positive("scenario.step", self.step, "seconds")?;
        positive("scenario.threshold", self.threshold, "metres")?;
        positive("scenario.sample_interval", self.sample_interval, "seconds")?;
        let r = &self.reference;
        for (name, v) in [
            ("speed", r.speed),
            ("heading", r.heading),
            ("turn_rate", r.turn_rate),
            ("x_rate", r.x_rate),
            ("amplitude", r.amplitude),
            ("omega", r.omega),
        ] {
            if !v.is_finite() {
                return Err(err(
                    format!("scenario.reference.{name}"),
                    "must be a finite number",
                ));
            }
        }
        let s = &self.ship;
        positive("scenario.ship.tau_v", s.tau_v, "seconds")?;
        positive("scenario.ship.tau_psi", s.tau_psi, "seconds")?;
        positive("scenario.ship.speed_guard", s.speed_guard, "m/s")?;
        if let Some(a) = s.accel_max {
            positive("scenario.ship.accel_max", a, "m/s^2")?;
        }
        if let Some(a) = s.turn_rate_max {
            positive("scenario.ship.turn_rate_max", a, "rad/s")?;
        }
        if let (Some(lo), Some(hi)) = (s.speed_min, s.speed_max) {
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(err(
                    "scenario.ship.speed_min",
                    format!(
                        "{} exceeds speed_max {}; give speed_min <= speed_max",
                        short(lo),
                        short(hi)
                    ),
                ));
            }
        }
        for (name, v) in [
            ("speed_gain", s.speed_gain),
            ("heading_gain", s.heading_gain),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(err(
                    format!("scenario.ship.{name}"),
                    format!("is {}; give a number >= 0 (0: off)", short(v)),
                ));
            }
        }
        for (name, v) in [("speed_min", s.speed_min), ("speed_max", s.speed_max)] {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(err(
                        format!("scenario.ship.{name}"),
                        "must be a finite number of m/s (or null: no limit)",
                    ));
                }
            }
        }
        Ok(())
    }
}
