//! Residual tests of the split (faer style): the blocks' characteristic functions multiply to
//! the full closed loop's, checked through determinants `det(s I - E - z F)` at points `s` off
//! the spectrum and several `z = e^{-j theta}` on the unit circle (so for every delay), on
//! random directed, undirected, chain and unequally pinned fleets; and the facts the split
//! rests on (topological order, block triangularity, state count).

use faer::Mat;
use num_complex::Complex64 as C64;
use proptest::prelude::*;

use super::*;
use crate::model::closed_loop::closed_loop;

pub(super) fn det_at(sys: &DelaySystem, s: C64, z: C64) -> C64 {
    let n = sys.dim();
    let m = Mat::from_fn(n, n, |i, j| {
        let d = if i == j { s } else { C64::new(0.0, 0.0) };
        d - sys.e[(i, j)] - z * sys.f[(i, j)]
    });
    m.determinant()
}

/// Largest relative mismatch `|det_full - prod_k det_k^{m_k}| / |det_full|` over test points.
fn factorisation_residual(full: &DelaySystem, st: &Structure) -> f64 {
    product_residual(
        full,
        &st.factors
            .iter()
            .map(|b| (&b.system, b.multiplicity))
            .collect::<Vec<_>>(),
    )
}

/// [`factorisation_residual`] for any list of blocks `(system, multiplicity)` (the exact split's,
/// or a certificate's split in `decompose`).
pub(super) fn product_residual(full: &DelaySystem, blocks: &[(&DelaySystem, usize)]) -> f64 {
    let mut worst: f64 = 0.0;
    for s in [
        C64::new(0.31, 0.77),
        C64::new(-0.23, 1.9),
        C64::new(1.1, -0.4),
    ] {
        for theta in [0.0, 1.3, 2.9] {
            let z = C64::from_polar(1.0, -theta);
            let lhs = det_at(full, s, z);
            let rhs = blocks.iter().fold(C64::new(1.0, 0.0), |acc, (sys, m)| {
                acc * det_at(sys, s, z).powu(*m as u32)
            });
            worst = worst.max((lhs - rhs).norm() / lhs.norm());
        }
    }
    worst
}

fn check(fleet: &Fleet, formulation: Formulation) -> Result<(), TestCaseError> {
    let full = closed_loop(fleet, formulation);
    let st = Structure::of_fleet(fleet, formulation).unwrap();
    prop_assert_eq!(st.states(), full.dim());
    let r = factorisation_residual(&full, &st);
    let tol = 1e-11 * full.dim() as f64;
    prop_assert!(r <= tol, "residual {} above {}", r, tol);
    Ok(())
}

/// A fleet from raw weights: `a_ij = w` where the weight exceeds `density`, plus the backbone
/// ship i hears ship i - 1 (a spanning tree), optionally symmetrised.
pub(super) fn fleet(
    n: usize,
    w: &[f64],
    density: f64,
    undirected: bool,
    pinning: Vec<f64>,
) -> Fleet {
    let mut a = Mat::from_fn(n, n, |i, j| {
        let x = w[(i * 11 + j) % w.len()];
        if i == j {
            0.0
        } else if i == j + 1 {
            0.5 + x
        } else if x > density {
            x
        } else {
            0.0
        }
    });
    if undirected {
        a = Mat::from_fn(n, n, |i, j| a[(i, j)].max(a[(j, i)]));
    }
    Fleet::from_adjacency(a, 0.73, 1.02, pinning).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Directed graphs with sparse extra links: several components, pinned alike or not.
    #[test]
    fn blocks_multiply_to_the_reduced_closed_loop_on_random_directed_fleets(
        n in 2usize..9,
        w in proptest::collection::vec(0.0f64..2.0, 121),
        density in 1.0f64..1.95,
        per_ship in proptest::bool::ANY,
        b in proptest::collection::vec(0.1f64..1.5, 9),
    ) {
        let pinning = if per_ship { b[..n].to_vec() } else { vec![b[0]; n] };
        let f = fleet(n, &w, density, false, pinning);
        check(&f, Formulation::Reduced)?;
        check(&f, Formulation::Paper)?;
    }

    /// Undirected graphs (one symmetric component), unpinned, uniform or per-ship pinning.
    #[test]
    fn blocks_multiply_to_the_reduced_closed_loop_on_random_undirected_fleets(
        n in 2usize..9,
        w in proptest::collection::vec(0.0f64..2.0, 121),
        density in 0.8f64..1.95,
        pin in 0usize..3,
        b in proptest::collection::vec(0.0f64..1.5, 9),
    ) {
        let pinning = match pin {
            0 => vec![0.0; n],
            1 => vec![0.2 + b[0]; n],
            _ => b[..n].iter().map(|x| x + 0.01).collect(),
        };
        let f = fleet(n, &w, density, true, pinning);
        check(&f, Formulation::Reduced)?;
    }
}

