//! The ladder of criteria: published values, interval coverage, time-varying delays,
//! `--criterion best`, bad input, and the long studies (`#[ignore]`).
//!
//! Reference values on the classic example `E = [[-2,0],[0,-0.9]]`, `F = [[-1,0],[-1,-1]]`
//! (exact margin `arccos(-0.9) / sqrt(0.19) = 6.1725813712`, Gu, Kharitonov & Chen 2003, p. 192):
//! the published criteria as reproduced independently with CVXPY + Clarabel in docs/math.md
//! section 7: Jensen-based 4.4717 (analytically sqrt(20) = 4.4721), Wirtinger-based 6.0593
//! (Seuret & Gouaisbaut 2013, Theorem 5), Bessel-Legendre order 2: 6.1689 and order 3: 6.1725
//! (Seuret & Gouaisbaut 2015).
//!
//! The switching example `E = [[0,1],[-2,0.1]]`, `F = [[0,0],[1,0]]` is unstable without delay and
//! stable exactly for tau in (0.1001683, 1.7178582) (docs/math.md section 7; crossings at omega =
//! 1.0025158 and 1.7277043).
//!
//! Long studies, one command each (release build, a few minutes to an hour on 2 cores):
//!
//! ```text
//! cargo test --release --test integration criteria::study_ -- --ignored --nocapture
//! ```

use std::collections::BTreeMap;

use delaycert::criteria::bessel_legendre::BesselLegendre;
use delaycert::criteria::ksection::SearchSettings;
use delaycert::criteria::proven_search::{certify, probe, Certification, KnownBound, Stop};
use delaycert::criteria::{BuildContext, Coverage, Criterion, DelayClass, Registry};
use delaycert::model::{DelaySystem, Formulation};
use delaycert::report::{Report, Verdict};
use faer::{mat, Mat};

use crate::common::{run, tempdir, topology};

const CLASSIC_EXACT: f64 = 6.1725813712;

fn classic() -> DelaySystem {
    DelaySystem {
        e: mat![[-2.0, 0.0], [0.0, -0.9]],
        f: mat![[-1.0, 0.0], [-1.0, -1.0]],
        formulation: Formulation::General,
    }
}

fn switching() -> DelaySystem {
    DelaySystem {
        e: mat![[0.0, 1.0], [-2.0, 0.1]],
        f: mat![[0.0, 0.0], [1.0, 0.0]],
        formulation: Formulation::General,
    }
}

fn build(spec: &str) -> Box<dyn Criterion> {
    Registry::builtin()
        .build(spec, &BuildContext::default())
        .unwrap_or_else(|e| panic!("{spec}: {e}"))
}

fn certify_classic(spec: &str) -> Certification {
    certify(
        &classic(),
        build(spec).as_ref(),
        KnownBound::ExactMargin(CLASSIC_EXACT),
        &SearchSettings::default(),
        &Stop::never(),
        &|_, _, _| {},
    )
}

/// The certified delay, checked: proven, below the exact margin, no refused claim.
fn checked(c: &Certification) -> f64 {
    let h = c.certified_delay();
    assert!(
        h < CLASSIC_EXACT,
        "{}: {h} above the exact margin",
        c.criterion
    );
    let cert = c.certificate.as_ref().expect("a certificate");
    assert!(cert.proof.margin > 0.0 && cert.solution.delay == h);
    h
}

#[test]
fn classic_example_reproduces_the_published_values() {
    // (spec, published value): docs/math.md section 7 (module doc for the tables).
    let mut got = Vec::new();
    for (spec, published) in [
        ("jensen", 4.4717),
        ("bessel-legendre:0", 4.4717),
        ("wirtinger", 6.0593),
        ("bessel-legendre:1", 6.0593),
        ("bessel-legendre:2", 6.1689),
        ("bessel-legendre:3", 6.1725),
    ] {
        let c = certify_classic(spec);
        let h = checked(&c);
        assert!(
            (h - published).abs() <= 1e-3,
            "{spec}: certified {h}, published {published}"
        );
        assert_eq!(c.criterion, spec);
        got.push(h);
    }
    // The hierarchy: each order proves at least what the one below proves.
    assert!(
        got[0] < got[2] && got[2] < got[4] && got[4] < got[5],
        "{got:?}"
    );
}

