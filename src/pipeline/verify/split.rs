//! Tying a decomposed certificate to its fleet (docs/math.md section 4a, "Verifying a decomposed
//! certificate"): the split is rebuilt from the input by exact means only, and every block of
//! the certificate must be one of its pieces, every piece covered, nothing twice.
//!
//! - **Components** are an exact permutation of the ships ([`crate::structure::components`]):
//!   a `component` block's E and F must equal [`component_system`] of the rebuilt component
//!   entry for entry.
//! - **Modes** rest on no floating-point basis: a `mode` block's E and F must be
//!   [`disk_system`] of its own disk with the fleet's gains and the component's common pinning
//!   gain (its proof covers every `mu` in the disk, [`super::blocks`]), and the disks of a
//!   component must contain every eigenvalue of its `L_CC`, the root's translation zero
//!   excepted. That is decided by [`cover_usage`] from independent rigorous enclosures (Weyl for
//!   a symmetric `L_CC`, Bauer-Fike otherwise). The pinned root also needs its consensus
//!   velocity block `q' = -eta2 b q` (`E = [[-eta2 b]]`, `F = [[0]]`).
//! - **General systems** split into the strongly connected components of their state graph
//!   (again a permutation): a `states` block holds exactly one of them, with E and F the
//!   submatrices of the system's on those states.
//!
//! By Lemma 2 (composition) the blocks' certificates then prove the whole system at the
//! smallest block delay. A missing piece, a piece certified twice, and a block that covers
//! nothing not covered already are all refused, with the block and the component named.

use num_complex::Complex64 as C64;

use super::bind::equal;
use super::block_proofs::Names;
use crate::model::{DelaySystem, Fleet, Formulation};
use crate::report::{BlockKind, Certificate};
use crate::structure::components::Component;
use crate::structure::enclosure::{cover_usage, Disk};
use crate::structure::factors::{component_system, disk_system};
use crate::structure::Structure;

/// The blocks of one component, as found in the certificate.
#[derive(Default)]
struct Found {
    whole: Vec<usize>,
    velocity: Vec<usize>,
    /// (block index, its disk).
    modes: Vec<(usize, Disk)>,
}

fn list(blocks: &[usize]) -> String {
    let s: Vec<String> = blocks
        .iter()
        .take(8)
        .map(|k| format!("certificate.blocks[{k}]"))
        .collect();
    let more = if blocks.len() > 8 {
        format!(" and {} more", blocks.len() - 8)
    } else {
        String::new()
    };
    format!("{}{more}", s.join(", "))
}

