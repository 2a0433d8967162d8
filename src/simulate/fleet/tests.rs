//! Tests of the fleet simulation against independent truth: the exact delay margin of each
//! mode in closed form (docs/math.md sections 5 and 7), the ship model's equality with the double
//! integrator (docs/math.md section 8), and the properties of the delay profiles.

use super::super::settings::Spacing;
use super::super::verdict::Verdict;
use super::*;
use crate::model::scenario::delay_profile::DelayProfileSpec;
use crate::model::scenario::reference::Reference;
use crate::model::scenario::InitialState;
use faer::Mat;

fn fleet(adj: &[Vec<f64>], b: f64) -> Fleet {
    let n = adj.len();
    let a = Mat::from_fn(n, n, |i, j| adj[i][j]);
    Fleet::from_adjacency(a, 0.73, 1.02, vec![b; n]).expect("valid test fleet")
}

fn undirected(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<f64>> {
    let mut a = vec![vec![0.0; n]; n];
    for &(i, j) in edges {
        a[i][j] = 1.0;
        a[j][i] = 1.0;
    }
    a
}

/// Exact delay margin of `s^2 + c s + k e^{-s tau}` (c, k > 0), docs/math.md sections 5 and 7:
/// `omega^2 = (sqrt(c^4 + 4 k^2) - c^2) / 2`, `tau* = arctan(c / omega) / omega`.
fn mode_margin(c: f64, k: f64) -> f64 {
    let w = ((c.powi(4) + 4.0 * k * k).sqrt() - c * c).sqrt() / std::f64::consts::SQRT_2;
    (c / w).atan() / w
}

/// tau* of a fleet with `B = b I` and real Laplacian eigenvalues `mu` (modal factorisation).
fn fleet_margin(mu: &[f64], eta1: f64, eta2: f64, b: f64) -> f64 {
    mu.iter()
        .filter(|&&m| m > 1e-12)
        .map(|&m| mode_margin(eta2 * (m + b), eta1 * m))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn mode_margin_matches_the_root_on_the_imaginary_axis() {
    // At tau*, s = j omega solves s^2 + c s + k e^{-s tau} = 0.
    let (c, k) = (1.02 * 2.8, 0.73 * 2.0);
    let tau = mode_margin(c, k);
    let w = ((c.powi(4) + 4.0 * k * k).sqrt() - c * c).sqrt() / std::f64::consts::SQRT_2;
    let s = num_complex::Complex64::new(0.0, w);
    let r = s * s + c * s + k * (-s * tau).exp();
    assert!(r.norm() < 1e-12, "{r}");
}

#[test]
fn converges_below_and_diverges_above_the_exact_margin_on_six_topologies() {
    use std::f64::consts::PI;
    let (eta1, eta2, b) = (0.73, 1.02, 0.8);
    let ring6: Vec<(usize, usize)> = (0..6).map(|i| (i, (i + 1) % 6)).collect();
    let mut chain = vec![vec![0.0; 4]; 4];
    for i in 1..4 {
        chain[i][i - 1] = 1.0; // each ship receives from the one ahead
    }
    // (name, adjacency, Laplacian eigenvalues)
    type Case = (&'static str, Vec<Vec<f64>>, Vec<f64>);
    let cases: Vec<Case> = vec![
        (
            "ring-6",
            undirected(6, &ring6),
            (0..6)
                .map(|k| 2.0 - 2.0 * (2.0 * PI * k as f64 / 6.0).cos())
                .collect(),
        ),
        (
            "complete-4",
            undirected(4, &[(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]),
            vec![0.0, 4.0, 4.0, 4.0],
        ),
        (
            "star-5",
            undirected(5, &[(0, 1), (0, 2), (0, 3), (0, 4)]),
            vec![0.0, 1.0, 1.0, 1.0, 5.0],
        ),
        (
            "path-4",
            undirected(4, &[(0, 1), (1, 2), (2, 3)]),
            (0..4)
                .map(|k| 2.0 - 2.0 * (PI * k as f64 / 4.0).cos())
                .collect(),
        ),
        (
            "diamond-4",
            undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]),
            vec![0.0, 2.0, 2.0, 4.0],
        ),
        ("directed-chain-4", chain, vec![0.0, 1.0, 1.0, 1.0]),
    ];
    for (name, adj, mu) in cases {
        let f = fleet(&adj, b);
        let tau_star = fleet_margin(&mu, eta1, eta2, b);
        let sc = Scenario {
            duration: 800.0,
            ..Default::default()
        };
        for (factor, expect) in [(0.95, true), (1.05, false)] {
            let s = SimSettings {
                delay: factor * tau_star,
                ..Default::default()
            };
            let o = simulate_fleet(&f, &sc, &s).unwrap();
            eprintln!("{name}: tau* = {tau_star:.6}, at {factor} tau*: rate {:.5} +- {:.1e}, final error {:.3e}", o.decay_rate, o.rate_stderr, o.final_error);
            assert_eq!(
                o.converged,
                expect,
                "{name} at {factor} tau* = {}: {o:?}",
                factor * tau_star
            );
            assert_eq!(o.decay_rate < 0.0, expect, "{name}: rate {}", o.decay_rate);
        }
    }
}

#[test]
fn ship_model_matches_linear_model_when_no_limit_binds() {
    let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
    let f = Fleet {
        offsets: Some(vec![[0.0, 10.0], [10.0, 0.0], [0.0, -10.0], [-10.0, 0.0]]),
        ..f
    };
    let init = [
        ([36.0, -5.0], 1.6, 0.59),
        ([20.0, 8.0], 1.8, 0.38),
        ([7.0, -2.0], 2.0, 1.02),
        ([23.0, -8.0], 1.7, 0.89),
    ];
    let sc = Scenario {
        initial: Some(
            init.iter()
                .map(|&(p, v, h)| InitialState {
                    position: p,
                    speed: v,
                    heading: h,
                })
                .collect(),
        ),
        reference: Reference {
            speed: 1.5,
            heading: 0.785,
            ..Default::default()
        },
        duration: 100.0,
        ..Default::default()
    };
    // The two models integrate different states ((v, psi) against (vx, vy)), so they agree
    // to the integration error: O(h^4), i.e. the gap shrinks about 16 times per halving.
    let gap = |h: f64| {
        let mut s = SimSettings {
            delay: 0.8,
            record: true,
            step: Some(h),
            ..Default::default()
        };
        let lin = simulate_fleet(&f, &sc, &s).unwrap();
        s.model = Some(ModelKind::Ship);
        let shp = simulate_fleet(&f, &sc, &s).unwrap();
        assert!(
            shp.min_speed > 0.3,
            "speed came near zero: {}",
            shp.min_speed
        );
        let (a, b) = (lin.series.unwrap(), shp.series.unwrap());
        let mut worst = 0.0f64;
        for i in 0..4 {
            for (p, q) in a.pos[i].iter().zip(&b.pos[i]) {
                worst = worst.max((p[0] - q[0]).hypot(p[1] - q[1]));
            }
        }
        worst
    };
    let gaps = [gap(0.05), gap(0.025), gap(0.0125)];
    eprintln!("ship vs linear: largest position difference over 100 s for h = 0.05, 0.025, 0.0125: {gaps:?} m");
    assert!(
        gaps[0] / gaps[1] > 10.0 && gaps[1] / gaps[2] > 10.0,
        "gap does not shrink at order 4: {gaps:?}"
    );
    assert!(
        gaps[2] < 5e-5,
        "ship and linear differ by {} m at h = 0.0125",
        gaps[2]
    );
}

#[test]
fn ship_limits_change_the_run() {
    // A turn-rate limit binds during the initial manoeuvre: the ship model departs from the
    // linear one but still converges (the limit only slows the transient).
    let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
    let mut sc = Scenario {
        duration: 300.0,
        ..Default::default()
    };
    let s = SimSettings {
        delay: 0.5,
        model: Some(ModelKind::Ship),
        ..Default::default()
    };
    let free = simulate_fleet(&f, &sc, &s).unwrap();
    sc.ship.turn_rate_max = Some(0.1);
    sc.ship.speed_max = Some(3.0);
    let limited = simulate_fleet(&f, &sc, &s).unwrap();
    assert!(free.converged && limited.converged, "{free:?}\n{limited:?}");
    assert!(limited.max_error > free.max_error || limited.settling_time > free.settling_time);
}

#[test]
fn same_seed_gives_the_same_random_delay_run() {
    let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
    let sc = Scenario {
        duration: 60.0,
        ..Default::default()
    };
    for spec in [
        "uniform:0.7:1.2:1",
        "per-link:0.2:1.0:0.5",
        "per-link:0.2:1.0",
        "loss:0.3:0.1",
    ] {
        let s = SimSettings {
            delay: 0.5,
            profile: Some(spec.parse().unwrap()),
            seed: Some(7),
            record: true,
            ..Default::default()
        };
        let a = simulate_fleet(&f, &sc, &s).unwrap();
        let b = simulate_fleet(&f, &sc, &s).unwrap();
        assert_eq!(a, b, "{spec}: two runs with seed 7 differ");
        let c = simulate_fleet(
            &f,
            &sc,
            &SimSettings {
                seed: Some(8),
                ..s.clone()
            },
        )
        .unwrap();
        assert_ne!(
            a.series.unwrap().pos,
            c.series.unwrap().pos,
            "{spec}: seeds 7 and 8 gave the same run"
        );
    }
}

#[test]
fn time_varying_delays_within_the_margin_converge() {
    // Diamond: tau* = 2.45 s (constant delay). Every profile below stays under 1.2 s.
    let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
    let sc = Scenario {
        duration: 200.0,
        ..Default::default()
    };
    for spec in [
        "uniform:0.7:1.2:1",
        "sine:0.9:0.3:15",
        "per-link:0.3:1.2:2",
        "loss:0.2:0.1",
    ] {
        let s = SimSettings {
            delay: 0.8,
            profile: Some(spec.parse().unwrap()),
            ..Default::default()
        };
        let o = simulate_fleet(&f, &sc, &s).unwrap();
        assert!(o.converged && o.final_error < 1e-3, "{spec}: {o:?}");
    }
}

#[test]
fn inconsistent_spacing_settles_with_a_residual() {
    // The printed Case I K^x (docs/math.md section 9): not antisymmetric, so eq. 47 cannot reach
    // zero error; the run settles (velocities agree) with a permanent error.
    let kx = vec![
        vec![0.0, 75.0, 0.0, 75.0],
        vec![-75.0, 0.0, 0.0, -75.0],
        vec![-75.0, 0.0, 0.0, -75.0],
        vec![0.0, 75.0, 75.0, 0.0],
    ];
    let ky = vec![
        vec![0.0, 0.0, 59.0, 59.0],
        vec![0.0, 0.0, 59.0, 59.0],
        vec![-59.0, -59.0, 0.0, 0.0],
        vec![-59.0, -59.0, 0.0, 0.0],
    ];
    let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
    let sp = Spacing { x: kx, y: ky };
    let sc = Scenario {
        duration: 200.0,
        ..Default::default()
    };
    let o = simulate_fleet(
        &f,
        &sc,
        &SimSettings {
            delay: 0.2,
            spacing: Some(sp),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(o.converged, "{o:?}");
    assert!(o.final_error > 1.0 && o.convergence_time.is_none(), "{o:?}");
    assert!(o.velocity_disagreement < 1e-6);
}

#[test]
fn consistent_spacing_gives_its_offsets() {
    let o = [[1.0, 2.0], [-3.0, 0.5], [2.0, -2.5]];
    let k = |a: usize| {
        (0..3)
            .map(|i| (0..3).map(|j| o[i][a] - o[j][a]).collect())
            .collect()
    };
    let sp = Spacing { x: k(0), y: k(1) };
    for (p, q) in sp.offsets().iter().zip(&o) {
        assert!((p[0] - q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12);
    }
}

/// A directed chain of `n` ships (ship i + 1 receives from ship i), every ship pinned with `b`.
fn chain(n: usize, eta1: f64, eta2: f64, b: f64) -> Fleet {
    let mut a = Mat::<f64>::zeros(n, n);
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    let f = Fleet::from_adjacency(a, eta1, eta2, vec![b; n]).expect("valid chain");
    Fleet {
        offsets: Some((0..n).map(|i| [-10.0 * i as f64, 0.0]).collect()),
        ..f
    }
}

#[test]
fn jordan_chain_verdict_does_not_change_with_the_duration() {
    // Math.md section 5a: chain of 4, b = 0.7, eta = (0.8, 1.1), delay 0.95 tau* = 3.074 s is
    // stable, but its error first grows 13.9 m -> 263 m (t^2 e^{sigma t}, a triple root). The
    // old envelope fit read such runs as "not converged" or "CONVERGED 13.9 m -> 21.5 m"
    // depending on the window.
    let f = chain(4, 0.8, 1.1, 0.7);
    let tau_star = mode_margin(1.1 * 1.7, 0.8);
    for &d in &[100.0, 200.0, 400.0, 800.0, 1200.0] {
        let o = simulate_fleet(
            &f,
            &Scenario::default(),
            &SimSettings {
                delay: 0.95 * tau_star,
                duration: Some(d),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(o.verdict, Verdict::Decaying, "{d} s: {}", o.reason);
        assert!(o.converged && o.convergence_time.is_none());
        let r = o.rightmost_root.unwrap();
        assert_eq!(r.multiplicity, 3);
        let above = simulate_fleet(
            &f,
            &Scenario::default(),
            &SimSettings {
                delay: 1.05 * tau_star,
                duration: Some(d),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(above.verdict, Verdict::Diverging, "{d} s: {}", above.reason);
    }
    // The default horizon runs until the slowest mode has brought the error below 0.1 m.
    let o = simulate_fleet(
        &f,
        &Scenario::default(),
        &SimSettings {
            delay: 0.95 * tau_star,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(o.verdict, Verdict::Converged, "{}", o.reason);
    assert!(o.max_error > 200.0 && o.final_error < 0.1, "{o:?}");
    eprintln!(
        "chain of 4 at 0.95 tau*: {} m -> max {} m -> {} m, below 0.1 m from {:?} s (run {} s)",
        o.initial_error, o.max_error, o.final_error, o.convergence_time, o.duration
    );
}

#[test]
fn chains_of_other_lengths_at_the_same_ratio_read_stable() {
    // Regression (docs/math.md section 5a): a shorter or longer chain at 0.95 tau* read "not
    // converged" although it is stable.
    let tau_star = mode_margin(1.1 * 1.7, 0.8);
    for n in [3, 5, 6] {
        let o = simulate_fleet(
            &chain(n, 0.8, 1.1, 0.7),
            &Scenario::default(),
            &SimSettings {
                delay: 0.95 * tau_star,
                duration: Some(200.0),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            o.verdict.converges(),
            "chain of {n}: {:?} {}",
            o.verdict,
            o.reason
        );
        assert_eq!(o.rightmost_root.unwrap().multiplicity, n - 1);
    }
}

#[test]
fn converged_is_only_said_below_the_threshold() {
    // Regression: "CONVERGED: 14.98 m -> 12.56 m" next to "convergence time: never". A slow
    // decay that is still above the threshold at the end is "decaying".
    let f = fleet(
        &undirected(6, &[(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 0)]),
        0.8,
    );
    let tau_star = fleet_margin(
        &(0..6)
            .map(|k| 2.0 - 2.0 * (2.0 * std::f64::consts::PI * k as f64 / 6.0).cos())
            .collect::<Vec<_>>(),
        0.73,
        1.02,
        0.8,
    );
    for d in [60.0, 100.0, 200.0] {
        let o = simulate_fleet(
            &f,
            &Scenario::default(),
            &SimSettings {
                delay: 0.98 * tau_star,
                duration: Some(d),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(
            o.verdict == Verdict::Converged,
            o.convergence_time.is_some(),
            "{d} s: {:?} with convergence time {:?}",
            o.verdict,
            o.convergence_time
        );
        assert!(o.converged, "{o:?}");
    }
}

#[test]
fn step_five_with_a_half_second_delay_integrates_at_most_the_delay() {
    // Regression: `--step 5` with a 0.5 s delay integrated with a 0.625 s step (h / 8 was
    // allowed when the delay was shorter), although the step never exceeds the shortest delay.
    let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
    for (delay, profile, shortest) in [
        (0.5, None, 0.5),
        (0.5, Some("per-link:0.3:1.0"), 0.3),
        (0.0, Some("uniform:0.2:1.2:1"), 0.2),
    ] {
        let o = simulate_fleet(
            &f,
            &Scenario::default(),
            &SimSettings {
                delay,
                step: Some(5.0),
                profile: profile.map(|p| p.parse().unwrap()),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            o.step <= shortest,
            "{profile:?}: step {} > {shortest}",
            o.step
        );
        assert!(o.converged, "{profile:?}: {}", o.reason);
    }
}

#[test]
fn stiff_gains_take_their_step_from_the_fastest_time_scale() {
    // Regression (simulate-stiff-gains-fixed-step): eta = 100 with the 0.05 s default step
    // blew up to 1.3e14 m and read NOT CONVERGED; the fleet is stable (tau* = 2.3529 s for its
    // mode mu = 2: s^2 + 100 (2 + 1) s + 200 e^{-s tau}).
    let a = Mat::from_fn(2, 2, |i, j| if i == j { 0.0 } else { 1.0 });
    let f = Fleet::from_adjacency(a, 100.0, 100.0, vec![1.0; 2]).unwrap();
    let tau_star = mode_margin(300.0, 200.0);
    assert!((tau_star - 2.3529).abs() < 1e-3, "{tau_star}");
    let o = simulate_fleet(
        &f,
        &Scenario::default(),
        &SimSettings {
            delay: 1.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(o.verdict, Verdict::Converged, "{}", o.reason);
    assert!(o.step <= 1.0 / 300.0, "step {}", o.step);
}

#[test]
fn integrator_failure_reads_inconclusive() {
    // The same stiff fleet forced to the 0.05 s step: RK4 leaves its stability interval. That
    // is no verdict on the fleet: against the stable rightmost root (linear model) and by the
    // half-step confirmation (ship model) the run is inconclusive, not "diverging".
    let a = Mat::from_fn(2, 2, |i, j| if i == j { 0.0 } else { 1.0 });
    let f = Fleet::from_adjacency(a, 100.0, 100.0, vec![1.0; 2]).unwrap();
    let sc = Scenario {
        duration: 20.0,
        duration_given: true,
        ..Default::default()
    };
    for model in [ModelKind::Linear, ModelKind::Ship] {
        let s = SimSettings {
            delay: 1.0,
            model: Some(model),
            ..Default::default()
        };
        let o = simulate_with_step(&f, &sc, &s, 0.05).unwrap();
        assert_eq!(o.verdict, Verdict::Inconclusive, "{model:?}: {}", o.reason);
        assert!(!o.converged);
        // At its own step the same run converges.
        let o = simulate_fleet(&f, &sc, &s).unwrap();
        assert!(o.verdict.converges(), "{model:?}: {}", o.reason);
    }
}

#[test]
fn settings_built_in_code_are_checked_not_run() {
    // A profile or scenario built in code skips the parser's checks; the run must refuse it
    // (a negative fixed delay read the future, a NaN sawtooth ran on NaN delays, five initial
    // states for four ships wrote past the state vector).
    let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
    let bad_profiles = [
        DelayProfileSpec::Uniform {
            low: 0.5,
            high: 1.0,
            period: 0.0,
        },
        DelayProfileSpec::Sawtooth {
            height: f64::NAN,
            period: 1.0,
        },
        DelayProfileSpec::Fixed(-1.0),
    ];
    for p in bad_profiles {
        let s = SimSettings {
            delay: 0.5,
            profile: Some(p.clone()),
            ..Default::default()
        };
        let e = simulate_fleet(&f, &Scenario::default(), &s).unwrap_err();
        assert!(e.to_string().starts_with("--delay-profile: "), "{p}: {e}");
    }
    let sc = Scenario {
        initial: Some(vec![
            InitialState {
                position: [0.0, 0.0],
                speed: 1.0,
                heading: 0.0
            };
            5
        ]),
        ..Default::default()
    };
    let e = simulate_fleet(
        &f,
        &sc,
        &SimSettings {
            delay: 0.5,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("scenario.initial"), "{e}");
}
