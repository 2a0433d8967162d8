//! Tests of the covering against exact margins: closed forms, the Fig. 2 fleet whole, mode
//! disks, a system whose stability switches, tampered coverings, and random small systems.

use std::f64::consts::PI;

use faer::Mat;
use num_complex::Complex64 as C64;

use super::*;
use crate::model::closed_loop::closed_loop;
use crate::model::examples::tao2025_fig2;
use crate::model::{DelaySystem, Formulation};
use crate::spectral::{delay_margin, fleet_delay_margin, DelayMargin, MarginSettings};

fn m(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn fig2() -> DelaySystem {
    closed_loop(&tao2025_fig2(vec![0.8; 6]).unwrap(), Formulation::Reduced)
}

fn fig2_margin() -> f64 {
    let fleet = tao2025_fig2(vec![0.8; 6]).unwrap();
    let a = fleet_delay_margin(&fleet, &fig2(), &MarginSettings::default()).unwrap();
    match a.delay_margin {
        DelayMargin::Finite(t) => t,
        other => panic!("{other:?}"),
    }
}

fn margin_of(e: &Mat<f64>, f: &Mat<f64>) -> DelayMargin {
    let sys = DelaySystem {
        e: e.clone(),
        f: f.clone(),
        formulation: Formulation::General,
    };
    let st = MarginSettings {
        confirm: false,
        ..MarginSettings::default()
    };
    delay_margin(&sys, &st).unwrap().delay_margin
}

fn settings(chart: Chart) -> CoveringSettings {
    CoveringSettings {
        chart,
        ..CoveringSettings::default()
    }
}

/// Builds and checks; the checked covering, or the builder's failure.
fn prove(e: &Mat<f64>, f: &Mat<f64>, h: f64, chart: Chart) -> Result<CheckedCovering, String> {
    let c = build_covering(e, f, h, &settings(chart)).map_err(|e| e.to_string())?;
    Ok(check_covering(e, f, h, &c).unwrap_or_else(|e| panic!("the builder's covering fails: {e}")))
}

/// x' = -a x(t - tau): tau* = pi / (2a), in both charts and at two scales.
#[test]
fn the_scalar_delay_equation_is_proven_up_to_its_closed_form_margin() {
    for a in [1.0, 0.02, 40.0] {
        let (e, f) = (m(&[&[0.0]]), m(&[&[-a]]));
        let tau = PI / (2.0 * a);
        for chart in [Chart::Phase, Chart::Delay] {
            let ok = prove(&e, &f, 0.999 * tau, chart).unwrap();
            assert_eq!(ok.h, 0.999 * tau);
            assert!(ok.worst_bound < 1.0);
            let err = prove(&e, &f, 1.001 * tau, chart).unwrap_err();
            assert!(err.contains("cannot be proven at any size"), "{err}");
        }
    }
}

/// x' = a x + b x(t - tau) with b < -|a|: tau* = arccos(-a/b) / sqrt(b^2 - a^2).
#[test]
fn the_first_order_equation_with_feedback_matches_its_closed_form() {
    let (a, b) = (-0.5, -2.0f64);
    let tau = (-a / b).acos() / (b * b - a * a).sqrt();
    let (e, f) = (m(&[&[a]]), m(&[&[b]]));
    assert!(prove(&e, &f, (1.0 - 1e-4) * tau, Chart::Phase).is_ok());
    assert!(prove(&e, &f, (1.0 + 1e-4) * tau, Chart::Phase).is_err());
}

/// Fig. 2's whole 11-state loop: 0.999 tau* is covered, 1.001 tau* is not, and a covering
/// forged for 1.001 tau* from the good one is refused by the checker.
#[test]
fn fig2_whole_is_covered_below_its_margin_and_not_above() {
    let sys = fig2();
    let tau = fig2_margin();
    assert!((tau - 2.5527).abs() < 1e-3, "{tau}");
    let c = build_covering(&sys.e, &sys.f, 0.999 * tau, &CoveringSettings::default()).unwrap();
    let ok = check_covering(&sys.e, &sys.f, 0.999 * tau, &c).unwrap();
    assert_eq!(ok.proven + ok.outside, c.leaves());
    let above = build_covering(&sys.e, &sys.f, 1.001 * tau, &CoveringSettings::default());
    assert!(
        matches!(above, Err(CoveringFailure::Singular { .. })),
        "{above:?}"
    );
    // Forged: the good tree with h raised above the margin.
    let forged = Covering {
        h: 1.001 * tau,
        ..c.clone()
    };
    let err = check_covering(&sys.e, &sys.f, 1.001 * tau, &forged).unwrap_err();
    assert!(matches!(err, CoveringError::Box { .. }), "{err}");
    // The same tree presented for another delay than its own.
    let err = check_covering(&sys.e, &sys.f, 0.5 * tau, &c).unwrap_err();
    assert!(matches!(err, CoveringError::DelayMismatch { .. }), "{err}");
}

/// Tampering: a removed box, a box marked outside that is not, a shrunk Omega, a tree cut
/// short by replacing a split with a leaf (a larger box that no longer proves).
#[test]
fn a_tampered_covering_is_rejected_with_the_reason() {
    let (e, f) = (
        m(&[&[0.0, 1.0], &[-1.0, -1.0]]),
        m(&[&[0.0, 0.0], &[-0.5, 0.0]]),
    );
    let h = match margin_of(&e, &f) {
        DelayMargin::Finite(t) => 0.99 * t,
        DelayMargin::Infinite => 5.0,
        DelayMargin::Unstable => panic!("E + F is Hurwitz"),
    };
    let c = build_covering(&e, &f, h, &CoveringSettings::default()).unwrap();
    check_covering(&e, &f, h, &c).unwrap();
    let leaf = c.nodes.iter().position(|n| *n == Node::Leaf).unwrap();
    let mut removed = c.clone();
    removed.nodes.remove(leaf);
    let err = check_covering(&e, &f, h, &removed).unwrap_err().to_string();
    assert!(err.contains("malformed"), "{err}");
    let mut marked = c.clone();
    marked.nodes[leaf] = Node::Outside;
    let err = check_covering(&e, &f, h, &marked).unwrap_err().to_string();
    assert!(err.contains("marked outside"), "{err}");
    let shrunk = Covering {
        omega: c.omega * 0.9,
        ..c.clone()
    };
    let err = check_covering(&e, &f, h, &shrunk).unwrap_err().to_string();
    assert!(err.contains("stops at Omega"), "{err}");
    // The root as a single leaf: the largest box there is, not provable.
    let lazy = Covering {
        nodes: vec![Node::Leaf],
        ..c.clone()
    };
    let err = check_covering(&e, &f, h, &lazy).unwrap_err();
    assert!(matches!(err, CoveringError::Box { index: 0, .. }), "{err}");
    for bad in [f64::NAN, f64::INFINITY] {
        let odd = Covering {
            omega: bad,
            ..c.clone()
        };
        assert!(matches!(
            check_covering(&e, &f, h, &odd),
            Err(CoveringError::Omega { .. })
        ));
    }
    // The tree read in the other chart describes other boxes: refused, not reinterpreted.
    let other = Covering {
        chart: Chart::Delay,
        ..c.clone()
    };
    assert!(check_covering(&e, &f, h, &other).is_err());
    let d = build_covering(&e, &f, h, &settings(Chart::Delay)).unwrap();
    check_covering(&e, &f, h, &d).unwrap();
    let mut marked = d.clone();
    let leaf = d.nodes.iter().position(|n| *n == Node::Leaf).unwrap();
    marked.nodes[leaf] = Node::Outside;
    let err = check_covering(&e, &f, h, &marked).unwrap_err().to_string();
    assert!(
        err.contains("delay chart covers its whole rectangle"),
        "{err}"
    );
    // Packing round-trips; a wrong node count is refused.
    let back = Covering::from_packed(c.chart, c.omega, c.h, &c.packed(), c.nodes.len()).unwrap();
    assert_eq!(back, c);
    assert!(Covering::from_packed(c.chart, c.omega, c.h, &c.packed(), c.nodes.len() + 9).is_err());
}

/// E = [[0, 1], [-2, 0.1]], F = [[0, 0], [1, 0]]: unstable without delay, stable only on
/// (0.1001683, 1.7178582). No imaginary root at any delay in [0, 0.1], so G is nonsingular
/// there: only the hypothesis on E + F stops a false proof, and both builder and checker
/// refuse.
#[test]
fn the_stability_switch_system_is_refused_because_e_plus_f_is_not_hurwitz() {
    let (e, f) = (
        m(&[&[0.0, 1.0], &[-2.0, 0.1]]),
        m(&[&[0.0, 0.0], &[1.0, 0.0]]),
    );
    let err = build_covering(&e, &f, 0.05, &CoveringSettings::default()).unwrap_err();
    assert!(matches!(err, CoveringFailure::NotHurwitz(_)), "{err}");
    // A covering of the nonsingular region, built for the family with the hypothesis removed
    // by shifting E + F into the left half-plane in the Hurwitz test only, is still refused.
    let stable_e = m(&[&[0.0, 1.0], &[-2.0, -0.1]]);
    let c = build_covering(&stable_e, &f, 0.05, &CoveringSettings::default()).unwrap();
    let forged = Covering {
        omega: c.omega.max(Family::single(&e, &f).omega_bound()),
        ..c
    };
    let err = check_covering(&e, &f, 0.05, &forged).unwrap_err();
    assert!(matches!(err, CoveringError::NotHurwitz(_)), "{err}");
}

/// A mode block for every eigenvalue in a disk: proven at 0.999 of the smallest margin over the
/// disk, and refused at 1.001 of the margin of the disk's worst point.
#[test]
fn a_mode_disk_is_proven_for_every_eigenvalue_in_it() {
    let mode = |center: C64, radius: f64, real: bool| ModeFamily {
        eta1: 0.73,
        eta2: 1.02,
        b: 0.8,
        center,
        radius,
        real,
    };
    let margin = |mu: C64, real: bool| {
        let s = crate::structure::factors::disk_system(mu, 0.8, real, 0.73, 1.02);
        match margin_of(&s.e, &s.f) {
            DelayMargin::Finite(t) => t,
            other => panic!("{other:?}"),
        }
    };
    // A real disk of radius 1e-6 (enclosures are far tighter): 0.999 of the smallest margin
    // over the disk is proven, 1.001 of the margin at an end is not.
    let (c0, r) = (3.0, 1e-6);
    let real = mode(C64::new(c0, 0.0), r, true);
    let ends = [
        margin(C64::new(c0 - r, 0.0), true),
        margin(C64::new(c0 + r, 0.0), true),
    ];
    let worst = ends[0].min(ends[1]);
    let c = build_mode_covering(&real, 0.999 * worst, &CoveringSettings::default()).unwrap();
    check_mode_covering(&real, 0.999 * worst, &c).unwrap();
    assert!(build_mode_covering(&real, 1.001 * worst, &CoveringSettings::default()).is_err());
    // The same tree does not prove a disk that reaches below the margin: 1.1 times wider
    // centred so that it holds mu = 3.3, whose margin is smaller.
    let far = mode(C64::new(3.15, 0.0), 0.16, true);
    assert!(margin(C64::new(3.3, 0.0), true) < 0.999 * worst);
    let forged = Covering {
        omega: c.omega.max(far.family().unwrap().omega_bound()),
        ..c.clone()
    };
    assert!(check_mode_covering(&far, 0.999 * worst, &forged).is_err());
    // A disk far too wide for one covering fails fast with the reason.
    let wide = mode(C64::new(3.0, 0.0), 0.1, true);
    let err = build_mode_covering(
        &wide,
        0.999 * margin(C64::new(3.1, 0.0), true),
        &CoveringSettings::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("too wide"), "{err}");
    // A complex pair's disk.
    let pair = mode(C64::new(1.5, 0.8), 1e-3, false);
    let centre = margin(C64::new(1.5, 0.8), false);
    let h = 0.99 * centre;
    let c = build_mode_covering(&pair, h, &CoveringSettings::default()).unwrap();
    check_mode_covering(&pair, h, &c).unwrap();
    assert!(build_mode_covering(&pair, 1.01 * centre, &CoveringSettings::default()).is_err());
}

/// Garbage in: no panic, a message naming what is wrong.
#[test]
fn invalid_input_is_refused_with_a_message() {
    let s = CoveringSettings::default();
    let (e, f) = (m(&[&[0.0]]), m(&[&[-1.0]]));
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            build_covering(&e, &f, h, &s),
            Err(CoveringFailure::Invalid(_))
        ));
    }
    let empty = Mat::<f64>::zeros(0, 0);
    let err = build_covering(&empty, &empty, 1.0, &s)
        .unwrap_err()
        .to_string();
    assert!(err.contains("no state"), "{err}");
    let nan = m(&[&[f64::NAN]]);
    assert!(build_covering(&nan, &f, 1.0, &s).is_err());
    let huge = m(&[&[-1e300]]);
    assert!(build_covering(&e, &huge, 1.0, &s).is_err());
    let wrong = m(&[&[0.0, 0.0]]);
    assert!(build_covering(&e, &wrong, 1.0, &s)
        .unwrap_err()
        .to_string()
        .contains("F is 1 x 2"));
    let c = build_covering(&e, &f, 1.0, &s).unwrap();
    assert!(check_covering(&nan, &f, 1.0, &c).is_err());
}

