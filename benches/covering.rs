//! Micro-benchmark of the frequency covering (`cargo bench --bench covering`), against the
//! targets of issue 16 for `--criterion frequency` (whole process there; the covering alone
//! here): Fig. 2 whole (`--decompose none`, 11 states) <= 0.1 s, decomposed <= 30 ms; a 10-ship
//! undirected ring pinned at ship 1 (19 states) <= 0.5 s; a 20-ship random geometric graph
//! pinned at 3 ships (39 states) <= 3 s; 50 ships (99 states) <= 60 s; the check within 2x of
//! the search.
//!
//! For each system: the exact margin tau* (the modal method for Fig. 2, otherwise a
//! floating-point frequency sweep below, cross-checked against the Kronecker method on the
//! ring), then the covering at h = 0.999 tau* and 0.9999 tau* (build, check) in the phase chart and, for
//! comparison, in the delay chart (boxes in (omega, tau), the theorem's form), and the build at
//! 1.001 tau*, which must fail. `-- quick` skips the 50-ship fleet and the delay chart.

use std::time::Instant;

use delaycert::covering::{
    build_covering, build_mode_covering, check_covering, check_mode_covering, Chart, Covering,
    CoveringSettings, Family, ModeFamily,
};
use delaycert::model::closed_loop::closed_loop;
use delaycert::model::examples::tao2025_fig2;
use delaycert::model::generators::{random_geometric, Controller, Pinning};
use delaycert::model::{DelaySystem, Fleet, Formulation};
use delaycert::spectral::{delay_margin, fleet_delay_margin, DelayMargin, MarginSettings};
use delaycert::structure::eigen::eig_complex;
use delaycert::structure::{FactorKind, Structure};
use faer::linalg::solvers::Solve;
use faer::Mat;
use num_complex::Complex64 as C64;

fn finite(m: DelayMargin) -> f64 {
    match m {
        DelayMargin::Finite(t) => t,
        other => panic!("margin {other:?}"),
    }
}

/// Count of eigenvalues `mu` of `(j omega I - E)^-1 F` outside the unit circle (a root
/// `j omega` at some delay is `|mu| = 1`, `mu = e^{j omega tau}`), and the one nearest it.
fn outside_count(e: &Mat<f64>, f: &Mat<f64>, w: f64) -> (usize, C64) {
    let n = e.nrows();
    let a = Mat::<C64>::from_fn(n, n, |i, j| {
        C64::new(-e[(i, j)], if i == j { w } else { 0.0 })
    });
    let fc = Mat::<C64>::from_fn(n, n, |i, j| C64::new(f[(i, j)], 0.0));
    let m = a.as_ref().partial_piv_lu().solve(&fc);
    let mu = eig_complex(&m, "pencil").expect("eigenvalues");
    let count = mu.iter().filter(|z| z.norm() > 1.0).count();
    let near = *mu
        .iter()
        .min_by(|a, b| (a.norm() - 1.0).abs().total_cmp(&(b.norm() - 1.0).abs()))
        .expect("nonempty");
    (count, near)
}

/// tau* by a frequency sweep in floating point (a benchmark's reference, not a proof): changes
/// of the count of `|mu| > 1` on a grid of 3000 frequencies in `(0, Omega]`, each refined by
/// bisection; `tau = arg(mu) / omega` with `arg` in `[0, 2 pi)`.
fn sweep_margin(e: &Mat<f64>, f: &Mat<f64>) -> f64 {
    let omega = Family::single(e, f).omega_bound();
    let k = 3000;
    let grid: Vec<f64> = (1..=k).map(|i| omega * i as f64 / k as f64).collect();
    let counts: Vec<usize> = grid.iter().map(|&w| outside_count(e, f, w).0).collect();
    let mut best = f64::INFINITY;
    for i in 1..k {
        if counts[i] == counts[i - 1] {
            continue;
        }
        let (mut lo, mut hi) = (grid[i - 1], grid[i]);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if outside_count(e, f, mid).0 == counts[i - 1] {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let w = 0.5 * (lo + hi);
        let mu = outside_count(e, f, w).1;
        let tau = mu.arg().rem_euclid(2.0 * std::f64::consts::PI) / w;
        best = best.min(tau);
    }
    best
}

fn controller(b: f64) -> Controller {
    Controller {
        eta1: 0.73,
        eta2: 1.02,
        pinning: Pinning::Uniform(b),
    }
}

/// An undirected ring of `n` ships, only ship 1 pinned (b = 0.8).
fn ring(n: usize) -> Fleet {
    let a = Mat::from_fn(n, n, |i, j| f64::from((i + 1) % n == j || (j + 1) % n == i));
    let mut pinning = vec![0.0; n];
    pinning[0] = 0.8;
    Fleet::from_adjacency(a, 0.73, 1.02, pinning).expect("ring")
}

/// A random geometric graph of `n` ships pinned at ships 1, n/2 and n (b = 0.8).
fn geometric(n: usize) -> Fleet {
    let fleet = random_geometric(n, 7, &controller(0.8)).expect("geometric");
    let mut pinning = vec![0.0; n];
    for k in [0, n / 2, n - 1] {
        pinning[k] = 0.8;
    }
    fleet
        .with_gains(None, None, Some(pinning))
        .expect("pinning")
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64())
}

