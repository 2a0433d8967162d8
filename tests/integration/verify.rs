//! Integration tests for `verify`: real eq. 66 certificates (Clarabel) proven exactly at their
//! delay and at smaller delays, tampered and hand-made bad certificates rejected with the right
//! reason, malformed input, and the binary's exit codes and messages.
#![allow(non_snake_case)]

use delaycert::criteria::eq66::lmi::{self as eq66, Eq66Outcome};
use delaycert::criteria::eq66::Eq66;
use delaycert::criteria::ksection::SearchSettings;
use delaycert::criteria::settings::LmiSettings;
use delaycert::criteria::Criterion;
use delaycert::criteria::{Coverage, DelayClass};
use delaycert::model::{DelaySystem, Formulation};
use delaycert::proof::{
    matrix_from_rows, system_from_rows, unknowns_from_rows, ProofOutcome, VerifyError,
};
use delaycert::report::{
    BlockCertificate, Certificate as ReportCertificate, ExactInfo, InputInfo, MarginValue, Report,
    SearchInfo, Settings, SystemSummary, Timing, ToolInfo, Verdict, REPORT_SCHEMA,
};
use faer::{Mat, Side};
use serde::Deserialize;

use crate::common;

fn mat(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// The classic example `E = [[-2,0],[0,-0.9]], F = [[-1,0],[-1,-1]]` (docs/math.md section 7).
fn classic() -> DelaySystem {
    DelaySystem {
        e: mat(&[&[-2.0, 0.0], &[0.0, -0.9]]),
        f: mat(&[&[-1.0, 0.0], &[-1.0, -1.0]]),
        formulation: Formulation::General,
    }
}

/// An eq. 66 certificate in the flat form these tests tamper with.
#[derive(Clone, Debug)]
struct Certificate {
    delay: f64,
    P: Vec<Vec<f64>>,
    Q: Vec<Vec<f64>>,
    R: Vec<Vec<f64>>,
    E: Vec<Vec<f64>>,
    F: Vec<Vec<f64>>,
    margin: f64,
}

/// What these tests read off a proof.
#[derive(Debug)]
struct Outcome {
    valid: bool,
    delay: f64,
    proven_margin: Option<f64>,
    failed: Option<String>,
}

/// The four bounds of an eq. 66 proof.
struct Bounds {
    p: f64,
    q: f64,
    r: f64,
    minus_m: f64,
}

/// Proves `c` at `at` through the library: stored rows checked, then `verify::prove` with eq. 66.
fn verify_certificate_detailed(
    c: &Certificate,
    at: f64,
) -> Result<(Outcome, Option<Bounds>), VerifyError> {
    let sys = system_from_rows("certificate", &c.E, &c.F)?;
    let stored: std::collections::BTreeMap<String, Vec<Vec<f64>>> =
        [("P", &c.P), ("Q", &c.Q), ("R", &c.R)]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
    let unknowns = unknowns_from_rows("certificate", &stored, sys.dim())?;
    delaycert::proof::check_delay("certificate.delay", c.delay)?;
    match Eq66::default()
        .prove(&sys, at, &unknowns)
        .map_err(|e| e.within("certificate"))?
    {
        ProofOutcome::Proven(p) => {
            let b = |k: usize| p.bounds[k].lower;
            Ok((
                Outcome {
                    valid: true,
                    delay: p.delay,
                    proven_margin: Some(p.margin),
                    failed: None,
                },
                Some(Bounds {
                    p: b(0),
                    q: b(1),
                    r: b(2),
                    minus_m: b(3),
                }),
            ))
        }
        ProofOutcome::Failed { delay, reason } => Ok((
            Outcome {
                valid: false,
                delay,
                proven_margin: None,
                failed: Some(reason),
            },
            None,
        )),
    }
}

fn verify_certificate(c: &Certificate, at: f64) -> Result<Outcome, VerifyError> {
    verify_certificate_detailed(c, at).map(|(o, _)| o)
}

/// An eq. 66 certificate from Clarabel at `tau` (the test fails if the solver finds none).
fn certificate(sys: &DelaySystem, tau: f64) -> Certificate {
    match eq66::solve(sys, tau, &LmiSettings::eq66()) {
        Eq66Outcome::Feasible(s) => Certificate {
            delay: tau,
            P: rows(&s.p),
            Q: rows(&s.q),
            R: rows(&s.r),
            E: rows(&sys.e),
            F: rows(&sys.f),
            margin: s.margin,
        },
        other => panic!("eq. 66 at tau = {tau} should be feasible: {other:?}"),
    }
}

fn to_mat(r: &[Vec<f64>]) -> Mat<f64> {
    Mat::from_fn(r.len(), r.len(), |i, j| r[i][j])
}

/// Floating-point smallest eigenvalues of P, Q, R and -M (an independent estimate, not a proof).
fn float_min_eigs(c: &Certificate, tau: f64) -> [f64; 4] {
    let min = |m: &Mat<f64>| m.self_adjoint_eigenvalues(Side::Lower).unwrap()[0];
    let (e, f, p, q, r) = (
        to_mat(&c.E),
        to_mat(&c.F),
        to_mat(&c.P),
        to_mat(&c.Q),
        to_mat(&c.R),
    );
    let m = eq66::m_matrix(
        e.as_ref(),
        f.as_ref(),
        tau,
        p.as_ref(),
        q.as_ref(),
        r.as_ref(),
    );
    [min(&p), min(&q), min(&r), min(&(-m))]
}

#[test]
fn classic_eq66_certificate_is_proven_at_its_delay_and_every_smaller_one() {
    let sys = classic();
    let h = 0.9;
    let cert = certificate(&sys, h);
    let (outcome, bounds) = verify_certificate_detailed(&cert, h).unwrap();
    assert!(outcome.valid, "{:?}", outcome.failed);
    let b = bounds.unwrap();
    let float = float_min_eigs(&cert, h);
    // Each proven bound is below the float eigenvalue (up to float error) and not far below it.
    for (proven, est) in [b.p, b.q, b.r, b.minus_m].into_iter().zip(float) {
        assert!(
            proven > 0.0 && proven <= est * (1.0 + 1e-9),
            "bound {proven:e} vs float {est:e}"
        );
        assert!(
            proven >= 0.85 * est,
            "bound {proven:e} far below float estimate {est:e}"
        );
    }
    let margin = outcome.proven_margin.unwrap();
    assert_eq!(margin, b.p.min(b.q).min(b.r).min(b.minus_m));
    // docs/math.md section 4: the same P, Q, R prove every delay in (0, h].
    for tau in [0.75 * h, 0.5 * h, 0.25 * h, 0.01 * h, 1e-6] {
        let o = verify_certificate(&cert, tau).unwrap();
        assert!(o.valid, "tau = {tau}: {:?}", o.failed);
        assert_eq!(o.delay, tau);
        assert!(float_min_eigs(&cert, tau)[3] > 0.0);
    }
}

#[test]
fn certificate_checked_far_above_its_delay_fails_on_m() {
    let sys = classic();
    let cert = certificate(&sys, 0.9);
    // At 3 s (above the eq. 66 limit 0.998 of this system) the same P, Q, R must fail.
    let o = verify_certificate(&cert, 3.0).unwrap();
    assert!(!o.valid);
    assert!(
        float_min_eigs(&cert, 3.0)[3] < 0.0,
        "independent float check agrees M(3) is not < 0"
    );
    let why = o.failed.unwrap();
    assert!(
        why.starts_with("M(tau = 3) is not negative definite"),
        "{why}"
    );
    assert_eq!(o.proven_margin, None);
}

#[test]
fn fig2_six_ship_certificate_is_proven() {
    // The reduced Fig. 2 system (N = 11, M is 33 x 33) at 1.5 s, below its certified 1.77 s.
    let topo =
        delaycert::model::topology::load(common::topology("tao2025-fig2.json").to_str().unwrap())
            .unwrap();
    let delaycert::model::Plant::Fleet(fleet) = topo.plant else {
        panic!("fig2 is a fleet file")
    };
    let sys = delaycert::model::closed_loop::closed_loop(&fleet, Formulation::Reduced);
    assert_eq!(sys.dim(), 11);
    let cert = certificate(&sys, 1.5);
    let o = verify_certificate(&cert, 1.5).unwrap();
    assert!(o.valid, "{:?}", o.failed);
    let est = float_min_eigs(&cert, 1.5)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let m = o.proven_margin.unwrap();
    assert!(
        m > 0.0 && m <= est * (1.0 + 1e-9),
        "proven {m:e} vs float {est:e}"
    );
}

#[test]
fn tampered_off_diagonal_entry_is_caught_as_asymmetry() {
    let mut cert = certificate(&classic(), 0.9);
    cert.P[0][1] += 1e-3;
    let o = verify_certificate(&cert, 0.9).unwrap();
    assert!(!o.valid);
    let why = o.failed.unwrap();
    assert!(why.starts_with("P is not symmetric: P[0][1] = "), "{why}");
    assert!(why.contains("but P[1][0] = "), "{why}");
}

#[test]
fn tampered_diagonal_entry_breaks_m() {
    // Near the eq. 66 limit (0.998) the certificate has little slack: lowering P[0][0] by 1e-3
    // keeps P > 0 but breaks M < 0, and verify must name M.
    let mut cert = certificate(&classic(), 0.99);
    assert!(verify_certificate(&cert, 0.99).unwrap().valid);
    cert.P[0][0] -= 1e-3;
    assert!(
        float_min_eigs(&cert, 0.99)[0] > 0.0,
        "P stays positive definite"
    );
    assert!(
        float_min_eigs(&cert, 0.99)[3] < 0.0,
        "independent float check: M(0.99) is no longer < 0"
    );
    let o = verify_certificate(&cert, 0.99).unwrap();
    assert!(!o.valid);
    let why = o.failed.unwrap();
    assert!(
        why.starts_with("M(tau = 0.99) is not negative definite"),
        "{why}"
    );
}

#[test]
fn indefinite_p_is_rejected_as_p() {
    let mut cert = certificate(&classic(), 0.5);
    // Positive diagonal, eigenvalues 3 and -1.
    cert.P = vec![vec![1.0, 2.0], vec![2.0, 1.0]];
    let o = verify_certificate(&cert, 0.5).unwrap();
    let why = o.failed.unwrap();
    assert!(
        why.starts_with("P is not positive definite: its smallest eigenvalue is about -1.000e0"),
        "{why}"
    );
    // A negative diagonal entry of R is named exactly.
    let mut cert = certificate(&classic(), 0.5);
    cert.R[1][1] = -cert.R[1][1];
    let why = verify_certificate(&cert, 0.5).unwrap().failed.unwrap();
    assert!(
        why.starts_with("R is not positive definite: its diagonal entry R[1][1] = -"),
        "{why}"
    );
}

#[test]
fn singular_psd_q_is_rejected_strictly() {
    let mut cert = certificate(&classic(), 0.5);
    cert.Q = vec![vec![1.0, 1.0], vec![1.0, 1.0]]; // eigenvalues 2 and 0
    let o = verify_certificate(&cert, 0.5).unwrap();
    assert!(!o.valid);
    let why = o.failed.unwrap();
    assert!(
        why.starts_with("Q ") && why.contains("positive definite"),
        "{why}"
    );
}

#[test]
fn hand_made_scalar_certificate_with_negative_zero_and_subnormal_inputs() {
    // x' = -x(t - tau) written as E = -0.0 (negative zero), F = -1 plus a subnormal perturbation of
    // E in a second, decoupled state. P, Q, R picked by hand; the float check agrees.
    let e = mat(&[&[-0.0, 0.0], &[0.0, -1.0 + 5e-324]]);
    let f = mat(&[&[-1.0, -0.0], &[0.0, -0.5]]);
    let p = mat(&[&[1.0, -0.0], &[0.0, 1.0]]);
    let q = mat(&[&[0.25, 0.0], &[0.0, 0.25]]);
    let r = mat(&[&[0.5, 0.0], &[0.0, 0.5]]);
    let tau = 0.25;
    let cert = Certificate {
        delay: tau,
        P: rows(&p),
        Q: rows(&q),
        R: rows(&r),
        E: rows(&e),
        F: rows(&f),
        margin: 0.0,
    };
    let o = verify_certificate(&cert, tau).unwrap();
    let m = eq66::m_matrix(
        e.as_ref(),
        f.as_ref(),
        tau,
        p.as_ref(),
        q.as_ref(),
        r.as_ref(),
    );
    let float_max = (-m).self_adjoint_eigenvalues(Side::Lower).unwrap()[0];
    assert!(
        float_max > 0.0,
        "hand-made certificate must be valid in floats too: {float_max}"
    );
    assert!(o.valid, "{:?}", o.failed);
    let margin = o.proven_margin.unwrap();
    assert!(margin > 0.0 && margin <= float_max.min(0.25) * (1.0 + 1e-12));
}

#[test]
fn malformed_certificates_are_errors_that_name_the_field() {
    let good = certificate(&classic(), 0.5);
    let mut c = good.clone();
    c.P[1].pop();
    let e = verify_certificate(&c, 0.5).unwrap_err();
    assert!(
        matches!(&e, VerifyError::Ragged { field, row: 1, len: 1, expected: 2 } if field == "certificate.P"),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("certificate.P[1] has 1 entries, expected 2"),
        "{e}"
    );
    let mut c = good.clone();
    c.F.push(vec![0.0, 0.0]);
    let e = verify_certificate(&c, 0.5).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("certificate.F is 3 x 2, expected 2 x 2"),
        "{e}"
    );
    let mut c = good.clone();
    c.Q[0][0] = f64::NAN;
    assert!(verify_certificate(&c, 0.5)
        .unwrap_err()
        .to_string()
        .contains("certificate.Q[0][0] = NaN"));
    assert!(matches!(
        verify_certificate(&good, 0.0),
        Err(VerifyError::Delay { .. })
    ));
    assert!(matches!(
        verify_certificate(&good, -1.0),
        Err(VerifyError::Delay { .. })
    ));
    assert!(matches!(
        verify_certificate(&good, f64::INFINITY),
        Err(VerifyError::Delay { .. })
    ));
    // An unknown of the wrong size is named by the criterion.
    let mut c = good.clone();
    c.P = rows(&Mat::<f64>::identity(3, 3));
    let err = verify_certificate(&c, 0.5).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("certificate.P: is 3 x 3, expected 2 x 2"),
        "{err}"
    );
    let _ = matrix_from_rows;
}