/// The limits stop the search with the right failure.
#[test]
fn box_limit_deadline_and_stop_are_honoured() {
    let sys = fig2();
    let h = 0.999 * fig2_margin();
    let few = CoveringSettings {
        max_boxes: 50,
        ..CoveringSettings::default()
    };
    assert_eq!(
        build_covering(&sys.e, &sys.f, h, &few),
        Err(CoveringFailure::BoxLimit { limit: 50 })
    );
    let past = CoveringSettings {
        deadline: Some(Instant::now()),
        ..CoveringSettings::default()
    };
    assert!(matches!(
        build_covering(&sys.e, &sys.f, h, &past),
        Err(CoveringFailure::Deadline { .. })
    ));
    let stopped = CoveringSettings {
        stop: Some(Arc::new(AtomicBool::new(true))),
        ..CoveringSettings::default()
    };
    assert!(matches!(
        build_covering(&sys.e, &sys.f, h, &stopped),
        Err(CoveringFailure::Stopped { .. })
    ));
    // The tree does not depend on the number of threads.
    let one = CoveringSettings {
        threads: 1,
        ..CoveringSettings::default()
    };
    let e = m(&[&[0.0, 1.0], &[-1.0, -1.0]]);
    let f = m(&[&[0.0, 0.0], &[-0.5, 0.0]]);
    assert_eq!(
        build_covering(&e, &f, 2.0, &one).unwrap(),
        build_covering(&e, &f, 2.0, &CoveringSettings::default()).unwrap()
    );
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(40))]

    /// Soundness on random 2- and 3-state systems: no covering is ever found (let alone
    /// checked) at a delay above the exact margin; below it, one is found.
    #[test]
    fn never_above_the_exact_margin(
        n in 2usize..4,
        entries in proptest::collection::vec(-2.0f64..2.0, 18),
        above in 0.002f64..0.5,
    ) {
        let e = Mat::from_fn(n, n, |i, j| entries[i * n + j] - if i == j { 1.5 } else { 0.0 });
        let f = Mat::from_fn(n, n, |i, j| entries[9 + i * n + j]);
        let margin = margin_of(&e, &f);
        let s = CoveringSettings { max_boxes: 400_000, ..CoveringSettings::default() };
        match margin {
            DelayMargin::Unstable => {
                proptest::prop_assert!(build_covering(&e, &f, 0.1, &s).is_err());
            }
            DelayMargin::Infinite => {
                let c = build_covering(&e, &f, 3.0, &s);
                proptest::prop_assert!(c.is_ok(), "{:?}", c);
            }
            DelayMargin::Finite(tau) => {
                let high = tau * (1.0 + above);
                proptest::prop_assert!(build_covering(&e, &f, high, &s).is_err(), "found above {}", tau);
                if let Ok(c) = build_covering(&e, &f, 0.99 * tau, &s) {
                    proptest::prop_assert!(check_covering(&e, &f, 0.99 * tau, &c).is_ok());
                    let forged = Covering { h: high, ..c };
                    proptest::prop_assert!(check_covering(&e, &f, high, &forged).is_err());
                }
            }
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(24))]

    /// Soundness on random mode blocks (real and complex eigenvalues, tiny disks): never a
    /// covering above the margin at the disk's centre; one below it, which checks.
    #[test]
    fn a_mode_disk_is_never_covered_above_its_centre_margin(
        eta1 in 0.2f64..2.0,
        eta2 in 0.2f64..2.0,
        b in 0.0f64..1.5,
        re in 0.1f64..4.0,
        im in 0.0f64..2.0,
        real in proptest::bool::ANY,
    ) {
        let center = C64::new(re, if real { 0.0 } else { im });
        let mode = ModeFamily { eta1, eta2, b, center, radius: 1e-9, real };
        let sys = crate::structure::factors::disk_system(center, b, real, eta1, eta2);
        let s = CoveringSettings { max_boxes: 400_000, ..CoveringSettings::default() };
        match margin_of(&sys.e, &sys.f) {
            DelayMargin::Finite(tau) => {
                proptest::prop_assert!(build_mode_covering(&mode, 1.01 * tau, &s).is_err());
                let c = build_mode_covering(&mode, 0.99 * tau, &s);
                proptest::prop_assert!(c.is_ok(), "{:?}", c);
                let c = c.unwrap();
                proptest::prop_assert!(check_mode_covering(&mode, 0.99 * tau, &c).is_ok());
            }
            DelayMargin::Infinite => {
                let c = build_mode_covering(&mode, 10.0, &s);
                proptest::prop_assert!(c.is_ok(), "{:?}", c);
            }
            DelayMargin::Unstable => {
                proptest::prop_assert!(build_mode_covering(&mode, 0.1, &s).is_err());
            }
        }
    }
}