fn verdict(t: f64, target: Option<f64>) -> String {
    match target {
        Some(x) if t <= x => format!("target {x} s: ok"),
        Some(x) => format!("target {x} s: OVER"),
        None => String::new(),
    }
}

fn case(label: &str, sys: &DelaySystem, tau: f64, chart: Chart, target: Option<f64>) {
    let s = CoveringSettings {
        chart,
        ..CoveringSettings::default()
    };
    for ratio in [0.999, 1.0 - 1e-4] {
        let h = ratio * tau;
        let (built, t_build) = timed(|| build_covering(&sys.e, &sys.f, h, &s));
        let c: Covering = match built {
            Ok(c) => c,
            Err(e) => {
                println!("{label:<34} {chart:?}: no covering at {ratio} tau*: {e}");
                continue;
            }
        };
        let (checked, t_check) = timed(|| check_covering(&sys.e, &sys.f, h, &c));
        let checked = checked.expect("the builder's covering checks");
        println!(
            "{label:<34} {:<5} N={:<3} h/tau* {ratio:<6} boxes {:>6} leaves {:>6} (outside \
             {:>4})  build {:>7.3} s  check {:>7.3} s  {:>5.0} bytes  {}",
            format!("{chart:?}"),
            sys.dim(),
            c.nodes.len(),
            c.leaves(),
            checked.outside,
            t_build,
            t_check,
            c.packed().len(),
            verdict(t_build + t_check, target)
        );
    }
    let (above, t_above) = timed(|| build_covering(&sys.e, &sys.f, 1.001 * tau, &s));
    assert!(above.is_err(), "{label}: a covering above the margin");
    println!("{label:<34} {chart:?}: 1.001 tau* fails, as it must, in {t_above:.3} s");
}

/// Fig. 2 decomposed: one covering per block of the modal split (mode disks of radius the
/// eigenvalue's error estimate, the velocity block as a system), each at 0.999 of the fleet's
/// margin.
fn fig2_decomposed(tau: f64) {
    let fleet = tao2025_fig2(vec![0.8; 6]).expect("fig2");
    let st = Structure::of_fleet(&fleet, Formulation::Reduced).expect("split");
    let h = 0.999 * tau;
    let s = CoveringSettings::default();
    let t = Instant::now();
    let (mut boxes, mut leaves, mut blocks) = (0, 0, 0);
    for b in &st.factors {
        match b.kind {
            FactorKind::Mode { mu, b: gain, error } => {
                let m = ModeFamily {
                    eta1: fleet.eta1,
                    eta2: fleet.eta2,
                    b: gain,
                    center: mu,
                    radius: error,
                    real: mu.im == 0.0,
                };
                let c = build_mode_covering(&m, h, &s).expect("mode covering");
                check_mode_covering(&m, h, &c).expect("mode check");
                boxes += c.nodes.len();
                leaves += c.leaves();
            }
            _ => {
                let c = build_covering(&b.system.e, &b.system.f, h, &s).expect("block covering");
                check_covering(&b.system.e, &b.system.f, h, &c).expect("block check");
                boxes += c.nodes.len();
                leaves += c.leaves();
            }
        }
        blocks += 1;
    }
    let el = t.elapsed().as_secs_f64();
    println!(
        "{:<34} {blocks} blocks, {boxes} boxes ({leaves} leaves) in all, build + check {el:.4} s  {}",
        "fig2 decomposed (every block)",
        verdict(el, Some(0.03))
    );
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let charts: &[Chart] = if quick {
        &[Chart::Phase]
    } else {
        &[Chart::Phase, Chart::Delay]
    };
    let st = MarginSettings::default();

    let fleet = tao2025_fig2(vec![0.8; 6]).expect("fig2");
    let sys = closed_loop(&fleet, Formulation::Reduced);
    let tau = finite(
        fleet_delay_margin(&fleet, &sys, &st)
            .expect("margin")
            .delay_margin,
    );
    println!("fig2: tau* = {tau:.10} (modal)");
    for &chart in charts {
        case("fig2 whole (--decompose none)", &sys, tau, chart, Some(0.1));
    }
    fig2_decomposed(tau);

    let fleet = ring(10);
    let sys = closed_loop(&fleet, Formulation::Reduced);
    let (tau, t_sweep) = timed(|| sweep_margin(&sys.e, &sys.f));
    let kron = finite(delay_margin(&sys, &st).expect("kronecker").delay_margin);
    println!(
        "ring10: tau* = {tau:.10} (sweep, {t_sweep:.2} s), Kronecker {kron:.10}, rel. diff {:.1e}",
        (tau - kron).abs() / kron
    );
    for &chart in charts {
        case("ring 10, pinned at ship 1", &sys, kron, chart, Some(0.5));
    }

    let mut sizes = vec![(20, Some(3.0))];
    if !quick {
        sizes.push((50, Some(60.0)));
    }
    for (n, target) in sizes {
        let fleet = geometric(n);
        let sys = closed_loop(&fleet, Formulation::Reduced);
        let (tau, t_sweep) = timed(|| sweep_margin(&sys.e, &sys.f));
        println!("geometric {n}: tau* = {tau:.10} (sweep, {t_sweep:.2} s)");
        for &chart in &charts[..1] {
            case(
                &format!("geometric {n}, pinned at 3 ships"),
                &sys,
                tau,
                chart,
                target,
            );
        }
    }
}
