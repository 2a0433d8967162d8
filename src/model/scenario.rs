//! The `scenario` section of a topology file: what `delaycert simulate` runs (initial states,
//! reference motion, duration, delay profile, ship parameters). Every field has a default, so a
//! file without a scenario still simulates. Parsed and validated by [`Scenario::from_json`],
//! which the topology loader calls; errors name the JSON path of the field.
//!
//! Format (all fields optional; units s, m, rad, m/s):
//!
//! ```json
//! "scenario": {
//!   "initial": [ {"position": [36, -5], "speed": 0.8, "heading": 0.59}, ... ],  // one per ship
//!   "reference": { "kind": "constant", "speed": 1.5, "heading": 0.785 },
//!   "duration": 200,
//!   "model": "linear",                   // or "ship"
//!   "delay_profile": "uniform:0.7:1.2:1.0",
//!   "link_delays": [ {"from": "asv2", "to": "asv1", "profile": "sine:1.0:0.2:20"} ],
//!   "seed": 1,
//!   "step": 0.05, "threshold": 0.1, "sample_interval": 0.1,
//!   "ship": { "tau_v": 1.0, "tau_psi": 1.0, "speed_max": 4.0, "accel_max": 0.5,
//!             "turn_rate_max": 0.3, "speed_guard": 0.05 }
//! }
//! ```
//!
//! - `reference.kind`: `constant` (`v_o = speed (cos heading, sin heading)`, the default),
//!   `circle` (the heading turns at `turn_rate` rad/s: Case I's circular motion), or `sine`
//!   (the path `x_R = x_rate t`, `y_R = amplitude sin(omega t)` rotated by `heading`: Case III
//!   uses `x_rate = 1, amplitude = 20, omega = 0.05`). The pinned ships track the reference
//!   *velocity* `v_o(t)` (eq. 47 has no reference position term); `start` only places the drawn
//!   reference path.
//! - `delay_profile` uses the syntax of `--delay-profile` ([`DelayProfileSpec`]); `link_delays`
//!   gives individual links (ship `to` receives from ship `from`; names or 1-based indices)
//!   their own profile.
//! - `ship`: the unicycle of paper eqs. 30, 33, 48-51. Limits default to none (then the ship
//!   model equals the double integrator exactly while `v > 0`, math.md section 8); `speed_gain`
//!   and `heading_gain` are the extra reference terms `c_i`, `b_i` of eqs. 50-51 (default 0: off).
//!
//! Owned by the simulation work; `topology` calls [`Scenario::from_json`].

use serde::Deserialize;
use std::fmt;
use std::str::FromStr;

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

/// Shape of the reference motion.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum ReferenceKind {
    /// Constant velocity `speed (cos heading, sin heading)`.
    #[default]
    Constant,
    /// Constant speed, heading `heading + turn_rate t` (circular motion).
    Circle,
    /// Path `x_R = x_rate t`, `y_R = amplitude sin(omega t)`, rotated by `heading`.
    Sine,
}

/// The reference (virtual leader) motion the pinned ships track.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Shape of the motion (default `constant`).
    #[serde(default)]
    pub kind: ReferenceKind,
    /// Reference speed `v_o`, m/s (constant and circle; default 1).
    #[serde(default = "default_ref_speed")]
    pub speed: f64,
    /// Reference heading, radians (initial heading for circle, path rotation for sine; default 0).
    #[serde(default)]
    pub heading: f64,
    /// Turn rate of the circle, rad/s (default 0.01).
    #[serde(default = "default_turn_rate")]
    pub turn_rate: f64,
    /// Along-track rate of the sine path, m/s (default 1).
    #[serde(default = "default_x_rate")]
    pub x_rate: f64,
    /// Amplitude of the sine path, m (default 20).
    #[serde(default = "default_amplitude")]
    pub amplitude: f64,
    /// Angular frequency of the sine path, rad/s (default 0.05).
    #[serde(default = "default_omega")]
    pub omega: f64,
    /// Where the drawn reference path starts, m (default: the mean initial position).
    #[serde(default)]
    pub start: Option<[f64; 2]>,
}

