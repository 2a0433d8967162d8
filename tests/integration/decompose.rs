//! The decomposition of `certify` (docs/math.md section 4a) against independent truth: the exact
//! delay margin bounds every decomposed certificate (random fleets of every shape), and the
//! decomposed certificate reaches at least what the single full LMI certifies (the composition
//! lemma makes the minimum over blocks a certificate of the whole; the compression lemma makes it
//! eq. 66's supremum when the binding block is invariant).

use delaycert::criteria::ksection::SearchSettings;
use delaycert::criteria::proven_search::KnownBound;
use delaycert::criteria::Registry;
use delaycert::model::generators::{
    leader_follower_tree, random_geometric, ring_with_chords, write_topology, Controller, Pinning,
};
use delaycert::pipeline::{certify, no_progress, CertifyRequest};
use delaycert::spectral::DelayMargin;
use delaycert::structure::DecomposeMode;

use crate::common::tempdir;

/// A request without simulation, at a coarser tolerance (the bounds checked do not depend on it).
fn request(path: &std::path::Path, decompose: DecomposeMode, tolerance: f64) -> CertifyRequest {
    let mut r = CertifyRequest::new(path.display().to_string());
    r.simulate = false;
    r.decompose = decompose;
    r.search = SearchSettings {
        tolerance,
        ..SearchSettings::default()
    };
    r
}

/// 500 random fleets (geometric graphs and directed rings with chords pinned alike,
/// leader-follower trees pinned at the leader or per ship; 3 to 8 ships; gains drawn over a wide
/// box): the fleet's
/// certified delay and every block's stay below their exact margins, and the run's own soundness
/// checks find nothing. Most fleets must certify something, or the test would prove nothing.
#[test]
fn decomposed_certificates_never_exceed_the_exact_margin_on_500_random_fleets() {
    let dir = tempdir("decompose-random");
    let registry = Registry::builtin();
    let mut certified = 0;
    let mut finite = 0;
    for seed in 0..500u64 {
        let n = 3 + (seed % 6) as usize;
        let unit = |k: u64| {
            ((seed.wrapping_mul(2654435761).wrapping_add(k * 40503)) % 1000) as f64 / 1000.0
        };
        // Strongly connected shapes pinned alike split into modes; trees into single ships, pinned
        // per ship or only at the leader. (A strongly connected fleet pinned unequally is one
        // full LMI of its own size, as slow as `--decompose none`: covered by the shipped files.)
        let b = 0.2 + 1.3 * unit(1);
        let gains = |pinning| Controller {
            eta1: 0.2 + 1.6 * unit(2),
            eta2: 0.3 + 1.9 * unit(3),
            pinning,
        };
        let fleet = match seed % 4 {
            0 => random_geometric(n, seed, &gains(Pinning::Uniform(b))),
            1 => ring_with_chords(n, 1, seed, &gains(Pinning::Uniform(b))),
            2 => leader_follower_tree(n, seed, &gains(Pinning::Leader(b))),
            _ => leader_follower_tree(
                n,
                seed,
                &gains(Pinning::Random {
                    low: 0.2,
                    high: 1.5,
                }),
            ),
        }
        .expect("generated fleet");
        let path = dir.join(format!("fleet-{seed}.json"));
        write_topology(&fleet, &format!("random-{seed}"), "test fleet", &path).unwrap();
        let run = certify(
            &request(&path, DecomposeMode::Auto, 1e-3),
            &registry,
            &no_progress,
        )
        .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(run.soundness.is_empty(), "seed {seed}: {:?}", run.soundness);
        let h = run.certified_delay();
        if h > 0.0 {
            certified += 1;
        }
        if let Some(DelayMargin::Finite(t)) = run.margin.delay_margin() {
            finite += 1;
            assert!(h < t, "seed {seed}: certified {h} >= exact {t}");
        }
        for (k, (c, p)) in run
            .certification
            .blocks
            .iter()
            .zip(&run.planned)
            .enumerate()
        {
            if let KnownBound::ExactMargin(t) = p.bound {
                assert!(
                    c.certified_delay() < t,
                    "seed {seed} block {k}: {} >= its exact margin {t}",
                    c.certified_delay()
                );
            }
        }
    }
    // Measured: 496 of 500 certified and 496 with a finite exact margin; 400 is the floor
    // below which the study would be too thin to mean much.
    assert!(
        certified >= 400 && finite >= 400,
        "{certified} of 500 fleets certified, {finite} with a finite margin"
    );
}

