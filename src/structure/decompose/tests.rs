//! The certificate's split must be a split: the blocks' characteristic functions (each to the
//! power of its multiplicity) multiply to the closed loop's, checked through determinants
//! `det(s I - E - z F)` at points off the spectrum and on the unit circle in `z` (so for every
//! delay); every block of the exact split is covered exactly once; and the parts are what the
//! graph and the pinning call for. These hold whatever `enclose` returns (disks or `Whole`).

use faer::Mat;
use num_complex::Complex64 as C64;
use proptest::prelude::*;

use super::*;
use crate::model::closed_loop::closed_loop;

use crate::structure::tests::{fleet, product_residual};

/// Largest relative mismatch `|det_full - prod_k det_k^{m_k}| / |det_full|`.
fn residual(full: &DelaySystem, d: &Decomposition) -> f64 {
    product_residual(
        full,
        &d.blocks
            .iter()
            .map(|b| (&b.system, b.multiplicity))
            .collect::<Vec<_>>(),
    )
}

fn check(fleet: &Fleet, mode: DecomposeMode) -> Result<Decomposition, TestCaseError> {
    let full = closed_loop(fleet, Formulation::Reduced);
    let st = Structure::of_fleet(fleet, Formulation::Reduced).unwrap();
    let d = decompose(&st, Some(fleet), &full, mode);
    prop_assert_eq!(d.states(), full.dim());
    let r = residual(&full, &d);
    let tol = 1e-11 * full.dim() as f64;
    prop_assert!(r <= tol, "residual {} above {}", r, tol);
    // Every block of the exact split is covered by exactly one certificate block.
    let mut seen = vec![0usize; st.factors.len()];
    for b in &d.blocks {
        for &k in &b.covers {
            seen[k] += 1;
        }
    }
    prop_assert!(seen.iter().all(|&c| c == 1), "covers {:?}", seen);
    for b in &d.blocks {
        match (&b.part, mode) {
            (Part::Full, DecomposeMode::None) => {}
            (Part::Full, _) => prop_assert!(false, "a fleet's split has no full block"),
            (Part::Component { .. }, _) => {}
            (_, DecomposeMode::Components) => {
                prop_assert!(false, "components only: {:?}", b.part)
            }
            (Part::Velocity { component, b: pin }, _) => {
                prop_assert!(st.components[*component].root && *pin > 0.0);
                prop_assert_eq!(b.dim(), 1);
            }
            (
                Part::Mode {
                    component,
                    b: pin,
                    disk,
                },
                _,
            ) => {
                let c = &st.components[*component];
                prop_assert_eq!(c.pinned_alike, Some(*pin));
                prop_assert_eq!(b.multiplicity, disk.count);
                prop_assert_eq!(b.dim(), if disk.real { 2 } else { 4 });
            }
            (Part::States { .. }, _) => prop_assert!(false, "a fleet has no state blocks"),
        }
    }
    Ok(d)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn the_split_multiplies_to_the_closed_loop_on_random_fleets(
        n in 2usize..9,
        w in proptest::collection::vec(0.0f64..2.0, 121),
        density in 0.8f64..1.95,
        undirected in proptest::bool::ANY,
        pin in 0usize..3,
        b in proptest::collection::vec(0.1f64..1.5, 9),
    ) {
        let pinning = match pin {
            0 if undirected => vec![0.0; n],
            0 | 1 => vec![b[0]; n],
            _ => b[..n].to_vec(),
        };
        let f = fleet(n, &w, density, undirected, pinning);
        for mode in [DecomposeMode::Auto, DecomposeMode::Components, DecomposeMode::None] {
            check(&f, mode)?;
        }
    }
}

#[test]
fn a_chain_is_a_velocity_block_and_one_exact_mode_per_follower() {
    // 0 <- 1 <- 2 <- 3, b = 0.7: the chain of the issue (L has the eigenvalue 1 four times
    // counting the leader's zero, in one Jordan block).
    let a = Mat::from_fn(4, 4, |i, j| f64::from(i == j + 1));
    let f = Fleet::from_adjacency(a, 0.8, 1.1, vec![0.7; 4]).unwrap();
    let d = check(&f, DecomposeMode::Auto).unwrap();
    assert_eq!(d.blocks.len(), 4);
    assert!(matches!(d.blocks[0].part, Part::Velocity { component: 0, b } if b == 0.7));
    for blk in &d.blocks[1..] {
        let Part::Mode { disk, .. } = blk.part else {
            panic!("{:?}", blk.part)
        };
        assert_eq!(
            (disk.center, disk.radius, disk.count),
            (C64::new(1.0, 0.0), 0.0, 1)
        );
        assert_eq!(blk.dim(), 2);
        assert!(
            blk.exact_if_binding,
            "a fleet pinned alike: every mode is exact"
        );
    }
    // --decompose components: one block per ship, the leader's 1-state reduced block.
    let c = check(&f, DecomposeMode::Components).unwrap();
    assert_eq!(c.blocks.len(), 4);
    assert_eq!(c.blocks[0].dim(), 1);
    assert!(c.components.iter().all(|p| p.whole.is_some()));
}