// ---- through the real binary ----

fn sha256_of(path: &std::path::Path) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(std::fs::read(path).unwrap())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A version 2 report for the classic example carrying `cert` (tied to the real input file, so
/// that `verify` binds it).
fn report_of(cert: Option<Certificate>, certified_delay: f64) -> Report {
    let input = common::topology("classic-2x2.json");
    Report {
        schema: REPORT_SCHEMA.to_string(),
        tool: ToolInfo {
            name: "delaycert".into(),
            version: "0.1.0".into(),
        },
        input: InputInfo {
            path: "topologies/classic-2x2.json".into(),
            sha256: sha256_of(&input),
        },
        system: SystemSummary {
            ships: 0,
            state_dim: 2,
            formulation: Formulation::General,
            laplacian_eigenvalues: vec![],
            delay_free_stable: true,
            spectral_abscissa: -0.38,
        },
        criterion: "eq66".into(),
        citation: delaycert::criteria::Criterion::citation(&Eq66::default()).into(),
        delay_class: DelayClass::Constant,
        certified_delay,
        search: SearchInfo {
            lower: certified_delay,
            upper: certified_delay,
            tolerance: 1e-4,
            solves: 1,
            undecided: vec![],
            refused: vec![],
            stopped: None,
        },
        verdict: if cert.is_some() {
            Verdict::Certified
        } else {
            Verdict::NotCertified
        },
        certificate: cert.map(|c| ReportCertificate {
            criterion: "eq66".into(),
            coverage: Coverage::ConstantInterval,
            delay: c.delay,
            blocks: vec![BlockCertificate {
                block: 0,
                part: delaycert::report::BlockKind::Full,
                delay: c.delay,
                E: c.E,
                F: c.F,
                unknowns: [("P", c.P), ("Q", c.Q), ("R", c.R)]
                    .into_iter()
                    .map(|(k, v)| (k.to_string(), v))
                    .collect(),
                margin: c.margin,
                proven_margin: None,
            }],
        }),
        exact: ExactInfo {
            delay_margin: MarginValue::Finite(6.1725813712),
            crossing_frequency: Some(0.4359),
        },
        conservatism: None,
        crosscheck: vec![],
        requirement: None,
        settings: Settings {
            formulation: Formulation::General,
            search: SearchSettings::default(),
            criterion: serde_json::json!({}),
            require_delay: None,
            simulation: false,
            allow_inconsistent_spacing: false,
            overrides: None,
            decompose: delaycert::structure::DecomposeMode::None,
        },
        decomposition: None,
        timing_ms: Timing::default(),
    }
}

fn report_json(cert: Option<Certificate>, certified_delay: f64) -> String {
    serde_json::to_string_pretty(&report_of(cert, certified_delay)).unwrap()
}

/// The JSON of `verify --format json`; unknown fields are an error so the schema cannot drift.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct VerifyJson {
    valid: bool,
    delay: f64,
    proven_margin: Option<f64>,
    failed: Option<String>,
    bound_to: Option<String>,
    unbound_reason: Option<String>,
    informational: Vec<String>,
}