impl Default for Reference {
    fn default() -> Self {
        Reference {
            kind: ReferenceKind::Constant,
            speed: default_ref_speed(),
            heading: 0.0,
            turn_rate: default_turn_rate(),
            x_rate: default_x_rate(),
            amplitude: default_amplitude(),
            omega: default_omega(),
            start: None,
        }
    }
}

impl Reference {
    /// Reference velocity `v_o(t)`, m/s.
    pub fn velocity(&self, t: f64) -> [f64; 2] {
        match self.kind {
            ReferenceKind::Constant => [
                self.speed * self.heading.cos(),
                self.speed * self.heading.sin(),
            ],
            ReferenceKind::Circle => {
                let h = self.heading + self.turn_rate * t;
                [self.speed * h.cos(), self.speed * h.sin()]
            }
            ReferenceKind::Sine => {
                let (vx, vy) = (
                    self.x_rate,
                    self.amplitude * self.omega * (self.omega * t).cos(),
                );
                let (c, s) = (self.heading.cos(), self.heading.sin());
                [c * vx - s * vy, s * vx + c * vy]
            }
        }
    }

    /// Reference position relative to its start, `int_0^t v_o`, m (closed form).
    pub fn displacement(&self, t: f64) -> [f64; 2] {
        match self.kind {
            ReferenceKind::Constant => [
                self.speed * t * self.heading.cos(),
                self.speed * t * self.heading.sin(),
            ],
            ReferenceKind::Circle => {
                let w = self.turn_rate;
                if w.abs() < 1e-12 {
                    return [
                        self.speed * t * self.heading.cos(),
                        self.speed * t * self.heading.sin(),
                    ];
                }
                let (h0, h1) = (self.heading, self.heading + w * t);
                [
                    self.speed / w * (h1.sin() - h0.sin()),
                    -self.speed / w * (h1.cos() - h0.cos()),
                ]
            }
            ReferenceKind::Sine => {
                let (dx, dy) = (self.x_rate * t, self.amplitude * (self.omega * t).sin());
                let (c, s) = (self.heading.cos(), self.heading.sin());
                [c * dx - s * dy, s * dx + c * dy]
            }
        }
    }
}

fn default_ref_speed() -> f64 {
    1.0
}
fn default_turn_rate() -> f64 {
    0.01
}
fn default_x_rate() -> f64 {
    1.0
}
fn default_amplitude() -> f64 {
    20.0
}
fn default_omega() -> f64 {
    0.05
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
fn default_tau() -> f64 {
    1.0
}
fn default_guard() -> f64 {
    0.05
}

/// Which fleet model `simulate` integrates.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Double integrator per axis (math.md section 1): exactly the certified system.
    #[default]
    Linear,
    /// Unicycle with first-order speed and heading responses (eqs. 30, 33, 48-51).
    Ship,
}

impl ModelKind {
    /// Name used in files and output.
    pub fn as_str(self) -> &'static str {
        match self {
            ModelKind::Linear => "linear",
            ModelKind::Ship => "ship",
        }
    }
}

