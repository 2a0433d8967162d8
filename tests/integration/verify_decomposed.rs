//! `verify` of decomposed certificates (docs/math.md sections 4a and 6): real reports of
//! `certify --decompose auto|components|none` on fleets (Fig. 2, a chain, a directed ring with
//! complex modes, unequal pinning) and on a general system verify VALID and bound to their input;
//! every way of tampering with the split (a block's E, an unknown, a disk's centre, radius or
//! `real` flag, a pinning gain, a block's component or kind, a dropped, duplicated or extra
//! block) is rejected with a message naming the block or the component; reports written before
//! the decomposition (`/2` without it, `/1`) still verify; and certify -> verify is VALID on
//! random generated fleets.

use std::sync::OnceLock;

use delaycert::criteria::Registry;
use delaycert::model::generators::{
    leader_follower_tree, random_geometric, ring_with_chords, write_topology, Controller, Pinning,
};
use delaycert::pipeline::verify::{Binding, VerifyRequest, VerifyRun};
use delaycert::pipeline::{self, CertifyRequest, PinningOverride, VerifyOutcome};
use delaycert::report::Report;
use delaycert::structure::factors::disk_system;
use delaycert::structure::DecomposeMode;
use num_complex::Complex64 as C64;
use serde_json::{json, Value};

use crate::common;

/// A report of `certify` (no simulation, tolerance 1e-3) as JSON.
fn certify(path: &str, decompose: DecomposeMode, pinning: Option<Vec<f64>>) -> Value {
    let mut request = CertifyRequest::new(path);
    request.simulate = false;
    request.search.tolerance = 1e-3;
    request.decompose = decompose;
    request.load.overrides.pinning = pinning.map(PinningOverride::PerShip);
    let run = pipeline::certify(&request, &Registry::builtin(), &pipeline::no_progress)
        .unwrap_or_else(|e| panic!("certify {path}: {e}"));
    serde_json::to_value(Report::from_run(&run)).unwrap()
}

/// The Fig. 2 report with `--decompose auto` (6 blocks: the root's velocity, then the modes
/// mu = 2 of {asv1, asv2}, 1 of {asv3}, 2 of {asv4}, 1 and 3 of {asv5, asv6}).
fn fig2() -> &'static Value {
    static R: OnceLock<Value> = OnceLock::new();
    R.get_or_init(|| certify("topologies/tao2025-fig2.json", DecomposeMode::Auto, None))
}

/// The directed 6-ring (`--decompose auto`): velocity, two complex pairs, one real mode.
fn ring() -> &'static Value {
    static R: OnceLock<Value> = OnceLock::new();
    R.get_or_init(|| certify("topologies/ring-directed-6.json", DecomposeMode::Auto, None))
}

/// The Fig. 2 report with `--decompose components` (4 component blocks).
fn fig2_components() -> &'static Value {
    static R: OnceLock<Value> = OnceLock::new();
    R.get_or_init(|| {
        certify(
            "topologies/tao2025-fig2.json",
            DecomposeMode::Components,
            None,
        )
    })
}

fn verify_value(report: &Value, name: &str) -> VerifyRun {
    let dir = common::tempdir(&format!("verify-decomposed-{name}"));
    let p = common::write(&dir, "report.json", &serde_json::to_string(report).unwrap());
    pipeline::verify(
        &VerifyRequest {
            report: p.to_str().unwrap().into(),
            ..VerifyRequest::default()
        },
        &Registry::builtin(),
    )
    .unwrap_or_else(|e| panic!("{name}: verify failed to run: {e}"))
}

/// Asserts VALID and bound; returns the block descriptions.
fn assert_valid_bound(report: &Value, name: &str) -> Vec<String> {
    match verify_value(report, name) {
        VerifyRun::Checked {
            outcome:
                VerifyOutcome::Valid {
                    delay,
                    margin,
                    proofs,
                    blocks,
                },
            binding: Binding::Bound { .. },
            ..
        } => {
            assert_eq!(delay, report["certified_delay"].as_f64().unwrap(), "{name}");
            assert!(margin > 0.0, "{name}: margin {margin}");
            // A version 1 report holds one undecomposed certificate.
            let n = report["certificate"]["blocks"]
                .as_array()
                .map_or(1, Vec::len);
            assert_eq!(proofs.len(), n, "{name}");
            assert_eq!(blocks.len(), n, "{name}");
            blocks
        }
        other => panic!("{name}: expected VALID and bound, got {other:?}"),
    }
}

