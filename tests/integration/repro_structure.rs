//! Reproducers of wrong eigenvalues and hangs in the structure phase (`tests/repro/*.json`,
//! copied from the project's list of inputs that made the tool misbehave), and the property that
//! ties them together: `verify` accepts every report `certify` writes, because the delay-free
//! decision, the exact margin and the certificate's disks all come from the same proven
//! enclosures (src/structure/enclosure.rs).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use delaycert::criteria::Registry;
use delaycert::model::generators::{
    leader_follower_tree, random_geometric, ring_with_chords, Controller, Pinning, SplitMix64,
};
use delaycert::model::Fleet;
use delaycert::pipeline::verify::{VerifyOutcome, VerifyRequest, VerifyRun};
use delaycert::pipeline::{self, no_progress, CertifyRequest};
use delaycert::report::Report;
use serde_json::Value;

use crate::common::{bin, root, run, tempdir};

fn repro(stem: &str) -> String {
    root()
        .join("tests/repro")
        .join(format!("{stem}.json"))
        .display()
        .to_string()
}

/// The exact eigenvalues of the 6-ring with one link of weight 5001: the characteristic
/// polynomial of L is x (x - 1) (x - 3) (x^3 - 5008 x^2 + 25019 x - 25012) (computed exactly);
/// the cubic's roots to 15 digits.
const RING_5001: [f64; 6] = [
    0.0,
    1.0,
    1.381_821_333_137_15,
    3.0,
    3.617_978_706_854_85,
    5_003.000_199_960_01,
];