/// Parameters and limits of the ship model (paper eqs. 30, 33, 48-51).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShipParams {
    /// Speed response time constant `tau_v` of eq. 33, s (default 1).
    #[serde(default = "default_tau")]
    pub tau_v: f64,
    /// Heading response time constant `tau_psi` of eq. 30, s (default 1).
    #[serde(default = "default_tau")]
    pub tau_psi: f64,
    /// Lowest commanded speed, m/s (default: none).
    #[serde(default)]
    pub speed_min: Option<f64>,
    /// Highest commanded speed, m/s (default: none).
    #[serde(default)]
    pub speed_max: Option<f64>,
    /// Largest |v'|, m/s^2 (default: none).
    #[serde(default)]
    pub accel_max: Option<f64>,
    /// Largest |psi'|, rad/s (default: none).
    #[serde(default)]
    pub turn_rate_max: Option<f64>,
    /// Eq. 49 divides by v: below this |v| (m/s) it divides by the guard instead (default 0.05).
    #[serde(default = "default_guard")]
    pub speed_guard: f64,
    /// `c_i` of eq. 50, the pull of the speed toward the reference speed (default 0: off).
    #[serde(default)]
    pub speed_gain: f64,
    /// `b_i` of eq. 51, the pull of the heading toward the reference heading (default 0: off).
    #[serde(default)]
    pub heading_gain: f64,
}

impl Default for ShipParams {
    fn default() -> Self {
        ShipParams {
            tau_v: default_tau(),
            tau_psi: default_tau(),
            speed_min: None,
            speed_max: None,
            accel_max: None,
            turn_rate_max: None,
            speed_guard: default_guard(),
            speed_gain: 0.0,
            heading_gain: 0.0,
        }
    }
}

/// A ship named in `link_delays`: its name from `ships` or its 1-based index.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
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

/// One link with its own delay profile.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LinkDelay {
    /// The sending ship.
    pub from: ShipRef,
    /// The receiving ship.
    pub to: ShipRef,
    /// Profile, `--delay-profile` syntax.
    pub profile: DelayProfileSpec,
}

/// How the communication delay behaves in a simulation (`--delay-profile` syntax in brackets).
/// Random profiles draw from a seeded generator: the same seed gives the same run.
#[derive(Clone, Debug, PartialEq)]
pub enum DelayProfileSpec {
    /// `constant`: the `--delay` value on every link.
    Constant,
    /// `fixed:S`: the constant delay S on this link (for `link_delays`).
    Fixed(f64),
    /// `uniform:A:B:T`: one delay shared by all links, drawn uniformly in `[A, B]` and redrawn
    /// every `T` s (the paper's Case II: `uniform:0.7:1.2:1`).
    Uniform { low: f64, high: f64, period: f64 },
    /// `sine:MEAN:AMP:PERIOD`: `MEAN + AMP sin(2 pi t / PERIOD)` on every link.
    Sine { mean: f64, amp: f64, period: f64 },
    /// `per-link:A:B` (each link its own constant delay drawn in `[A, B]`) or `per-link:A:B:T`
    /// (each link its own delay, redrawn every `T` s independently).
    PerLink {
        low: f64,
        high: f64,
        period: Option<f64>,
    },
    /// `loss:P` or `loss:P:T`: packets sent every `T` s (default 0.1) arrive after the
    /// `--delay` value; each is lost with probability `P`, and the receiver holds the last
    /// packet that arrived.
    Loss { probability: f64, period: f64 },
}

impl DelayProfileSpec {
    /// Smallest delay the profile can produce, given the nominal `--delay` value.
    pub fn min_delay(&self, nominal: f64) -> f64 {
        match *self {
            DelayProfileSpec::Constant | DelayProfileSpec::Loss { .. } => nominal,
            DelayProfileSpec::Fixed(s) => s,
            DelayProfileSpec::Uniform { low, .. } | DelayProfileSpec::PerLink { low, .. } => low,
            DelayProfileSpec::Sine { mean, amp, .. } => (mean - amp.abs()).max(0.0),
        }
    }

    /// Largest delay the profile can produce (loss: plus the hold; see [`Self::max_lookback`]).
    pub fn max_delay(&self, nominal: f64) -> f64 {
        match *self {
            DelayProfileSpec::Constant | DelayProfileSpec::Loss { .. } => nominal,
            DelayProfileSpec::Fixed(s) => s,
            DelayProfileSpec::Uniform { high, .. } | DelayProfileSpec::PerLink { high, .. } => high,
            DelayProfileSpec::Sine { mean, amp, .. } => mean + amp.abs(),
        }
    }