#[test]
fn every_spec_names_what_verify_rebuilds() {
    // verify builds the criterion from the certificate's spec with a default context: the spec
    // must carry everything (the class of a time-varying criterion included).
    let registry = Registry::builtin();
    let any = BuildContext {
        delay_class: DelayClass::Any,
        ..BuildContext::default()
    };
    let rate = BuildContext {
        delay_class: DelayClass::Rate { mu: 0.3 },
        ..BuildContext::default()
    };
    for (spec, ctx, want, coverage) in [
        (
            "jensen",
            &BuildContext::default(),
            "jensen",
            Coverage::ConstantInterval,
        ),
        ("jensen", &any, "jensen:any", Coverage::Any),
        (
            "jensen",
            &rate,
            "jensen:rate:0.3",
            Coverage::Rate { mu: 0.3 },
        ),
        ("wirtinger", &any, "wirtinger:any", Coverage::Any),
        (
            "wirtinger:rate:0.5",
            &any,
            "wirtinger:rate:0.5",
            Coverage::Rate { mu: 0.5 },
        ),
        (
            "wirtinger:constant",
            &any,
            "wirtinger",
            Coverage::ConstantInterval,
        ),
        (
            "bessel-legendre:4",
            &any,
            "bessel-legendre:4",
            Coverage::ConstantInterval,
        ),
    ] {
        let c = registry.build(spec, ctx).unwrap();
        assert_eq!(c.spec(), want, "{spec} in {:?}", ctx.delay_class);
        assert_eq!(c.coverage(), coverage, "{spec}");
        let again = registry.build(&c.spec(), &BuildContext::default()).unwrap();
        assert_eq!(again.spec(), c.spec());
        assert_eq!(again.coverage(), c.coverage());
    }
}

/// No criterion may claim `[0, h]` for a system unstable at tau = 0, whatever h: every
/// registered criterion, for every class, is asked directly at delays where the system is
/// stable (the pipeline would not even ask: E + F is not Hurwitz). The paper's point form of
/// the same Bessel-Legendre LMI does prove the single delay 1.0 s, which is why the interval
/// criteria prove both ends.
#[test]
fn switching_example_gets_no_interval_certificate_but_a_point_one_at_1_0() {
    let sys = switching();
    let registry = Registry::builtin();
    let contexts = [
        DelayClass::Constant,
        DelayClass::Any,
        DelayClass::Rate { mu: 0.2 },
    ];
    let mut asked = 0;
    for entry in registry.entries() {
        let specs: Vec<String> = match entry.name {
            "bessel-legendre" => (0..=3).map(|n| format!("bessel-legendre:{n}")).collect(),
            name => vec![name.to_string()],
        };
        for spec in specs {
            for class in contexts {
                let ctx = BuildContext {
                    delay_class: class,
                    ..BuildContext::default()
                };
                let c = registry.build(&spec, &ctx).unwrap();
                assert_ne!(c.coverage(), Coverage::ConstantPoint, "{}", c.spec());
                for tau in [0.5, 1.0, 1.5] {
                    let p = probe(&sys, c.as_ref(), tau);
                    assert!(
                        p.certificate.is_none(),
                        "{} proved tau = {tau} for a system unstable at 0",
                        c.spec()
                    );
                    asked += 1;
                }
            }
        }
    }
    assert!(asked >= 3 * 3 * 7, "{asked}");
    // The point form: the same LMI without Phi(0) < 0 proves the single delay 1.0 s.
    let point = BesselLegendre::point(3);
    assert_eq!(point.coverage(), Coverage::ConstantPoint);
    assert!(!point.coverage().covers(DelayClass::Constant));
    let p = probe(&sys, &point, 1.0);
    let cert = p
        .certificate
        .unwrap_or_else(|| panic!("point form at 1.0: {:?} {:?}", p.result, p.rejection));
    assert!(cert.proof.margin > 0.0);
    // ...and proves nothing at 0.05 (unstable there).
    assert!(probe(&sys, &point, 0.05).certificate.is_none());
}

/// Time-varying criteria on the classic example (values measured here; see the report of the
/// `criteria` branch for their comparison with the published tables), with the structure every
/// correct implementation must show: `rate:0` contains the constant delays and reaches the
/// constant Jensen value, the bound decreases with the rate, `any` is below every rate, and the
/// Wirtinger functional proves at least what the Jensen one proves.
#[test]
fn time_varying_criteria_on_the_classic_example() {
    let mut h = BTreeMap::new();
    for spec in [
        "jensen:any",
        "jensen:rate:0",
        "jensen:rate:0.1",
        "jensen:rate:0.5",
        "wirtinger:any",
    ] {
        let c = certify_classic(spec);
        let v = checked(&c);
        assert_eq!(c.criterion, spec);
        h.insert(spec, v);
    }
    let jensen = checked(&certify_classic("jensen"));
    assert!(
        (h["jensen:rate:0"] - jensen).abs() <= 1e-3,
        "{h:?} vs {jensen}"
    );
    assert!(h["jensen:rate:0"] > h["jensen:rate:0.1"]);
    assert!(h["jensen:rate:0.1"] > h["jensen:rate:0.5"]);
    assert!(h["jensen:rate:0.5"] > h["jensen:any"]);
    assert!(h["wirtinger:any"] > h["jensen:any"]);
    // Measured values (regression, 1e-3): Jensen + reciprocally convex combination.
    for (spec, value) in [
        ("jensen:any", 1.8674),
        ("jensen:rate:0.1", 3.6579),
        ("jensen:rate:0.5", 2.3370),
        ("wirtinger:any", 2.1130),
    ] {
        assert!(
            (h[spec] - value).abs() <= 1e-3,
            "{spec}: {} vs {value}",
            h[spec]
        );
    }
}