/// Ties the blocks of a decomposed certificate of `fleet` to its rebuilt components `comps`.
#[allow(clippy::too_many_arguments)]
pub(super) fn bind_fleet(
    fleet: &Fleet,
    comps: &[Component],
    cert: &Certificate,
    systems: &[DelaySystem],
    formulation: Formulation,
    names: &Names,
    topology: &str,
) -> Result<String, String> {
    if formulation == Formulation::Paper {
        return Err(format!(
            "settings.formulation = paper, but the certificate has {} blocks: a fleet is split only in reduced \
             coordinates (docs/math.md section 3)",
            cert.blocks.len()
        ));
    }
    let mut found: Vec<Found> = comps.iter().map(|_| Found::default()).collect();
    let rebuilt = format!("the block rebuilt from {topology}");
    for (k, (b, sys)) in cert.blocks.iter().zip(systems).enumerate() {
        let name = names.block(k, &b.part);
        let check = |e: &faer::Mat<f64>, f: &faer::Mat<f64>| -> Result<(), String> {
            equal(&format!("{name}: E"), &sys.e, e, &rebuilt)?;
            equal(&format!("{name}: F"), &sys.f, f, &rebuilt)
        };
        let component = |c: usize| {
            comps.get(c).ok_or_else(|| {
                format!(
                    "{name}: part.component = {c}, but {topology} has {} components (0 to {})",
                    comps.len(),
                    comps.len().saturating_sub(1)
                )
            })
        };
        let alike = |c: &Component, b: f64| -> Result<(), String> {
            match c.pinned_alike {
                Some(p) if p == b => Ok(()),
                Some(p) => Err(format!(
                    "{name}: part.b = {b}, but every ship of {} has pinning gain {p}",
                    names.component(c.index)
                )),
                None => Err(format!(
                    "{name}: the ships of {} are not pinned alike, so it has no mode blocks; it is certified \
                     whole (one `component` block)",
                    names.component(c.index)
                )),
            }
        };
        match &b.part {
            BlockKind::Component { component: c } => {
                let comp = component(*c)?;
                let own = component_system(fleet, comp);
                check(&own.e, &own.f)?;
                found[*c].whole.push(k);
            }
            BlockKind::Velocity {
                component: c,
                b: pin,
            } => {
                let comp = component(*c)?;
                if !comp.root {
                    return Err(format!(
                        "{name}: a consensus velocity block belongs to the root component ({}), not to {}",
                        names.component(0),
                        names.component(*c)
                    ));
                }
                alike(comp, *pin)?;
                let e = faer::Mat::from_fn(1, 1, |_, _| -fleet.eta2 * pin);
                check(&e, &faer::Mat::zeros(1, 1))?;
                found[*c].velocity.push(k);
            }
            BlockKind::Mode {
                component: c,
                b: pin,
                center,
                radius,
                real,
                count,
            } => {
                let comp = component(*c)?;
                alike(comp, *pin)?;
                let center = C64::new(center[0], center[1]);
                let own = disk_system(center, *pin, *real, fleet.eta1, fleet.eta2);
                check(&own.e, &own.f)?;
                found[*c].modes.push((
                    k,
                    Disk {
                        center,
                        radius: *radius,
                        count: *count,
                        real: *real,
                    },
                ));
            }
            BlockKind::States { .. } => {
                return Err(format!(
                "{name}: a `states` block belongs to a general system, but {topology} is a fleet"
            ))
            }
            BlockKind::Full => {
                return Err(format!(
                    "{name}: a full block must be the only block of a certificate"
                ))
            }
        }
    }
    let mut disks = 0;
    for (c, f) in comps.iter().zip(&found) {
        let who = names.component(c.index);
        if let [first, second, ..] = f.whole.as_slice() {
            return Err(format!(
                "certificate.blocks[{second}] ({who} whole): a second block for {who}, which \
                 certificate.blocks[{first}] already certifies whole (a duplicated block)"
            ));
        }
        if let Some(&w) = f.whole.first() {
            let extra = f
                .velocity
                .iter()
                .chain(f.modes.iter().map(|(k, _)| k))
                .min();
            if let Some(&k) = extra {
                return Err(format!(
                    "{}: {who} is already certified whole by certificate.blocks[{w}] (an extra block)",
                    names.block(k, &cert.blocks[k].part)
                ));
            }
            continue;
        }
        if let [_, second, ..] = f.velocity.as_slice() {
            return Err(format!(
                "{}: a second consensus velocity block of {who} (a duplicated block)",
                names.block(*second, &cert.blocks[*second].part)
            ));
        }
        let modes: Vec<usize> = f.modes.iter().map(|(k, _)| *k).collect();
        let pinned_root = c.root && c.pinned_alike.is_some_and(|b| b > 0.0);
        if f.modes.is_empty() && f.velocity.is_empty() {
            if component_system(fleet, c).dim() == 0 {
                continue; // a single unpinned leader: no state left in reduced coordinates
            }
            return Err(format!(
                "{who} is covered by no block of the certificate (a missing block): it needs one `component` \
                 block, or its `mode` blocks{}",
                if pinned_root {
                    " and its consensus `velocity` block"
                } else {
                    ""
                }
            ));
        }
        if pinned_root && f.velocity.is_empty() {
            return Err(format!(
                "{who}: the consensus velocity block of the pinned root is missing (a missing block; its mode \
                 blocks are {})",
                list(&modes)
            ));
        }
        let own: Vec<Disk> = f.modes.iter().map(|(_, d)| *d).collect();
        let usage = cover_usage(c, &own).map_err(|why| {
            format!(
                "{who} is not covered by its mode blocks ({}): {why} (a missing block, or a disk too small or \
                 off its eigenvalue)",
                if modes.is_empty() {
                    "none".to_string()
                } else {
                    list(&modes)
                }
            )
        })?;
        if let Some(i) = usage.iter().position(|&u| u == 0) {
            let k = modes[i];
            return Err(format!(
                "{}: its disk holds no eigenvalue of L_CC of {who} that another of its mode blocks does not \
                 already cover (an extra or duplicated block)",
                names.block(k, &cert.blocks[k].part)
            ));
        }
        disks += own.len();
    }
    let plural =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    Ok(format!(
        "the split rebuilt from it matches the certificate's {}: {} (an exact permutation of the ships), \
         every block's E and F equal to the rebuilt ones{}",
        plural(cert.blocks.len(), "block", "blocks"),
        plural(comps.len(), "component", "components"),
        if disks > 0 {
            format!(
                ", and its {} contain every eigenvalue of their component's L_CC (independent rigorous enclosures)",
                plural(disks, "mode disk", "mode disks")
            )
        } else {
            String::new()
        }
    ))
}

