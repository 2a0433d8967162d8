//! Benchmark of the exact delay margin (`cargo bench --bench margin`): 6, 12 and 50 ships with
//! uniform pinning (modal path), the same fleets with per-ship pinning (general Kronecker path,
//! while its `2 N^2` eigenproblem is affordable), and 1,000 ships on the modal path.
//! Targets (issue 5): 6 ships < 5 ms, 12 ships < 50 ms, 50 ships < 2 s, 1,000 ships (modal) < 1 s.
//! Prints one line per case: median and minimum wall time over the repetitions.

use std::time::{Duration, Instant};

use delaycert::model::closed_loop::closed_loop;
use delaycert::model::{Fleet, Formulation};
use delaycert::spectral::{delay_margin, fleet_delay_margin, DelayMargin, MarginSettings};
use faer::Mat;

/// A connected undirected graph: a ring plus chords `i -> i + 3` (deterministic).
fn graph(n: usize, directed: bool) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| {
        let fwd = (i + 1) % n == j || (n > 6 && (i + 3) % n == j);
        let back = (j + 1) % n == i || (n > 6 && (j + 3) % n == i);
        if fwd || (!directed && back) {
            1.0
        } else {
            0.0
        }
    })
}

fn time<F: FnMut() -> DelayMargin>(reps: usize, mut f: F) -> (Duration, Duration, DelayMargin) {
    let mut t = Vec::new();
    let mut last = DelayMargin::Unstable;
    for _ in 0..reps {
        let s = Instant::now();
        last = f();
        t.push(s.elapsed());
    }
    t.sort();
    (t[t.len() / 2], t[0], last)
}

fn show(label: &str, target_ms: f64, (med, min, m): (Duration, Duration, DelayMargin)) {
    let ms = med.as_secs_f64() * 1e3;
    let verdict = if ms <= target_ms { "ok" } else { "OVER TARGET" };
    println!(
        "{label:<52} median {ms:>10.3} ms  min {:>10.3} ms  target {target_ms:>6.0} ms  {verdict}  margin {m:?}",
        min.as_secs_f64() * 1e3
    );
}

fn main() {
    let st = MarginSettings::default();
    for (n, target, reps) in [(6usize, 5.0, 20usize), (12, 50.0, 10), (50, 2000.0, 5)] {
        for directed in [false, true] {
            let kind = if directed { "directed" } else { "undirected" };
            let uniform = Fleet::from_adjacency(graph(n, directed), 0.73, 1.02, vec![0.8; n])
                .expect("valid fleet");
            let sys = closed_loop(&uniform, Formulation::Reduced);
            show(
                &format!("{n} ships, {kind}, B = 0.8 I (modal)"),
                target,
                time(reps, || {
                    fleet_delay_margin(&uniform, &sys, &st)
                        .expect("margin")
                        .delay_margin
                }),
            );
            let pin: Vec<f64> = (0..n).map(|i| 0.5 + 0.1 * (i % 5) as f64).collect();
            let per_ship =
                Fleet::from_adjacency(graph(n, directed), 0.73, 1.02, pin).expect("valid fleet");
            let sys = closed_loop(&per_ship, Formulation::Reduced);
            let label = format!(
                "{n} ships, {kind}, per-ship pinning (kronecker, N={})",
                sys.dim()
            );
            if sys.dim() <= st.max_kronecker_dim {
                let r = if n >= 12 { 2 } else { reps };
                show(
                    &label,
                    target,
                    time(r, || delay_margin(&sys, &st).expect("margin").delay_margin),
                );
            } else {
                println!(
                    "{label:<52} not run: 2 N^2 = {} exceeds the general method's limit (N <= {})",
                    2 * sys.dim() * sys.dim(),
                    st.max_kronecker_dim
                );
            }
        }
    }
    for directed in [false, true] {
        let n = 1000;
        let kind = if directed { "directed" } else { "undirected" };
        let fleet = Fleet::from_adjacency(graph(n, directed), 0.73, 1.02, vec![0.8; n])
            .expect("valid fleet");
        let sys = closed_loop(&fleet, Formulation::Reduced);
        show(
            &format!("{n} ships, {kind}, B = 0.8 I (modal)"),
            1000.0,
            time(3, || {
                fleet_delay_margin(&fleet, &sys, &st)
                    .expect("margin")
                    .delay_margin
            }),
        );
    }
}