/// Asserts a rejection whose reason contains every one of `needles`; returns the reason.
fn assert_rejected(report: &Value, name: &str, needles: &[&str]) -> String {
    match verify_value(report, name) {
        VerifyRun::Checked {
            outcome: VerifyOutcome::Rejected { reason, .. },
            ..
        } => {
            for n in needles {
                assert!(reason.contains(n), "{name}: `{n}` not in: {reason}");
            }
            reason
        }
        other => panic!("{name}: expected a rejection, got {other:?}"),
    }
}

fn blocks_mut(report: &mut Value) -> &mut Vec<Value> {
    report["certificate"]["blocks"].as_array_mut().unwrap()
}

/// Removes block `k` and renumbers the rest, keeping the section's count and binding coherent,
/// so that the only defect left is the missing block.
fn drop_block(report: &mut Value, k: usize) {
    let blocks = blocks_mut(report);
    blocks.remove(k);
    for (i, b) in blocks.iter_mut().enumerate() {
        b["block"] = json!(i);
    }
    let n = blocks.len();
    report["decomposition"]["blocks"] = json!(n);
    report["decomposition"]["binding"] = json!(0);
}

/// Appends a copy of block `k` (renumbered), keeping the section's count coherent.
fn duplicate_block(report: &mut Value, k: usize) {
    let blocks = blocks_mut(report);
    let mut copy = blocks[k].clone();
    copy["block"] = json!(blocks.len());
    blocks.push(copy);
    let n = blocks.len();
    report["decomposition"]["blocks"] = json!(n);
}

fn rows(m: &faer::Mat<f64>) -> Value {
    json!((0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>())
        .collect::<Vec<_>>())
}

// ---- valid reports ----

#[test]
fn decomposed_fig2_report_verifies_and_is_bound() {
    let r = fig2();
    let parts: Vec<&str> = r["certificate"]["blocks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["part"]["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        parts,
        ["velocity", "mode", "mode", "mode", "mode", "mode"],
        "the split this file's tampering tests assume"
    );
    // The mode centres are the eigenvalues of each component's L_CC (Fig. 2's Laplacian:
    // 0, 2 for {asv1, asv2}; 1 for {asv3}; 2 for {asv4}; 1, 3 for {asv5, asv6}).
    let centres: Vec<f64> = r["certificate"]["blocks"].as_array().unwrap()[1..]
        .iter()
        .map(|b| b["part"]["center"][0].as_f64().unwrap())
        .collect();
    for (c, want) in centres.iter().zip([2.0, 1.0, 2.0, 1.0, 3.0]) {
        assert!((c - want).abs() < 1e-12, "{centres:?}");
    }
    let blocks = assert_valid_bound(r, "fig2-auto");
    let radius = r["certificate"]["blocks"][5]["part"]["radius"]
        .as_f64()
        .unwrap();
    assert!(radius > 0.0 && radius < 1e-10, "{radius}");
    assert_eq!(
        blocks[5],
        format!("mode mu = 3 (radius {radius:.1e}) of component 3 {{asv5, asv6}}")
    );
    assert_eq!(blocks[0], "consensus velocity of component 0 {asv1, asv2}");
}

#[test]
fn components_and_undecomposed_fig2_reports_verify_and_are_bound() {
    let blocks = assert_valid_bound(fig2_components(), "fig2-components");
    assert_eq!(blocks[3], "component 3 {asv5, asv6} whole");
    let none = certify("topologies/tao2025-fig2.json", DecomposeMode::None, None);
    assert_eq!(none["certificate"]["blocks"].as_array().unwrap().len(), 1);
    let blocks = assert_valid_bound(&none, "fig2-none");
    assert_eq!(blocks, ["the whole system"]);
}

