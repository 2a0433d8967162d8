//! The proof of one block of a certificate, dispatched on what the block stands for
//! (docs/math.md sections 4a and 6), and the block's name in messages.
//!
//! - a `mode` block stands for every eigenvalue `mu` of its component's `L_CC` in the disk
//!   `|mu - center| <= radius`, so its unknowns are proven for **every** `mu` in the disk
//!   ([`crate::proof::mode_disk::prove_mode_disk`], the conditions' degree-2 polynomial in `mu`
//!   bounded over the disk), never only at the centre. The block is formed exactly from the
//!   gains `eta1`, `eta2`: the fleet's when the certificate is bound to its input, otherwise
//!   the gains the stored E and F were built with (recovered from them and checked bit for bit:
//!   internal consistency only, and the run says so);
//! - every other block (`full`, `component`, `velocity`, `states`) is a plain delay system whose
//!   stored E and F are proven as they are ([`crate::proof::prove`]); binding them to the fleet
//!   is [`super::bind`]'s job.
//!
//! A proof counts only with a positive proven margin.

use num_complex::Complex64 as C64;

use crate::conditions::Unknowns;
use crate::criteria::Criterion;
use crate::model::DelaySystem;
use crate::proof::mode_disk::ModeDisk;
use crate::proof::{Proof, ProofOutcome, VerifyError};
use crate::report::{BlockCertificate, BlockKind};
use crate::structure::factors::disk_system;

/// Ship names shown for a component before the list is shortened.
const NAMED_SHIPS: usize = 4;

/// The ships of each component, by name, for messages (from the fleet when bound, else from
/// the report's `decomposition.components`).
#[derive(Clone, Debug, Default)]
pub(super) struct Names {
    pub components: Vec<Vec<String>>,
}

impl Names {
    /// `component 3 {asv5, asv6}` (the index of `decomposition.components`).
    pub fn component(&self, c: usize) -> String {
        match self.components.get(c) {
            Some(ships) if !ships.is_empty() => {
                let shown: Vec<&str> = ships.iter().take(NAMED_SHIPS).map(String::as_str).collect();
                if ships.len() > NAMED_SHIPS {
                    format!(
                        "component {c} {{{}, ... ({} ships)}}",
                        shown.join(", "),
                        ships.len()
                    )
                } else {
                    format!("component {c} {{{}}}", shown.join(", "))
                }
            }
            _ => format!("component {c}"),
        }
    }

    /// What a block stands for, in words: `mode mu = 3 (radius 4.2e-14) of component 3 {asv5, asv6}`.
    pub fn part(&self, part: &BlockKind) -> String {
        match part {
            BlockKind::Full => "the whole system".into(),
            BlockKind::Component { component } => format!("{} whole", self.component(*component)),
            BlockKind::Velocity { component, .. } => {
                format!("consensus velocity of {}", self.component(*component))
            }
            BlockKind::Mode {
                component,
                center,
                radius,
                ..
            } => format!(
                "mode mu = {}{} of {}",
                show_mu(C64::new(center[0], center[1])),
                if *radius > 0.0 {
                    format!(" (radius {radius:.1e})")
                } else {
                    String::new()
                },
                self.component(*component)
            ),
            BlockKind::States { states } => {
                let shown: Vec<String> = states.iter().take(8).map(|s| s.to_string()).collect();
                let more = if states.len() > 8 { ", ..." } else { "" };
                format!("states {{{}{more}}}", shown.join(", "))
            }
        }
    }

    /// `certificate.blocks[5] (mode mu = 3 of component 3 {asv5, asv6})`.
    pub fn block(&self, k: usize, part: &BlockKind) -> String {
        format!("certificate.blocks[{k}] ({})", self.part(part))
    }
}

/// `3`, `0.5 + 0.866025j`.
pub(super) fn show_mu(mu: C64) -> String {
    let short = |x: f64| {
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
        if s == "-0" {
            "0".to_string()
        } else {
            s
        }
    };
    if mu.im == 0.0 {
        short(mu.re)
    } else {
        format!(
            "{} {} {}j",
            short(mu.re),
            if mu.im < 0.0 { '-' } else { '+' },
            short(mu.im.abs())
        )
    }
}

/// A block's proof, or why it does not prove its part (the reason names the block).
pub(super) type BlockResult = Result<Proof, String>;

