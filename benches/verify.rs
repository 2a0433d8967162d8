//! Benchmark of the exact certificate check (`delaycert verify`): wall time of
//! `verify::prove` on real eq. 66 solutions for fleets of 6 and 12 ships (state dimension
//! N = 11 and 23, M of size 33 and 69), plus the same with the float-only eigenvalue check for
//! scale.
//!
//! Run: `cargo bench --bench verify` (optionally `-- 4 6 12` for the fleet sizes). Fleets: an
//! undirected ring, every ship pinned with b = 0.8, eta1 = 0.73, eta2 = 1.02; the certificate is
//! the eq. 66 solution (Clarabel) at the largest delay of 0.8, 0.4, 0.2, ... that is feasible.

use std::time::Instant;

use delaycert::conditions::Unknowns;
use delaycert::criteria::eq66::lmi::{self as eq66, Eq66Outcome};
use delaycert::criteria::eq66::Eq66;
use delaycert::criteria::settings::LmiSettings;
use delaycert::criteria::Criterion;
use delaycert::model::closed_loop::closed_loop;
use delaycert::model::{Fleet, Formulation};
use delaycert::proof::ProofOutcome;
use faer::Mat;

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() { vec![6, 12] } else { sizes };
    println!(
        "ships  N  size(M)  tau     solve_ms  verify_ms(median of 5)  proven_margin  solver_margin"
    );
    for n in sizes {
        let adj = Mat::from_fn(n, n, |i, j| {
            if (i + 1) % n == j || (j + 1) % n == i {
                1.0
            } else {
                0.0
            }
        });
        let fleet = Fleet::from_adjacency(adj, 0.73, 1.02, vec![0.8; n]).expect("ring fleet");
        let sys = closed_loop(&fleet, Formulation::Reduced);
        let mut tau = 0.8;
        let (sol, solve_ms) = loop {
            let t0 = Instant::now();
            let out = eq66::solve(&sys, tau, &LmiSettings::eq66());
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            match out {
                Eq66Outcome::Feasible(s) => break (s, ms),
                _ if tau > 1e-3 => tau /= 2.0,
                other => panic!("no eq. 66 certificate for {n} ships: {other:?}"),
            }
        };
        let unknowns: Unknowns = [("P", &sol.p), ("Q", &sol.q), ("R", &sol.r)]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        let mut times = Vec::new();
        let mut outcome = None;
        for _ in 0..5 {
            let t0 = Instant::now();
            let o = Eq66::default()
                .prove(&sys, tau, &unknowns)
                .expect("well-formed certificate");
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            outcome = Some(o);
        }
        times.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let o = outcome.unwrap();
        println!(
            "{n:5} {:3} {:8}  {tau:<6}  {solve_ms:8.1}  {:10.1}  (min {:.1}, max {:.1})  {}  {:.3e}  valid={}",
            sys.dim(),
            3 * sys.dim(),
            times[2],
            times[0],
            times[4],
            o.proof().map_or("-".to_string(), |p| format!("{:.3e}", p.margin)),
            sol.margin,
            o.proof().is_some()
        );
        if let ProofOutcome::Failed { reason, .. } = &o {
            println!("      failed: {reason}");
        }
    }
}