#[test]
fn chain_ring_unequal_pinning_and_general_system_reports_verify_and_are_bound() {
    let chain = certify("topologies/chain-5.json", DecomposeMode::Auto, None);
    let blocks = assert_valid_bound(&chain, "chain-5");
    assert_eq!(blocks.len(), 5, "{blocks:?}");
    let blocks = assert_valid_bound(ring(), "ring-directed-6");
    assert!(
        blocks.iter().any(|b| b.contains(" + 0.866025j")),
        "complex pairs expected: {blocks:?}"
    );
    // Unequal pinning in the root component: it is certified whole, the others by modes.
    let pinned = certify(
        "topologies/tao2025-fig2.json",
        DecomposeMode::Auto,
        Some(vec![0.5, 0.8, 0.8, 0.6, 0.9, 0.9]),
    );
    let blocks = assert_valid_bound(&pinned, "fig2-unequal-pinning");
    assert_eq!(blocks[0], "component 0 {asv1, asv2} whole");
    assert!(
        blocks[1..].iter().all(|b| b.starts_with("mode ")),
        "{blocks:?}"
    );
    // A general system splits into its strongly connected sets of states.
    let classic = certify("topologies/classic-2x2.json", DecomposeMode::Auto, None);
    let blocks = assert_valid_bound(&classic, "classic");
    assert_eq!(blocks, ["states {0}", "states {1}"]);
}

