//! Integration tests for `certify`: published values, soundness, the CI gate, the report.
//!
//! Reference values and their provenance:
//! - classic `E = [[-2,0],[0,-0.9]], F = [[-1,0],[-1,-1]]`: eq. 66 certifies about 0.998 (an
//!   independent CVXPY + Clarabel bisection, docs/math.md section 7); exact margin
//!   `arccos(-0.9) / sqrt(0.19) = 6.1725813712` (Gu, Kharitonov & Chen 2003, p. 192).
//! - Fig. 2 graph of Tao et al. (2025) with eta1 = 0.73, eta2 = 1.02, b = 0.8, reduced
//!   coordinates: about 1.77 s certified, about 2.55 s exact (docs/math.md section 7).

use crate::common::{run, tempdir, topology, write};
use delaycert::report::{MarginValue, Report, Verdict};

fn report_of(stdout: &str) -> Report {
    serde_json::from_str(stdout)
        .unwrap_or_else(|e| panic!("stdout is not a report ({e}):\n{stdout}"))
}

fn certify_json(file: &str, extra: &[&str]) -> (i32, Report, String) {
    let path = topology(file);
    let mut args = vec![
        "certify".to_string(),
        path.display().to_string(),
        "--format".into(),
        "json".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let r = run(&args);
    assert!(
        r.code != 2,
        "certify {file} {extra:?} failed with exit 2: {}",
        r.stderr
    );
    (r.code, report_of(&r.stdout), r.stderr)
}

fn exact_margin(r: &Report) -> f64 {
    r.exact.delay_margin.finite().expect("finite exact margin")
}

#[test]
fn classic_2x2_certifies_about_0_998() {
    // The whole 2x2 LMI, as the CVXPY reference solves it.
    let (code, r, _) = certify_json("classic-2x2.json", &["--decompose", "none"]);
    assert_eq!(code, 0);
    assert_eq!(r.verdict, Verdict::Certified);
    // CVXPY reference: 0.998 (4th digit limited by solver accuracy).
    assert!(
        (0.995..=0.9985).contains(&r.certified_delay),
        "certified {}",
        r.certified_delay
    );
    assert!((exact_margin(&r) - 6.1725813712).abs() < 1e-6);
    let cons = r.conservatism.unwrap();
    assert!((cons - r.certified_delay / 6.1725813712).abs() < 1e-6);
}

#[test]
fn classic_2x2_decomposed_equals_its_binding_scalar_block_alone() {
    // F is lower triangular: the states split into {x1} (x1' = -2 x1 - x1(t - tau), stable for
    // every delay since |-1| < 2) and {x2} (x2' = -0.9 x2 - x2(t - tau) - x1(t - tau)), a sink
    // that binds. By the compression lemma (docs/math.md section 4a) eq. 66 for the whole reaches
    // exactly as far as for the scalar block: the decomposed certificate must equal the scalar
    // system certified on its own (a second, independent run), and reach at least the full 2x2
    // SDP's 0.998 (which stops short by its solver accuracy), below the exact margin.
    let (code, r, _) = certify_json("classic-2x2.json", &[]);
    assert_eq!(code, 0);
    let d = r.decomposition.as_ref().expect("decomposition");
    assert_eq!(d.blocks, 2);
    assert_eq!(d.binding_description.as_deref(), Some("states {1}"));
    assert!(d.supremum, "the sink block {{x2}} is invariant");
    let dir = tempdir("classic-scalar");
    let scalar = write(
        &dir,
        "scalar.json",
        r#"{"name": "x2 block", "system": {"E": [[-0.9]], "F": [[-1]]}}"#,
    );
    let alone = run(&[
        "certify".to_string(),
        scalar.to_string_lossy().into_owned(),
        "--format".into(),
        "json".into(),
        "--no-simulation".into(),
    ]);
    assert_eq!(alone.code, 0, "{}", alone.stderr);
    let alone = report_of(&alone.stdout);
    assert!(
        (r.certified_delay - alone.certified_delay).abs() <= 1e-4,
        "decomposed {} vs the scalar block alone {}",
        r.certified_delay,
        alone.certified_delay
    );
    assert!(
        (0.998..6.1725813712).contains(&r.certified_delay),
        "certified {}",
        r.certified_delay
    );
}

#[test]
fn fig2_certifies_about_1_77_and_is_cross_checked() {
    let (code, r, _) = certify_json("tao2025-fig2.json", &[]);
    assert_eq!(code, 0, "{r:?}");
    assert_eq!(r.system.state_dim, 11);
    assert!(
        (1.76..=1.78).contains(&r.certified_delay),
        "certified {}",
        r.certified_delay
    );
    let tau_star = exact_margin(&r);
    assert!((2.54..=2.56).contains(&tau_star), "exact {tau_star}");
    assert!(r.certified_delay < tau_star);
    assert!(r.search.upper - r.search.lower <= 1e-4 + 1e-12);
    // Cross-checks: converges at the certified delay, diverges at 1.05 x the exact margin.
    assert_eq!(r.crosscheck.len(), 2);
    let (at_cert, above) = (&r.crosscheck[0], &r.crosscheck[1]);
    assert!(at_cert.converged && at_cert.decay_rate < 0.0);
    assert!(!above.converged && above.decay_rate > 0.0);
    assert!((above.delay - 1.05 * tau_star).abs() < 1e-9);
    // The measured rates agree with the rightmost characteristic root there.
    for c in &r.crosscheck {
        let root = c.rightmost_root_real.expect("rightmost root reported");
        assert!(
            (c.decay_rate - root).abs() <= 0.1 * root.abs() + 1e-3,
            "{c:?}"
        );
    }
}

#[test]
fn paper_formulation_is_infeasible_and_says_why() {
    let r = run([
        "certify",
        topology("tao2025-fig2.json").to_str().unwrap(),
        "--formulation",
        "paper",
    ]);
    assert_eq!(r.code, 1, "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("singular"), "{}", r.stdout);
    assert!(r.stdout.contains("L 1 = 0"), "{}", r.stdout);
    assert!(r.stdout.contains("not-certified"));
    let (_, rep, _) = certify_json("tao2025-fig2.json", &["--formulation", "paper"]);
    assert_eq!(rep.certified_delay, 0.0);
    assert!(rep.certificate.is_none());
    assert_eq!(rep.system.state_dim, 12);
    assert!(!rep.system.delay_free_stable);
    // And the SDP itself agrees at every delay tried (docs/math.md section 2 checked the same delays).
    use delaycert::criteria::eq66::lmi::{solve, Eq66Outcome};
    use delaycert::criteria::settings::LmiSettings;
    use delaycert::model::{topology::load, Formulation};
    let topo = load(topology("tao2025-fig2.json").to_str().unwrap()).unwrap();
    let sys = topo.system(Formulation::Paper).unwrap();
    for tau in [1e-4, 0.1, 0.5, 1.0] {
        let out = solve(&sys, tau, &LmiSettings::eq66());
        assert!(
            !matches!(out, Eq66Outcome::Feasible(_)),
            "paper form feasible at {tau}: {out:?}"
        );
    }
}

#[test]
fn certificate_is_verified_at_its_delay_and_below() {
    let dir = tempdir("certify-verify");
    let report = dir.join("fig2.json");
    let r = run([
        "certify",
        topology("tao2025-fig2.json").to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--no-simulation",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let rep: Report = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let h = rep.certified_delay;
    assert!(r.stdout.contains(report.to_str().unwrap()));
    for at in [h, 0.9 * h, 0.5 * h, 0.1 * h, 1e-3] {
        let v = run([
            "verify",
            report.to_str().unwrap(),
            "--at",
            &format!("{at}"),
            "--format",
            "json",
        ]);
        assert_eq!(v.code, 0, "verify at {at}: {}{}", v.stdout, v.stderr);
        let j: serde_json::Value = serde_json::from_str(&v.stdout).unwrap();
        assert_eq!(j["valid"], true);
    }
    // Well above the exact margin the same matrices cannot be a proof.
    let v = run(["verify", report.to_str().unwrap(), "--at", "3.0"]);
    assert_eq!(v.code, 1, "{}", v.stdout);
}

#[test]
fn gate_passes_and_fails_with_one_clear_line() {
    let file = topology("tao2025-fig2.json");
    let f = file.to_str().unwrap();
    let ok = run(["certify", f, "--require-delay", "1.2", "--no-simulation"]);
    assert_eq!(ok.code, 0, "{}", ok.stderr);
    assert!(ok.stdout.contains("PASS: certified delay"), "{}", ok.stdout);
    // Regression: solver-undecided probes above a delay already decided infeasible (1.985 s and
    // 2.269 s here) turned this verdict into `inconclusive` (exit 3); they cannot change it.
    let bad = run(["certify", f, "--require-delay", "2.0", "--no-simulation"]);
    assert_eq!(bad.code, 1, "{}", bad.stdout);
    let line = bad
        .stdout
        .lines()
        .find(|l| l.contains("FAIL:"))
        .expect("a FAIL line");
    assert!(
        line.contains("below the required 2.0000 s") && line.contains("short by"),
        "{line}"
    );
    // Weaker gains through the override lose margin: eta1 larger means less delay tolerated.
    let (_, base, _) = certify_json(
        "tao2025-fig2.json",
        &["--no-simulation", "--tolerance", "1e-3"],
    );
    let (_, stiff, _) = certify_json(
        "tao2025-fig2.json",
        &["--no-simulation", "--tolerance", "1e-3", "--eta1", "1.5"],
    );
    assert!(
        stiff.certified_delay < base.certified_delay,
        "{} vs {}",
        stiff.certified_delay,
        base.certified_delay
    );
    assert_eq!(
        stiff.settings.overrides.as_ref().and_then(|o| o.eta1),
        Some(1.5)
    );
    // A pinning array of the wrong length is a usage error naming the flag.
    let wrong = run(["certify", f, "--pinning", "0.8,0.8"]);
    assert_eq!(wrong.code, 2);
    assert!(wrong.stderr.contains("--pinning"), "{}", wrong.stderr);
}

#[test]
fn junit_output_has_a_failure_when_the_requirement_is_missed() {
    let f = topology("tao2025-fig2.json");
    let r = run([
        "certify",
        f.to_str().unwrap(),
        "--require-delay",
        "2.0",
        "--format",
        "junit",
        "--no-simulation",
    ]);
    assert_eq!(r.code, 1);
    assert!(r.stdout.starts_with("<?xml"));
    assert!(r.stdout.contains(r#"<testcase classname="delaycert."#));
    assert!(
        r.stdout
            .contains(r#"name="certified delay &gt;= 2 s (eq66, constant delays)""#),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains(r#"<failure type="requirement-not-met""#));
    let ok = run([
        "certify",
        f.to_str().unwrap(),
        "--require-delay",
        "1.0",
        "--format",
        "junit",
        "--no-simulation",
    ]);
    assert_eq!(ok.code, 0);
    assert!(ok.stdout.contains(r#"failures="0""#) && !ok.stdout.contains("<failure"));
}

#[test]
fn requirement_from_the_file_is_used() {
    // tao2025-case2-diamond.json states delay.required = 1.2 s.
    let (_, r, _) = certify_json(
        "tao2025-case2-diamond.json",
        &["--no-simulation", "--tolerance", "1e-3"],
    );
    let req = r.requirement.expect("delay.required from the file");
    assert_eq!(req.delay, 1.2);
    // The assumed Case II graph (an undirected 4-ring) has exact margin 2.4497 s (modal closed
    // form); eq. 66 certifies well above 1.2 s, so the file's requirement is met.
    assert!(
        req.met && r.certified_delay > 1.2,
        "{req:?}, certified {}",
        r.certified_delay
    );
    assert_eq!(r.verdict, Verdict::Certified);
    // The flag overrides the file.
    let (code, r, _) = certify_json(
        "tao2025-case2-diamond.json",
        &[
            "--no-simulation",
            "--tolerance",
            "1e-3",
            "--require-delay",
            "2.0",
        ],
    );
    assert_eq!(code, 1);
    assert_eq!(r.requirement.unwrap().delay, 2.0);
    assert_eq!(r.verdict, Verdict::RequirementNotMet);
}

#[test]
fn bad_usage_exits_2_naming_the_flag() {
    let f = topology("tao2025-fig2.json");
    for (flag, value) in [
        ("--tolerance", "0"),
        ("--require-delay", "-1"),
        ("--eta1", "-0.5"),
        ("--max-delay", "nan"),
    ] {
        let r = run([
            "certify".to_string(),
            f.display().to_string(),
            format!("{flag}={value}"),
        ]);
        assert_eq!(r.code, 2, "{flag} {value}: {}", r.stderr);
        let named = r.stderr.contains(flag) || r.stderr.contains(&flag[2..]);
        assert!(named, "{flag}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"));
    }
    let missing = run(["certify", "no/such/file.json"]);
    assert_eq!(missing.code, 2);
    assert!(missing.stderr.contains("no/such/file.json"));
}

#[test]
fn general_system_rejects_gain_overrides() {
    let r = run([
        "certify",
        topology("classic-2x2.json").to_str().unwrap(),
        "--eta1",
        "1",
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--eta1"));
}

#[test]
fn report_is_deterministic_apart_from_timing() {
    let strip = |s: &str| {
        let mut v: serde_json::Value = serde_json::from_str(s).unwrap();
        v.as_object_mut().unwrap().remove("timing_ms");
        v
    };
    let f = topology("tao2025-fig2.json");
    let a = run(["certify", f.to_str().unwrap(), "--format", "json"]);
    let b = run(["certify", f.to_str().unwrap(), "--format", "json"]);
    assert_eq!(strip(&a.stdout), strip(&b.stdout));
    let ra = report_of(&a.stdout);
    assert_eq!(ra.schema, "delaycert.report/2");
    assert_eq!(ra.input.sha256.len(), 64);
}

#[test]
fn an_unstable_system_is_not_certified() {
    let dir = tempdir("certify-unstable");
    let p = write(
        &dir,
        "u.json",
        r#"{"name": "unstable", "system": {"E": [[0.1, 0], [0, -1]], "F": [[0, 0], [0, 0]]}}"#,
    );
    let r = run(["certify", p.to_str().unwrap(), "--format", "json"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    let rep = report_of(&r.stdout);
    assert_eq!(rep.verdict, Verdict::NotCertified);
    assert_eq!(rep.exact.delay_margin, MarginValue::None);
    assert_eq!(rep.search.solves, 0);
}

/// A small deterministic generator (SplitMix64) so the random study is reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

/// Soundness on 200 random stable systems: the search runs WITHOUT the exact margin as its
/// upper bracket (doubling instead), so only the solver's strictness threshold and the exact
/// proof stand between it and a false certificate; the result must never exceed the exact margin.
#[test]
fn soundness_on_200_random_stable_systems() {
    use delaycert::criteria::eq66::Eq66;
    use delaycert::criteria::ksection::SearchSettings;
    use delaycert::criteria::proven_search::{certify, KnownBound, Stop};
    use delaycert::model::closed_loop::closed_loop;
    use delaycert::model::{DelaySystem, Fleet, Formulation};
    use delaycert::spectral::{delay_margin, DelayMargin, MarginSettings};
    use faer::Mat;

    let mut rng = Rng(0x5EED_2025);
    let mut systems: Vec<(String, DelaySystem)> = Vec::new();
    // 120 general systems of size 2..8: E random and shifted, F random.
    while systems.len() < 120 {
        let n = 2 + rng.below(7);
        let shift = rng.range(0.5, 3.0);
        let scale_f = rng.range(0.2, 1.5);
        let e = Mat::<f64>::from_fn(n, n, |i, j| {
            rng.range(-1.0, 1.0) - if i == j { shift } else { 0.0 }
        });
        let f = Mat::<f64>::from_fn(n, n, |_, _| {
            scale_f * rng.range(-1.0, 1.0) / (n as f64).sqrt()
        });
        systems.push((
            format!("general-{}", systems.len()),
            DelaySystem {
                e,
                f,
                formulation: Formulation::General,
            },
        ));
    }
    // 80 random formations of 2..5 ships: a directed ring plus random extra edges, random gains.
    while systems.len() < 200 {
        let n = 2 + rng.below(4);
        let mut a = Mat::<f64>::zeros(n, n);
        for i in 0..n {
            a[((i + 1) % n, i)] = rng.range(0.3, 2.0);
        }
        for _ in 0..n {
            let (i, j) = (rng.below(n), rng.below(n));
            if i != j {
                a[(i, j)] = rng.range(0.3, 2.0);
            }
        }
        let (eta1, eta2) = (rng.range(0.2, 2.0), rng.range(0.3, 2.5));
        let pinning: Vec<f64> = (0..n)
            .map(|i| {
                if i == 0 || rng.next() < 0.5 {
                    rng.range(0.2, 1.5)
                } else {
                    0.0
                }
            })
            .collect();
        let fleet = Fleet::from_adjacency(a, eta1, eta2, pinning).expect("valid random fleet");
        systems.push((
            format!("fleet-{}", systems.len()),
            closed_loop(&fleet, Formulation::Reduced),
        ));
    }

    let mut settings = SearchSettings {
        tolerance: 1e-2,
        ..SearchSettings::default()
    };
    let mut certified_count = 0;
    for (name, sys) in &systems {
        let m = delay_margin(sys, &MarginSettings::default()).expect("margin");
        let bound = match m.delay_margin {
            DelayMargin::Unstable => KnownBound::DelayFreeUnstable,
            DelayMargin::Finite(t) => {
                settings.max_delay = 4.0 * t;
                KnownBound::Unbounded
            }
            DelayMargin::Infinite => {
                settings.max_delay = 20.0;
                KnownBound::Unbounded
            }
        };
        let c = certify(
            sys,
            &Eq66::default(),
            bound,
            &settings,
            &Stop::never(),
            &|_, _, _| {},
        );
        let h = c.certified_delay();
        assert!(h >= 0.0, "{name}: negative certified delay {h}");
        if let DelayMargin::Finite(t) = m.delay_margin {
            assert!(h < t, "{name}: certified {h} exceeds the exact margin {t}");
        }
        if matches!(m.delay_margin, DelayMargin::Unstable) {
            assert_eq!(h, 0.0, "{name}: certified a system unstable without delay");
        }
        if let Some(cert) = &c.certificate {
            assert!(cert.proof.margin > 0.0);
            certified_count += 1;
        }
    }
    // The study must exercise the certificate path, not only the trivial cases.
    assert!(
        certified_count >= 100,
        "only {certified_count} of 200 systems certified"
    );
}

/// Regression (docs/math.md section 7): with a strictness margin of 1e-10 and trusting only the
/// solver's status, a bisection accepted a delay above the exact margin. Here even with the
/// acceptance threshold lowered to 1e-10, nothing above what the matrices prove is accepted.
#[test]
fn tiny_strictness_margin_cannot_produce_a_false_certificate() {
    use delaycert::criteria::eq66::lmi::{solve, Eq66Outcome};
    use delaycert::criteria::eq66::Eq66;
    use delaycert::criteria::ksection::SearchSettings;
    use delaycert::criteria::proven_search::{certify, KnownBound, Stop};
    use delaycert::criteria::settings::LmiSettings;
    use delaycert::criteria::Criterion;
    use delaycert::model::{DelaySystem, Formulation};
    use delaycert::proof::ProofOutcome;
    use faer::mat;

    let sys = DelaySystem {
        e: mat![[-2.0, 0.0], [0.0, -0.9]],
        f: mat![[-1.0, 0.0], [-1.0, -1.0]],
        formulation: Formulation::General,
    };
    let settings = LmiSettings {
        threshold: 1e-10,
        ..LmiSettings::eq66()
    };
    let eq66 = Eq66 {
        settings: settings.clone(),
    };
    // Above the eq. 66 supremum (about 0.998): whatever the solver returns must not be proven.
    for tau in [1.0, 1.2, 3.0, 6.2, 7.0] {
        if let Eq66Outcome::Feasible(sol) = solve(&sys, tau, &settings) {
            let unknowns = [("P", sol.p), ("Q", sol.q), ("R", sol.r)]
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect();
            let proof = (&eq66 as &dyn Criterion)
                .prove(&sys, tau, &unknowns)
                .unwrap();
            assert!(
                matches!(proof, ProofOutcome::Failed { .. }),
                "a certificate above the eq. 66 supremum was proven at tau = {tau}"
            );
        }
    }
    let search = SearchSettings {
        max_delay: 50.0,
        ..SearchSettings::default()
    };
    let c = certify(
        &sys,
        &eq66,
        KnownBound::Unbounded,
        &search,
        &Stop::never(),
        &|_, _, _| {},
    );
    assert!(
        c.certified_delay() < 1.0,
        "certified {}",
        c.certified_delay()
    );
    assert!(c.certified_delay() < 6.1725813712);
}

/// `--time-limit`: a search cut short keeps what it proved and says it stopped; with nothing
/// proven yet the verdict is inconclusive (exit 3), not "not certified".
#[test]
fn time_limit_stops_the_search_and_says_so() {
    let f = topology("tao2025-fig2.json");
    let r = run([
        "certify",
        f.to_str().unwrap(),
        "--no-simulation",
        "--time-limit",
        "1e-9",
        "--format",
        "json",
    ]);
    assert_eq!(r.code, 3, "{}{}", r.stdout, r.stderr);
    let rep = report_of(&r.stdout);
    assert_eq!(rep.verdict, Verdict::Inconclusive);
    assert!(
        rep.search
            .stopped
            .as_deref()
            .is_some_and(|s| s.contains("time limit")),
        "{:?}",
        rep.search
    );
    let bad = run(["certify", f.to_str().unwrap(), "--time-limit", "-1"]);
    assert_eq!(bad.code, 2);
    assert!(bad.stderr.contains("--time-limit"), "{}", bad.stderr);
}

/// Reproducer `tests/repro/certify-ring-60-unbounded-memory.json` (an 11 KB file, 60 ships):
/// `certify --no-simulation` aborted in Clarabel's allocator (a 50-ship fleet grew to 24 GB and
/// was killed by the kernel). It must end with a result, or refuse with the size, the estimate
/// and what to do, naming --max-memory (exit 2), never an abort.
#[test]
fn repro_certify_ring_60_unbounded_memory() {
    // Decomposed (the default), 60 ships are 59 small mode problems: certified.
    let r = run([
        "certify",
        "tests/repro/certify-ring-60-unbounded-memory.json",
        "--no-simulation",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    // The whole 119-state LMI under a 2 GiB limit: solved or refused, never an abort.
    let r = run([
        "certify",
        "tests/repro/certify-ring-60-unbounded-memory.json",
        "--decompose",
        "none",
        "--no-simulation",
        "--max-memory",
        "2G",
    ]);
    assert!(
        r.code == 0 || r.code == 1 || r.code == 2,
        "exit {}: {}",
        r.code,
        r.stderr
    );
    if r.code == 2 {
        assert!(
            r.stderr.contains("--max-memory")
                && r.stderr.contains("estimated")
                && r.stderr.contains("above the limit of 1.0 GiB")
                && r.stderr.contains("divided by the 2 solves run at once"),
            "{}",
            r.stderr
        );
    }
    let bad = run([
        "certify",
        "topologies/classic-2x2.json",
        "--max-memory",
        "lots",
    ]);
    assert_eq!(bad.code, 2);
    assert!(bad.stderr.contains("--max-memory"), "{}", bad.stderr);
}

/// Regression (found while documenting): on a dense 260-state system whose stability without
/// delay the exact tests cannot decide at that size (`inspect` says UNDECIDED, exit 3), `certify`
/// printed "E + F NOT Hurwitz", "unstable without delay" and exited 1, a false "no". It must not
/// claim instability it did not prove: here the full LMI is refused by the memory guard (exit 2),
/// naming --max-memory.
#[test]
fn undecided_delay_free_stability_is_not_reported_as_unstable() {
    let n = 260;
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut small = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-3
    };
    let mut rows = |diag: f64| -> String {
        let rows: Vec<String> = (0..n)
            .map(|i| {
                let r: Vec<String> = (0..n)
                    .map(|j| {
                        if i == j {
                            diag.to_string()
                        } else {
                            small().to_string()
                        }
                    })
                    .collect();
                format!("[{}]", r.join(","))
            })
            .collect();
        format!("[{}]", rows.join(","))
    };
    let (e, f) = (rows(-2.0), rows(0.5));
    let dir = tempdir("dense260");
    let file = write(
        &dir,
        "dense260.json",
        &format!(r#"{{"name": "dense-260", "system": {{"E": {e}, "F": {f}}}}}"#),
    );
    let r = run(["certify", file.to_str().unwrap(), "--no-simulation"]);
    assert_ne!(r.code, 1, "a false no: {}{}", r.stdout, r.stderr);
    for claim in ["NOT Hurwitz", "unstable without delay"] {
        assert!(
            !r.stdout.contains(claim) && !r.stderr.contains(claim),
            "claims {claim:?}: {}{}",
            r.stdout,
            r.stderr
        );
    }
    if r.code == 2 {
        assert!(r.stderr.contains("--max-memory"), "{}", r.stderr);
    }
}

/// Reproducer `tests/repro/certify-ring-13-slow.json` (13 ships on a ring): `certify
/// --no-simulation` took 98 s, one 25-state SDP per probe. Decomposed (the default) the ring is
/// one component pinned alike, so its 12 Laplacian modes and the consensus velocity are
/// certified separately in 2- and 4-state problems; the certificate stays below the exact margin
/// and reaches the undecomposed one (1.68 s, measured with `--decompose none`).
#[test]
fn repro_certify_ring_13_slow() {
    let r = run([
        "certify",
        "tests/repro/certify-ring-13-slow.json",
        "--no-simulation",
        "--format",
        "json",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let rep = report_of(&r.stdout);
    let d = rep.decomposition.as_ref().expect("decomposition");
    assert_eq!(d.summary, "13 ships -> 1 component -> 12 modes");
    assert_eq!(d.blocks, rep.certificate.as_ref().unwrap().blocks.len());
    // Measured 26 solves: one bisection of the binding mode and one check of each other block.
    // Bisecting all 13 blocks would take about 13 x 20; 80 leaves room without allowing that.
    assert!(rep.search.solves <= 80, "{} solves", rep.search.solves);
    let exact = exact_margin(&rep);
    assert!(
        (1.68..exact).contains(&rep.certified_delay),
        "certified {} (exact {exact})",
        rep.certified_delay
    );
}

/// SIGINT (Ctrl-C) during a long search: the run ends with the certificate proven so far and
/// says it was interrupted, never an abort. The 13-ship ring undecomposed takes about 4 s per
/// solve, so the signal always lands mid-search.
#[test]
fn sigint_keeps_the_proven_certificate_and_says_interrupted() {
    use std::process::{Command, Stdio};
    let child = Command::new(crate::common::bin())
        .current_dir(crate::common::root())
        .args([
            "certify",
            "tests/repro/certify-ring-13-slow.json",
            "--decompose",
            "none",
            "--no-simulation",
            "--format",
            "json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start delaycert");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("run kill");
    assert!(killed.success());
    let out = child.wait_with_output().expect("delaycert ends");
    let code = out.status.code();
    assert!(
        matches!(code, Some(0 | 1 | 3)),
        "exit {code:?} (a signal death is None): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rep = report_of(&String::from_utf8_lossy(&out.stdout));
    assert!(
        rep.search
            .stopped
            .as_deref()
            .is_some_and(|s| s.contains("interrupted")),
        "{:?}",
        rep.search
    );
    // Whatever was proven is a real certificate below the exact margin.
    assert!(rep.certified_delay < exact_margin(&rep));
    if rep.certified_delay > 0.0 {
        assert!(rep.certificate.is_some());
    } else {
        assert_eq!(rep.verdict, Verdict::Inconclusive);
    }
}

/// Issue "Trust under bad input and faults", done-when: rings of 60, 200 and 1,000 ships with
/// unequal pinning (one strongly connected component that cannot split into modes) end with a
/// clear message naming the component, its size and what to do (exit 2), not a hang: building
/// the 1,999-state SDP alone took 194 s and 3.4 GB before the memory guard could refuse it.
#[test]
fn unequally_pinned_rings_too_large_for_one_lmi_are_refused_at_once() {
    let dir = tempdir("unequal-rings");
    for n in [60usize, 200, 1000] {
        let edges: Vec<String> = (0..n)
            .map(|i| format!(r#"{{"from": {}, "to": {}}}"#, i + 1, (i + 1) % n + 1))
            .collect();
        let pinning: Vec<String> = (0..n)
            .map(|i| format!("{}", 0.5 + 0.5 * ((i * 7) % 11) as f64 / 11.0))
            .collect();
        let file = write(
            &dir,
            &format!("ring-{n}.json"),
            &format!(
                r#"{{"name": "ring-{n}", "graph": {{"edges": [{}]}}, "controller": {{"eta1": 0.73, "eta2": 1.02, "pinning": [{}]}}}}"#,
                edges.join(", "),
                pinning.join(", ")
            ),
        );
        let r = run([
            "certify",
            file.to_str().unwrap(),
            "--no-simulation",
            "--max-memory",
            "4G",
        ]);
        assert_eq!(r.code, 2, "ring of {n}: {}{}", r.stdout, r.stderr);
        for needle in [
            "--max-memory",
            "whole",
            &format!("({} states)", 2 * n - 1),
            "pinned unequally",
            "estimated",
        ] {
            assert!(
                r.stderr.contains(needle),
                "ring of {n}: no {needle:?} in {}",
                r.stderr
            );
        }
    }
}

/// Issue "Trust under bad input and faults", item 5: a report that cannot be written names
/// --report, the result is still printed, and a previous report at that path survives.
#[test]
fn report_write_failures_name_the_flag_keep_the_result_and_the_old_report() {
    let f = topology("classic-2x2.json");
    let f = f.to_str().unwrap();
    let dir = tempdir("certify-report-faults");
    // A directory, a missing parent, an empty path, the input itself.
    let missing = dir.join("no/such/dir/r.json");
    for (target, what) in [
        (dir.to_str().unwrap().to_string(), "a directory"),
        (missing.to_str().unwrap().to_string(), "a missing parent"),
    ] {
        let r = run(["certify", f, "--no-simulation", "--report", &target]);
        assert_eq!(r.code, 2, "{what}: {}", r.stderr);
        assert!(r.stderr.contains("--report"), "{what}: {}", r.stderr);
        assert!(
            r.stdout.contains("certified"),
            "{what}: the result is printed: {}",
            r.stdout
        );
    }
    let empty = run(["certify", f, "--report", ""]);
    assert_eq!(empty.code, 2);
    assert!(
        empty.stderr.contains("--report needs a file path"),
        "{}",
        empty.stderr
    );
    let copy = write(&dir, "input.json", &std::fs::read_to_string(f).unwrap());
    let over = run([
        "certify",
        copy.to_str().unwrap(),
        "--report",
        copy.to_str().unwrap(),
    ]);
    assert_eq!(over.code, 2);
    assert!(over.stderr.contains("is the input file"), "{}", over.stderr);
    assert!(
        std::fs::read_to_string(&copy)
            .unwrap()
            .contains("\"system\""),
        "the input is untouched"
    );
    // /dev/full: the write fails after the temporary file is created; the old report stays.
    if std::path::Path::new("/dev/full").exists() {
        let r = run(["certify", f, "--no-simulation", "--report", "/dev/full"]);
        assert_eq!(r.code, 2, "{}", r.stderr);
        assert!(r.stderr.contains("--report /dev/full"), "{}", r.stderr);
    }
    let good = dir.join("good.json");
    let first = run([
        "certify",
        f,
        "--no-simulation",
        "--report",
        good.to_str().unwrap(),
    ]);
    assert_eq!(first.code, 0, "{}", first.stderr);
    let before = std::fs::read_to_string(&good).unwrap();
    // A read-only directory cannot take the temporary file: the old report is kept.
    use std::os::unix::fs::PermissionsExt;
    let ro = dir.join("ro");
    std::fs::create_dir_all(&ro).unwrap();
    let kept = ro.join("r.json");
    std::fs::write(&kept, &before).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let r = run([
        "certify",
        f,
        "--no-simulation",
        "--report",
        kept.to_str().unwrap(),
    ]);
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    if r.code == 2 {
        // (as root the directory stays writable and the write succeeds)
        assert!(
            r.stderr.contains("any previous file there is unchanged"),
            "{}",
            r.stderr
        );
        assert_eq!(std::fs::read_to_string(&kept).unwrap(), before);
    }
    // No temporary file is left behind anywhere.
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "left behind: {name}");
    }
}

/// Issue "Trust under bad input and faults", item 8: with --format json or junit, bad input
/// still gives CI a well-formed document on stdout; negative flag values reach the real message.
#[test]
fn structured_output_on_bad_input_and_negative_flag_values() {
    let f = topology("tao2025-fig2.json");
    let f = f.to_str().unwrap();
    let j = run(["certify", f, "--eta1", "-1", "--format", "json"]);
    assert_eq!(j.code, 2, "{}", j.stderr);
    let v: serde_json::Value = serde_json::from_str(&j.stdout).expect("a JSON error object");
    let msg = v["error"].as_str().unwrap();
    assert!(msg.contains("--eta1") && msg.contains("-1"), "{msg}");
    let x = run(["certify", "no/such.json", "--format", "junit"]);
    assert_eq!(x.code, 2);
    assert!(
        x.stdout.starts_with("<?xml") && x.stdout.contains("<error type=\"bad-input\""),
        "{}",
        x.stdout
    );
    assert!(x.stdout.contains("no/such.json"), "{}", x.stdout);
    let usage = run(["certify", f, "--format", "junit", "--no-such-flag"]);
    assert_eq!(usage.code, 2);
    assert!(
        usage.stdout.contains("<error type=\"bad-input\""),
        "{}",
        usage.stdout
    );
}

/// Reproducer (INDEX.md, "Not a file"): `certify ... --progress 2>&1 | head -c 1` exited 101: a
/// probe thread panicked printing to the closed stderr.
#[test]
fn progress_to_a_closed_stderr_does_not_panic() {
    use std::process::{Command, Stdio};
    let mut child = Command::new(crate::common::bin())
        .current_dir(crate::common::root())
        .args([
            "certify",
            "topologies/classic-2x2.json",
            "--no-simulation",
            "--progress",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take()); // the reader goes away, as `| head -c 1` does
    let status = child.wait().unwrap();
    assert_ne!(status.code(), Some(101), "panicked on a closed stderr");
    assert!(status.code().is_some(), "killed by a signal: {status:?}");
}

/// Regression: the atomic write (temporary file, then rename) replaced whatever sat at the
/// --report path: a symlink became a regular file, and `--report /dev/full` replaced the device
/// node itself with a file. A symlink is followed (its target is replaced atomically), and a
/// device or FIFO is written in place.
#[test]
fn report_through_a_symlink_or_to_a_device_keeps_the_path_what_it_was() {
    let f = topology("classic-2x2.json");
    let dir = tempdir("certify-report-symlink");
    let target = dir.join("real.json");
    std::fs::write(&target, "old").unwrap();
    let link = dir.join("link.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let r = run([
        "certify",
        f.to_str().unwrap(),
        "--no-simulation",
        "--report",
        link.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let meta = std::fs::symlink_metadata(&link).unwrap();
    assert!(
        meta.file_type().is_symlink(),
        "the symlink was replaced by a file"
    );
    assert!(std::fs::read_to_string(&target)
        .unwrap()
        .contains("delaycert.report/2"));
    let r = run([
        "certify",
        f.to_str().unwrap(),
        "--no-simulation",
        "--report",
        "/dev/null",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device(),
        "/dev/null is no longer a device"
    );
}
