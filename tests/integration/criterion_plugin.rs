//! A second criterion registered from test code only, certified through the same search, report
//! and `verify` path as eq. 66, touching no module of the library: the proof that adding a
//! criterion is one module plus one registration.
//!
//! The criterion is the classic delay-independent LMI (Hale & Verduyn Lunel 1993; Gu, Kharitonov
//! & Chen 2003, Prop. 5.19): `V = w'Pw + int_{t-tau}^t w'Qw` with `P, Q > 0` and
//! `[[E'P + PE + Q, PF], [F'P, -Q]] < 0` proves stability for every constant delay, so a
//! certificate found at any h covers `[0, h]`.

use std::collections::BTreeMap;

use delaycert::conditions::{Condition, ExactSystem, Sense, ShapeError, Unknowns};
use delaycert::criteria::{
    BuildContext, Coverage, Criterion, CriterionError, Registration, Registry, Solution,
    SolveOutcome,
};
use delaycert::exact::DyadicMatrix;
use delaycert::model::DelaySystem;
use delaycert::pipeline::{self, CertifyRequest, VerifyOutcome, VerifyRequest, VerifyRun};
use delaycert::report::{Report, Verdict};
use faer::Mat;
use sdp::{BlockMatrix, MatExpr, Problem, StrictOutcome, StrictSettings};

use crate::common::{tempdir, write};

struct DelayIndependent;

impl Criterion for DelayIndependent {
    fn spec(&self) -> String {
        "delay-independent".into()
    }
    fn citation(&self) -> &'static str {
        "Gu, Kharitonov & Chen (2003), Stability of Time-Delay Systems, Prop. 5.19"
    }
    fn coverage(&self) -> Coverage {
        Coverage::ConstantInterval
    }
    fn solve(&self, sys: &DelaySystem, delay: f64, _attempt: usize) -> SolveOutcome {
        let n = sys.dim();
        let mut prob = Problem::new();
        let (p, q) = (prob.sym_var(n), prob.sym_var(n));
        let e_t = sys.e.transpose().to_owned();
        let f_t = sys.f.transpose().to_owned();
        let m = BlockMatrix::new(vec![
            vec![
                MatExpr::var(p).left_mul(&e_t)
                    + MatExpr::var(p).right_mul(&sys.e)
                    + MatExpr::var(q),
                MatExpr::var(p).right_mul(&sys.f),
            ],
            vec![MatExpr::var(p).left_mul(&f_t), -1.0 * MatExpr::var(q)],
        ])
        .expect("symmetric by construction");
        let built = (|| -> Result<(), sdp::SdpError> {
            prob.add_lmi(
                "P",
                BlockMatrix::single(MatExpr::var(p))?,
                sdp::Sense::PositiveDefinite,
            )?;
            prob.add_lmi(
                "Q",
                BlockMatrix::single(MatExpr::var(q))?,
                sdp::Sense::PositiveDefinite,
            )?;
            prob.add_lmi("M", m, sdp::Sense::NegativeDefinite)?;
            prob.add_trace_normalisation(&[p, q], 1.0)
        })();
        if let Err(e) = built {
            return SolveOutcome::Inconclusive {
                detail: e.to_string(),
            };
        }
        let settings = StrictSettings {
            threshold: 1e-9,
            ..StrictSettings::default()
        };
        match sdp::strictly_feasible(&prob, &settings) {
            Ok(StrictOutcome::Feasible { margin, solution }) => {
                let unknowns = BTreeMap::from([
                    ("P".to_string(), solution.value(p)),
                    ("Q".to_string(), solution.value(q)),
                ]);
                SolveOutcome::Feasible(Solution {
                    delay,
                    unknowns,
                    margin,
                })
            }
            Ok(StrictOutcome::NotStrictlyFeasible { margin, detail }) => {
                SolveOutcome::Infeasible { margin, detail }
            }
            Ok(StrictOutcome::Inconclusive { detail, .. }) => SolveOutcome::Inconclusive { detail },
            Err(e) => SolveOutcome::Inconclusive {
                detail: e.to_string(),
            },
        }
    }
    fn conditions(
        &self,
        sys: &ExactSystem,
        _delay: f64,
        u: &Unknowns,
    ) -> Result<Vec<Condition>, ShapeError> {
        let n = sys.n;
        let get = |name: &str| -> Result<DyadicMatrix, ShapeError> {
            let m: &Mat<f64> = u
                .get(name)
                .filter(|m| m.nrows() == n && m.ncols() == n)
                .ok_or(ShapeError {
                    field: name.into(),
                    message: format!("missing or not {n} x {n}"),
                })?;
            let flat: Vec<f64> = (0..n * n).map(|k| m[(k / n, k % n)]).collect();
            Ok(DyadicMatrix::from_f64(n, n, &flat))
        };
        let (p, q) = (get("P")?, get("Q")?);
        let pe = p.mul(&sys.e);
        let pf = p.mul(&sys.f);
        let m11 = pe.add(&pe.transpose()).add(&q);
        let minus_m = DyadicMatrix::from_blocks(&[
            vec![&m11.neg(), &pf.neg()],
            vec![&pf.transpose().neg(), &q],
        ]);
        let cond = |name: &str, sense, matrix| Condition {
            name: name.into(),
            sense,
            matrix,
            scale: 1.0,
            block: Some(n),
        };
        Ok(vec![
            cond("P", Sense::PositiveDefinite, p.clone()),
            cond("Q", Sense::PositiveDefinite, q.clone()),
            cond("M", Sense::NegativeDefinite, minus_m),
        ])
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::json!({ "threshold": 1e-9 })
    }
}

