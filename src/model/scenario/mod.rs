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
//! - `ship`: the unicycle of paper eqs. 30, 33, 48-51 ([`ShipParams`]). Limits default to none (then the ship
//!   model equals the double integrator exactly while `v > 0`, docs/math.md section 8); `speed_gain`
//!   and `heading_gain` are the extra reference terms `c_i`, `b_i` of eqs. 50-51 (default 0: off).
//!
//! The topology loader calls [`Scenario::from_json`] with the file's path, so that every error
//! names the file and the field.

pub mod delay_profile;
mod error;
pub mod model_kind;
mod parse;
pub mod reference;
mod section;
pub mod ship_params;

pub use delay_profile::{DelayProfileSpec, PROFILE_SYNTAX};
pub use error::ScenarioError;
pub use model_kind::ModelKind;
pub use reference::{Reference, ReferenceKind};
pub use section::{InitialState, LinkDelay, Scenario, ShipRef};
pub use ship_params::ShipParams;

impl Scenario {
    /// Parses and validates the `scenario` value of the file `path` for a fleet of `ships`
    /// ships (`None`: the file has no scenario, every field takes its default).
    pub fn from_json(
        path: &str,
        value: Option<&serde_json::Value>,
        ships: usize,
    ) -> Result<Scenario, ScenarioError> {
        let mut sc = match value {
            None => Scenario::default(),
            Some(v) => parse::scenario(v).map_err(|e| e.in_file(path))?,
        };
        sc.validate(ships).map_err(|e| e.in_file(path))?;
        sc.source = Some(path.to_string());
        Ok(sc)
    }
}

#[cfg(test)]
mod tests {
    use super::delay_profile::DelayProfileSpec;
    use super::model_kind::ModelKind;
    use super::*;
    use serde_json::json;

    #[test]
    fn absent_scenario_gives_defaults() {
        assert_eq!(
            Scenario::from_json("t.json", None, 3).unwrap(),
            Scenario {
                source: Some("t.json".into()),
                ..Scenario::default()
            }
        );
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
        let sc = Scenario::from_json("t.json", Some(&v), 3).unwrap();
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
    fn bad_fields_are_named() {
        let e = Scenario::from_json("t.json", Some(&json!({"duration": -1})), 2).unwrap_err();
        assert_eq!(e.field(), "scenario.duration");
        assert!(
            e.to_string().starts_with("t.json: scenario.duration: "),
            "{e}"
        );
        let e = Scenario::from_json(
            "t.json",
            Some(&json!({"initial": [{"position": [0, 0]}]})),
            2,
        )
        .unwrap_err();
        assert_eq!(e.field(), "scenario.initial");
        let e = Scenario::from_json(
            "t.json",
            Some(&json!({"delay_profile": "uniform:1.2:0.7:1"})),
            2,
        )
        .unwrap_err();
        assert!(e.message().contains("0 <= A <= B"), "{e}");
        assert_eq!(e.field(), "scenario.delay_profile");
        let e = Scenario::from_json("t.json", Some(&json!({"bogus": 1})), 2).unwrap_err();
        assert_eq!(e.field(), "scenario.bogus");
        let e = Scenario::from_json(
            "t.json",
            Some(&json!({"link_delays": [{"from": 1, "to": 2, "profile": "fixed:1"}, {"from": 0, "to": 1, "profile": "fixed:1"}]})),
            2,
        )
        .unwrap_err();
        assert_eq!(e.field(), "scenario.link_delays[1].from");
        let e =
            Scenario::from_json("t.json", Some(&json!({"ship": {"tau_v": "1"}})), 2).unwrap_err();
        assert_eq!(e.field(), "scenario.ship.tau_v");
        assert!(e.message().contains("a string"), "{e}");
        let e = Scenario::from_json(
            "t.json",
            Some(&json!({"initial": [{"position": [0, 0]}, {"position": [1, "2"]}]})),
            2,
        )
        .unwrap_err();
        assert_eq!(e.field(), "scenario.initial[1].position[1]");
    }

    #[test]
    fn sections_must_be_objects() {
        // Regression (scenario-positional-arrays-accepted): a positional array was read into
        // the struct field by field.
        let v = json!([[[[0, 0], 1, 0], [[5, 5], 1, 0]], ["sine", 1, 0]]);
        let e = Scenario::from_json("t.json", Some(&v), 2).unwrap_err();
        assert_eq!(e.field(), "scenario");
        assert!(
            e.message().contains("an array") && e.message().contains("object"),
            "{e}"
        );
        for (v, field) in [
            (json!({"reference": ["sine", 1, 0]}), "scenario.reference"),
            (json!({"ship": [1, 1]}), "scenario.ship"),
            (
                json!({"initial": [[[0, 0], 1, 0], [[5, 5], 1, 0]]}),
                "scenario.initial[0]",
            ),
            (
                json!({"link_delays": [[1, 2, "fixed:1"]]}),
                "scenario.link_delays[0]",
            ),
        ] {
            let e = Scenario::from_json("t.json", Some(&v), 2).unwrap_err();
            assert_eq!(e.field(), field, "{e}");
        }
    }

    #[test]
    fn duration_given_is_recorded() {
        let sc = Scenario::from_json("t.json", Some(&json!({"step": 0.01})), 2).unwrap();
        assert!(!sc.duration_given);
        let sc = Scenario::from_json("t.json", Some(&json!({"duration": 50})), 2).unwrap();
        assert!(sc.duration_given && sc.duration == 50.0);
    }
}