/// Ties the `states` blocks of a certificate of the general system `sys` to the strongly
/// connected components of its state graph.
pub(super) fn bind_states(
    sys: &DelaySystem,
    cert: &Certificate,
    systems: &[DelaySystem],
    names: &Names,
    topology: &str,
) -> Result<String, String> {
    let st = Structure::of_system(sys);
    let n = sys.dim();
    let mut of_state = vec![usize::MAX; n];
    let mut members: Vec<Vec<usize>> = Vec::with_capacity(st.factors.len());
    for (c, b) in st.factors.iter().enumerate() {
        if let crate::structure::FactorKind::States { states } = &b.kind {
            for &s in states {
                if let Some(slot) = of_state.get_mut(s) {
                    *slot = c;
                }
            }
            members.push(states.clone());
        }
    }
    let show = |states: &[usize]| {
        let s: Vec<String> = states.iter().take(8).map(|x| x.to_string()).collect();
        let more = if states.len() > 8 { ", ..." } else { "" };
        format!("{{{}{more}}}", s.join(", "))
    };
    let mut covered: Vec<Option<usize>> = vec![None; members.len()];
    let rebuilt = format!("the submatrix rebuilt from {topology}");
    for (k, (b, stored)) in cert.blocks.iter().zip(systems).enumerate() {
        let name = names.block(k, &b.part);
        let BlockKind::States { states } = &b.part else {
            return Err(format!(
                "{name}: a block of a fleet, but {topology} gives a general system (its blocks are `states`)"
            ));
        };
        if let Some(&s) = states.iter().find(|&&s| s >= n) {
            return Err(format!(
                "{name}: state {s} does not exist (the system has {n} states, 0 to {})",
                n.saturating_sub(1)
            ));
        }
        let c = states.first().map(|&s| of_state[s]);
        let Some(c) = c.filter(|&c| c != usize::MAX) else {
            return Err(format!("{name}: part.states is empty"));
        };
        let mut sorted = states.clone();
        sorted.sort_unstable();
        if sorted != members[c] {
            return Err(format!(
                "{name}: part.states is not one strongly connected set of states of the system; state {} \
                 belongs to {}",
                states[0],
                show(&members[c])
            ));
        }
        if let Some(j) = covered[c] {
            return Err(format!(
                "{name}: the states {} are already certified by certificate.blocks[{j}] (a duplicated block)",
                show(&members[c])
            ));
        }
        covered[c] = Some(k);
        let m = states.len();
        let e = faer::Mat::from_fn(m, m, |i, j| sys.e[(states[i], states[j])]);
        let f = faer::Mat::from_fn(m, m, |i, j| sys.f[(states[i], states[j])]);
        equal(&format!("{name}: E"), &stored.e, &e, &rebuilt)?;
        equal(&format!("{name}: F"), &stored.f, &f, &rebuilt)?;
    }
    if let Some(c) = covered.iter().position(Option::is_none) {
        return Err(format!(
            "the states {} of the system are in no block of the certificate (a missing block)",
            show(&members[c])
        ));
    }
    Ok(format!(
        "the {} strongly connected sets of states rebuilt from it (an exact permutation) are the \
         certificate's blocks, each with E and F equal to the rebuilt submatrices",
        members.len()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Plant;
    use crate::report::BlockCertificate;
    use crate::structure::components::components;
    use crate::structure::enclosure::{enclose, Enclosure};

    fn fig2() -> (Fleet, Vec<Component>, Names) {
        let topo = crate::model::topology::load("topologies/tao2025-fig2.json").unwrap();
        let Plant::Fleet(fleet) = topo.plant else {
            panic!("a fleet")
        };
        let comps = components(&fleet).unwrap();
        let names = Names {
            components: comps
                .iter()
                .map(|c| c.ships.iter().map(|&i| fleet.names[i].clone()).collect())
                .collect(),
        };
        (fleet, comps, names)
    }

    fn block(k: usize, part: BlockKind) -> BlockCertificate {
        BlockCertificate {
            block: k,
            part,
            delay: 1.0,
            E: Vec::new(),
            F: Vec::new(),
            unknowns: Default::default(),
            margin: 0.0,
            proven_margin: None,
        }
    }

    /// The split `certify` would prove, built here from the rebuilt fleet: the root's velocity,
    /// then every enclosure disk with E and F at its centre.
    fn split_of(fleet: &Fleet, comps: &[Component]) -> (Certificate, Vec<DelaySystem>) {
        let mut parts = Vec::new();
        let mut systems = Vec::new();
        for c in comps {
            let b = c.pinned_alike.unwrap();
            if c.root {
                parts.push(BlockKind::Velocity {
                    component: c.index,
                    b,
                });
                systems.push(DelaySystem {
                    e: faer::Mat::from_fn(1, 1, |_, _| -fleet.eta2 * b),
                    f: faer::Mat::zeros(1, 1),
                    formulation: Formulation::General,
                });
            }
            let Enclosure::Disks(disks) = enclose(c) else {
                panic!("Fig. 2's components are enclosed")
            };
            for d in disks {
                parts.push(BlockKind::Mode {
                    component: c.index,
                    b,
                    center: [d.center.re, d.center.im],
                    radius: d.radius,
                    real: d.real,
                    count: d.count,
                });
                systems.push(disk_system(d.center, b, d.real, fleet.eta1, fleet.eta2));
            }
        }
        let blocks = parts
            .into_iter()
            .enumerate()
            .map(|(k, p)| block(k, p))
            .collect();
        let cert = Certificate {
            criterion: "eq66".into(),
            coverage: crate::criteria::Coverage::ConstantInterval,
            delay: 1.0,
            blocks,
        };
        (cert, systems)
    }

    fn bind(
        fleet: &Fleet,
        comps: &[Component],
        cert: &Certificate,
        systems: &[DelaySystem],
        names: &Names,
    ) -> Result<String, String> {
        bind_fleet(
            fleet,
            comps,
            cert,
            systems,
            Formulation::Reduced,
            names,
            "fig2.json",
        )
    }

    #[test]
    fn the_split_of_fig2_binds_and_a_foreign_pinning_gain_does_not() {
        let (fleet, comps, names) = fig2();
        let (cert, systems) = split_of(&fleet, &comps);
        let detail = bind(&fleet, &comps, &cert, &systems, &names).unwrap();
        assert!(detail.contains("6 blocks: 4 components"), "{detail}");
        // A mode block built consistently with b = 0.9 (E and F of that disk): the fleet's
        // ships of {asv5, asv6} are pinned 0.8.
        let (mut cert, mut systems) = (cert.clone(), systems.clone());
        let k = 5;
        let BlockKind::Mode { center, real, .. } = cert.blocks[k].part.clone() else {
            panic!("block 5 is a mode")
        };
        if let BlockKind::Mode { b, .. } = &mut cert.blocks[k].part {
            *b = 0.9;
        }
        systems[k] = disk_system(C64::new(center[0], center[1]), 0.9, real, 0.73, 1.02);
        let why = bind(&fleet, &comps, &cert, &systems, &names).unwrap_err();
        assert!(
            why.starts_with("certificate.blocks[5] (mode mu = 3")
                && why.contains(
                    "part.b = 0.9, but every ship of component 3 {asv5, asv6} has pinning gain 0.8"
                ),
            "{why}"
        );
    }

    #[test]
    fn the_paper_formulation_and_foreign_kinds_are_refused() {
        let (fleet, comps, names) = fig2();
        let (cert, systems) = split_of(&fleet, &comps);
        let why = bind_fleet(
            &fleet,
            &comps,
            &cert,
            &systems,
            Formulation::Paper,
            &names,
            "fig2.json",
        )
        .unwrap_err();
        assert!(why.starts_with("settings.formulation = paper"), "{why}");
        let mut states = cert.clone();
        states.blocks[3].part = BlockKind::States { states: vec![0] };
        let why = bind(&fleet, &comps, &states, &systems, &names).unwrap_err();
        assert!(
            why.starts_with(
                "certificate.blocks[3] (states {0}): a `states` block belongs to a general system"
            ),
            "{why}"
        );
    }

    /// `x0 <-> x1` strongly connected, `x2` driven by them: two sets of states.
    fn three_states() -> DelaySystem {
        let e = faer::Mat::from_fn(3, 3, |i, j| match (i, j) {
            (0, 0) | (1, 1) | (2, 2) => -2.0,
            (0, 1) => 0.5,
            _ => 0.0,
        });
        let f = faer::Mat::from_fn(3, 3, |i, j| match (i, j) {
            (1, 0) => -0.25,
            (2, 1) => 0.125,
            _ => 0.0,
        });
        DelaySystem {
            e,
            f,
            formulation: Formulation::General,
        }
    }

    fn states_cert(sys: &DelaySystem, sets: &[Vec<usize>]) -> (Certificate, Vec<DelaySystem>) {
        let systems = sets
            .iter()
            .map(|s| {
                let m = s.len();
                let at = |a: &faer::Mat<f64>, i: usize, j: usize| {
                    if s[i] < a.nrows() && s[j] < a.nrows() {
                        a[(s[i], s[j])]
                    } else {
                        0.0 // a state that does not exist
                    }
                };
                DelaySystem {
                    e: faer::Mat::from_fn(m, m, |i, j| at(&sys.e, i, j)),
                    f: faer::Mat::from_fn(m, m, |i, j| at(&sys.f, i, j)),
                    formulation: Formulation::General,
                }
            })
            .collect();
        let cert = Certificate {
            criterion: "eq66".into(),
            coverage: crate::criteria::Coverage::ConstantInterval,
            delay: 1.0,
            blocks: sets
                .iter()
                .enumerate()
                .map(|(k, s)| block(k, BlockKind::States { states: s.clone() }))
                .collect(),
        };
        (cert, systems)
    }

    #[test]
    fn state_blocks_bind_once_each_and_exactly() {
        let sys = three_states();
        let names = Names::default();
        let bind = |sets: &[Vec<usize>]| {
            let (cert, systems) = states_cert(&sys, sets);
            bind_states(&sys, &cert, &systems, &names, "sys.json")
        };
        bind(&[vec![0, 1], vec![2]]).unwrap();
        // The same set in another order is the same block up to a permutation of its states.
        bind(&[vec![2], vec![1, 0]]).unwrap();
        let why = bind(&[vec![0, 1]]).unwrap_err();
        assert!(
            why.contains("the states {2} of the system are in no block"),
            "{why}"
        );
        let why = bind(&[vec![0, 1], vec![2], vec![2]]).unwrap_err();
        assert!(
            why.starts_with("certificate.blocks[2] (states {2}): the states {2} are already certified by certificate.blocks[1]"),
            "{why}"
        );
        let why = bind(&[vec![0], vec![1], vec![2]]).unwrap_err();
        assert!(
            why.starts_with(
                "certificate.blocks[0] (states {0}): part.states is not one strongly connected set"
            ) && why.contains("belongs to {0, 1}"),
            "{why}"
        );
        let why = bind(&[vec![0, 1, 2]]).unwrap_err();
        assert!(why.contains("is not one strongly connected set"), "{why}");
        let why = bind(&[vec![0, 1], vec![7]]).unwrap_err();
        assert!(why.contains("state 7 does not exist"), "{why}");
        // A stored E that is not the submatrix.
        let (cert, mut systems) = states_cert(&sys, &[vec![0, 1], vec![2]]);
        systems[0].e[(0, 1)] = 0.25;
        let why = bind_states(&sys, &cert, &systems, &names, "sys.json").unwrap_err();
        assert!(
            why.starts_with("certificate.blocks[0] (states {0, 1}): E[0][1] = 0.25 but the submatrix rebuilt from sys.json has 0.5"),
            "{why}"
        );
    }
}