/// On every shipped fleet the decomposed certificate reaches the single full LMI's, to the search
/// tolerance (it is eq. 66's supremum whenever the binding block is invariant: every shipped
/// fleet pinned alike).
#[test]
fn decomposition_reaches_the_full_lmi_on_every_shipped_topology() {
    let registry = Registry::builtin();
    let files = crate::common::shipped_topologies();
    assert!(files.len() >= 8);
    for f in files {
        let tol = 1e-4;
        let auto = certify(
            &request(&f, DecomposeMode::Auto, tol),
            &registry,
            &no_progress,
        )
        .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let full = certify(
            &request(&f, DecomposeMode::None, tol),
            &registry,
            &no_progress,
        )
        .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert_eq!(full.decomposition.blocks.len(), 1);
        let (a, b) = (auto.certified_delay(), full.certified_delay());
        assert!(
            a >= b - 2.0 * tol * b.max(1.0),
            "{}: decomposed {a} below the full LMI's {b}",
            f.display()
        );
        // Without repeated Laplacian eigenvalues the full SDP is well conditioned enough to
        // reach the same supremum: the two agree to the tolerance. (With a repeated, defective
        // eigenvalue it stops short: chain-5 1.3123 s full against 1.3972 s decomposed.)
        let eigs = &auto.summary.laplacian_eigenvalues;
        let distinct = !eigs.is_empty()
            && eigs.iter().enumerate().all(|(i, x)| {
                eigs[i + 1..]
                    .iter()
                    .all(|y| (x[0] - y[0]).abs() + (x[1] - y[1]).abs() > 1e-9)
            });
        if distinct {
            assert!(
                (a - b).abs() <= 2.0 * tol * b.max(1.0),
                "{}: distinct eigenvalues, decomposed {a} vs full {b}",
                f.display()
            );
        }
        let supremum = auto
            .decomposition
            .blocks
            .get(auto.certification.binding.unwrap())
            .is_some_and(|b| b.exact_if_binding);
        let alike = match &auto.loaded.topology.plant {
            delaycert::model::Plant::Fleet(fl) => fl.pinning.iter().all(|&p| p == fl.pinning[0]),
            delaycert::model::Plant::General(_) => true,
        };
        assert!(
            supremum || !alike,
            "{}: binding block not invariant",
            f.display()
        );
    }
}

/// The chain of the issue "Decompose before solving": 4 ships, each hearing the one ahead,
/// b = 0.7 on every ship, eta1 = 0.8, eta2 = 1.1. The full SDP stops short of eq. 66's reach
/// (2.2816 s when the issue was filed: its certificate is badly conditioned); the decomposition
/// reaches the supremum 2.3375 s, which is eq. 66 on the 2-state mode mu = 1 alone, certified
/// here as a separate general system (a second, independent run).
#[test]
fn chain_of_4_reaches_eq66s_supremum_of_its_mode() {
    let dir = tempdir("decompose-chain4");
    let chain = dir.join("chain4.json");
    std::fs::write(
        &chain,
        r#"{"name": "chain-4-b07", "graph": {"edges": [{"from": 1, "to": 2}, {"from": 2, "to": 3}, {"from": 3, "to": 4}]}, "controller": {"eta1": 0.8, "eta2": 1.1, "pinning": 0.7}}"#,
    )
    .unwrap();
    // The mode mu = 1: E = [[0, 1], [0, -eta2 (mu + b)]], F = [[0, 0], [-eta1 mu, 0]].
    let mode = dir.join("mode.json");
    let c = 1.1 * (1.0 + 0.7);
    std::fs::write(
        &mode,
        format!(
            r#"{{"name": "mode", "system": {{"E": [[0, 1], [0, {}]], "F": [[0, 0], [-0.8, 0]]}}}}"#,
            -c
        ),
    )
    .unwrap();
    let registry = Registry::builtin();
    let tol = 1e-4;
    let decomposed = certify(
        &request(&chain, DecomposeMode::Auto, tol),
        &registry,
        &no_progress,
    )
    .unwrap()
    .certified_delay();
    let alone = certify(
        &request(&mode, DecomposeMode::None, tol),
        &registry,
        &no_progress,
    )
    .unwrap()
    .certified_delay();
    assert!(
        (decomposed - alone).abs() <= 3.0 * tol,
        "chain {decomposed} vs its mode alone {alone}"
    );
    assert!(decomposed >= 2.337, "{decomposed}");
}
