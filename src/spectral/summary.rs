//! The `system` object of docs/formats.md (shared by `inspect --format json` and the certify report):
//! ships, state dimension, formulation, Laplacian eigenvalues, and stability of `E + F`, all
//! from the same exact split ([`crate::structure`]) and the same delay-free decision
//! ([`super::stability`]) that `margin` uses, so no two commands can disagree about `tau = 0`.
//!
//! The eigenvalues of `E + F` (for information: the decision does not use them) are the
//! blocks': the roots of `s^2 + eta2 (mu + b) s + eta1 mu` for a mode, `-eta2 b` for the
//! velocity block, the dense eigenvalues of a full block up to [`EIGENVALUE_MAX_DIM`] states.
//! The Laplacian eigenvalues are the components' spectra, so a 2,000-ship leader-follower tree
//! needs no eigenvalue computation at all and an undirected fleet only the symmetric solver.

use faer::c64;
use serde::{Deserialize, Serialize};

use super::mode::ConsensusMode;
use super::stability::{self, BlockStability, DelayFreeStability};
use super::SpectralError;
use crate::model::{DelaySystem, Formulation, Plant, Topology};
use crate::structure::eigen::eig_real;
use crate::structure::{FactorKind, Structure};

/// The `system` object: what was certified (shared by `inspect --format json` and the report).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SystemSummary {
    /// Number of ships (0 for a general `system: {E, F}` file).
    pub ships: usize,
    /// State dimension N of E and F.
    pub state_dim: usize,
    /// The coordinates of E and F.
    pub formulation: Formulation,
    /// Eigenvalues of the Laplacian as `[re, im]` pairs, sorted by real part then imaginary part
    /// (empty for a general system).
    pub laplacian_eigenvalues: Vec<[f64; 2]>,
    /// Whether `E + F` is Hurwitz (stable at tau = 0).
    pub delay_free_stable: bool,
    /// Largest real part of the eigenvalues of `E + F`.
    pub spectral_abscissa: f64,
}

/// The `system` object of docs/formats.md for `sys` built from `topology`. When the analysis fails
/// (an eigenvalue iteration, or non-finite matrices), `delay_free_stable` is false and the
/// spectral abscissa NaN: use [`analyse_system`] to see the error, and
/// [`crate::spectral::exact_margin`]'s `delay_free_stability` for the three-way decision.
pub fn system_summary(topology: &Topology, sys: &DelaySystem) -> SystemSummary {
    match analyse_system(topology, sys) {
        Ok(a) => a.summary,
        Err(_) => SystemSummary {
            ships: match &topology.plant {
                Plant::Fleet(f) => f.len(),
                Plant::General(_) => 0,
            },
            state_dim: sys.dim(),
            formulation: sys.formulation,
            laplacian_eigenvalues: Vec::new(),
            delay_free_stable: false,
            spectral_abscissa: f64::NAN,
        },
    }
}

/// Largest full block whose floating-point eigenvalues are listed (a dense nonsymmetric
/// eigenproblem: about 2.5 s at 2,000 states on the development machine).
pub const EIGENVALUE_MAX_DIM: usize = 2000;

/// Sorts by real part, then imaginary part; entries within `1e-12` of the largest magnitude of
/// zero are set to exactly 0, so output does not flicker between `-0`, `1e-17` and `0`.
pub fn clean_sort(mut v: Vec<c64>) -> Vec<c64> {
    let scale = v.iter().fold(f64::MIN_POSITIVE, |m, z| m.max(z.norm()));
    for z in &mut v {
        if z.re.abs() <= 1e-12 * scale {
            z.re = 0.0;
        }
        if z.im.abs() <= 1e-12 * scale {
            z.im = 0.0;
        }
    }
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    v
}