fn report_of(stdout: &str) -> Report {
    serde_json::from_str(stdout)
        .unwrap_or_else(|e| panic!("stdout is not a report ({e}):\n{stdout}"))
}

#[test]
fn best_climbs_to_0_9995_on_the_classic_example_and_verify_proves_it() {
    let dir = tempdir("best-classic");
    let report = dir.join("best.json");
    let r = run([
        "certify",
        &topology("classic-2x2.json").display().to_string(),
        "--criterion",
        "best",
        "--no-simulation",
        "--report",
        &report.display().to_string(),
    ]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    for needle in [
        "ladder       best for constant delays: target 0.9995 x exact",
        "wirtinger",
        "bessel-legendre:2",
        "bessel-legendre:3",
        "reached the target  (kept)",
    ] {
        assert!(
            r.stdout.contains(needle),
            "missing {needle:?}:\n{}",
            r.stdout
        );
    }
    let rep: Report = report_of(&std::fs::read_to_string(&report).unwrap());
    assert!(
        rep.certified_delay >= 6.1700 && rep.certified_delay < CLASSIC_EXACT,
        "{}",
        rep.certified_delay
    );
    assert_eq!(rep.criterion, "bessel-legendre:3");
    assert_eq!(
        rep.certificate.as_ref().unwrap().coverage,
        Coverage::ConstantInterval
    );
    let v = run(["verify", &report.display().to_string()]);
    assert_eq!(v.code, 0, "{}{}", v.stdout, v.stderr);
    assert!(v.stdout.contains("VALID"), "{}", v.stdout);
}

/// Issue "A ladder of criteria" targets, on the decomposition: `best` reaches 0.999 of the exact
/// margin on every shipped fleet (uniform pinning) and 0.99 with unequal pinning, and never
/// exceeds it. Regression: before the lkf criteria could prove a mode block (its entries
/// `-eta2 (mu + b)` are not binary64 numbers), every rung above eq. 66 certified nothing on a
/// decomposed fleet ("E: has an entry that is not a binary64 number").
#[test]
fn best_reaches_0_999_of_exact_on_every_shipped_topology_decomposed() {
    let files = crate::common::shipped_topologies();
    let mut cases: Vec<(String, Vec<String>, f64)> = files
        .iter()
        .map(|f| (f.display().to_string(), Vec::new(), 0.999))
        .collect();
    cases.push((
        topology("tao2025-fig2.json").display().to_string(),
        vec!["--pinning".into(), "0.8,0.5,0.9,0.7,0.6,1.0".into()],
        0.99,
    ));
    for (file, extra, ratio) in cases {
        let mut args = vec![
            "certify".to_string(),
            file.clone(),
            "--criterion".into(),
            "best".into(),
            "--no-simulation".into(),
            "--format".into(),
            "json".into(),
        ];
        args.extend(extra.iter().cloned());
        let r = run(&args);
        assert_eq!(r.code, 0, "{file} {extra:?}: {}", r.stderr);
        let rep = report_of(&r.stdout);
        let exact = rep.exact.delay_margin.finite().expect("finite margin");
        assert!(
            rep.certified_delay >= ratio * exact && rep.certified_delay < exact,
            "{file} {extra:?}: certified {} vs exact {exact}",
            rep.certified_delay
        );
    }
}

#[test]
fn junit_names_the_kept_rung_and_the_class_with_best() {
    let r = run([
        "certify",
        &topology("classic-2x2.json").display().to_string(),
        "--criterion",
        "best",
        "--delay-class",
        "any",
        "--no-simulation",
        "--require-delay",
        "1.5",
        "--format",
        "junit",
    ]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .contains(r#"name="certified delay &gt;= 1.5 s (best: wirtinger:any, any delays)""#),
        "{}",
        r.stdout
    );
    assert!(
        r.stdout
            .contains(r#"<property name="criterion" value="wirtinger:any"/>"#),
        "{}",
        r.stdout
    );
}

/// A time-varying certificate through the binary, verified, then tampered with.
#[test]
fn a_time_varying_certificate_is_verified_and_a_tampered_one_rejected() {
    let dir = tempdir("tv-verify");
    let report = dir.join("tv.json");
    let r = run([
        "certify",
        &topology("classic-2x2.json").display().to_string(),
        "--criterion",
        "wirtinger",
        "--delay-class",
        "rate:0.3",
        "--no-simulation",
        "--report",
        &report.display().to_string(),
    ]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .contains("wirtinger:rate:0.3 holds for every delay tau(t) in [0, "),
        "{}",
        r.stdout
    );
    let v = run(["verify", &report.display().to_string()]);
    assert_eq!(v.code, 0, "{}{}", v.stdout, v.stderr);
    assert!(v.stdout.contains("tau'(t) <= 0.3"), "{}", v.stdout);
    // Flip the sign of one entry of the slack matrix X: the proof must fail.
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let x = &mut doc["certificate"]["blocks"][0]["unknowns"]["X"][0][1];
    let flipped = -x.as_f64().unwrap() - 0.5;
    *x = flipped.into();
    let tampered = dir.join("tampered.json");
    std::fs::write(&tampered, serde_json::to_string(&doc).unwrap()).unwrap();
    let v = run(["verify", &tampered.display().to_string()]);
    assert_eq!(v.code, 1, "{}{}", v.stdout, v.stderr);
}

#[test]
fn bad_criterion_and_class_arguments_are_usage_errors() {
    let file = topology("classic-2x2.json").display().to_string();
    for (args, needles) in [
        (
            vec!["--criterion", "bessel-legendre:-1"],
            vec!["must not be negative", "from 0 to 8"],
        ),
        (
            vec!["--criterion", "bessel-legendre:x"],
            vec!["`x` is not an integer", "from 0 to 8"],
        ),
        (
            vec!["--criterion", "bessel-legendre:99"],
            vec!["above the maximum 8", "from 0 to 8"],
        ),
        (
            vec!["--delay-class", "rate:1.5"],
            vec!["must be in [0, 1)", "accepted: constant, rate:MU"],
        ),
        (
            vec!["--criterion", "jensen:rate:1.5"],
            vec!["must be in [0, 1)", "jensen:any"],
        ),
        (
            vec!["--criterion", "eq66", "--delay-class", "any"],
            vec![
                "criterion `eq66` proves every constant delay in [0, h]",
                "class `any`; criteria for that class: jensen, wirtinger, best",
            ],
        ),
        (
            vec![
                "--criterion",
                "bessel-legendre:2",
                "--delay-class",
                "rate:0.5",
            ],
            vec![
                "`bessel-legendre:2` proves every constant delay",
                "rate:0.5",
            ],
        ),
        (
            vec!["--criterion", "jensen:any", "--delay-class", "constant"],
            vec![], // covers it: not an error (checked below)
        ),
        (
            vec!["--criterion", "razumikhin"],
            vec![
                "unknown criterion `razumikhin`",
                "bessel-legendre:N",
                "best",
            ],
        ),
        (
            vec!["--criterion", "best", "--budget", "-1"],
            vec!["--budget", "positive number of seconds"],
        ),
    ] {
        let mut all = vec!["certify", file.as_str(), "--no-simulation"];
        all.extend(args.iter());
        let r = run(&all);
        if needles.is_empty() {
            assert_eq!(r.code, 0, "{args:?}: {}{}", r.stdout, r.stderr);
            continue;
        }
        assert_eq!(r.code, 2, "{args:?}: {}{}", r.stdout, r.stderr);
        for n in needles {
            assert!(
                r.stderr.contains(n),
                "{args:?}: missing {n:?} in {}",
                r.stderr
            );
        }
    }
}

/// The paper's Case II fleet (random delay 0.7-1.2 s: a time-varying delay) gets a certificate
/// for time-varying delays with the class stated, or an honest "not certified for this class".
#[test]
fn case_ii_gets_an_answer_for_time_varying_delays() {
    let r = run([
        "certify",
        &topology("tao2025-case2-diamond.json").display().to_string(),
        "--criterion",
        "jensen",
        "--delay-class",
        "any",
        "--no-simulation",
        "--format",
        "json",
    ]);
    assert!(r.code == 0 || r.code == 1, "{}{}", r.stdout, r.stderr);
    let rep = report_of(&r.stdout);
    assert_eq!(rep.delay_class, DelayClass::Any);
    let req = rep.requirement.as_ref().expect("the file requires 1.2 s");
    assert_eq!(req.delay, 1.2);
    match rep.verdict {
        Verdict::Certified => {
            assert!(rep.certified_delay >= 1.2);
            assert_eq!(rep.certificate.as_ref().unwrap().coverage, Coverage::Any);
        }
        Verdict::RequirementNotMet | Verdict::NotCertified => {
            assert!(rep.certified_delay < 1.2);
            assert_eq!(r.code, 1);
        }
        other => panic!("unexpected verdict {other:?}"),
    }
    // Whatever the verdict, nothing above the constant-delay margin.
    assert!(rep.certified_delay < rep.exact.delay_margin.finite().unwrap());
}

// ---------------------------------------------------------------------------------------------
// Time-varying cross-check by simulation: a small fixed-step integrator of
// w' = E w + F w(t - tau(t)) written here, independent of the simulate module.

/// A delay profile in [0, h].
#[derive(Clone, Copy, Debug)]
enum Profile {
    /// Piecewise constant, redrawn uniformly in [0, h] every `dwell` seconds (seeded).
    Switching { h: f64, dwell: f64, seed: u64 },
    /// `tau(t) = h (t mod period) / period`: rises at rate h / period, drops to 0 (sampling).
    Sawtooth { h: f64, period: f64 },
    /// The constant delay h (the control case).
    Constant { h: f64 },
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Profile {
    fn delay(&self, t: f64) -> f64 {
        match *self {
            Profile::Switching { h, dwell, seed } => {
                let k = (t / dwell).floor() as u64;
                h * (splitmix(seed ^ k.wrapping_mul(0x2545_F491_4F6C_DD1D)) >> 11) as f64
                    / (1u64 << 53) as f64
            }
            Profile::Sawtooth { h, period } => h * (t.rem_euclid(period) / period),
            Profile::Constant { h } => h,
        }
    }
    fn max(&self) -> f64 {
        match *self {
            Profile::Switching { h, .. }
            | Profile::Sawtooth { h, .. }
            | Profile::Constant { h } => h,
        }
    }
}

/// Integrates from the constant history `w0` with Heun's method (step `dt`), the delayed state
/// interpolated linearly in the stored trajectory; returns (max |w| over the first 10% of the
/// horizon, max |w| over the last 10%).
fn simulate_tv(sys: &DelaySystem, profile: Profile, horizon: f64, dt: f64) -> (f64, f64) {
    let n = sys.dim();
    let steps = (horizon / dt).ceil() as usize;
    let w0: Vec<f64> = (0..n).map(|i| 1.0 + 0.37 * i as f64).collect();
    let mut hist: Vec<Vec<f64>> = vec![w0.clone()];
    let at = |hist: &Vec<Vec<f64>>, s: f64| -> Vec<f64> {
        if s <= 0.0 {
            return w0.clone();
        }
        let x = s / dt;
        let k = (x.floor() as usize).min(hist.len() - 1);
        let a = x - k as f64;
        if k + 1 >= hist.len() {
            return hist[k].clone();
        }
        (0..n)
            .map(|i| (1.0 - a) * hist[k][i] + a * hist[k + 1][i])
            .collect()
    };
    let rhs = |w: &[f64], d: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| sys.e[(i, j)] * w[j] + sys.f[(i, j)] * d[j])
                    .sum()
            })
            .collect()
    };
    let norm = |w: &[f64]| w.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (mut first, mut last) = (0.0f64, 0.0f64);
    for k in 0..steps {
        let t = k as f64 * dt;
        let w = hist[k].clone();
        let d0 = at(&hist, t - profile.delay(t));
        let k1 = rhs(&w, &d0);
        let pred: Vec<f64> = (0..n).map(|i| w[i] + dt * k1[i]).collect();
        // The delayed state at t + dt may lie in the step being taken (tau < dt): use the
        // predictor there.
        let s = t + dt - profile.delay(t + dt);
        let d1 = if s > t {
            let a = (s - t) / dt;
            (0..n).map(|i| (1.0 - a) * w[i] + a * pred[i]).collect()
        } else {
            at(&hist, s)
        };
        let k2 = rhs(&pred, &d1);
        let next: Vec<f64> = (0..n).map(|i| w[i] + 0.5 * dt * (k1[i] + k2[i])).collect();
        let v = norm(&next);
        assert!(v.is_finite(), "blow-up at t = {t}");
        if t < 0.1 * horizon {
            first = first.max(v);
        }
        if t >= 0.9 * horizon {
            last = last.max(v);
        }
        hist.push(next);
    }
    (first, last)
}

