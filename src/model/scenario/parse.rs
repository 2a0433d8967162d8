//! Reading a `scenario` JSON value into a [`Scenario`], field by field, so that every error
//! names the JSON path of the field (`scenario.link_delays[2].from`) and what belongs there.
//! Sections must be JSON objects with known keys: a positional array is refused (serde's
//! derived readers would accept `[[...], ["sine", 1, 0]]` as a struct), as the topology
//! loader refuses a positional `graph`.

use serde_json::{Map, Value};

use super::delay_profile::DelayProfileSpec;
use super::error::ScenarioError;
use super::model_kind::ModelKind;
use super::reference::{Reference, ReferenceKind};
use super::section::{InitialState, LinkDelay, Scenario, ShipRef};
use super::ship_params::ShipParams;

type R<T> = Result<T, ScenarioError>;

const SCENARIO_FIELDS: &[&str] = &[
    "initial",
    "reference",
    "duration",
    "model",
    "delay_profile",
    "link_delays",
    "seed",
    "step",
    "threshold",
    "sample_interval",
    "ship",
];
const INITIAL_FIELDS: &[&str] = &["position", "speed", "heading"];
const REFERENCE_FIELDS: &[&str] = &[
    "kind",
    "speed",
    "heading",
    "turn_rate",
    "x_rate",
    "amplitude",
    "omega",
    "start",
];
const LINK_FIELDS: &[&str] = &["from", "to", "profile"];
const SHIP_FIELDS: &[&str] = &[
    "tau_v",
    "tau_psi",
    "speed_min",
    "speed_max",
    "accel_max",
    "turn_rate_max",
    "speed_guard",
    "speed_gain",
    "heading_gain",
];

/// The JSON type of a value, as a noun phrase for messages.
fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn wrong(field: &str, expected: &'static str, v: &Value) -> ScenarioError {
    ScenarioError::WrongType {
        path: None,
        field: field.to_string(),
        expected,
        found: kind(v),
    }
}

/// `v` as an object whose keys are all in `known`.
fn object<'a>(
    v: &'a Value,
    field: &str,
    expected: &'static str,
    known: &'static [&'static str],
) -> R<&'a Map<String, Value>> {
    let Value::Object(m) = v else {
        return Err(wrong(field, expected, v));
    };
    if let Some(k) = m.keys().find(|k| !known.contains(&k.as_str())) {
        return Err(ScenarioError::UnknownField {
            path: None,
            field: format!("{field}.{k}"),
            known,
        });
    }
    Ok(m)
}

fn number(v: &Value, field: &str) -> R<f64> {
    match v.as_f64() {
        Some(x) if v.is_number() => Ok(x),
        _ => Err(wrong(field, "a number", v)),
    }
}

/// A number, or `None` for `null`.
fn optional_number(v: &Value, field: &str) -> R<Option<f64>> {
    if v.is_null() {
        Ok(None)
    } else {
        number(v, field).map(Some)
    }
}

fn point(v: &Value, field: &str) -> R<[f64; 2]> {
    match v.as_array().map(Vec::as_slice) {
        Some([x, y]) => Ok([
            number(x, &format!("{field}[0]"))?,
            number(y, &format!("{field}[1]"))?,
        ]),
        _ => Err(wrong(field, "a point [x, y] of two numbers", v)),
    }
}

fn string<'a>(v: &'a Value, field: &str, expected: &'static str) -> R<&'a str> {
    v.as_str().ok_or_else(|| wrong(field, expected, v))
}

fn profile(v: &Value, field: &str) -> R<DelayProfileSpec> {
    let s = string(
        v,
        field,
        "a delay profile string such as \"uniform:0.7:1.2:1\"",
    )?;
    s.parse()
        .map_err(|m: String| ScenarioError::invalid(field, m))
}