/// Everything known about the closed loop before any delay is considered.
#[derive(Clone, Debug)]
pub struct SystemAnalysis {
    /// The docs/formats.md `system` object.
    pub summary: SystemSummary,
    /// The coordinates analysed (`Reduced` or `Paper` for a fleet, `General` otherwise).
    pub formulation: Formulation,
    /// The split it was computed from.
    pub structure: Structure,
    /// The decision at `tau = 0`, with how it was made.
    pub delay_free: DelayFreeStability,
    /// Each block's decision.
    pub block_decisions: Vec<BlockStability>,
    /// The eigenvalues of `E + F`, cleaned and sorted; `None` when a full block is larger than
    /// [`EIGENVALUE_MAX_DIM`] states.
    pub eigenvalues: Option<Vec<c64>>,
}

/// The split, decision and summary of `sys` built from `topology` (`sys` must be
/// `topology.system(formulation)`).
pub fn analyse_system(
    topology: &Topology,
    sys: &DelaySystem,
) -> Result<SystemAnalysis, SpectralError> {
    let a = analyse_plant(topology, sys.formulation)?;
    if a.summary.state_dim != sys.dim() {
        return Err(SpectralError::InvalidArgument(format!(
            "{}: the system has {} states, the split of its plant {}; pass the topology's own closed loop",
            topology.path,
            sys.dim(),
            a.summary.state_dim
        )));
    }
    Ok(a)
}

/// The split, decision and summary of `topology`'s closed loop in `formulation` (for a fleet,
/// `Reduced` or `Paper`; a general system is analysed as given). The dense `E` and `F` of a
/// fleet are never formed: the blocks are all that is needed.
pub fn analyse_plant(
    topology: &Topology,
    formulation: Formulation,
) -> Result<SystemAnalysis, SpectralError> {
    let structure = match &topology.plant {
        Plant::Fleet(fleet) => Structure::of_fleet(fleet, formulation)?,
        Plant::General(sys) => Structure::of_system(sys),
    };
    analyse_split(topology, structure)
}