/// Proves block `k` of a certificate at `at`. `sys` and `unknowns` are the block's stored
/// E, F and unknowns, already checked for shape; `gains` are the fleet's `(eta1, eta2)` when the
/// certificate is bound to its input. `named` prefixes reasons with the block's name.
#[allow(clippy::too_many_arguments)]
pub(super) fn prove_block(
    criterion: &dyn Criterion,
    k: usize,
    block: &BlockCertificate,
    sys: &DelaySystem,
    unknowns: &Unknowns,
    at: f64,
    gains: Option<(f64, f64)>,
    names: &Names,
    named: bool,
) -> Result<BlockResult, VerifyError> {
    let name = || names.block(k, &block.part);
    let reject = |reason: String| {
        Ok(Err(if named {
            format!("{}: {reason}", name())
        } else {
            reason
        }))
    };
    let outcome = match &block.part {
        BlockKind::Mode {
            b,
            center,
            radius,
            real,
            ..
        } => {
            if let Some(why) = bad_disk(*b, *center, *radius, *real) {
                return reject(why);
            }
            let dim = if *real { 2 } else { 4 };
            if sys.dim() != dim {
                return reject(format!(
                    "E is {n} x {n}, but the block of a {} has {dim} states",
                    if *real { "real mode" } else { "complex pair" },
                    n = sys.dim()
                ));
            }
            let center = C64::new(center[0], center[1]);
            let (eta1, eta2) = match gains {
                Some(g) => g,
                None => match recover_gains(sys, center, *b, *real, *radius) {
                    Ok(g) => g,
                    Err(why) => return reject(why),
                },
            };
            let disk = ModeDisk {
                eta1,
                eta2,
                b: *b,
                center,
                radius: *radius,
                real: *real,
            };
            criterion.prove_mode_disk(&disk, at, unknowns)?
        }
        BlockKind::Velocity { b, .. } => {
            if !(b.is_finite() && *b > 0.0) {
                return reject(format!(
                    "part.b = {b}: the consensus velocity block is that of a pinned root, b > 0"
                ));
            }
            criterion.prove(sys, at, unknowns)?
        }
        BlockKind::Full | BlockKind::Component { .. } | BlockKind::States { .. } => {
            criterion.prove(sys, at, unknowns)?
        }
    };
    match outcome {
        ProofOutcome::Proven(p) if p.margin > 0.0 => Ok(Ok(p)),
        ProofOutcome::Proven(p) => reject(format!(
            "every condition holds, but the proven margin is {:e}: a certificate needs a positive margin",
            p.margin
        )),
        ProofOutcome::Failed { reason, .. } => reject(reason),
    }
}

/// What is wrong with a mode part's disk, if anything.
fn bad_disk(b: f64, center: [f64; 2], radius: f64, real: bool) -> Option<String> {
    if !(b.is_finite() && b >= 0.0) {
        return Some(format!(
            "part.b = {b}: a pinning gain is a finite number >= 0"
        ));
    }
    if !(center[0].is_finite() && center[1].is_finite()) {
        return Some("part.center is not a finite complex number".into());
    }
    if !(radius.is_finite() && radius >= 0.0) {
        return Some(format!(
            "part.radius = {radius}: a disk's radius is a finite number >= 0"
        ));
    }
    if real && center[1] != 0.0 {
        return Some(format!(
            "part.real = true, but the centre {} is not real: a real mode block holds only real eigenvalues",
            show_mu(C64::new(center[0], center[1]))
        ));
    }
    None
}

/// The gains `(eta1, eta2)` the stored E, F of a mode block were built with: the candidate
/// quotients of their entries and a few neighbouring doubles, kept only when
/// [`disk_system`] rebuilds E (it depends on `eta2` alone) and F (`eta1` alone) exactly.
fn recover_gains(
    sys: &DelaySystem,
    center: C64,
    b: f64,
    real: bool,
    radius: f64,
) -> Result<(f64, f64), String> {
    // (entry of F, its factor of -eta1) and (entry of E, its factor of -eta2).
    let (f_pairs, e_pairs) = if real {
        (
            vec![(sys.f[(1, 0)], center.re)],
            vec![(sys.e[(1, 1)], center.re + b)],
        )
    } else {
        (
            vec![(sys.f[(3, 0)], center.im), (sys.f[(2, 0)], center.re)],
            vec![(sys.e[(3, 2)], center.im), (sys.e[(2, 2)], center.re + b)],
        )
    };
    let builds = |eta1: f64, eta2: f64| disk_system(center, b, real, eta1, eta2);
    let same = |a: &faer::Mat<f64>, c: &faer::Mat<f64>| {
        (0..a.nrows()).all(|i| (0..a.ncols()).all(|j| a[(i, j)] == c[(i, j)]))
    };
    let eta1 = find_gain(&f_pairs, radius, |g| same(&builds(g, 1.0).f, &sys.f));
    let eta2 = find_gain(&e_pairs, radius, |g| same(&builds(1.0, g).e, &sys.e));
    match (eta1, eta2) {
        (Some(a), Some(c)) => Ok((a, c)),
        (a, _) => Err(format!(
            "its {} not the mode block of its disk for any gain {} (E and F must be the block of \
             docs/math.md section 4a at the disk's centre; pass --topology to prove it with the fleet's gains)",
            if a.is_none() { "F is" } else { "E is" },
            if a.is_none() { "eta1" } else { "eta2" },
        )),
    }
}