#[test]
fn fig2_splits_into_its_four_components() {
    let f = crate::model::examples::tao2025_fig2(vec![0.8; 6]).unwrap();
    let d = check(&f, DecomposeMode::Auto).unwrap();
    assert_eq!(d.components.len(), 4);
    // The single-ship components asv3 and asv4 are exact modes mu = 1 and mu = 2.
    let singles: Vec<f64> = d
        .blocks
        .iter()
        .filter_map(|b| match &b.part {
            Part::Mode {
                component: 1 | 2,
                disk,
                ..
            } => Some(disk.center.re),
            _ => None,
        })
        .collect();
    assert_eq!(singles, vec![1.0, 2.0]);
    // The two-ship components are split into modes or certified whole, never dropped.
    for k in [0, 3] {
        let plan = &d.components[k];
        let n = d
            .blocks
            .iter()
            .filter(|b| b.part.component() == Some(k))
            .count();
        match &plan.whole {
            Some(_) => assert_eq!(n, 1),
            None => assert!(n >= 1),
        }
    }
}

#[test]
fn unequal_pinning_and_components_mode_keep_components_whole() {
    let f = crate::model::examples::tao2025_fig2(vec![0.8, 0.3, 0.5, 0.5, 0.4, 0.9]).unwrap();
    let d = check(&f, DecomposeMode::Auto).unwrap();
    assert_eq!(
        d.components[0].whole.as_deref(),
        Some("its ships are not pinned alike")
    );
    assert!(matches!(d.blocks[0].part, Part::Component { component: 0 }));
    // The root block is the reduced root: 2 ships, pinned, 3 states.
    assert_eq!(d.blocks[0].dim(), 3);
    // Not pinned alike as a fleet: a non-sink mode is not exact when binding.
    for b in &d.blocks {
        if let Part::Mode { component, .. } = b.part {
            assert_eq!(b.exact_if_binding, component == 3);
        }
    }
}

#[test]
fn none_is_the_whole_closed_loop() {
    let f = crate::model::examples::tao2025_fig2(vec![0.8; 6]).unwrap();
    let full = closed_loop(&f, Formulation::Reduced);
    let st = Structure::of_fleet(&f, Formulation::Reduced).unwrap();
    let d = decompose(&st, Some(&f), &full, DecomposeMode::None);
    assert_eq!(d.blocks.len(), 1);
    assert_eq!(d.blocks[0].part, Part::Full);
    assert_eq!(d.blocks[0].system.e, full.e);
    assert_eq!(d.blocks[0].covers.len(), st.factors.len());
}

#[test]
fn a_general_system_splits_by_its_state_components() {
    let sys = DelaySystem {
        e: Mat::from_fn(2, 2, |i, j| [[-2.0, 0.0], [0.0, -0.9]][i][j]),
        f: Mat::from_fn(2, 2, |i, j| [[-1.0, 0.0], [-1.0, -1.0]][i][j]),
        formulation: Formulation::General,
    };
    let st = Structure::of_system(&sys);
    let d = decompose(&st, None, &sys, DecomposeMode::Auto);
    assert_eq!(d.blocks.len(), 2);
    assert!(d
        .blocks
        .iter()
        .all(|b| matches!(b.part, Part::States { .. }) && b.dim() == 1));
    let r = residual(&sys, &d);
    assert!(r < 1e-14, "{r}");
    // A strongly connected general system does not split: one full block.
    let one = DelaySystem {
        e: Mat::from_fn(2, 2, |i, j| [[-2.0, 1.0], [1.0, -0.9]][i][j]),
        ..sys
    };
    let st = Structure::of_system(&one);
    let d = decompose(&st, None, &one, DecomposeMode::Auto);
    assert_eq!(d.blocks.len(), 1);
    assert_eq!(d.blocks[0].part, Part::Full);
}

#[test]
fn the_modes_of_the_issues_mode_strings() {
    assert_eq!("auto".parse::<DecomposeMode>(), Ok(DecomposeMode::Auto));
    assert_eq!(
        "components".parse::<DecomposeMode>(),
        Ok(DecomposeMode::Components)
    );
    assert_eq!("none".parse::<DecomposeMode>(), Ok(DecomposeMode::None));
    let e = "modes".parse::<DecomposeMode>().unwrap_err();
    assert!(
        e.contains("auto") && e.contains("components") && e.contains("none"),
        "{e}"
    );
}