/// [`analyse_plant`] on a split already built for `topology`'s plant (`Structure::of_fleet` or
/// `Structure::of_system`), which the analysis keeps.
pub fn analyse_split(
    topology: &Topology,
    structure: Structure,
) -> Result<SystemAnalysis, SpectralError> {
    let (eta1, eta2, names, ships) = match &topology.plant {
        Plant::Fleet(fleet) => (fleet.eta1, fleet.eta2, fleet.names.as_slice(), fleet.len()),
        Plant::General(_) => (1.0, 1.0, &[][..], 0),
    };
    let formulation = structure.formulation;
    let dim = structure.states();
    let block_decisions: Vec<BlockStability> = structure
        .factors
        .iter()
        .map(|b| stability::block_stability(b, eta1, eta2))
        .collect();
    let delay_free = stability::delay_free_stability(&structure, &block_decisions, names);
    let mut eigs = Some(Vec::with_capacity(dim));
    for b in &structure.factors {
        let roots: Vec<c64> = match b.kind {
            FactorKind::Velocity { b: pin } => vec![c64::new(-eta2 * pin, 0.0)],
            FactorKind::Mode { mu, b: pin, .. } => {
                let m = ConsensusMode::new(mu, pin, eta1, eta2);
                let mut r = m.roots_at_zero().to_vec();
                if mu.im != 0.0 {
                    r.extend(m.conj().roots_at_zero());
                }
                r
            }
            _ if b.dim() > EIGENVALUE_MAX_DIM => {
                eigs = None;
                break;
            }
            _ => match eig_real(&(&b.system.e + &b.system.f), "E + F of a block") {
                Ok(r) => r,
                // The listing only: an eigensolver abandoned at its time bound leaves the
                // eigenvalues unlisted (the decision above does not use them).
                Err(crate::structure::EigenError::Stopped { .. }) => {
                    eigs = None;
                    break;
                }
                Err(e) => return Err(e.into()),
            },
        };
        if let Some(e) = eigs.as_mut() {
            for _ in 0..b.multiplicity {
                e.extend(roots.iter().copied());
            }
        }
    }
    let eigenvalues = eigs.map(clean_sort);
    let spectral_abscissa = match &eigenvalues {
        Some(e) if !e.is_empty() => e.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max),
        _ => f64::NAN,
    };
    let laplacian = clean_sort(structure.laplacian_eigenvalues());
    let summary = SystemSummary {
        ships,
        state_dim: dim,
        formulation,
        laplacian_eigenvalues: laplacian.iter().map(|z| [z.re, z.im]).collect(),
        delay_free_stable: delay_free.is_stable(),
        spectral_abscissa,
    };
    Ok(SystemAnalysis {
        summary,
        formulation,
        structure,
        delay_free,
        block_decisions,
        eigenvalues,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::closed_loop::closed_loop;
    use crate::model::{Fleet, Scenario};
    use faer::Mat;

    fn topo(plant: Plant) -> Topology {
        Topology {
            name: "t".into(),
            description: None,
            path: "t.json".into(),
            sha256: String::new(),
            plant,
            required_delay: None,
            scenario: Scenario::default(),
        }
    }

    fn fig2(b: f64) -> Fleet {
        crate::model::examples::tao2025_fig2(vec![b; 6]).unwrap()
    }

    #[test]
    fn fig2_laplacian_eigenvalues_are_0_1_1_2_2_3() {
        // L is block lower triangular: {1,2} gives 0 and 2, ship 3 gives 1, ship 4 gives 2,
        // {5,6} ([[2,-1],[-1,2]]) gives 1 and 3.
        let fleet = fig2(0.8);
        let sys = closed_loop(&fleet, Formulation::Reduced);
        let a = analyse_system(&topo(Plant::Fleet(fleet)), &sys).unwrap();
        let want = [0.0, 1.0, 1.0, 2.0, 2.0, 3.0];
        let got = &a.summary.laplacian_eigenvalues;
        assert_eq!(got.len(), 6);
        for (z, w) in got.iter().zip(want) {
            assert!((z[0] - w).abs() < 1e-12 && z[1] == 0.0, "{got:?}");
        }
    }

    /// The blocks' roots match the dense eigenvalues of E + F through their power sums
    /// (well-conditioned even for the repeated eigenvalues of this graph), for a uniformly
    /// pinned, an unpinned, a per-ship pinned fleet and the paper formulation.
    #[test]
    fn block_eigenvalues_match_dense_ones() {
        for (p, form) in [
            (vec![0.8; 6], Formulation::Reduced),
            (vec![0.0; 6], Formulation::Reduced),
            (vec![0.8, 0.3, 0.0, 0.5, 0.0, 1.1], Formulation::Reduced),
            (vec![0.8; 6], Formulation::Paper),
        ] {
            let fleet = crate::model::examples::tao2025_fig2(p).unwrap();
            let sys = closed_loop(&fleet, form);
            let a = analyse_system(&topo(Plant::Fleet(fleet)), &sys).unwrap();
            let blocks = a.eigenvalues.unwrap();
            let n = sys.dim();
            let dense = eig_real(
                &Mat::from_fn(n, n, |i, j| sys.e[(i, j)] + sys.f[(i, j)]),
                "t",
            )
            .unwrap();
            assert_eq!(blocks.len(), dense.len());
            for k in 1..=4 {
                let sb: c64 = blocks.iter().map(|z| z.powi(k)).sum();
                let sd: c64 = dense.iter().map(|z| z.powi(k)).sum();
                assert!(
                    (sb - sd).norm() < 1e-9 * (1.0 + sd.norm()),
                    "power sum {k}: {sb} vs {sd}"
                );
            }
        }
    }

    #[test]
    fn summary_says_paper_form_is_not_hurwitz_and_reduced_is() {
        let fleet = fig2(0.8);
        let red = closed_loop(&fleet, Formulation::Reduced);
        let paper = closed_loop(&fleet, Formulation::Paper);
        let t = topo(Plant::Fleet(fleet));
        let r = analyse_system(&t, &red).unwrap();
        assert_eq!(r.summary.state_dim, 11);
        assert!(r.summary.delay_free_stable, "{:?}", r.delay_free);
        let p = analyse_system(&t, &paper).unwrap();
        assert_eq!(p.summary.state_dim, 12);
        assert!(!p.summary.delay_free_stable);
        assert_eq!(p.summary.spectral_abscissa, 0.0);
        assert!(
            p.delay_free.detail().contains("L 1 = 0"),
            "{:?}",
            p.delay_free
        );
    }
}