    /// Mean delay of the profile (reported as the run's `delay`).
    pub fn mean_delay(&self, nominal: f64) -> f64 {
        match *self {
            DelayProfileSpec::Uniform { low, high, .. }
            | DelayProfileSpec::PerLink { low, high, .. } => 0.5 * (low + high),
            DelayProfileSpec::Sine { mean, .. } => mean,
            _ => self.min_delay(nominal),
        }
    }

    /// Whether the profile reads the `--delay` value.
    pub fn uses_nominal(&self) -> bool {
        matches!(
            self,
            DelayProfileSpec::Constant | DelayProfileSpec::Loss { .. }
        )
    }
}

impl fmt::Display for DelayProfileSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DelayProfileSpec::Constant => write!(f, "constant"),
            DelayProfileSpec::Fixed(s) => write!(f, "fixed:{s}"),
            DelayProfileSpec::Uniform { low, high, period } => {
                write!(f, "uniform:{low}:{high}:{period}")
            }
            DelayProfileSpec::Sine { mean, amp, period } => write!(f, "sine:{mean}:{amp}:{period}"),
            DelayProfileSpec::PerLink {
                low,
                high,
                period: None,
            } => write!(f, "per-link:{low}:{high}"),
            DelayProfileSpec::PerLink {
                low,
                high,
                period: Some(p),
            } => write!(f, "per-link:{low}:{high}:{p}"),
            DelayProfileSpec::Loss {
                probability,
                period,
            } => write!(f, "loss:{probability}:{period}"),
        }
    }
}

/// Syntax help shown in profile errors.
pub const PROFILE_SYNTAX: &str = "constant | fixed:S | uniform:A:B:T | sine:MEAN:AMP:PERIOD | \
per-link:A:B[:T] | loss:P[:T]  (seconds; P a probability in [0, 1))";

impl FromStr for DelayProfileSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.trim().split(':').collect();
        let nums: Result<Vec<f64>, String> = parts[1..]
            .iter()
            .map(|p| {
                p.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("`{p}` in `{s}` is not a number"))
            })
            .collect();
        let nums = nums?;
        let bad = |why: &str| {
            Err(format!(
                "delay profile `{s}`: {why}; syntax: {PROFILE_SYNTAX}"
            ))
        };
        if nums.iter().any(|v| !v.is_finite()) {
            return bad("numbers must be finite");
        }
        let spec = match (parts[0], nums.as_slice()) {
            ("constant", []) => DelayProfileSpec::Constant,
            ("fixed", [d]) => DelayProfileSpec::Fixed(*d),
            ("uniform", [a, b, t]) => DelayProfileSpec::Uniform {
                low: *a,
                high: *b,
                period: *t,
            },
            ("sine", [m, a, p]) => DelayProfileSpec::Sine {
                mean: *m,
                amp: *a,
                period: *p,
            },
            ("per-link", [a, b]) => DelayProfileSpec::PerLink {
                low: *a,
                high: *b,
                period: None,
            },
            ("per-link", [a, b, t]) => DelayProfileSpec::PerLink {
                low: *a,
                high: *b,
                period: Some(*t),
            },
            ("loss", [p]) => DelayProfileSpec::Loss {
                probability: *p,
                period: 0.1,
            },
            ("loss", [p, t]) => DelayProfileSpec::Loss {
                probability: *p,
                period: *t,
            },
            ("constant" | "fixed" | "uniform" | "sine" | "per-link" | "loss", _) => {
                return bad("wrong number of numbers")
            }
            _ => return bad("unknown kind"),
        };
        match &spec {
            DelayProfileSpec::Fixed(d) if *d < 0.0 => return bad("the delay must be >= 0"),
            DelayProfileSpec::Uniform { low, high, period }
            | DelayProfileSpec::PerLink {
                low,
                high,
                period: Some(period),
            } if !(0.0 <= *low && low <= high && *period > 0.0) => {
                return bad("need 0 <= A <= B and T > 0")
            }
            DelayProfileSpec::PerLink {
                low,
                high,
                period: None,
            } if !(0.0 <= *low && low <= high) => return bad("need 0 <= A <= B"),
            DelayProfileSpec::Sine { mean, amp, period }
                if !(*period > 0.0 && mean - amp.abs() >= 0.0) =>
            {
                return bad("need PERIOD > 0 and MEAN >= |AMP| (a delay cannot be negative)")
            }
            DelayProfileSpec::Loss {
                probability,
                period,
            } if !((0.0..1.0).contains(probability) && *period > 0.0) => {
                return bad("need 0 <= P < 1 and T > 0")
            }
            _ => {}
        }
        Ok(spec)
    }
}

