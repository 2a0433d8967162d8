//! The `scenario` section of a topology file: what `simulate` runs (initial states, reference
//! motion, duration, delay profile, ship parameters). Every field has a default, so a file
//! without a scenario still simulates.
//!
//! Owned by the simulation work; `topology` calls [`Scenario::from_json`].

use serde::Deserialize;
use std::fmt;

/// Initial state of one ship.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// Position `[x, y]`, metres.
    pub position: [f64; 2],
    /// Speed over ground, m/s.
    #[serde(default)]
    pub speed: f64,
    /// Heading, radians (0 = +x axis, counter-clockwise).
    #[serde(default)]
    pub heading: f64,
}

/// The reference (virtual leader) motion the pinned ships track.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Reference speed `v_o`, m/s.
    #[serde(default = "default_ref_speed")]
    pub speed: f64,
    /// Reference heading, radians.
    #[serde(default)]
    pub heading: f64,
}

impl Default for Reference {
    fn default() -> Self {
        Reference { speed: default_ref_speed(), heading: 0.0 }
    }
}

fn default_ref_speed() -> f64 {
    1.0
}

fn default_duration() -> f64 {
    200.0
}

/// The whole scenario, defaults filled in.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// One initial state per ship; `None` means the default spread-out start.
    #[serde(default)]
    pub initial: Option<Vec<InitialState>>,
    /// Reference motion.
    #[serde(default)]
    pub reference: Reference,
    /// Simulated time, seconds.
    #[serde(default = "default_duration")]
    pub duration: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario { initial: None, reference: Reference::default(), duration: default_duration() }
    }
}

/// What is wrong with a `scenario` section. `field` is a JSON path such as
/// `scenario.initial[2].speed`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// JSON path of the offending field.
    pub field: String,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

impl std::error::Error for ScenarioError {}

impl Scenario {
    /// Parses and validates a `scenario` value for a fleet of `ships` ships (`None`: absent).
    pub fn from_json(value: Option<&serde_json::Value>, ships: usize) -> Result<Scenario, ScenarioError> {
        let Some(value) = value else { return Ok(Scenario::default()) };
        let sc: Scenario = serde_json::from_value(value.clone())
            .map_err(|e| ScenarioError { field: "scenario".into(), message: e.to_string() })?;
        if let Some(init) = &sc.initial {
            if init.len() != ships {
                return Err(ScenarioError {
                    field: "scenario.initial".into(),
                    message: format!(
                        "has {} initial states but the graph has {} ships; give one per ship, in the order of `ships`",
                        init.len(),
                        ships
                    ),
                });
            }
        }
        if !(sc.duration.is_finite() && sc.duration > 0.0) {
            return Err(ScenarioError {
                field: "scenario.duration".into(),
                message: format!("must be a positive number of seconds, got {}", sc.duration),
            });
        }
        Ok(sc)
    }
}