fn build(_: &str, _: &BuildContext) -> Result<Box<dyn Criterion>, CriterionError> {
    Ok(Box::new(DelayIndependent))
}

#[test]
fn a_criterion_registered_in_test_code_certifies_reports_and_verifies() {
    let mut registry = Registry::builtin();
    registry.register(Registration {
        name: "delay-independent",
        usage: "delay-independent",
        summary: "Gu et al. Prop. 5.19: every constant delay",
        build,
    });
    // |F| well below the decay of E: stable for every delay (exact margin: infinite).
    let dir = tempdir("criterion-plugin");
    let topology = write(
        &dir,
        "independent.json",
        r#"{"name": "independent", "system": {"E": [[-2, 0.3], [0, -3]], "F": [[0.5, 0], [0.2, -0.6]]}}"#,
    );
    let mut request = CertifyRequest::new(topology.to_str().unwrap());
    request.criterion = "delay-independent".into();
    request.search.max_delay = 50.0;
    request.simulate = false;
    let run = pipeline::certify(&request, &registry, &pipeline::no_progress).expect("certify runs");
    assert_eq!(run.verdict, Verdict::Certified);
    assert_eq!(
        run.certified_delay(),
        50.0,
        "certified at every delay up to --max-delay"
    );
    let report = Report::from_run(&run);
    assert_eq!(report.criterion, "delay-independent");
    let cert = report.certificate.as_ref().expect("a certificate");
    assert_eq!(
        cert.blocks[0].unknowns.keys().collect::<Vec<_>>(),
        ["P", "Q"]
    );
    let path = write(
        &dir,
        "report.json",
        &serde_json::to_string_pretty(&report).unwrap(),
    );

    let verify = |registry: &Registry| {
        pipeline::verify(
            &VerifyRequest {
                report: path.to_str().unwrap().into(),
                ..VerifyRequest::default()
            },
            registry,
        )
    };
    match verify(&registry).expect("verify runs") {
        VerifyRun::Checked {
            outcome: VerifyOutcome::Valid { margin, .. },
            binding,
            ..
        } => {
            assert!(margin > 0.0);
            assert!(
                matches!(binding, pipeline::verify::Binding::Bound { .. }),
                "{binding:?}"
            );
        }
        other => panic!("expected a valid certificate: {other:?}"),
    }
    // The built-in registry does not know the criterion: a clear error, not a pass.
    let err = verify(&Registry::builtin()).unwrap_err().to_string();
    assert!(
        err.contains("unknown criterion `delay-independent`"),
        "{err}"
    );
    // Tampering with one entry of Q breaks the exact proof.
    let mut tampered = report.clone();
    tampered.certificate.as_mut().unwrap().blocks[0]
        .unknowns
        .get_mut("Q")
        .unwrap()[0][0] = -1.0;
    std::fs::write(&path, serde_json::to_string(&tampered).unwrap()).unwrap();
    match verify(&registry).expect("verify runs") {
        VerifyRun::Checked {
            outcome: VerifyOutcome::Rejected { reason, .. },
            ..
        } => {
            assert!(reason.starts_with("Q is not positive definite"), "{reason}")
        }
        other => panic!("expected a rejection: {other:?}"),
    }
}