/// inspect-weight-5001-wrong-laplacian-eigenvalues: `inspect` printed 0, 2.24995 (x4), 5003:
/// the four small eigenvalues were merged as if defective. Each printed eigenvalue must be the
/// true one.
#[test]
fn inspect_weight_5001_wrong_laplacian_eigenvalues() {
    let path = repro("inspect-weight-5001-wrong-laplacian-eigenvalues");
    let r = run(["inspect", path.as_str(), "--format", "json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let got: Vec<f64> = v["system"]["laplacian_eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| {
            assert_eq!(z[1].as_f64(), Some(0.0), "{z}");
            z[0].as_f64().unwrap()
        })
        .collect();
    assert_eq!(got.len(), 6, "{got:?}");
    for (g, t) in got.iter().zip(RING_5001) {
        assert!((g - t).abs() <= 1e-9 * t.max(1.0), "{got:?}");
    }
    let text = run(["inspect", path.as_str()]);
    assert!(
        text.stdout
            .contains("0, 1, 1.381821, 3, 3.617979, 5003.0002"),
        "{}",
        text.stdout
    );
    assert!(
        text.stdout.contains("stable without delay"),
        "{}",
        text.stdout
    );
}

/// certify-weight-5001-says-unstable-verify-rejects: `certify` said "unstable without delay"
/// and certified 0.6257 s; `verify` rejected its own report. The fleet is stable (every mode's
/// margin is at least 1.678 s); the report must say so and verify must accept it.
#[test]
fn certify_weight_5001_says_unstable_verify_rejects() {
    let path = repro("certify-weight-5001-says-unstable-verify-rejects");
    let dir = tempdir("repro-weight-5001");
    let report = dir.join("report.json");
    let rs = report.display().to_string();
    let c = run([
        "certify",
        path.as_str(),
        "--no-simulation",
        "--report",
        rs.as_str(),
    ]);
    assert_eq!(c.code, 0, "{}\n{}", c.stdout, c.stderr);
    assert!(!c.stdout.contains("unstable without delay"), "{}", c.stdout);
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(v["system"]["delay_free_stable"], Value::Bool(true), "{v}");
    let h = v["certified_delay"].as_f64().unwrap();
    let exact = v["exact"]["delay_margin"].as_f64().unwrap();
    assert!(h > 0.0 && h < exact, "certified {h}, exact {exact}");
    assert!((exact - 1.678).abs() < 1e-3, "exact {exact}");
    let check = run(["verify", rs.as_str()]);
    assert_eq!(check.code, 0, "{}\n{}", check.stdout, check.stderr);
    assert!(check.stdout.contains("VALID"), "{}", check.stdout);
}

/// inspect-ring200-alternating-pinning-schur-hang: faer 0.21's real Schur form never returned
/// on the 399-state block of this fleet (`inspect` killed after 600 s). Every dense
/// eigen-routine is now bounded (src/structure/eigen.rs): `inspect` ends, and says what it
/// knows. Watched from outside so that a regression fails instead of hanging the suite.
#[test]
fn inspect_ring200_alternating_pinning_schur_hang() {
    let path = repro("inspect-ring200-alternating-pinning-schur-hang");
    let start = Instant::now();
    let mut child = Command::new(bin())
        .current_dir(root())
        .args(["inspect", path.as_str()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn delaycert");
    // The routine's own bound is 2 s + 5e-8 n^3 s (5.2 s at n = 399); 120 s leaves room for a
    // loaded machine and is far below the hang.
    let limit = Duration::from_secs(120);
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("inspect still running after {limit:?}: the eigenvalue routine hangs");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("200 ships -> 1 component"), "{stdout}");
}

/// A fleet with its link weights scaled by `10^(4 u)` (u uniform in [0, 1), drawn per link, so
/// up to 1e4 and different in the two directions of an undirected link: badly scaled,
/// non-normal Laplacians like the 5001 reproducer).
fn badly_scaled(f: &Fleet, seed: u64) -> Fleet {
    let mut rng = SplitMix64::new(seed ^ 0x5eed);
    let n = f.len();
    let a = faer::Mat::from_fn(n, n, |i, j| {
        let w = f.adjacency[(i, j)];
        if w == 0.0 {
            0.0
        } else {
            (w * 10f64.powf(4.0 * rng.next_f64())).round()
        }
    });
    Fleet::from_adjacency(a, f.eta1, f.eta2, f.pinning.clone()).expect("scaled fleet")
}

fn certify_then_verify(fleet: &Fleet, dir: &std::path::Path, seed: u64) -> f64 {
    let path = dir.join(format!("fleet-{seed}.json"));
    delaycert::model::generators::write_topology(fleet, &format!("p-{seed}"), "test", &path)
        .unwrap();
    let mut request = CertifyRequest::new(path.display().to_string());
    request.simulate = false;
    request.search.tolerance = 1e-3;
    let registry = Registry::builtin();
    let run = pipeline::certify(&request, &registry, &no_progress)
        .unwrap_or_else(|e| panic!("seed {seed}: certify: {e}"));
    let h = run.certified_delay();
    let report = dir.join(format!("report-{seed}.json"));
    std::fs::write(
        &report,
        serde_json::to_string(&Report::from_run(&run)).unwrap(),
    )
    .unwrap();
    let checked = pipeline::verify(
        &VerifyRequest {
            report: report.display().to_string(),
            ..VerifyRequest::default()
        },
        &registry,
    )
    .unwrap_or_else(|e| panic!("seed {seed}: verify did not run: {e}"));
    if h > 0.0 {
        match checked {
            VerifyRun::Checked {
                outcome: VerifyOutcome::Valid { .. },
                ..
            } => {}
            other => panic!("seed {seed}: verify does not accept certify's report: {other:?}"),
        }
    }
    h
}

/// For every report `certify` writes, `verify` accepts it: 500 random fleets (geometric graphs,
/// directed rings with chords, leader-follower trees; pinned alike, at the leader or per ship;
/// half of them with link weights badly scaled up to 1e4). A certificate whose delay-free
/// claim, disks or blocks came from other facts than verify's would be rejected here.
#[test]
fn verify_accepts_every_report_certify_writes_on_500_random_fleets() {
    let dir = tempdir("repro-structure-property");
    let mut certified = 0;
    for seed in 0..500u64 {
        let n = 3 + (seed % 6) as usize;
        let mut rng = SplitMix64::new(seed);
        let b = 0.2 + 1.3 * rng.next_f64();
        let (eta1, eta2) = (0.2 + 1.6 * rng.next_f64(), 0.3 + 1.9 * rng.next_f64());
        let gains = |pinning| Controller {
            eta1,
            eta2,
            pinning,
        };
        let per_ship = Pinning::Random {
            low: 0.2,
            high: 1.5,
        };
        let fleet = match seed % 5 {
            0 => random_geometric(n, seed, &gains(Pinning::Uniform(b))),
            1 => ring_with_chords(n, 1, seed, &gains(Pinning::Uniform(b))),
            2 => leader_follower_tree(n, seed, &gains(Pinning::Leader(b))),
            3 => leader_follower_tree(n, seed, &gains(per_ship)),
            // A small strongly connected fleet pinned per ship: one whole block.
            _ => random_geometric(3, seed, &gains(per_ship)),
        }
        .expect("generated fleet");
        let fleet = if (seed / 5) % 2 == 1 {
            badly_scaled(&fleet, seed)
        } else {
            fleet
        };
        if certify_then_verify(&fleet, &dir, seed) > 0.0 {
            certified += 1;
        }
    }
    assert!(certified >= 400, "only {certified} of 500 fleets certified");
}
