//! Integration tests for `margin`: the real binary on shipped topologies and on general systems
//! written to temp files; JSON schema (docs/formats.md), text output, exit codes (0 ok, 2 bad input).

use serde::Deserialize;
use serde_json::Value;

use crate::common::{run, tempdir, topology, write};

fn json_of(args: &[&str]) -> Value {
    let r = run(args);
    assert_eq!(r.code, 0, "stderr: {}", r.stderr);
    serde_json::from_str(&r.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", r.stdout))
}

#[test]
fn margin_json_of_fig2_has_the_formats_md_fields() {
    let p = topology("tao2025-fig2.json");
    let v = json_of(&["margin", p.to_str().unwrap(), "--format", "json"]);
    let tau = v["delay_margin"].as_f64().expect("a number");
    assert!((tau - 2.55).abs() < 0.01, "{tau}");
    assert!(v["crossing_frequency"].as_f64().unwrap() > 0.0);
    assert_eq!(v["delay_free_stable"], Value::Bool(true));
    assert_eq!(v["max_delay"].as_f64(), Some(20.0));
    let c = v["crossings"].as_array().unwrap();
    assert!((c[0]["delay"].as_f64().unwrap() - tau).abs() < 1e-12);
    assert_eq!(c[0]["direction"], "destabilising");
    let iv = v["stability_intervals"].as_array().unwrap();
    assert_eq!(iv.len(), 1);
    assert_eq!(iv[0][0].as_f64(), Some(0.0));
    assert!((iv[0][1].as_f64().unwrap() - tau).abs() < 1e-12);
    assert_eq!(v["method"], "modal");
}

#[test]
fn margin_classic_2x2_text_prints_the_published_margin() {
    let p = topology("classic-2x2.json");
    let r = run(["margin", p.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("exact delay margin: 6.17258137"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("destabilising"), "{}", r.stdout);
}

#[test]
fn margin_stability_switch_reports_two_crossings_and_one_interval() {
    let d = tempdir("margin-switch");
    let f = write(
        &d,
        "switch.json",
        r#"{ "name": "switch", "system": { "E": [[0,1],[-2,0.1]], "F": [[0,0],[1,0]] } }"#,
    );
    let v = json_of(&[
        "margin",
        f.to_str().unwrap(),
        "--format",
        "json",
        "--max-delay",
        "3",
    ]);
    assert_eq!(v["delay_margin"], Value::Null);
    assert_eq!(v["delay_free_stable"], Value::Bool(false));
    let c = v["crossings"].as_array().unwrap();
    assert_eq!(c[0]["direction"], "stabilising");
    assert_eq!(c[1]["direction"], "destabilising");
    let iv = v["stability_intervals"].as_array().unwrap();
    assert_eq!(iv.len(), 1, "{iv:?}");
    assert!((iv[0][0].as_f64().unwrap() - 0.1001683).abs() < 5e-8);
    assert!((iv[0][1].as_f64().unwrap() - 1.7178582).abs() < 5e-8);
}

#[test]
fn margin_infinite_when_no_crossing_exists() {
    let d = tempdir("margin-inf");
    let f = write(
        &d,
        "inf.json",
        r#"{ "system": { "E": [[-2]], "F": [[1]] } }"#,
    );
    let v = json_of(&["margin", f.to_str().unwrap(), "--format", "json"]);
    assert_eq!(v["delay_margin"], "inf");
    assert_eq!(v["crossings"].as_array().unwrap().len(), 0);
}

#[test]
fn margin_paper_formulation_is_null_and_explains_the_root_at_zero() {
    let p = topology("tao2025-fig2.json");
    let v = json_of(&[
        "margin",
        p.to_str().unwrap(),
        "--format",
        "json",
        "--formulation",
        "paper",
    ]);
    assert_eq!(v["delay_margin"], Value::Null);
    assert_eq!(v["zero_root"], Value::Bool(true));
    assert!(v["notes"]
        .as_array()
        .unwrap()
        .iter()
        .any(|n| n.as_str().unwrap().contains("s = 0")));
}

#[test]
fn margin_at_gives_rightmost_roots_stable_below_unstable_above() {
    let p = topology("classic-2x2.json");
    let below = json_of(&[
        "margin",
        p.to_str().unwrap(),
        "--format",
        "json",
        "--at",
        "6.1",
        "--roots",
        "3",
    ]);
    let above = json_of(&[
        "margin",
        p.to_str().unwrap(),
        "--format",
        "json",
        "--at",
        "6.25",
        "--roots",
        "3",
    ]);
    let re = |v: &Value| v["rightmost_roots"][0][0].as_f64().unwrap();
    assert_eq!(below["rightmost_roots"].as_array().unwrap().len(), 3);
    assert!(
        re(&below) < 0.0 && re(&above) > 0.0,
        "{} {}",
        re(&below),
        re(&above)
    );
}

#[test]
fn margin_defective_chain_reports_a_fourfold_crossing() {
    // A chain is five one-ship components: 2-state modes, whatever the pinning.
    let p = topology("chain-5.json");
    let v = json_of(&["margin", p.to_str().unwrap(), "--format", "json"]);
    assert_eq!(v["method"], "modal");
    assert_eq!(v["crossings"][0]["multiplicity"].as_u64(), Some(4));
    let (c, k): (f64, f64) = (1.02, 0.73);
    let om = (((c.powi(4) + 4.0 * k * k).sqrt() - c * c) / 2.0).sqrt();
    let exact = (c / om).atan() / om;
    assert!((v["delay_margin"].as_f64().unwrap() - exact).abs() < 1e-9 * exact);
}

#[test]
fn margin_bad_input_exits_2_with_a_message() {
    let missing = run(["margin", "no/such/file.json"]);
    assert_eq!(missing.code, 2, "{}", missing.stderr);
    assert!(missing.stderr.contains("no/such/file.json"));
    let p = topology("classic-2x2.json");
    let bad = run(["margin", p.to_str().unwrap(), "--max-delay=-1"]);
    assert_eq!(bad.code, 2);
    assert!(bad.stderr.contains("--max-delay"), "{}", bad.stderr);
    let neg = run(["margin", p.to_str().unwrap(), "--at=-0.5"]);
    assert_eq!(neg.code, 2);
    let junit = run(["margin", p.to_str().unwrap(), "--format", "junit"]);
    assert_eq!(junit.code, 2);
    let d = tempdir("margin-bad");
    let f = write(
        &d,
        "bad.json",
        r#"{ "system": { "E": [[0, 1]], "F": [[0]] } }"#,
    );
    let r = run(["margin", f.to_str().unwrap()]);
    assert_eq!(r.code, 2, "{} {}", r.stdout, r.stderr);
}

/// The whole `margin --format json` object, so its schema cannot drift (docs/formats.md fields plus
/// the ones documented with the command).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct MarginJson {
    name: String,
    formulation: String,
    state_dim: usize,
    delay_margin: Value,
    crossing_frequency: Option<f64>,
    delay_free_stable: bool,
    delay_free_stability: Value,
    spectral_abscissa: f64,
    zero_root: bool,
    crossings: Vec<CrossingJson>,
    stability_intervals: Vec<[f64; 2]>,
    max_delay: f64,
    method: String,
    method_reason: String,
    limiting_block: Option<String>,
    blocks: usize,
    confirmation: Option<ConfirmationJson>,
    notes: Vec<String>,
    #[serde(default)]
    at: Option<f64>,
    #[serde(default)]
    rightmost_roots: Option<Vec<[f64; 2]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct CrossingJson {
    delay: f64,
    frequency: f64,
    direction: String,
    multiplicity: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct ConfirmationJson {
    abscissa_below: f64,
    abscissa_above: f64,
    by: String,
}

#[test]
fn margin_json_schema_is_fixed() {
    for (file, method) in [
        ("tao2025-fig2.json", "modal"),
        ("classic-2x2.json", "kronecker"),
        ("chain-5.json", "modal"),
    ] {
        let p = topology(file);
        let r = run(["margin", p.to_str().unwrap(), "--format", "json"]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let m: MarginJson = serde_json::from_str(&r.stdout)
            .unwrap_or_else(|e| panic!("{file}: margin JSON drifted ({e}):\n{}", r.stdout));
        assert_eq!(m.method, method, "{file}");
        assert!(!m.method_reason.is_empty());
        assert_eq!(m.confirmation.unwrap().by, "rightmost-roots");
        assert!(m.limiting_block.is_some());
    }
}

/// Per-ship pinning inside a strongly connected component is one full block solved by the
/// general method; the rest of the fleet stays modes ("mixed"), and the margin equals the
/// general method on the whole closed loop.
#[test]
fn margin_mixed_fleet_agrees_with_the_general_method_on_the_whole_loop() {
    use delaycert::model::closed_loop::closed_loop;
    use delaycert::model::Formulation;
    use delaycert::spectral::{
        delay_margin, fleet_delay_margin, DelayMargin, MarginMethod, MarginSettings,
    };
    let f = delaycert::model::examples::tao2025_fig2(vec![0.8, 0.4, 0.0, 0.3, 0.5, 0.2]).unwrap();
    let sys = closed_loop(&f, Formulation::Reduced);
    let st = MarginSettings::default();
    let split = fleet_delay_margin(&f, &sys, &st).unwrap();
    let whole = delay_margin(&sys, &st).unwrap();
    assert_eq!(split.method, MarginMethod::Mixed);
    let (DelayMargin::Finite(a), DelayMargin::Finite(b)) = (split.delay_margin, whole.delay_margin)
    else {
        panic!("finite margins expected");
    };
    assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
    assert_eq!(split.crossings.len(), whole.crossings.len());
    for (x, y) in split.crossings.iter().zip(&whole.crossings) {
        assert!((x.delay - y.delay).abs() < 1e-8 * y.delay, "{x:?} vs {y:?}");
        assert_eq!(x.multiplicity, y.multiplicity);
    }
}

/// A strongly connected component with unequal pinning beyond the general method's 40 states
/// is refused with exit 3 and a message naming the file, the component, its ships and states,
/// and the fix; the 2-ship tree in front of it does not count.
#[test]
fn margin_refuses_an_oversized_component_by_name() {
    let n = 22;
    // Ship 1 leads; ships 2..22 form a directed ring that hears ship 1 at ship 2.
    let mut edges = vec![r#"{"from": 1, "to": 2}"#.to_string()];
    for i in 2..=n {
        let next = if i == n { 2 } else { i + 1 };
        edges.push(format!(r#"{{"from": {next}, "to": {i}}}"#));
    }
    let pinning: Vec<String> = (0..n)
        .map(|i| format!("{}", 0.5 + 0.01 * i as f64))
        .collect();
    let text = format!(
        r#"{{"graph": {{"edges": [{}]}}, "controller": {{"eta1": 0.73, "eta2": 1.02, "pinning": [{}]}}}}"#,
        edges.join(", "),
        pinning.join(", ")
    );
    let d = tempdir("margin-too-large");
    let f = write(&d, "ring-21.json", &text);
    let r = run(["margin", f.to_str().unwrap()]);
    assert_eq!(r.code, 3, "{} {}", r.stdout, r.stderr);
    for want in [
        "ring-21.json",
        "component 2 (21 ships: ship2, ship3",
        "42 states",
        "at most 40 states",
        "one common pinning gain",
    ] {
        assert!(
            r.stderr.contains(want),
            "stderr lacks `{want}`: {}",
            r.stderr
        );
    }
}

#[test]
fn margin_help_offers_only_the_formats_it_supports() {
    // Regression: `margin --help` offered `junit`, which the command then refused.
    let help = run(["margin", "--help"]);
    assert_eq!(help.code, 0);
    assert!(
        help.stdout.contains("text") && help.stdout.contains("json"),
        "{}",
        help.stdout
    );
    assert!(!help.stdout.contains("junit"), "{}", help.stdout);
    let p = topology("classic-2x2.json");
    let junit = run(["margin", p.to_str().unwrap(), "--format", "junit"]);
    assert_eq!(junit.code, 2);
    assert!(
        junit.stderr.contains("--format") && junit.stderr.contains("possible values: text, json"),
        "{}",
        junit.stderr
    );
}
