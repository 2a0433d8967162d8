//! Integration tests for `simulate`: the real binary on the shipped topology files.

use crate::common::{run, tempdir, topology};
use serde::Deserialize;

/// The `simulate --format json` object (docs/formats.md), every field named so the schema cannot
/// drift unnoticed.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Outcome {
    verdict: String,
    reason: String,
    model: String,
    delay: f64,
    profile: String,
    seed: u64,
    duration: f64,
    converged: bool,
    final_error: f64,
    initial_error: f64,
    max_error: f64,
    convergence_time: Option<f64>,
    predicted_convergence_time: Option<f64>,
    settling_time: Option<f64>,
    threshold: f64,
    decay_rate: f64,
    rate_stderr: f64,
    velocity_decay_rate: f64,
    velocity_disagreement: f64,
    heading_disagreement: f64,
    min_speed: f64,
    step: f64,
    step_bound: String,
    steps: usize,
    rightmost_root: Option<Root>,
    notes: Vec<String>,
    ships: Vec<Ship>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Root {
    re: f64,
    im: f64,
    multiplicity: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Ship {
    name: String,
    final_error: f64,
    max_error: f64,
}

fn json(args: &[&str]) -> (i32, Outcome) {
    let r = run(args);
    let o: Outcome = serde_json::from_str(&r.stdout)
        .unwrap_or_else(|e| panic!("bad JSON ({e}): {}\n{}", r.stdout, r.stderr));
    (r.code, o)
}

#[test]
fn case_two_converges_under_random_delay_and_reports_the_schema() {
    let f = topology("tao2025-case2-diamond.json");
    let (code, o) = json(&["simulate", f.to_str().unwrap(), "--format", "json"]);
    assert_eq!(code, 0);
    assert!(o.converged && o.final_error < 1e-3, "{o:?}");
    assert_eq!(o.profile, "uniform:0.7:1.2:1");
    assert_eq!(o.ships.len(), 4);
    assert_eq!(o.ships[0].name, "asv1");
    assert!(o.convergence_time.is_some() && o.decay_rate < 0.0);
}

#[test]
fn divergence_above_the_margin_exits_one() {
    // Fig. 2 graph: exact margin about 2.55 s (docs/math.md section 7).
    let f = topology("tao2025-fig2.json");
    let (code, o) = json(&[
        "simulate",
        f.to_str().unwrap(),
        "--delay",
        "2.8",
        "--duration",
        "300",
        "--format",
        "json",
    ]);
    assert_eq!(code, 1, "{o:?}");
    assert!(!o.converged && o.decay_rate > 0.0);
    let (code, o) = json(&[
        "simulate",
        f.to_str().unwrap(),
        "--delay",
        "1.2",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{o:?}");
}

#[test]
fn general_system_is_simulated_as_itself() {
    // Classic 2x2: tau* = 6.1725813712.
    let f = topology("classic-2x2.json");
    let r = run(["simulate", f.to_str().unwrap(), "--delay", "5.9"]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    let r = run(["simulate", f.to_str().unwrap(), "--delay", "6.5"]);
    assert_eq!(r.code, 1, "{}{}", r.stdout, r.stderr);
}

#[test]
fn same_seed_same_run_and_seed_changes_it() {
    let f = topology("tao2025-case2-diamond.json");
    let a = run([
        "simulate",
        f.to_str().unwrap(),
        "--delay-profile",
        "per-link:0.5:1.2:1",
        "--seed",
        "3",
        "--format",
        "json",
    ]);
    let b = run([
        "simulate",
        f.to_str().unwrap(),
        "--delay-profile",
        "per-link:0.5:1.2:1",
        "--seed",
        "3",
        "--format",
        "json",
    ]);
    let c = run([
        "simulate",
        f.to_str().unwrap(),
        "--delay-profile",
        "per-link:0.5:1.2:1",
        "--seed",
        "4",
        "--format",
        "json",
    ]);
    assert_eq!(a.stdout, b.stdout);
    assert_ne!(a.stdout, c.stdout);
}

#[test]
fn csv_and_svg_are_written() {
    let dir = tempdir("simulate-out");
    let (csv, svg) = (dir.join("run.csv"), dir.join("run.svg"));
    let f = topology("tao2025-case3-leader-followers.json");
    let r = run([
        "simulate",
        f.to_str().unwrap(),
        "--delay",
        "1.0",
        "--model",
        "ship",
        "--csv",
        csv.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.starts_with("t,leader_x,leader_y,leader_vx"),
        "{header}"
    );
    assert!(header.ends_with(
        "fleet_error,velocity_disagreement,heading_disagreement,reference_x,reference_y"
    ));
    let cols = header.split(',').count();
    assert!(text.lines().skip(1).all(|l| l.split(',').count() == cols));
    // 300 s sampled every 0.1 s.
    assert!(text.lines().count() > 2900, "{} rows", text.lines().count());
    let pic = std::fs::read_to_string(&svg).unwrap();
    assert!(
        pic.starts_with("<svg")
            && pic.contains("x (m)")
            && pic.contains("time (s)")
            && pic.contains("follower2")
    );
}

#[test]
fn printed_case_one_needs_the_flag_and_then_settles_with_a_residual() {
    let f = topology("tao2025-case1-square-printed.json");
    let r = run(["simulate", f.to_str().unwrap(), "--delay", "0.22"]);
    assert_eq!(r.code, 2, "{}{}", r.stdout, r.stderr);
    let (code, o) = json(&[
        "simulate",
        f.to_str().unwrap(),
        "--delay",
        "0.22",
        "--allow-inconsistent-spacing",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    assert!(
        o.converged && o.final_error > 1.0 && o.convergence_time.is_none(),
        "{o:?}"
    );
}

#[test]
fn bad_usage_exits_two_with_a_message() {
    let f = topology("tao2025-case2-diamond.json");
    let r = run([
        "simulate",
        f.to_str().unwrap(),
        "--delay-profile",
        "uniform:1.2:0.7:1",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("0 <= A <= B"), "{}", r.stderr);
    let f = topology("ring-undirected-6.json");
    let r = run(["simulate", f.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--delay"), "{}", r.stderr);
    let r = run(["simulate", f.to_str().unwrap(), "--delay", "-1"]);
    assert_eq!(r.code, 2);
}

#[test]
fn simulate_help_offers_only_the_formats_it_supports() {
    // Regression: `simulate --help` offered `junit`, which the command then refused.
    let help = run(["simulate", "--help"]);
    assert_eq!(help.code, 0);
    assert!(!help.stdout.contains("junit"), "{}", help.stdout);
    let p = topology("classic-2x2.json");
    let junit = run([
        "simulate",
        p.to_str().unwrap(),
        "--delay",
        "1",
        "--format",
        "junit",
    ]);
    assert_eq!(junit.code, 2);
    assert!(
        junit.stderr.contains("possible values: text, json"),
        "{}",
        junit.stderr
    );
}

#[test]
fn simulate_cap_messages_state_the_cap_and_the_fix_without_a_time_claim() {
    // Regression: the sample cap message said "more than the cap of 5e5 (a few seconds of work)":
    // the cap on recorded samples is about the size of the series, not time, and the message
    // did not say that leaving out --csv and --svg avoids it.
    let dir = tempdir("simulate-sample-cap");
    let csv = dir.join("series.csv");
    let fig2 = topology("tao2025-fig2.json");
    let r = run([
        "simulate",
        fig2.to_str().unwrap(),
        "--delay",
        "1",
        "--duration",
        "10000",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("more than the cap of 5e5 recorded ship-samples")
            && r.stderr.contains("--csv")
            && r.stderr.contains("--duration")
            && !r.stderr.contains("few seconds"),
        "{}",
        r.stderr
    );
    assert!(!csv.exists());
    // The step cap names its count and unit, and no time either.
    let r = run([
        "simulate",
        fig2.to_str().unwrap(),
        "--delay",
        "1",
        "--duration",
        "1e6",
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("more than the cap of 1.818e6 integration steps")
            && r.stderr.contains("give a duration of at most 90909 s")
            && !r.stderr.contains("few seconds"),
        "{}",
        r.stderr
    );
}