#[test]
fn chains_with_equal_weights_are_exact_defective_modes() {
    // A chain (each ship hears the one ahead, weight 1) is n one-ship components: all 2-state
    // blocks, the followers' modes identical (mu = 1), whatever the pinning.
    for pinning in [vec![0.8, 0.0, 0.0, 0.0, 0.0], vec![0.8; 5], vec![0.0; 5]] {
        let a = Mat::from_fn(5, 5, |i, j| f64::from(i == j + 1));
        let f = Fleet::from_adjacency(a, 0.73, 1.02, pinning).unwrap();
        let st = Structure::of_fleet(&f, Formulation::Reduced).unwrap();
        assert_eq!(st.components.len(), 5);
        for b in &st.factors {
            assert!(b.dim() <= 2, "block of {} states", b.dim());
            if let FactorKind::Mode { error, .. } = b.kind {
                assert_eq!(error, 0.0);
            }
        }
        check(&f, Formulation::Reduced).unwrap();
        check(&f, Formulation::Paper).unwrap();
    }
}

#[test]
fn components_are_in_topological_order_and_make_l_block_triangular() {
    let f = crate::model::examples::tao2025_fig2(vec![0.8; 6]).unwrap();
    let st = Structure::of_fleet(&f, Formulation::Reduced).unwrap();
    // Fig. 2: {asv1, asv2} -> asv3, asv4 -> {asv5, asv6}.
    let ships: Vec<Vec<usize>> = st.components.iter().map(|c| c.ships.clone()).collect();
    assert_eq!(ships[0], vec![0, 1]);
    assert_eq!(ships.last().unwrap(), &vec![4, 5]);
    assert!(st.components[0].root && !st.components[0].sink);
    assert!(st.components.last().unwrap().sink);
    let order = components::permutation(&st.components);
    let mut sorted = order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..6).collect::<Vec<_>>());
    let comp_of = |ship: usize| st.components.iter().position(|c| c.ships.contains(&ship));
    for i in 0..6 {
        for j in 0..6 {
            if f.adjacency[(i, j)] > 0.0 {
                // i hears j: j's component is upstream of (or equal to) i's.
                assert!(comp_of(j) <= comp_of(i), "edge {j} -> {i}");
            }
        }
    }
    // 6 ships -> 4 components -> 5 modes + the velocity block.
    assert_eq!(st.components.len(), 4);
    assert_eq!(st.mode_count(), 5);
    assert_eq!(st.factors.len(), 6);
}

#[test]
fn tree5_is_all_two_state_blocks_with_the_in_degrees_as_eigenvalues() {
    // docs: the 5-ship leader-follower tree of the reproducer, leader pinned only.
    let mut a = Mat::<f64>::zeros(5, 5);
    for (to, from, w) in [
        (1, 0, 1.0),
        (2, 0, 1.0),
        (3, 1, 1.0),
        (4, 2, 1.0),
        (4, 3, 0.5),
    ] {
        a[(to, from)] = w;
    }
    let f = Fleet::from_adjacency(a, 0.3, 2.0, vec![1.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    let st = Structure::of_fleet(&f, Formulation::Reduced).unwrap();
    assert_eq!(st.components.len(), 5);
    let mut mus: Vec<f64> = st
        .factors
        .iter()
        .filter_map(|b| match b.kind {
            FactorKind::Mode { mu, b: pin, error } => {
                assert_eq!((pin, error), (0.0, 0.0));
                Some(mu.re)
            }
            _ => None,
        })
        .collect();
    mus.sort_by(f64::total_cmp);
    assert_eq!(mus, vec![1.0, 1.0, 1.0, 1.5]);
    assert!(matches!(st.factors[0].kind, FactorKind::Velocity { b } if b == 1.0));
    check(&f, Formulation::Reduced).unwrap();
}

#[test]
fn general_system_splits_by_the_strongly_connected_components_of_its_states() {
    // The classic 2x2 system: E diagonal, F lower triangular -> two 1x1 blocks
    // (s + 2 + e^{-s tau}) and (s + 0.9 + e^{-s tau}).
    let sys = DelaySystem {
        e: Mat::from_fn(2, 2, |i, j| [[-2.0, 0.0], [0.0, -0.9]][i][j]),
        f: Mat::from_fn(2, 2, |i, j| [[-1.0, 0.0], [-1.0, -1.0]][i][j]),
        formulation: Formulation::General,
    };
    let st = Structure::of_system(&sys);
    assert_eq!(st.factors.len(), 2);
    assert_eq!(st.states(), 2);
    assert!(factorisation_residual(&sys, &st) < 1e-14);
    assert!(st.factors[1].sink && !st.factors[0].sink);
}

#[test]
fn circulant_and_symmetric_fleets_match_the_full_closed_loop() {
    for n in [3usize, 6, 10] {
        let ring = Mat::from_fn(n, n, |i, j| {
            f64::from(j == (i + 1) % n || (n > 4 && j == (i + 3) % n))
        });
        let f = Fleet::from_adjacency(ring, 0.73, 1.02, vec![0.8; n]).unwrap();
        let st = Structure::of_fleet(&f, Formulation::Reduced).unwrap();
        assert_eq!(st.components[0].spectrum.method, SpectrumMethod::Circulant);
        check(&f, Formulation::Reduced).unwrap();
    }
}