impl<'de> Deserialize<'de> for DelayProfileSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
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
    /// Fleet model (default `linear`; `--model` overrides).
    #[serde(default)]
    pub model: ModelKind,
    /// Delay profile (default `constant`; `--delay-profile` overrides).
    #[serde(default)]
    pub delay_profile: Option<DelayProfileSpec>,
    /// Links with their own profile.
    #[serde(default)]
    pub link_delays: Vec<LinkDelay>,
    /// Seed of the random profiles (default 1; `--seed` overrides).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Nominal integration step, s (default 0.05).
    #[serde(default = "default_step")]
    pub step: f64,
    /// Formation error below which the fleet counts as converged, m (default 0.1).
    #[serde(default = "default_threshold")]
    pub threshold: f64,
    /// Spacing of the recorded time series (CSV, plots), s (default 0.1).
    #[serde(default = "default_sample_interval")]
    pub sample_interval: f64,
    /// Ship-model parameters and limits.
    #[serde(default)]
    pub ship: ShipParams,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            initial: None,
            reference: Reference::default(),
            duration: default_duration(),
            model: ModelKind::Linear,
            delay_profile: None,
            link_delays: Vec::new(),
            seed: default_seed(),
            step: default_step(),
            threshold: default_threshold(),
            sample_interval: default_sample_interval(),
            ship: ShipParams::default(),
        }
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

fn err(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError {
        field: field.into(),
        message: message.into(),
    }
}

fn positive(field: &str, v: f64, what: &str) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(
            field,
            format!("must be a positive number of {what}, got {v}"),
        ))
    }
}

impl Scenario {
    /// Parses and validates a `scenario` value for a fleet of `ships` ships (`None`: absent).
    pub fn from_json(
        value: Option<&serde_json::Value>,
        ships: usize,
    ) -> Result<Scenario, ScenarioError> {
        let Some(value) = value else {
            return Ok(Scenario::default());
        };
        let sc: Scenario =
            serde_json::from_value(value.clone()).map_err(|e| err("scenario", e.to_string()))?;
        sc.validate(ships)?;
        Ok(sc)
    }

