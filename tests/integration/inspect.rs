//! Integration tests for `inspect`: what a control engineer sees (text), the machine schema
//! (`--format json`, its `system` object deserialized with `deny_unknown_fields`), and the
//! explanation of the paper's singular formulation.

use serde::Deserialize;

use crate::common::{run, topology};
use delaycert::report::SystemSummary;

/// The top level of `inspect --format json`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct InspectJson {
    name: String,
    description: Option<String>,
    path: String,
    sha256: String,
    system: SystemSummary,
    delay_required: Option<f64>,
    graph: serde_json::Value,
    #[serde(default)]
    controller: Option<serde_json::Value>,
    formation: serde_json::Value,
    delay_free_eigenvalues: Vec<[f64; 2]>,
    notes: Vec<String>,
    #[serde(default, rename = "E")]
    e: Option<Vec<Vec<f64>>>,
    #[serde(default, rename = "F")]
    f: Option<Vec<Vec<f64>>>,
    delay_free_stability: DelayFreeJson,
    structure: StructureJson,
}

/// `delay_free_stability`: the one decision at tau = 0.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct DelayFreeJson {
    verdict: String,
    #[serde(default)]
    proof: Option<String>,
    #[serde(default)]
    reason: Option<String>,
}

/// `structure`: components and blocks (docs/math.md section 4a).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct StructureJson {
    summary: String,
    ships: usize,
    states: usize,
    modes: usize,
    largest_block: usize,
    components: Vec<ComponentJson>,
    blocks: Vec<BlockJson>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct ComponentJson {
    index: usize,
    ships: Vec<String>,
    size: usize,
    root: bool,
    sink: bool,
    pinned_alike: bool,
    pinning: Option<f64>,
    symmetric: bool,
    upstream: Vec<usize>,
    eigenvalue_method: String,
    eigenvalues_not_enclosed: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct BlockJson {
    index: usize,
    component: usize,
    kind: String,
    states: usize,
    multiplicity: usize,
    sink: bool,
    #[serde(default)]
    mu: Option<[f64; 2]>,
    #[serde(default)]
    mu_error: Option<f64>,
    #[serde(default)]
    pinning: Option<f64>,
    #[serde(default)]
    state_indices: Option<Vec<usize>>,
}

fn inspect_json(file: &str, extra: &[&str]) -> InspectJson {
    let path = topology(file);
    let mut args = vec![
        "inspect".to_string(),
        path.display().to_string(),
        "--format".into(),
        "json".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let r = run(&args);
    assert_eq!(r.code, 0, "{}", r.stderr);
    serde_json::from_str(&r.stdout)
        .unwrap_or_else(|e| panic!("stdout is not inspect JSON ({e}):\n{}", r.stdout))
}

#[test]
fn fig2_text_shows_what_was_read() {
    let r = run(["inspect", "topologies/tao2025-fig2.json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let o = &r.stdout;
    for want in [
        "6 ships",
        "9 directed links",
        "asv4          2          0.8  asv2, asv3",
        "roots (each reaches every ship): asv1, asv2",
        "6 of 6 ships pinned",
        "Laplacian eigenvalues  0, 1, 1, 2, 2, 3",
        "11 = 2n - 1 states",
        "Hurwitz: stable without delay",
        "1.2 s (delay.required)",
        "eta1 = 0.73",
        "eta2 = 1.02",
    ] {
        assert!(o.contains(want), "inspect output lacks `{want}`:\n{o}");
    }
}

#[test]
fn fig2_json_has_the_system_object() {
    let j = inspect_json("tao2025-fig2.json", &[]);
    assert_eq!(j.name, "tao2025-fig2");
    assert_eq!(j.system.ships, 6);
    assert_eq!(j.system.state_dim, 11);
    assert_eq!(j.system.formulation, delaycert::model::Formulation::Reduced);
    assert!(j.system.delay_free_stable);
    // Fig. 2's L is block lower triangular with diagonal blocks [[1,-1],[-1,1]], [1], [2],
    // [[2,-1],[-1,2]]: eigenvalues 0, 2, 1, 2, 1, 3, sorted.
    let want = [0.0, 1.0, 1.0, 2.0, 2.0, 3.0];
    assert_eq!(j.system.laplacian_eigenvalues.len(), 6);
    for (z, w) in j.system.laplacian_eigenvalues.iter().zip(want) {
        assert!(
            (z[0] - w).abs() < 1e-7 && z[1].abs() < 1e-7,
            "{:?}",
            j.system.laplacian_eigenvalues
        );
    }
    // Spectral abscissa from the modal closed form: the slowest mode is mu = 1, b = 0.8:
    // s^2 + 1.02 * 1.8 s + 0.73 = 0, roots (-1.836 +- sqrt(1.836^2 - 2.92)) / 2.
    let c: f64 = 1.02 * 1.8;
    let slow = (-c + (c * c - 4.0 * 0.73f64).sqrt()) / 2.0;
    // Other modes: mu = 0 leaves -eta2 b = -0.816; mu = 2, 3 are faster than mu = 1.
    assert!(
        (j.system.spectral_abscissa - slow).abs() < 1e-9,
        "{} vs {slow}",
        j.system.spectral_abscissa
    );
    assert_eq!(j.delay_free_eigenvalues.len(), 11);
    assert_eq!(j.delay_required, Some(1.2));
    assert_eq!(
        j.graph["spanning_tree_roots"],
        serde_json::json!(["asv1", "asv2"])
    );
    assert_eq!(j.graph["form"], "adjacency");
    assert_eq!(j.formation["source"], "offsets");
    assert!(j.notes.is_empty());
    assert_eq!(j.sha256.len(), 64);
}

#[test]
fn json_writes_only_json_on_stdout_and_matrices_on_request() {
    let j = inspect_json("chain-5.json", &["--matrices"]);
    let e = j.e.expect("E with --matrices");
    let f = j.f.expect("F with --matrices");
    assert_eq!((e.len(), f.len()), (9, 9));
    // Row 0 of E: z_2' = q_2 - q_1 (positions relative to the lead ship).
    assert_eq!(e[0], vec![0.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0, 0.0]);
    assert_eq!(j.system.state_dim, 9);
    assert_eq!(j.graph["pinned"], serde_json::json!(["lead"]));
}

#[test]
fn paper_formulation_is_explained_as_singular() {
    let r = run([
        "inspect",
        "topologies/tao2025-fig2.json",
        "--formulation",
        "paper",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for want in [
        "12 = 2n states",
        "NOT Hurwitz",
        "singular",
        "L 1 = 0",
        "infeasible at every delay",
    ] {
        assert!(r.stdout.contains(want), "lacks `{want}`:\n{}", r.stdout);
    }
    let j = inspect_json("tao2025-fig2.json", &["--formulation", "paper"]);
    assert_eq!(j.system.formulation, delaycert::model::Formulation::Paper);
    assert_eq!(j.system.state_dim, 12);
    assert!(!j.system.delay_free_stable);
    assert_eq!(j.system.spectral_abscissa, 0.0);
    assert!(j.notes.iter().any(|n| n.contains("singular")));
}

#[test]
fn unpinned_fleet_has_2n_minus_2_states() {
    let j = inspect_json("ring-undirected-6.json", &[]);
    assert_eq!(j.system.state_dim, 10);
    // Undirected ring: eigenvalues 2 - 2 cos(2 pi k / 6) = 0, 1, 1, 3, 3, 4.
    for (z, w) in j
        .system
        .laplacian_eigenvalues
        .iter()
        .zip([0.0, 1.0, 1.0, 3.0, 3.0, 4.0])
    {
        assert!(
            (z[0] - w).abs() < 1e-12 && z[1] == 0.0,
            "{:?}",
            j.system.laplacian_eigenvalues
        );
    }
    // Slowest mode mu = 1, b = 0: s^2 + 1.02 s + 0.73, complex pair with real part -0.51.
    assert!(
        (j.system.spectral_abscissa + 0.51).abs() < 1e-12,
        "{}",
        j.system.spectral_abscissa
    );
    assert!(j.system.delay_free_stable);
}

#[test]
fn directed_ring_has_complex_laplacian_eigenvalues() {
    let j = inspect_json("ring-directed-6.json", &[]);
    // 1 - exp(2 pi i k / 6), sorted by real then imaginary part.
    let h = 3f64.sqrt() / 2.0;
    let want = [
        [0.0, 0.0],
        [0.5, -h],
        [0.5, h],
        [1.5, -h],
        [1.5, h],
        [2.0, 0.0],
    ];
    for (z, w) in j.system.laplacian_eigenvalues.iter().zip(want) {
        assert!(
            (z[0] - w[0]).abs() < 1e-9 && (z[1] - w[1]).abs() < 1e-9,
            "{:?}",
            j.system.laplacian_eigenvalues
        );
    }
}

#[test]
fn general_system_summary() {
    let j = inspect_json("classic-2x2.json", &[]);
    assert_eq!(j.system.ships, 0);
    assert_eq!(j.system.state_dim, 2);
    assert_eq!(j.system.formulation, delaycert::model::Formulation::General);
    assert!(j.system.laplacian_eigenvalues.is_empty());
    // E + F = [[-3, 0], [-1, -1.9]]: eigenvalues -3 and -1.9.
    assert!((j.system.spectral_abscissa + 1.9).abs() < 1e-12);
    assert!(j.system.delay_free_stable);
    let r = run([
        "inspect",
        "topologies/classic-2x2.json",
        "--formulation",
        "paper",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("system") && r.stderr.contains("only for a fleet"),
        "{}",
        r.stderr
    );
}

#[test]
fn fig2_structure_shows_components_and_modes() {
    let r = run(["inspect", "topologies/tao2025-fig2.json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for want in [
        "Structure    6 ships -> 4 components -> 5 modes + the consensus velocity  (6 blocks of at most 2 states)",
        "component   1     2 ships  pinned alike (b = 0.8), root  (asv1, asv2)",
        "component   4     2 ships  pinned alike (b = 0.8), sink  (asv5, asv6)",
        "decided by Routh-Hurwitz on the exact characteristic polynomial (6 blocks)",
    ] {
        assert!(r.stdout.contains(want), "inspect output lacks `{want}`:\n{}", r.stdout);
    }
    let j = inspect_json("tao2025-fig2.json", &[]);
    assert_eq!(j.structure.components.len(), 4);
    assert_eq!(j.structure.modes, 5);
    assert_eq!(j.structure.states, 11);
    let c = &j.structure.components;
    assert_eq!(c[0].ships, vec!["asv1", "asv2"]);
    assert!(c[0].root && !c[0].sink && c[3].sink);
    assert_eq!(c[3].upstream, vec![2, 3]);
    assert_eq!(j.delay_free_stability.verdict, "stable");
}

#[test]
fn chain_with_one_pinned_ship_is_one_ship_components() {
    let j = inspect_json("chain-5.json", &[]);
    assert_eq!(j.structure.components.len(), 5);
    assert!(j
        .structure
        .components
        .iter()
        .all(|c| c.size == 1 && c.pinned_alike));
    assert!(j.structure.blocks.iter().all(|b| b.states <= 2));
    assert_eq!(j.structure.largest_block, 2);
}

#[test]
fn inspect_help_offers_only_its_formats_and_states_the_exit_codes() {
    // Regression: `inspect --help` offered `junit`, which the command then refused, and did not
    // say what its exit codes mean.
    let help = run(["inspect", "--help"]);
    assert_eq!(help.code, 0);
    assert!(!help.stdout.contains("junit"), "{}", help.stdout);
    assert!(
        help.stdout.contains("Exit codes: 0 ")
            && help.stdout.contains("2 bad input")
            && help.stdout.contains("3 "),
        "{}",
        help.stdout
    );
    let p = topology("classic-2x2.json");
    let junit = run(["inspect", p.to_str().unwrap(), "--format", "junit"]);
    assert_eq!(junit.code, 2);
    assert!(
        junit.stderr.contains("possible values: text, json"),
        "{}",
        junit.stderr
    );
}

#[test]
fn inspect_general_system_prints_no_scenario_line() {
    // Regression: `inspect` on a general system printed "Scenario ... reference constant at
    // 1 m/s, 200 s simulated", which is about ships and does not apply to `w' = E w + F w(t - tau)`.
    let p = topology("classic-2x2.json");
    let r = run(["inspect", p.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("General delay system"), "{}", r.stdout);
    assert!(!r.stdout.contains("Scenario"), "{}", r.stdout);
    // A fleet still shows its scenario.
    let fleet = run(["inspect", topology("tao2025-fig2.json").to_str().unwrap()]);
    assert_eq!(fleet.code, 0, "{}", fleet.stderr);
    assert!(fleet.stdout.contains("Scenario "), "{}", fleet.stdout);
}