fn ship_ref(v: &Value, field: &str) -> R<ShipRef> {
    match v {
        Value::String(s) => Ok(ShipRef::Name(s.clone())),
        Value::Number(_) => match v.as_u64() {
            Some(k) if k >= 1 => Ok(ShipRef::Index(k as usize)),
            _ => Err(ScenarioError::invalid(
                field,
                format!(
                    "{v} is not a ship number; ships are numbered from 1 in the order of `ships`, or give a name"
                ),
            )),
        },
        _ => Err(wrong(field, "a ship name from `ships` or a 1-based ship number", v)),
    }
}

/// Reads the `scenario` value (its ranges are checked by [`Scenario::validate`]).
pub(super) fn scenario(value: &Value) -> R<Scenario> {
    let m = object(
        value,
        "scenario",
        "an object such as {\"duration\": 200, \"reference\": {...}}",
        SCENARIO_FIELDS,
    )?;
    let mut sc = Scenario {
        duration_given: m.contains_key("duration"),
        ..Scenario::default()
    };
    for (key, v) in m {
        let field = format!("scenario.{key}");
        let field = field.as_str();
        match key.as_str() {
            "initial" => sc.initial = initial(v, field)?,
            "reference" => sc.reference = reference(v, field)?,
            "duration" => sc.duration = number(v, field)?,
            "model" => {
                sc.model = match string(v, field, "\"linear\" or \"ship\"")? {
                    "linear" => ModelKind::Linear,
                    "ship" => ModelKind::Ship,
                    other => {
                        return Err(ScenarioError::invalid(
                            field,
                            format!("`{other}` is not a model; give \"linear\" or \"ship\""),
                        ))
                    }
                }
            }
            "delay_profile" => {
                sc.delay_profile = if v.is_null() {
                    None
                } else {
                    Some(profile(v, field)?)
                }
            }
            "link_delays" => sc.link_delays = link_delays(v, field)?,
            "seed" => {
                sc.seed = v.as_u64().ok_or_else(|| {
                    ScenarioError::invalid(field, format!("{v} is not a whole number >= 0"))
                })?
            }
            "step" => sc.step = number(v, field)?,
            "threshold" => sc.threshold = number(v, field)?,
            "sample_interval" => sc.sample_interval = number(v, field)?,
            "ship" => sc.ship = ship(v, field)?,
            _ => unreachable_key(field)?,
        }
    }
    Ok(sc)
}

/// A key `object` let through but the reader does not handle (a programming slip, reported
/// as an unknown field rather than a panic).
fn unreachable_key(field: &str) -> R<()> {
    Err(ScenarioError::invalid(
        field,
        "is not read by this version of delaycert; remove it",
    ))
}

fn initial(v: &Value, field: &str) -> R<Option<Vec<InitialState>>> {
    if v.is_null() {
        return Ok(None);
    }
    let Some(items) = v.as_array() else {
        return Err(wrong(
            field,
            "an array of initial states, one per ship: [{\"position\": [x, y], \"speed\": v, \"heading\": psi}, ...]",
            v,
        ));
    };
    let mut out = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let f = format!("{field}[{i}]");
        let m = object(
            item,
            &f,
            "an object {\"position\": [x, y], \"speed\": v, \"heading\": psi}",
            INITIAL_FIELDS,
        )?;
        let Some(p) = m.get("position") else {
            return Err(ScenarioError::Missing {
                path: None,
                field: format!("{f}.position"),
                what: "the start position [x, y] in metres",
            });
        };
        let mut s = InitialState {
            position: point(p, &format!("{f}.position"))?,
            speed: 0.0,
            heading: 0.0,
        };
        if let Some(x) = m.get("speed") {
            s.speed = number(x, &format!("{f}.speed"))?;
        }
        if let Some(x) = m.get("heading") {
            s.heading = number(x, &format!("{f}.heading"))?;
        }
        out.push(s);
    }
    Ok(Some(out))
}