#[test]
fn the_binary_names_each_block_and_what_was_bound() {
    let dir = common::tempdir("verify-decomposed-binary");
    let p = common::write(&dir, "fig2.json", &serde_json::to_string(fig2()).unwrap());
    let r = common::run(["verify", p.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .contains("  block 2 (mode mu = 1 of component 1 {asv3}): P >= "),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains(
            "bound to topologies/tao2025-fig2.json: sha256 matches, and the split rebuilt from it matches the \
             certificate's 6 blocks: 4 components (an exact permutation of the ships)"
        ),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout.contains("5 mode disks contain every eigenvalue"),
        "{}",
        r.stdout
    );
}

// ---- tampering ----

#[test]
fn a_flipped_entry_of_a_blocks_e_is_rejected() {
    // A mode block: its proof uses the fleet's gains, the binding compares E with the block
    // rebuilt at the disk's centre.
    let mut r = fig2().clone();
    let e = &mut blocks_mut(&mut r)[5]["E"][1][1];
    *e = json!(-e.as_f64().unwrap());
    assert_rejected(
        &r,
        "flip-mode-e",
        &[
            "certificate.blocks[5] (mode mu = 3",
            "component 3 {asv5, asv6}",
            "E[1][1]",
        ],
    );
    // A whole component: its E is the system proven.
    let mut r = fig2_components().clone();
    let e = &mut blocks_mut(&mut r)[3]["E"][2][0];
    *e = json!(e.as_f64().unwrap() + 0.25);
    assert_rejected(
        &r,
        "flip-component-e",
        &["certificate.blocks[3] (component 3 {asv5, asv6} whole)"],
    );
}

#[test]
fn a_changed_entry_of_p_is_rejected() {
    let mut r = fig2().clone();
    let p = &mut blocks_mut(&mut r)[2]["unknowns"]["P"][0][0];
    *p = json!(-p.as_f64().unwrap());
    assert_rejected(
        &r,
        "flip-p",
        &["certificate.blocks[2] (mode mu = 1 of component 1 {asv3}): P is not positive definite: its diagonal entry P[0][0] = -"],
    );
    // An off-diagonal entry: P is no longer symmetric.
    let mut r = fig2().clone();
    let p = &mut blocks_mut(&mut r)[2]["unknowns"]["P"][0][1];
    *p = json!(p.as_f64().unwrap() + 1e-3);
    assert_rejected(
        &r,
        "asymmetric-p",
        &["certificate.blocks[2] (mode mu = 1 of component 1 {asv3}): P is not symmetric: P[0][1] = "],
    );
}

#[test]
fn a_mode_centre_moved_by_1e_6_is_rejected() {
    // The stored margin no longer holds at the moved centre (and E no longer matches).
    let mut r = fig2().clone();
    let c = &mut blocks_mut(&mut r)[5]["part"]["center"][0];
    *c = json!(c.as_f64().unwrap() + 1e-6);
    assert_rejected(
        &r,
        "centre",
        &[
            "certificate.blocks[5].proven_margin",
            "(mode mu = 3.000001",
            "component 3 {asv5, asv6}",
        ],
    );
    // Without the stored margin: the block's E is not the one of the moved disk.
    blocks_mut(&mut r)[5]["proven_margin"] = Value::Null;
    assert_rejected(
        &r,
        "centre-no-margin",
        &[
            "certificate.blocks[5] (mode mu = 3.000001",
            "component 3 {asv5, asv6}",
            ": E[1][1] = ",
        ],
    );
    // With E and F rebuilt at the moved centre too, the moved disk (radius 4e-14) no longer
    // holds the eigenvalue 3.
    let b = &mut blocks_mut(&mut r)[5];
    let center = b["part"]["center"][0].as_f64().unwrap();
    let sys = disk_system(C64::new(center, 0.0), 0.8, true, 0.73, 1.02);
    b["E"] = rows(&sys.e);
    b["F"] = rows(&sys.f);
    assert_rejected(
        &r,
        "centre-consistent",
        &[
            "component 3 {asv5, asv6} is not covered by its mode blocks (certificate.blocks[4], certificate.blocks[5])",
            "the eigenvalue near 3.000000",
        ],
    );
}

#[test]
fn a_shrunk_radius_is_rejected() {
    let mut r = fig2().clone();
    blocks_mut(&mut r)[5]["part"]["radius"] = json!(1e-16);
    assert_rejected(
        &r,
        "radius",
        &[
            "component 3 {asv5, asv6} is not covered by its mode blocks (certificate.blocks[4], certificate.blocks[5])",
            "the eigenvalue near 3.000000",
        ],
    );
}

#[test]
fn a_changed_pinning_gain_is_rejected() {
    let mut r = fig2().clone();
    blocks_mut(&mut r)[5]["part"]["b"] = json!(0.9);
    assert_rejected(
        &r,
        "b",
        &["certificate.blocks[5].part.b = 0.9, but decomposition.components[3].pinning is 0.8"],
    );
    // With the section edited to agree (and both blocks of the component), the fleet refuses
    // it; which check speaks first depends on whether the old unknowns still prove the blocks
    // at b = 0.9, so the fleet's own check is tested in `split`'s unit tests.
    r["decomposition"]["components"][3]["pinning"] = json!(0.9);
    blocks_mut(&mut r)[4]["part"]["b"] = json!(0.9);
    assert_rejected(
        &r,
        "b-and-section",
        &["certificate.blocks[4]", "component 3 {asv5, asv6}"],
    );
    // The velocity block's gain.
    let mut r = fig2().clone();
    blocks_mut(&mut r)[0]["part"]["b"] = json!(0.0);
    assert_rejected(
        &r,
        "velocity-b",
        &["certificate.blocks[0] (consensus velocity of component 0 {asv1, asv2})"],
    );
}

#[test]
fn a_dropped_mode_block_is_rejected() {
    let mut r = fig2().clone();
    drop_block(&mut r, 5);
    assert_rejected(
        &r,
        "drop-mode",
        &[
            "component 3 {asv5, asv6} is not covered by its mode blocks (certificate.blocks[4])",
            "the eigenvalue near 3.000000",
        ],
    );
    // The only block of a one-ship component.
    let mut r = fig2().clone();
    drop_block(&mut r, 2);
    assert_rejected(
        &r,
        "drop-only-mode",
        &["component 1 {asv3} is covered by no block of the certificate (a missing block)"],
    );
}

#[test]
fn a_dropped_velocity_block_is_rejected() {
    let mut r = fig2().clone();
    drop_block(&mut r, 0);
    assert_rejected(
        &r,
        "drop-velocity",
        &["component 0 {asv1, asv2}: the consensus velocity block of the pinned root is missing"],
    );
}

#[test]
fn a_duplicated_block_is_rejected() {
    let mut r = fig2().clone();
    duplicate_block(&mut r, 2);
    assert_rejected(
        &r,
        "duplicate-mode",
        &[
            "certificate.blocks[6] (mode mu = 1 of component 1 {asv3})",
            "an extra or duplicated block",
        ],
    );
    let mut r = fig2().clone();
    duplicate_block(&mut r, 0);
    assert_rejected(
        &r,
        "duplicate-velocity",
        &[
            "certificate.blocks[6] (consensus velocity of component 0 {asv1, asv2})",
            "duplicated",
        ],
    );
    let mut r = fig2_components().clone();
    duplicate_block(&mut r, 1);
    assert_rejected(
        &r,
        "duplicate-component",
        &[
            "certificate.blocks[4] (component 1 {asv3} whole)",
            "already certifies whole",
        ],
    );
    let mut r = certify("topologies/classic-2x2.json", DecomposeMode::Auto, None);
    duplicate_block(&mut r, 1);
    assert_rejected(
        &r,
        "duplicate-states",
        &[
            "certificate.blocks[2] (states {1})",
            "already certified by certificate.blocks[1]",
        ],
    );
    drop_block(&mut r, 2);
    drop_block(&mut r, 0);
    assert_rejected(
        &r,
        "missing-states",
        &["the states {0} of the system are in no block"],
    );
}

#[test]
fn a_changed_component_is_rejected() {
    // mu = 2 of {asv4} claimed for {asv3}: that disk holds none of {asv3}'s eigenvalues.
    let mut r = fig2().clone();
    blocks_mut(&mut r)[3]["part"]["component"] = json!(1);
    assert_rejected(
        &r,
        "component-3-to-1",
        &[
            "certificate.blocks[3] (mode mu = 2 of component 1 {asv3})",
            "an extra or duplicated block",
        ],
    );
    // mu = 1 of {asv3} claimed for {asv5, asv6}, which has a mode mu = 1 too: {asv3} is left
    // without a block.
    let mut r = fig2().clone();
    blocks_mut(&mut r)[2]["part"]["component"] = json!(3);
    assert_rejected(
        &r,
        "component-2-to-3",
        &["component 1 {asv3}", "a missing block"],
    );
    // A component that does not exist.
    let mut r = fig2().clone();
    blocks_mut(&mut r)[2]["part"]["component"] = json!(9);
    assert_rejected(
        &r,
        "component-9",
        &["certificate.blocks[2]", "component = 9"],
    );
    // The velocity block moved off the root.
    let mut r = fig2().clone();
    blocks_mut(&mut r)[0]["part"]["component"] = json!(1);
    assert_rejected(
        &r,
        "velocity-off-root",
        &["certificate.blocks[0]", "not the root"],
    );
}

#[test]
fn real_set_on_a_complex_disk_is_rejected() {
    let r0 = ring();
    let k = r0["certificate"]["blocks"]
        .as_array()
        .unwrap()
        .iter()
        .position(|b| b["part"]["real"] == json!(false))
        .expect("a complex pair");
    let mut r = r0.clone();
    blocks_mut(&mut r)[k]["part"]["real"] = json!(true);
    assert_rejected(
        &r,
        "real",
        &[
            &format!("certificate.blocks[{k}] (mode mu = "),
            "part.real = true, but the centre",
        ],
    );
}

#[test]
fn a_mode_turned_into_a_component_is_rejected() {
    let mut r = fig2().clone();
    blocks_mut(&mut r)[5]["part"] = json!({"kind": "component", "component": 3});
    assert_rejected(
        &r,
        "mode-to-component",
        &["certificate.blocks[5] (component 3 {asv5, asv6} whole): E is 2 x 2, but the block rebuilt from"],
    );
}

#[test]
fn the_decomposition_section_is_checked_against_the_certificate_and_the_fleet() {
    let mut r = fig2().clone();
    r["decomposition"]["blocks"] = json!(5);
    assert_rejected(
        &r,
        "section-blocks",
        &["decomposition.blocks = 5 but the certificate has 6 blocks"],
    );
    let mut r = fig2().clone();
    r["decomposition"]["components"][3]["ships"] = json!(["asv6", "asv5"]);
    assert_rejected(&r, "section-ships", &["decomposition.components[3].ships"]);
    let mut r = fig2().clone();
    r["decomposition"]["components"][2]["upstream"] = json!([0]);
    assert_rejected(
        &r,
        "section-upstream",
        &["decomposition.components[2].upstream is [0]", "[0, 1]"],
    );
    let mut r = fig2().clone();
    r["decomposition"]["components"][1]["root"] = json!(true);
    assert_rejected(&r, "section-root", &["decomposition.components[1].root"]);
    let mut r = fig2().clone();
    r["settings"]["decompose"] = json!("none");
    assert_rejected(
        &r,
        "settings-none",
        &["settings.decompose = none, but certificate.blocks[0] is a `velocity` block"],
    );
    // Descriptions are informational: editing them does not change the answer.
    let mut r = fig2().clone();
    r["decomposition"]["summary"] = json!("anything");
    r["decomposition"]["components"][0]["treatment"] = json!("whole");
    assert_valid_bound(&r, "section-informational");
}

// ---- without the input ----

#[test]
fn without_the_input_each_block_is_proven_over_its_disk_and_the_run_says_unbound() {
    let mut r = fig2().clone();
    r["input"]["path"] = json!("no/such/fig2.json");
    match verify_value(&r, "unbound") {
        VerifyRun::Checked {
            outcome: VerifyOutcome::Valid { proofs, .. },
            binding: Binding::Unbound { reason },
            ..
        } => {
            assert_eq!(proofs.len(), 6);
            assert!(reason.contains("no/such/fig2.json"), "{reason}");
        }
        other => panic!("expected VALID and unbound: {other:?}"),
    }
    // A disk much wider than the certificate proves is refused without the input too.
    let mut wide = r.clone();
    blocks_mut(&mut wide)[5]["part"]["radius"] = json!(0.5);
    assert_rejected(
        &wide,
        "unbound-wide",
        &["certificate.blocks[5]", "does not cover the disk"],
    );
    // E and F that are no mode block of the disk for any gains.
    let mut bad = r.clone();
    let e = &mut blocks_mut(&mut bad)[5]["E"][1][1];
    *e = json!(-e.as_f64().unwrap());
    assert_rejected(
        &bad,
        "unbound-e",
        &[
            "certificate.blocks[5]",
            "E is not the mode block of its disk",
        ],
    );
    // The binary says what was and was not proven.
    let dir = common::tempdir("verify-decomposed-unbound-binary");
    let p = common::write(&dir, "r.json", &serde_json::to_string(&r).unwrap());
    let out = common::run(["verify", p.to_str().unwrap()]);
    assert_eq!(out.code, 0, "{}", out.stdout);
    assert!(
        out.stdout.contains("NOT bound to a fleet") && out.stdout.contains("internal consistency"),
        "{}",
        out.stdout
    );
}

// ---- reports older than the decomposition ----

/// An undecomposed /2 report (one `full` block) in the layout of schema `delaycert.report/1`
/// (`src/report/v1.rs`): the certificate's P, Q, R, E, F at the top level of `certificate`,
/// settings without `allow_inconsistent_spacing` (a /1 report did not record it).
fn to_v1(r: &Value) -> Value {
    let b = &r["certificate"]["blocks"][0];
    assert_eq!(
        b["part"]["kind"],
        json!("full"),
        "only a full block can be /1"
    );
    json!({
        "schema": "delaycert.report/1",
        "tool": r["tool"],
        "input": r["input"],
        "system": {
            "ships": r["system"]["ships"],
            "state_dim": r["system"]["state_dim"],
            "formulation": r["system"]["formulation"]
        },
        "certified_delay": r["certified_delay"],
        "certificate": {
            "delay": b["delay"],
            "P": b["unknowns"]["P"],
            "Q": b["unknowns"]["Q"],
            "R": b["unknowns"]["R"],
            "E": b["E"],
            "F": b["F"],
            "margin": b["margin"],
            "proven_margin": b["proven_margin"]
        },
        "verdict": r["verdict"],
        "settings": {
            "search": r["settings"]["search"],
            "eq66": {},
            "retries": 1,
            "formulation": r["settings"]["formulation"],
            "simulation": false,
            "overrides": null
        }
    })
}

#[test]
fn v1_report_of_a_fleet_with_inconsistent_spacing_is_bound_after_retrying_with_the_flag() {
    // Regression: a /1 report does not record --allow-inconsistent-spacing, so rebuilding the
    // Case I fleet (printed, inconsistent K^x) failed and the valid report was REJECTED.
    // Spacings do not enter E and F, so verify retries the load with the flag and says so.
    let path = "topologies/tao2025-case1-square-printed.json";
    let mut request = CertifyRequest::new(path);
    request.simulate = false;
    request.search.tolerance = 1e-3;
    request.decompose = DecomposeMode::None;
    request.load.allow_inconsistent_spacing = true;
    let run = pipeline::certify(&request, &Registry::builtin(), &pipeline::no_progress)
        .unwrap_or_else(|e| panic!("certify {path}: {e}"));
    let v2 = serde_json::to_value(Report::from_run(&run)).unwrap();
    assert!(
        v2["certified_delay"].as_f64().unwrap() > 1.0,
        "{}",
        v2["certified_delay"]
    );
    // The /2 report records the flag and binds as it is.
    assert_valid_bound(&v2, "case1-v2");
    let v1 = to_v1(&v2);
    assert_valid_bound(&v1, "case1-v1");
    match verify_value(&v1, "case1-v1-detail") {
        VerifyRun::Checked {
            binding: Binding::Bound { detail, .. },
            ..
        } => assert!(
            detail.contains("--allow-inconsistent-spacing") && detail.contains("spacing"),
            "{detail}"
        ),
        other => panic!("expected bound, got {other:?}"),
    }
    // A consistent fleet's /1 report is bound without the retry, and says nothing of it.
    let fig2 = to_v1(&certify(
        "topologies/tao2025-fig2.json",
        DecomposeMode::None,
        None,
    ));
    match verify_value(&fig2, "fig2-v1-detail") {
        VerifyRun::Checked {
            binding: Binding::Bound { detail, .. },
            ..
        } => assert!(!detail.contains("spacing"), "{detail}"),
        other => panic!("expected bound, got {other:?}"),
    }
}

#[test]
fn v1_report_messages_name_the_v1_fields() {
    // Regression: messages about a /1 report named /2 paths (`certificate.blocks[0].E` for the
    // file's `certificate.E`), and an unknown formulation read `settings.formulation is
    // Some("...")` (Rust debug formatting).
    let v1 = to_v1(&certify(
        "topologies/tao2025-fig2.json",
        DecomposeMode::None,
        None,
    ));
    // An E entry moved by one ulp: the certificate is still proven, the binding names
    // certificate.E.
    let mut edited = v1.clone();
    let (i, j, e) = (0..11)
        .flat_map(|i| (0..11).map(move |j| (i, j)))
        .map(|(i, j)| (i, j, v1["certificate"]["E"][i][j].as_f64().unwrap()))
        .find(|(_, _, e)| *e != 0.0)
        .unwrap();
    edited["certificate"]["E"][i][j] = json!(f64::from_bits(e.to_bits() + 1));
    let at = format!("certificate.E[{i}][{j}]");
    let reason = match verify_value(&edited, "v1-edited-e") {
        VerifyRun::Checked {
            outcome: VerifyOutcome::Rejected { reason, .. },
            ..
        } => reason,
        other => panic!("expected a rejection, got {other:?}"),
    };
    assert!(
        reason.contains(&at) && !reason.contains("blocks["),
        "{reason}"
    );
    // A malformed unknown: named as the /1 field.
    let mut ragged = v1.clone();
    ragged["certificate"]["P"][1] = json!([1.0]);
    let dir = common::tempdir("verify-decomposed-v1-ragged");
    let p = common::write(&dir, "r.json", &serde_json::to_string(&ragged).unwrap());
    let err = pipeline::verify(
        &VerifyRequest {
            report: p.to_str().unwrap().into(),
            ..VerifyRequest::default()
        },
        &Registry::builtin(),
    )
    .expect_err("a ragged P is malformed")
    .to_string();
    assert!(
        err.contains("certificate.P") && !err.contains("blocks[") && !err.contains("unknowns"),
        "{err}"
    );
    // An overstated proven margin: named as the /1 field.
    let mut overstated = v1.clone();
    overstated["certificate"]["proven_margin"] = json!(1.0);
    let reason = assert_rejected(
        &overstated,
        "v1-proven-margin",
        &["certificate.proven_margin"],
    );
    assert!(!reason.contains("blocks["), "{reason}");
    // A formulation the tool does not know: the report stays unbound, said without `Some(`.
    for (value, shown) in [
        (json!("weird"), "settings.formulation is \"weird\""),
        (Value::Null, "settings.formulation is null"),
    ] {
        let mut odd = v1.clone();
        odd["settings"]["formulation"] = value;
        match verify_value(&odd, "v1-formulation") {
            VerifyRun::Checked {
                binding: Binding::Unbound { reason },
                ..
            } => assert!(
                reason.contains(shown) && !reason.contains("Some("),
                "{reason}"
            ),
            other => panic!("expected unbound, got {other:?}"),
        }
    }
    let mut odd = v1.clone();
    odd["settings"]["overrides"] = json!({"pinning": "0.8,x"});
    match verify_value(&odd, "v1-pinning") {
        VerifyRun::Checked {
            binding: Binding::Unbound { reason },
            ..
        } => assert!(
            reason.contains("settings.overrides.pinning \"0.8,x\"") && !reason.contains("Some("),
            "{reason}"
        ),
        other => panic!("expected unbound, got {other:?}"),
    }
}

#[test]
fn reports_written_before_the_decomposition_still_verify() {
    // Schema /2 without `decomposition` and `settings.decompose`: one full block.
    let mut old = certify("topologies/tao2025-fig2.json", DecomposeMode::None, None);
    old.as_object_mut().unwrap().remove("decomposition");
    old["settings"].as_object_mut().unwrap().remove("decompose");
    assert_valid_bound(&old, "v2-before-decomposition");
    // Schema /1: the certificate's fields P, Q, R, E, F at the top level of `certificate`.
    assert_valid_bound(&to_v1(&old), "v1");
    // An old report reads as `--decompose none`: it cannot carry a decomposed block.
    let mut mixed = old.clone();
    let mut extra = fig2()["certificate"]["blocks"][0].clone();
    extra["block"] = json!(1);
    blocks_mut(&mut mixed).push(extra.clone());
    assert_rejected(
        &mixed,
        "old-and-decomposed",
        &["settings.decompose = none, but certificate.blocks[1] is a `velocity` block"],
    );
    // Nor can a full block share a certificate with others.
    let mut mixed = certify("topologies/tao2025-fig2.json", DecomposeMode::None, None);
    mixed["settings"]["decompose"] = json!("auto");
    mixed["decomposition"]["mode"] = json!("auto");
    mixed["decomposition"]["blocks"] = json!(2);
    blocks_mut(&mut mixed).push(extra);
    assert_rejected(
        &mixed,
        "full-and-more",
        &["certificate.blocks[0] is the whole system, but the certificate has 2 blocks: a full block must be the only one"],
    );
}

// ---- soundness on generated fleets ----

#[test]
fn certify_then_verify_is_valid_and_bound_on_random_fleets() {
    let dir = common::tempdir("verify-decomposed-random");
    let controller = |pinning| Controller {
        eta1: 0.73,
        eta2: 1.02,
        pinning,
    };
    let random_pins = || Pinning::Random {
        low: 0.5,
        high: 1.0,
    };
    let fleets = [
        (
            "rgg-9",
            random_geometric(9, 3, &controller(Pinning::Uniform(0.8))),
        ),
        (
            "rgg-7-per-ship",
            random_geometric(7, 5, &controller(random_pins())),
        ),
        (
            "ring-8-chords",
            ring_with_chords(8, 1, 2, &controller(Pinning::Uniform(0.7))),
        ),
        (
            "ring-7-per-ship",
            ring_with_chords(7, 1, 4, &controller(random_pins())),
        ),
        (
            "tree-12-leader",
            leader_follower_tree(12, 7, &controller(Pinning::Leader(0.9))),
        ),
        (
            "tree-10-per-ship",
            leader_follower_tree(10, 9, &controller(random_pins())),
        ),
    ];
    for (name, fleet) in fleets {
        let fleet = fleet.unwrap_or_else(|e| panic!("{name}: {e}"));
        let path = dir.join(format!("{name}.json"));
        write_topology(&fleet, name, "verify_decomposed.rs", &path).unwrap();
        let report = certify(path.to_str().unwrap(), DecomposeMode::Auto, None);
        assert_eq!(report["verdict"], json!("certified"), "{name}");
        let blocks = assert_valid_bound(&report, name);
        assert!(!blocks.is_empty(), "{name}");
    }
}

/// Every checked-in report (`reports/`, regenerated by `scripts/regenerate-reports.sh`, split or
/// not) verifies VALID and bound through the binary.
#[test]
fn every_checked_in_report_verifies_and_is_bound() {
    let mut checked = 0;
    let mut paths: Vec<_> = std::fs::read_dir(common::root().join("reports"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    for p in paths {
        let r = common::run(["verify", p.to_str().unwrap()]);
        assert_eq!(r.code, 0, "{}: {}{}", p.display(), r.stdout, r.stderr);
        assert!(
            r.stdout.contains("  bound to topologies/"),
            "{}: {}",
            p.display(),
            r.stdout
        );
        checked += 1;
    }
    assert!(checked >= 8, "only {checked} reports");
}