/// A gain `g > 0` with `matches(g)`, tried from `-entry / factor` outwards by a few doubles for
/// each pair with a nonzero factor. With no such pair every gain gives the same matrix, which
/// then determines the block only at a single point (`radius` 0).
fn find_gain(pairs: &[(f64, f64)], radius: f64, matches: impl Fn(f64) -> bool) -> Option<f64> {
    let mut any = false;
    for &(entry, factor) in pairs {
        if factor == 0.0 {
            continue;
        }
        any = true;
        let guess = -entry / factor;
        if !(guess.is_finite() && guess > 0.0) {
            continue;
        }
        let (mut up, mut down) = (guess, guess);
        for _ in 0..8 {
            for g in [up, down] {
                if g > 0.0 && matches(g) {
                    return Some(g);
                }
            }
            up = up.next_up();
            down = down.next_down();
        }
    }
    (!any && radius == 0.0 && matches(1.0)).then_some(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::criteria::eq66::Eq66;

    fn mode_block(center: [f64; 2], real: bool, eta1: f64, eta2: f64, b: f64) -> DelaySystem {
        disk_system(C64::new(center[0], center[1]), b, real, eta1, eta2)
    }

    #[test]
    fn the_gains_of_a_mode_block_are_recovered_bit_for_bit() {
        for (center, real) in [
            ([3.0, 0.0], true),
            ([30.438536, 0.0], true),
            ([0.5000000000000002, 0.8660254037844385], false),
            ([1.9999999999999996, 0.0], false),
        ] {
            for (eta1, eta2, b) in [(0.73, 1.02, 0.8), (0.1, 7.3, 0.0), (1e-3, 0.3, 2.5)] {
                let sys = mode_block(center, real, eta1, eta2, b);
                let (g1, g2) = recover_gains(&sys, C64::new(center[0], center[1]), b, real, 1e-9)
                    .expect("recovered");
                let again = mode_block(center, real, g1, g2, b);
                assert!(same_matrix(&again.e, &sys.e) && same_matrix(&again.f, &sys.f));
                assert!((g1 - eta1).abs() <= 1e-12 * eta1 && (g2 - eta2).abs() <= 1e-12 * eta2);
            }
        }
    }

    fn same_matrix(a: &faer::Mat<f64>, b: &faer::Mat<f64>) -> bool {
        (0..a.nrows()).all(|i| (0..a.ncols()).all(|j| a[(i, j)] == b[(i, j)]))
    }

    #[test]
    fn a_block_that_is_no_mode_block_has_no_gains() {
        let mut sys = mode_block([3.0, 0.0], true, 0.73, 1.02, 0.8);
        sys.e[(0, 1)] = 0.5; // no gain builds a 0.5 there
        let why = recover_gains(&sys, C64::new(3.0, 0.0), 0.8, true, 0.0).unwrap_err();
        assert!(why.contains("E is not the mode block"), "{why}");
        let mut sys = mode_block([3.0, 0.0], true, 0.73, 1.02, 0.8);
        sys.f[(1, 0)] = 2.0; // a positive entry would need eta1 < 0
        let why = recover_gains(&sys, C64::new(3.0, 0.0), 0.8, true, 0.0).unwrap_err();
        assert!(why.contains("F is not the mode block"), "{why}");
    }

    /// The mode at the centre proves nothing about a wider disk: the proof is over the disk.
    #[test]
    fn a_mode_block_is_proven_over_its_disk_not_at_its_centre() {
        let (eta1, eta2, b) = (0.73, 1.02, 0.8);
        let sys = mode_block([3.0, 0.0], true, eta1, eta2, b);
        let unknowns = match Eq66::default().solve(&sys, 1.7, 0) {
            crate::criteria::SolveOutcome::Feasible(s) => s.unknowns,
            other => panic!("{other:?}"),
        };
        let block = |radius: f64| BlockCertificate {
            block: 0,
            part: BlockKind::Mode {
                component: 0,
                b,
                center: [3.0, 0.0],
                radius,
                real: true,
                count: 1,
            },
            delay: 1.7,
            E: vec![],
            F: vec![],
            unknowns: Default::default(),
            margin: 0.0,
            proven_margin: None,
        };
        let names = Names::default();
        let at_centre = prove_block(
            &Eq66::default(),
            0,
            &block(0.0),
            &sys,
            &unknowns,
            1.7,
            Some((eta1, eta2)),
            &names,
            true,
        )
        .unwrap();
        assert!(at_centre.is_ok(), "{at_centre:?}");
        // The same certificate at the same centre, claimed for a disk reaching mu = 4: refused.
        let wide = prove_block(
            &Eq66::default(),
            0,
            &block(1.0),
            &sys,
            &unknowns,
            1.7,
            Some((eta1, eta2)),
            &names,
            true,
        )
        .unwrap();
        let why = wide.unwrap_err();
        assert!(
            why.starts_with("certificate.blocks[0] (mode mu = 3 (radius 1.0e0) of component 0): ")
                && why.contains("does not cover the disk"),
            "{why}"
        );
        // Unbound: the gains come from the stored E and F, with the same answers.
        let unbound = prove_block(
            &Eq66::default(),
            0,
            &block(0.0),
            &sys,
            &unknowns,
            1.7,
            None,
            &names,
            true,
        )
        .unwrap();
        assert!(unbound.is_ok(), "{unbound:?}");
    }
}