/// At the delay certified for `any` on the classic example, switching and sawtooth delays in
/// [0, h] converge; the constant delay 1.5 x the exact margin does not (the integrator can tell
/// the difference).
#[test]
fn classic_converges_under_switching_and_sawtooth_delays_at_the_certified_any_bound() {
    let sys = classic();
    let h = checked(&certify_classic("wirtinger:any"));
    for profile in [
        Profile::Switching {
            h,
            dwell: 0.7,
            seed: 1,
        },
        Profile::Switching {
            h,
            dwell: 0.05,
            seed: 2,
        },
        Profile::Sawtooth { h, period: h },
        Profile::Sawtooth { h, period: 0.2 },
    ] {
        let (first, last) = simulate_tv(&sys, profile, 120.0, 0.005);
        assert!(
            last < 1e-3 * first,
            "{profile:?} (max {}): {first} -> {last}",
            profile.max()
        );
    }
    let (first, last) = simulate_tv(
        &sys,
        Profile::Constant {
            h: 1.5 * CLASSIC_EXACT,
        },
        120.0,
        0.005,
    );
    assert!(last > first, "{first} -> {last}");
}

// ---------------------------------------------------------------------------------------------
// Studies (#[ignore]; see the module doc for the command).

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(1);
        (splitmix(self.0) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

fn random_system(rng: &mut Rng) -> DelaySystem {
    use delaycert::model::closed_loop::closed_loop;
    use delaycert::model::Fleet;
    if rng.next() < 0.8 {
        // General 2- or 3-state systems, some unstable at 0, some switching.
        let n = 2 + rng.below(2);
        let shift = rng.range(-0.5, 2.5);
        let e = Mat::<f64>::from_fn(n, n, |i, j| {
            rng.range(-1.5, 1.5) - if i == j { shift } else { 0.0 }
        });
        let s = rng.range(0.2, 2.0);
        let f = Mat::<f64>::from_fn(n, n, |_, _| s * rng.range(-1.0, 1.0));
        DelaySystem {
            e,
            f,
            formulation: Formulation::General,
        }
    } else {
        // Formations of 2 or 3 ships (3 or 5 reduced states), random digraph, gains, pinning.
        let n = 2 + rng.below(2);
        loop {
            let mut a = Mat::<f64>::zeros(n, n);
            for i in 0..n {
                a[((i + 1) % n, i)] = rng.range(0.3, 2.0);
            }
            if rng.next() < 0.5 {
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
            if let Ok(fleet) = Fleet::from_adjacency(a, eta1, eta2, pinning) {
                return closed_loop(&fleet, Formulation::Reduced);
            }
        }
    }
}

/// Soundness over 10,000 random systems and small fleets: for every criterion of the ladder
/// (constant, `any`, `rate:0.4`), no certificate is ever proven at a delay above the exact
/// constant-delay margin (drawn in (tau*, 1.1 tau*]), nor at any delay when E + F is not Hurwitz;
/// and, so that the study is not vacuous, proofs below the margin are counted.
#[test]
#[ignore]
fn study_soundness_on_10000_random_systems() {
    use delaycert::spectral::{delay_margin, DelayMargin, MarginSettings};
    let specs = [
        "eq66",
        "wirtinger",
        "bessel-legendre:2",
        "bessel-legendre:3",
        "jensen:any",
        "wirtinger:any",
        "wirtinger:rate:0.4",
    ];
    let criteria: Vec<Box<dyn Criterion>> = specs.iter().map(|s| build(s)).collect();
    let mut rng = Rng(0x5EED_1ADD);
    let (mut above, mut unstable, mut below_proven, mut below_asked) = (0, 0, 0, 0);
    let total = std::env::var("STUDY_SYSTEMS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000usize);
    let t0 = std::time::Instant::now();
    for k in 0..total {
        let sys = random_system(&mut rng);
        let Ok(m) = delay_margin(&sys, &MarginSettings::default()) else {
            continue;
        };
        let c = &criteria[k % criteria.len()];
        match m.delay_margin {
            DelayMargin::Finite(t) => {
                let h = t * (1.0 + 0.1 * rng.next().max(1e-6));
                assert!(
                    probe(&sys, c.as_ref(), h).certificate.is_none(),
                    "SOUNDNESS: {} proved {h} > exact margin {t} for {sys:?}",
                    c.spec()
                );
                above += 1;
                if k % 4 == 0 {
                    below_asked += 1;
                    if probe(&sys, c.as_ref(), 0.3 * t).certificate.is_some() {
                        below_proven += 1;
                    }
                }
            }
            DelayMargin::Unstable => {
                let h = rng.range(0.01, 5.0);
                assert!(
                    probe(&sys, c.as_ref(), h).certificate.is_none(),
                    "SOUNDNESS: {} proved {h} for a system unstable at 0: {sys:?}",
                    c.spec()
                );
                unstable += 1;
            }
            DelayMargin::Infinite => {}
        }
        if (k + 1) % 1000 == 0 {
            eprintln!(
                "{} systems, {:.0} s: {above} probes above the margin, {unstable} on systems unstable \
                 at 0, none proven; {below_proven} of {below_asked} proven at 0.3 x the margin",
                k + 1,
                t0.elapsed().as_secs_f64()
            );
        }
    }
    eprintln!(
        "done: {total} systems, {above} probes above the exact margin and {unstable} on systems \
         unstable at 0, none proven; {below_proven} of {below_asked} proven at 0.3 x the margin"
    );
    assert!(above + unstable >= total / 2);
    assert!(
        below_proven * 2 >= below_asked,
        "the study must exercise proofs"
    );
}

/// The ladder on every shipped topology (full systems; the figures of the report).
#[test]
#[ignore]
fn study_best_on_every_shipped_topology() {
    let budget = std::env::var("STUDY_BUDGET").unwrap_or("600".into());
    let class = std::env::var("STUDY_CLASS").unwrap_or("constant".into());
    let mut files: Vec<_> = std::fs::read_dir(crate::common::root().join("topologies"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    for f in files {
        let r = run([
            "certify",
            &f.display().to_string(),
            "--criterion",
            "best",
            "--delay-class",
            &class,
            "--budget",
            &budget,
            "--no-simulation",
        ]);
        eprintln!(
            "=== {} (exit {})\n{}{}",
            f.display(),
            r.code,
            r.stdout,
            r.stderr
        );
    }
}

/// Simulation of every shipped topology under switching and sawtooth delays in [0, h] at the
/// delay certified for `any` (Jensen + reciprocally convex combination, the cheaper rung).
#[test]
#[ignore]
fn study_time_varying_simulation_on_every_shipped_topology() {
    use delaycert::pipeline::{self, CertifyRequest};
    let mut files: Vec<_> = std::fs::read_dir(crate::common::root().join("topologies"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    for f in files {
        let mut req = CertifyRequest::new(f.display().to_string());
        req.simulate = false;
        req.criterion = std::env::var("STUDY_SPEC").unwrap_or("jensen".into());
        req.delay_class = DelayClass::Any;
        let run = match pipeline::certify(&req, &Registry::builtin(), &|_| {}) {
            Ok(run) => run,
            Err(e) => {
                eprintln!("{}: not loaded ({e})", f.display());
                continue;
            }
        };
        let h = run.certified_delay();
        if h <= 0.0 {
            eprintln!("{}: nothing certified for `any`", f.display());
            continue;
        }
        let sys = &run.loaded.system;
        for profile in [
            Profile::Switching {
                h,
                dwell: 0.5,
                seed: 7,
            },
            Profile::Switching {
                h,
                dwell: 0.05,
                seed: 8,
            },
            Profile::Sawtooth { h, period: h },
            Profile::Sawtooth { h, period: 0.1 },
        ] {
            let (first, last) = simulate_tv(sys, profile, 400.0, 0.01);
            let ok = last < 1e-2 * first;
            eprintln!(
                "{}: h = {h:.4} {profile:?}: {first:.3e} -> {last:.3e} {}",
                f.display(),
                if ok { "converges" } else { "DOES NOT CONVERGE" }
            );
            assert!(ok, "{}: {profile:?}", f.display());
        }
    }
}

/// The 2-state mode blocks of a uniformly pinned fleet (docs/math.md section 4a):
/// `E_mu = [[0, 1], [0, -eta2 (mu + b)]]`, `F_mu = [[0, 0], [-eta1 mu, 0]]`.
fn mode_block(mu: f64, eta1: f64, eta2: f64, b: f64) -> DelaySystem {
    DelaySystem {
        e: mat![[0.0, 1.0], [0.0, -eta2 * (mu + b)]],
        f: mat![[0.0, 0.0], [-eta1 * mu, 0.0]],
        formulation: Formulation::General,
    }
}

/// What the decomposition will make of `best`, measured on the mode blocks the modal theorem
/// gives (the decomposition itself lands separately): every block climbs the constant-delay
/// ladder at the fleet's goal `0.9999 tau*` (`tau*` the smallest block margin) until one rung
/// proves it, so a block far from binding costs one Wirtinger solve. Fig. 2 (Laplacian
/// eigenvalues 1, 2, 3) and an undirected ring of 1,000 ships (500 distinct modes
/// `2 - 2 cos(2 pi k / 1000)`), eta1 = 0.73, eta2 = 1.02, b = 0.8.
#[test]
#[ignore]
fn study_goal_first_ladder_on_mode_blocks() {
    use delaycert::pipeline::ladder::{rungs, GOAL_RATIO};
    use delaycert::spectral::{delay_margin, DelayMargin, MarginSettings};
    let (eta1, eta2, b) = (0.73, 1.02, 0.8);
    let fleets: Vec<(&str, Vec<f64>)> = vec![
        ("fig2", vec![1.0, 2.0, 3.0]),
        (
            "ring-1000",
            (1..=500)
                .map(|k| 2.0 - 2.0 * (2.0 * std::f64::consts::PI * k as f64 / 1000.0).cos())
                .collect(),
        ),
    ];
    let ladder: Vec<Box<dyn Criterion>> = rungs(DelayClass::Constant)
        .iter()
        .map(|s| build(s))
        .collect();
    for (name, modes) in fleets {
        let t0 = std::time::Instant::now();
        let blocks: Vec<DelaySystem> = modes
            .iter()
            .map(|&mu| mode_block(mu, eta1, eta2, b))
            .collect();
        let margins: Vec<f64> = blocks
            .iter()
            .map(|s| {
                match delay_margin(s, &MarginSettings::default())
                    .unwrap()
                    .delay_margin
                {
                    DelayMargin::Finite(t) => t,
                    other => panic!("{other:?}"),
                }
            })
            .collect();
        let exact = margins.iter().cloned().fold(f64::INFINITY, f64::min);
        let t_margin = t0.elapsed().as_secs_f64();
        let goal = GOAL_RATIO * exact;
        let mut solves = 0;
        let mut used: BTreeMap<String, usize> = BTreeMap::new();
        for (k, blk) in blocks.iter().enumerate() {
            let mut proven = false;
            for c in &ladder {
                solves += 1;
                if probe(blk, c.as_ref(), goal).certificate.is_some() {
                    *used.entry(c.spec()).or_default() += 1;
                    proven = true;
                    break;
                }
            }
            assert!(
                proven,
                "{name}: block {k} (mu = {}) not proven at the goal",
                modes[k]
            );
        }
        eprintln!(
            "{name}: {} blocks, exact margin {exact:.6} s ({t_margin:.2} s), certified {goal:.6} s \
             = {GOAL_RATIO} x exact, {solves} solves, whole process {:.2} s; criteria used {used:?}",
            blocks.len(),
            t0.elapsed().as_secs_f64()
        );
    }
}

/// A budget that runs out mid-ladder keeps the best proof so far and says which rungs it did
/// not start; a stopped solve is not reported as a solver failure.
#[test]
fn a_short_budget_stops_the_ladder_honestly() {
    let r = run([
        "certify",
        &topology("classic-2x2.json").display().to_string(),
        "--criterion",
        "best",
        "--budget",
        "0.05",
        "--no-simulation",
    ]);
    assert!(r.code == 0 || r.code == 1, "{}{}", r.stdout, r.stderr);
    let line = r
        .stdout
        .lines()
        .find(|l| l.contains("bessel-legendre:8"))
        .unwrap_or_else(|| panic!("{}", r.stdout));
    assert!(line.ends_with("not started (budget)"), "{line}");
    assert!(!r.stdout.contains("budget exhausted"), "{}", r.stdout);
    assert!(!r.stdout.contains("undecided"), "{}", r.stdout);
}

/// Regression: `--max-memory` (and the time limit inside a solve) reached only eq. 66; the
/// Lyapunov-Krasovskii criteria built their solver settings without them, so a Wirtinger LMI
/// that eq. 66's guard would refuse was solved whatever the limit. Every criterion now refuses
/// alike: under a 4 MiB limit (2 MiB per solve, below the SDP layer's 8 MiB base) nothing is
/// solved.
#[test]
fn every_criterion_honours_max_memory() {
    let f = topology("tao2025-fig2.json");
    for spec in ["eq66", "wirtinger", "bessel-legendre:2"] {
        let r = run([
            "certify",
            f.to_str().unwrap(),
            "--criterion",
            spec,
            "--decompose",
            "none",
            "--no-simulation",
            "--max-memory",
            "4M",
        ]);
        assert_eq!(r.code, 2, "{spec}: {}{}", r.stdout, r.stderr);
        assert!(r.stderr.contains("--max-memory"), "{spec}: {}", r.stderr);
    }
    // The time-varying criteria share the same settings.
    let r = run([
        "certify",
        f.to_str().unwrap(),
        "--criterion",
        "jensen",
        "--delay-class",
        "any",
        "--decompose",
        "none",
        "--no-simulation",
        "--max-memory",
        "4M",
    ]);
    assert_eq!(r.code, 2, "jensen:any: {}{}", r.stdout, r.stderr);
}

/// With every criterion honouring `--max-memory`, a rung of `--criterion best` too large for the
/// limit ends the ladder (the rungs above are larger still) and the strongest proven rung is
/// kept, instead of failing the run. Estimates on the classic 2x2 system, one solve at a time:
/// wirtinger 8.1 MiB, bessel-legendre:2 8.2 MiB, bessel-legendre:3 8.5 MiB (from the refusal
/// messages of each criterion alone under a 1 MiB limit), so 8.4 MiB admits the first two.
#[test]
fn best_stops_at_the_first_rung_too_large_for_max_memory_and_keeps_the_proof() {
    let r = run([
        "certify",
        topology("classic-2x2.json").to_str().unwrap(),
        "--criterion",
        "best",
        "--decompose",
        "none",
        "--no-simulation",
        "--parallel",
        "1",
        "--max-memory",
        "8.4M",
    ]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout.contains("too large for --max-memory") && r.stdout.contains("(kept)"),
        "{}",
        r.stdout
    );
    let kept = r
        .stdout
        .lines()
        .find(|l| l.contains("(kept)"))
        .unwrap_or_default();
    assert!(kept.contains("bessel-legendre:2"), "{}", r.stdout);
}