#[test]
fn binary_accepts_a_valid_report_with_exit_0() {
    let dir = common::tempdir("verify-valid");
    let cert = certificate(&classic(), 0.9);
    let path = common::write(&dir, "report.json", &report_json(Some(cert), 0.9));
    let r = common::run(["verify", path.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout.contains("certificate VALID at tau = 0.9 s"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("proven margin: "), "{}", r.stdout);
    assert!(
        r.stdout.contains("every constant delay in [0, 0.9] s"),
        "{}",
        r.stdout
    );

    let r = common::run(["verify", path.to_str().unwrap(), "--format", "json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let j: VerifyJson = serde_json::from_str(&r.stdout).unwrap();
    assert!(
        j.valid && j.delay == 0.9 && j.failed.is_none() && j.proven_margin.unwrap() > 0.0,
        "{j:?}"
    );

    let r = common::run([
        "verify",
        path.to_str().unwrap(),
        "--at",
        "0.3",
        "--format",
        "json",
    ]);
    let j: VerifyJson = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(r.code, 0);
    assert!(j.valid && j.delay == 0.3, "{j:?}");

    let r = common::run(["verify", path.to_str().unwrap(), "--at", "3"]);
    assert_eq!(r.code, 1, "{}", r.stdout);
    assert!(r.stdout.contains("REJECTED at tau = 3 s"), "{}", r.stdout);
    assert!(
        r.stdout.contains("M(tau = 3) is not negative definite"),
        "{}",
        r.stdout
    );

    let r = common::run(["verify", path.to_str().unwrap(), "--at=-1"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("--at -1"), "{}", r.stderr);
}

#[test]
fn binary_rejects_tampered_reports_with_exit_1_and_the_reason() {
    let dir = common::tempdir("verify-tampered");
    let mut cert = certificate(&classic(), 0.9);
    cert.P[1][0] += 1e-3;
    let path = common::write(&dir, "tampered.json", &report_json(Some(cert), 0.9));
    let r = common::run(["verify", path.to_str().unwrap(), "--format", "json"]);
    assert_eq!(r.code, 1, "{}{}", r.stdout, r.stderr);
    let j: VerifyJson = serde_json::from_str(&r.stdout).unwrap();
    assert!(!j.valid && j.proven_margin.is_none());
    assert!(j.failed.unwrap().starts_with("P is not symmetric: P[0][1]"));

    // A report that claims more than its certificate proves.
    let cert = certificate(&classic(), 0.5);
    let path = common::write(&dir, "overclaim.json", &report_json(Some(cert), 0.9));
    let r = common::run(["verify", path.to_str().unwrap()]);
    assert_eq!(r.code, 1, "{}", r.stdout);
    assert!(
        r.stdout
            .contains("claims certified_delay = 0.9 but its certificate is for delay 0.5"),
        "{}",
        r.stdout
    );

    // A report with no certificate has nothing to verify.
    let path = common::write(&dir, "none.json", &report_json(None, 0.0));
    let r = common::run(["verify", path.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    assert!(
        r.stdout
            .contains("the report contains no certificate (verdict: not-certified"),
        "{}",
        r.stdout
    );
}

#[test]
fn binary_exits_2_on_malformed_or_unreadable_reports_naming_file_and_field() {
    let dir = common::tempdir("verify-malformed");
    let mut cert = certificate(&classic(), 0.5);
    cert.R[1] = vec![1.0];
    let path = common::write(&dir, "ragged.json", &report_json(Some(cert), 0.5));
    let p = path.to_str().unwrap();
    let r = common::run(["verify", p]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains(&format!(
            "{p}: certificate.blocks[0].unknowns.R[1] has 1 entries, expected 2"
        )),
        "{}",
        r.stderr
    );

    let path = common::write(&dir, "garbage.json", "{ not json");
    let r = common::run(["verify", path.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("garbage.json: not valid JSON"),
        "{}",
        r.stderr
    );

    let path = common::write(
        &dir,
        "schema.json",
        r#"{"schema": "other/1", "certificate": null}"#,
    );
    let r = common::run(["verify", path.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("field `schema` is \"other/1\", expected \"delaycert.report/2\""),
        "{}",
        r.stderr
    );

    let text = report_json(Some(certificate(&classic(), 0.5)), 0.5).replace("\"P\"", "\"Pp\"");
    let path = common::write(&dir, "field.json", &text);
    let r = common::run(["verify", path.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("certificate.blocks[0].unknowns.P: missing"),
        "{}",
        r.stderr
    );

    let r = common::run(["verify", dir.join("missing.json").to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("missing.json"), "{}", r.stderr);

    let r = common::run(["verify", p, "--format", "junit"]);
    assert_eq!(r.code, 2);
}

#[test]
fn binary_binds_the_certificate_to_the_input_file() {
    let dir = common::tempdir("verify-binding");
    let cert = certificate(&classic(), 0.9);
    let path = common::write(&dir, "report.json", &report_json(Some(cert.clone()), 0.9));
    let r = common::run(["verify", path.to_str().unwrap(), "--format", "json"]);
    let j: VerifyJson = serde_json::from_str(&r.stdout).unwrap();
    assert!(j.valid, "{j:?}");
    assert_eq!(j.bound_to.as_deref(), Some("topologies/classic-2x2.json"));
    assert!(j.informational.iter().any(|f| f == "exact"));

    // A zeroed sha256: the report no longer names this input.
    let mut rep = report_of(Some(cert.clone()), 0.9);
    rep.input.sha256 = "0".repeat(64);
    let p = common::write(&dir, "sha.json", &serde_json::to_string(&rep).unwrap());
    let r = common::run(["verify", p.to_str().unwrap()]);
    assert_eq!(r.code, 1, "{}", r.stdout);
    assert!(
        r.stdout.contains("input.sha256 is 0000000000000000..."),
        "{}",
        r.stdout
    );

    // Without the input file at hand: valid, and said to be unbound.
    let mut rep = report_of(Some(cert), 0.9);
    rep.input.path = "no/such/topology.json".into();
    let p = common::write(&dir, "unbound.json", &serde_json::to_string(&rep).unwrap());
    let r = common::run(["verify", p.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stdout);
    assert!(
        r.stdout.contains("NOT bound to a fleet") && r.stdout.contains("internal consistency"),
        "{}",
        r.stdout
    );
    let r = common::run(["verify", p.to_str().unwrap(), "--format", "json"]);
    let j: VerifyJson = serde_json::from_str(&r.stdout).unwrap();
    assert!(j.valid && j.bound_to.is_none(), "{j:?}");
    assert!(
        j.unbound_reason
            .is_some_and(|w| w.contains("no/such/topology.json")),
        "{r:?}",
        r = r.stdout
    );
}

/// Every leaf of a JSON document, as a JSON pointer and a dotted path with `[]` for indices.
fn leaves(v: &serde_json::Value, pointer: String, path: String, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(x, format!("{pointer}/{k}"), p, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, format!("{pointer}/{i}"), format!("{path}[]"), out);
            }
        }
        _ => out.push((pointer, path)),
    }
}

/// The edit a tamperer makes: numbers moved up (and off zero), signs of matrix entries flipped,
/// booleans flipped, strings changed.
fn tamper(v: &mut serde_json::Value, in_matrix: bool) {
    use serde_json::Value as V;
    *v = match v.clone() {
        V::Number(n) => {
            let x = n.as_f64().unwrap();
            let y = if in_matrix && x != 0.0 {
                -x
            } else {
                1.5 * x + 1.0
            };
            serde_json::json!(y)
        }
        V::Bool(b) => V::Bool(!b),
        V::String(s) => V::String(format!("{s}x")),
        V::Null => serde_json::json!(1.0),
        other => other,
    };
}

/// Issue "Trust under bad input": a report with any edited field other than the informational
/// ones fails `verify`, with the field named. Every leaf of a classic 2x2 report (split into
/// its two state blocks) is edited in turn, and a sample of the leaves of Fig. 2 reports
/// undecomposed (with its requirement) and decomposed into modes, and of the directed 6-ring
/// (complex mode disks). Each unedited report must verify VALID and bound first, so that a
/// rejection is the edit's doing.
#[test]
fn every_edited_field_is_rejected_or_informational() {
    use delaycert::pipeline::verify::{Binding, INFORMATIONAL};
    use delaycert::pipeline::{self, CertifyRequest, VerifyOutcome, VerifyRequest, VerifyRun};
    use delaycert::structure::DecomposeMode;
    let dir = common::tempdir("verify-tamper-every-field");
    for (file, stride, decompose) in [
        ("classic-2x2.json", 1, DecomposeMode::Auto),
        ("tao2025-fig2.json", 7, DecomposeMode::None),
        ("tao2025-fig2.json", 7, DecomposeMode::Auto),
        ("ring-directed-6.json", 11, DecomposeMode::Auto),
    ] {
        let mut request = CertifyRequest::new(format!("topologies/{file}"));
        request.simulate = false;
        request.search.tolerance = 1e-3;
        request.decompose = decompose;
        let run = pipeline::certify(
            &request,
            &delaycert::criteria::Registry::builtin(),
            &pipeline::no_progress,
        )
        .unwrap();
        let report = serde_json::to_value(Report::from_run(&run)).unwrap();
        let p = common::write(
            &dir,
            "unedited.json",
            &serde_json::to_string(&report).unwrap(),
        );
        let unedited = pipeline::verify(
            &VerifyRequest {
                report: p.to_str().unwrap().into(),
                ..VerifyRequest::default()
            },
            &delaycert::criteria::Registry::builtin(),
        );
        assert!(
            matches!(
                unedited,
                Ok(VerifyRun::Checked {
                    outcome: VerifyOutcome::Valid { .. },
                    binding: Binding::Bound { .. },
                    ..
                })
            ),
            "{file} ({decompose}): the unedited report must verify: {unedited:?}"
        );
        let mut all = Vec::new();
        leaves(&report, String::new(), String::new(), &mut all);
        let mut checked = 0;
        for (k, (pointer, path)) in all.iter().enumerate() {
            let informational = INFORMATIONAL.iter().any(|f| {
                path == f
                    || path.starts_with(&format!("{f}."))
                    || path.starts_with(&format!("{f}["))
            });
            let in_matrix =
                path.contains(".E[]") || path.contains(".F[]") || path.contains(".unknowns.");
            if informational || (in_matrix && k % stride != 0) {
                continue;
            }
            let mut edited = report.clone();
            tamper(edited.pointer_mut(pointer).unwrap(), in_matrix);
            let p = common::write(
                &dir,
                "edited.json",
                &serde_json::to_string(&edited).unwrap(),
            );
            let got = pipeline::verify(
                &VerifyRequest {
                    report: p.to_str().unwrap().into(),
                    ..VerifyRequest::default()
                },
                &delaycert::criteria::Registry::builtin(),
            );
            match got {
                Err(_) => {}
                Ok(VerifyRun::Checked {
                    outcome: VerifyOutcome::Rejected { .. },
                    ..
                }) => {}
                Ok(VerifyRun::NoCertificate { .. }) => {}
                // Pointing the report elsewhere unbinds it, and the run says so plainly.
                Ok(VerifyRun::Checked {
                    binding: pipeline::verify::Binding::Unbound { .. },
                    ..
                }) if path == "input.path" => {}
                Ok(other) => panic!(
                    "{file} ({decompose}): editing {path} ({pointer}) still verifies: {other:?}"
                ),
            }
            checked += 1;
        }
        assert!(
            checked > 40,
            "{file} ({decompose}): only {checked} fields edited"
        );
    }
}

/// Reproducer `tests/repro/verify-accepts-certificate-of-other-system.json`: a Fig. 2 report
/// (6 ships, N = 11, Fig. 2's sha256) carrying the classic 2x2 certificate verified VALID,
/// because `verify` never tied the certificate to the fleet.
#[test]
fn repro_verify_accepts_certificate_of_other_system() {
    let r = common::run([
        "verify",
        "tests/repro/verify-accepts-certificate-of-other-system.json",
    ]);
    assert_eq!(r.code, 1, "{}{}", r.stdout, r.stderr);
    assert!(
        r.stdout
            .contains("certificate.E is 2 x 2, but the system rebuilt from topologies/tao2025-fig2.json is 11 x 11"),
        "{}",
        r.stdout
    );
}

/// Reproducer `tests/repro/verify-ignores-non-numeric-certified-delay.json`:
/// `"certified_delay": "99"` verified VALID.
#[test]
fn repro_verify_ignores_non_numeric_certified_delay() {
    let r = common::run([
        "verify",
        "tests/repro/verify-ignores-non-numeric-certified-delay.json",
    ]);
    assert_eq!(r.code, 2, "{}{}", r.stdout, r.stderr);
    assert!(
        r.stderr
            .contains("field `certified_delay` is \"99\", expected a number"),
        "{}",
        r.stderr
    );
}

#[test]
fn verify_topology_flag_naming_a_missing_file_says_so() {
    // Regression: `verify R --topology nothere.json` printed "--topology nothere.json: entity
    // not found", which neither says that the file does not exist nor what to give instead.
    let dir = common::tempdir("verify-topology-missing");
    let cert = certificate(&classic(), 0.9);
    let path = common::write(&dir, "report.json", &report_json(Some(cert), 0.9));
    let r = common::run([
        "verify",
        path.to_str().unwrap(),
        "--topology",
        "nothere.json",
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("--topology nothere.json")
            && r.stderr.contains("does not exist")
            && !r.stderr.contains("entity not found"),
        "{}",
        r.stderr
    );
    // A directory is not a topology file either.
    let r = common::run([
        "verify",
        path.to_str().unwrap(),
        "--topology",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("is a directory"), "{}", r.stderr);
}

#[test]
fn verify_help_states_the_exit_codes() {
    // Regression: `verify --help` did not say what its exit codes mean.
    let r = common::run(["verify", "--help"]);
    assert_eq!(r.code, 0);
    assert!(
        r.stdout.contains("Exit codes: 0 valid")
            && r.stdout.contains("1 rejected")
            && r.stdout.contains("2 "),
        "{}",
        r.stdout
    );
}