    /// Checks ranges and sizes (also used after command-line overrides).
    pub fn validate(&self, ships: usize) -> Result<(), ScenarioError> {
        if let Some(init) = &self.initial {
            if init.len() != ships {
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
                if !(s.position.iter().all(|v| v.is_finite())
                    && s.speed.is_finite()
                    && s.heading.is_finite())
                {
                    return Err(err(
                        format!("scenario.initial[{i}]"),
                        "position, speed and heading must be finite numbers",
                    ));
                }
            }
        }
        positive("scenario.duration", self.duration, "seconds")?;
        if self.duration > 1e6 {
            return Err(err(
                "scenario.duration",
                format!("{} s is more than the cap of 1e6 s", self.duration),
            ));
        }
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
            if !(lo <= hi) {
                return Err(err(
                    "scenario.ship.speed_min",
                    format!("{lo} exceeds speed_max {hi}"),
                ));
            }
        }
        if !(s.speed_gain >= 0.0 && s.heading_gain >= 0.0) {
            return Err(err(
                "scenario.ship.speed_gain",
                "speed_gain and heading_gain must be >= 0",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn absent_scenario_gives_defaults() {
        assert_eq!(Scenario::from_json(None, 3).unwrap(), Scenario::default());
    }

    #[test]
    fn case_three_reference_and_profiles_parse() {
        let v = json!({
            "reference": {"kind": "sine", "x_rate": 1.0, "amplitude": 20.0, "omega": 0.05},
            "delay_profile": "uniform:0.7:1.2:1",
            "link_delays": [{"from": "asv2", "to": 1, "profile": "fixed:0.5"}],
            "model": "ship",
            "ship": {"speed_max": 3.0}
        });
        let sc = Scenario::from_json(Some(&v), 3).unwrap();
        assert_eq!(sc.model, ModelKind::Ship);
        assert_eq!(
            sc.delay_profile,
            Some(DelayProfileSpec::Uniform {
                low: 0.7,
                high: 1.2,
                period: 1.0
            })
        );
        assert_eq!(sc.link_delays[0].to, ShipRef::Index(1));
        // x_R = t, y_R = 20 sin(0.05 t): velocity (1, cos(0.05 t)).
        let v = sc.reference.velocity(10.0);
        assert!((v[0] - 1.0).abs() < 1e-15 && (v[1] - (0.5f64).cos()).abs() < 1e-15);
        let d = sc.reference.displacement(10.0);
        assert!((d[0] - 10.0).abs() < 1e-12 && (d[1] - 20.0 * 0.5f64.sin()).abs() < 1e-12);
    }

    #[test]
    fn circle_displacement_is_the_integral_of_the_velocity() {
        let r = Reference {
            kind: ReferenceKind::Circle,
            speed: 1.5,
            heading: 0.3,
            turn_rate: 0.02,
            ..Default::default()
        };
        let (mut x, mut y, n) = (0.0, 0.0, 20000);
        let dt = 100.0 / n as f64;
        for k in 0..n {
            let v = r.velocity((k as f64 + 0.5) * dt);
            x += v[0] * dt;
            y += v[1] * dt;
        }
        let d = r.displacement(100.0);
        assert!(
            (d[0] - x).abs() < 1e-6 && (d[1] - y).abs() < 1e-6,
            "{d:?} vs {x}, {y}"
        );
    }

    #[test]
    fn bad_fields_are_named() {
        let e = Scenario::from_json(Some(&json!({"duration": -1})), 2).unwrap_err();
        assert_eq!(e.field, "scenario.duration");
        let e =
            Scenario::from_json(Some(&json!({"initial": [{"position": [0, 0]}]})), 2).unwrap_err();
        assert_eq!(e.field, "scenario.initial");
        let e = Scenario::from_json(Some(&json!({"delay_profile": "uniform:1.2:0.7:1"})), 2)
            .unwrap_err();
        assert!(e.message.contains("0 <= A <= B"), "{e}");
        let e = Scenario::from_json(Some(&json!({"bogus": 1})), 2).unwrap_err();
        assert!(e.message.contains("bogus"), "{e}");
    }

    #[test]
    fn profile_syntax_round_trips() {
        for s in [
            "constant",
            "fixed:0.5",
            "uniform:0.7:1.2:1",
            "sine:1:0.2:10",
            "per-link:0.5:1",
            "per-link:0.5:1:2",
            "loss:0.3:0.1",
        ] {
            let p: DelayProfileSpec = s.parse().unwrap();
            assert_eq!(p.to_string().parse::<DelayProfileSpec>().unwrap(), p);
        }
        assert!("sine:0.1:0.5:10".parse::<DelayProfileSpec>().is_err());
        assert!("loss:1.0".parse::<DelayProfileSpec>().is_err());
        assert!("warp:1".parse::<DelayProfileSpec>().is_err());
    }
}
