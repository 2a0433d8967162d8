//! The proof of a mode certificate over an eigenvalue disk ([`crate::proof::mode_disk`]),
//! exercised with the paper's eq. 66 as the criterion that forms the conditions.

use num_complex::Complex64 as C64;

use super::eq66::Eq66;
use super::{Criterion, SolveOutcome};
use crate::conditions::Unknowns;
use crate::proof::mode_disk::ModeDisk;
use crate::proof::ProofOutcome;
use crate::structure::factors::mode_system;

fn solve_mode(m: &ModeDisk, delay: f64) -> Unknowns {
    let sys = mode_system(m.center, m.b, m.eta1, m.eta2);
    match Eq66::default().solve(&sys, delay, 0) {
        SolveOutcome::Feasible(s) => s.unknowns,
        other => panic!("mode at {delay} not feasible: {other:?}"),
    }
}

/// A real mode certificate at half its certified delay covers a small disk, but not a disk
/// that reaches a mode with a much smaller margin.
#[test]
fn a_real_mode_certificate_covers_a_small_disk_and_not_a_large_one() {
    let base = ModeDisk {
        eta1: 0.73,
        eta2: 1.02,
        b: 0.8,
        center: C64::new(3.0, 0.0),
        radius: 0.0,
        real: true,
    };
    let u = solve_mode(&base, 0.8);
    let exact = Eq66::default().prove_mode_disk(&base, 0.8, &u).unwrap();
    let m0 = exact.proof().expect("proven at the centre").margin;
    let small = ModeDisk {
        radius: 1e-9,
        ..base
    };
    let p = Eq66::default().prove_mode_disk(&small, 0.8, &u).unwrap();
    let m = p.proof().expect("a tiny disk is covered").margin;
    assert!(m <= m0 && m > 0.5 * m0, "{m} vs {m0}");
    // mu = 3 + 10 has eq. 66 margin far below (stiffer coupling): a disk reaching it fails.
    let large = ModeDisk {
        radius: 10.0,
        ..base
    };
    assert!(matches!(
        Eq66::default().prove_mode_disk(&large, 0.8, &u).unwrap(),
        ProofOutcome::Failed { .. }
    ));
}

/// The 4-state block at (alpha, 0) is two copies of the real block: a complex-pair
/// certificate at beta = 0.4 proves a small disk around it.
#[test]
fn a_complex_pair_certificate_covers_a_small_disk() {
    let m = ModeDisk {
        eta1: 0.8,
        eta2: 1.1,
        b: 0.7,
        center: C64::new(1.5, 0.4),
        radius: 1e-8,
        real: false,
    };
    let u = solve_mode(&ModeDisk { radius: 0.0, ..m }, 0.6);
    let p = Eq66::default().prove_mode_disk(&m, 0.6, &u).unwrap();
    assert!(p.proof().is_some(), "{p:?}");
}

#[test]
fn malformed_disks_are_errors() {
    let m = ModeDisk {
        eta1: 1.0,
        eta2: 1.0,
        b: 0.5,
        center: C64::new(1.0, 0.5),
        radius: 0.0,
        real: true,
    };
    assert!(Eq66::default()
        .prove_mode_disk(&m, 0.5, &Unknowns::new())
        .is_err());
    let m = ModeDisk {
        center: C64::new(1.0, 0.0),
        radius: -1.0,
        ..m
    };
    assert!(Eq66::default()
        .prove_mode_disk(&m, 0.5, &Unknowns::new())
        .is_err());
}