fn reference(v: &Value, field: &str) -> R<Reference> {
    let m = object(
        v,
        field,
        "an object such as {\"kind\": \"constant\", \"speed\": 1.5, \"heading\": 0.785}",
        REFERENCE_FIELDS,
    )?;
    let mut r = Reference::default();
    for (key, x) in m {
        let f = format!("{field}.{key}");
        match key.as_str() {
            "kind" => {
                r.kind = match string(x, &f, "\"constant\", \"circle\" or \"sine\"")? {
                    "constant" => ReferenceKind::Constant,
                    "circle" => ReferenceKind::Circle,
                    "sine" => ReferenceKind::Sine,
                    other => {
                        return Err(ScenarioError::invalid(
                            f,
                            format!(
                                "`{other}` is not a reference kind; give \"constant\", \"circle\" or \"sine\""
                            ),
                        ))
                    }
                }
            }
            "speed" => r.speed = number(x, &f)?,
            "heading" => r.heading = number(x, &f)?,
            "turn_rate" => r.turn_rate = number(x, &f)?,
            "x_rate" => r.x_rate = number(x, &f)?,
            "amplitude" => r.amplitude = number(x, &f)?,
            "omega" => r.omega = number(x, &f)?,
            "start" => {
                r.start = if x.is_null() {
                    None
                } else {
                    Some(point(x, &f)?)
                }
            }
            _ => unreachable_key(&f)?,
        }
    }
    Ok(r)
}

fn link_delays(v: &Value, field: &str) -> R<Vec<LinkDelay>> {
    let Some(items) = v.as_array() else {
        return Err(wrong(
            field,
            "an array of links: [{\"from\": \"asv2\", \"to\": \"asv1\", \"profile\": \"fixed:0.5\"}, ...]",
            v,
        ));
    };
    let mut out = Vec::with_capacity(items.len());
    for (k, item) in items.iter().enumerate() {
        let f = format!("{field}[{k}]");
        let m = object(
            item,
            &f,
            "an object {\"from\": ship, \"to\": ship, \"profile\": \"...\"}",
            LINK_FIELDS,
        )?;
        let get = |key: &str, what: &'static str| {
            m.get(key).ok_or_else(|| ScenarioError::Missing {
                path: None,
                field: format!("{f}.{key}"),
                what,
            })
        };
        out.push(LinkDelay {
            from: ship_ref(
                get(
                    "from",
                    "the sending ship (a name from `ships` or a 1-based number)",
                )?,
                &format!("{f}.from"),
            )?,
            to: ship_ref(
                get(
                    "to",
                    "the receiving ship (a name from `ships` or a 1-based number)",
                )?,
                &format!("{f}.to"),
            )?,
            profile: profile(
                get("profile", "the link's delay profile, e.g. \"fixed:0.5\"")?,
                &format!("{f}.profile"),
            )?,
        });
    }
    Ok(out)
}

fn ship(v: &Value, field: &str) -> R<ShipParams> {
    let m = object(
        v,
        field,
        "an object such as {\"tau_v\": 1.0, \"speed_max\": 4.0}",
        SHIP_FIELDS,
    )?;
    let mut s = ShipParams::default();
    for (key, x) in m {
        let f = format!("{field}.{key}");
        match key.as_str() {
            "tau_v" => s.tau_v = number(x, &f)?,
            "tau_psi" => s.tau_psi = number(x, &f)?,
            "speed_min" => s.speed_min = optional_number(x, &f)?,
            "speed_max" => s.speed_max = optional_number(x, &f)?,
            "accel_max" => s.accel_max = optional_number(x, &f)?,
            "turn_rate_max" => s.turn_rate_max = optional_number(x, &f)?,
            "speed_guard" => s.speed_guard = number(x, &f)?,
            "speed_gain" => s.speed_gain = number(x, &f)?,
            "heading_gain" => s.heading_gain = number(x, &f)?,
            _ => unreachable_key(&f)?,
        }
    }
    Ok(s)
}
