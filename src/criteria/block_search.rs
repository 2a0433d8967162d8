//! The delay search over the blocks of a block-triangular system (docs/math.md section 4a).
//!
//! When `w' = E w + F w(t - tau)` splits into diagonal blocks `(E_k, F_k)` (strongly connected
//! components, Laplacian modes), the composition lemma makes the whole certified at h when every
//! block is certified at some `h_k >= h` (a certificate at `h_k` covers every delay of its class
//! in `[0, h_k]`), so the whole's certified delay is the minimum over blocks. Bisecting every
//! block would waste solves: most blocks are certified far beyond the binding one. Instead:
//!
//! 1. order the blocks by their exact delay margins, as the caller computed them (the smallest
//!    is the likely binding block; blocks stable for every delay last);
//! 2. bisect the first block to its certified delay `h`;
//! 3. check every other block at `h` (one solve each, in parallel); a block certified there is
//!    done;
//! 4. if some failed, bisect below `h` only the failed block with the smallest exact margin, to
//!    `h' < h`, and check the other failed ones at `h'`; repeat until none fails. Each round
//!    settles at least one block, and usually the first one settles every other: one bisection
//!    and one solve per block in all.
//!
//! Every accepted certificate is proven exactly, as in [`super::proven_search`]. Blocks whose
//! `(E_k, F_k)` and proof target are bitwise identical are solved once (repeated Laplacian
//! eigenvalues, identical followers of a tree).

use std::collections::HashMap;

use rayon::prelude::*;

use super::ksection::{ProbeResult, SearchOutcome, SearchSettings};
use super::proven_search::{
    certify_as, probe_as, Certification, KnownBound, Refusal, Rejection, Stop, Target,
};
use super::Criterion;
use crate::model::DelaySystem;

/// One block to certify: its system and what is known of its exact margin.
#[derive(Clone, Copy, Debug)]
pub struct BlockTask<'a> {
    /// `(E_k, F_k)`.
    pub system: &'a DelaySystem,
    /// Its exact margin (or that it is unbounded, or unstable without delay).
    pub bound: KnownBound,
    /// What each certificate's exact proof must cover (a mode block: its eigenvalue disk).
    pub target: Target,
}

/// The certification of every block and of the whole.
#[derive(Clone, Debug)]
pub struct BlocksCertification {
    /// One certification per block, in the blocks' order. A block checked only at the candidate
    /// delay has a one-probe search whose `lower` is that delay.
    pub blocks: Vec<Certification>,
    /// The certified delay of the whole: the smallest block delay (0 when a block has none).
    pub certified: f64,
    /// The block that sets it (`None` when there are no blocks).
    pub binding: Option<usize>,
    /// SDP solves over all blocks (identical blocks counted once).
    pub solves: usize,
}

impl BlocksCertification {
    /// The certification of an undecomposed system: one block.
    pub fn single(c: Certification) -> BlocksCertification {
        BlocksCertification {
            certified: c.certified_delay(),
            binding: Some(0),
            solves: c.search.probes,
            blocks: vec![c],
        }
    }

    /// True when some block's search was stopped early (time limit, interrupt).
    pub fn stopped(&self) -> bool {
        self.blocks.iter().any(|c| c.search.stopped)
    }

    /// True when every block has a proven certificate.
    pub fn complete(&self) -> bool {
        !self.blocks.is_empty() && self.blocks.iter().all(|c| c.certificate.is_some())
    }
}

/// How the likely binding block (the one with the smallest exact margin) is searched, given its
/// index and block: [`certify_blocks`] uses the plain search of [`certify_as`];
/// `--criterion best` hands in the certification its ladder already climbed on that block.
pub type FirstSearch<'a> = &'a (dyn Fn(usize, &BlockTask) -> Certification + Sync);

/// A search of one probe at `tau` (a block checked at the candidate delay).
fn single_probe(
    sys: &DelaySystem,
    criterion: &dyn Criterion,
    tau: f64,
    stop: &Stop,
    target: &Target,
) -> Certification {
    if stop.now() {
        return Certification {
            criterion: criterion.spec(),
            search: SearchOutcome {
                lower: 0.0,
                upper: tau,
                probes: 0,
                trace: Vec::new(),
                inconclusive: Vec::new(),
                converged: false,
                stopped: true,
            },
            certificate: None,
            rejections: Vec::new(),
            refused: Vec::new(),
        };
    }
    let p = probe_as(sys, criterion, tau, target);
    let proven = matches!(p.result, ProbeResult::Proven { .. });
    let inconclusive = match &p.result {
        ProbeResult::Inconclusive { detail } => vec![(tau, detail.clone())],
        _ => Vec::new(),
    };
    Certification {
        criterion: criterion.spec(),
        search: SearchOutcome {
            lower: if proven { tau } else { 0.0 },
            upper: tau,
            probes: 1,
            trace: vec![(tau, p.result.clone())],
            inconclusive,
            converged: proven,
            stopped: false,
        },
        certificate: p.certificate,
        rejections: p.rejection.into_iter().collect::<Vec<Rejection>>(),
        refused: p
            .refused
            .map(|reason| vec![Refusal { delay: tau, reason }])
            .unwrap_or_default(),
    }
}

/// `later` with the record of the earlier, failed searches of the same block in front (an
/// undecided probe there matters for the verdict).
fn absorb(earlier: Option<Certification>, mut later: Certification) -> Certification {
    if let Some(prev) = earlier {
        later.search.trace.splice(0..0, prev.search.trace);
        later
            .search
            .inconclusive
            .splice(0..0, prev.search.inconclusive);
        later.search.probes += prev.search.probes;
        later.search.upper = later
            .search
            .upper
            .min(prev.search.upper.max(later.search.lower));
        later.search.stopped |= prev.search.stopped;
        later.rejections.splice(0..0, prev.rejections);
        later.refused.splice(0..0, prev.refused);
    }
    later
}

/// The bits of a block's matrices and target, to solve identical blocks once.
fn key(sys: &DelaySystem, target: &Target) -> Vec<u64> {
    let n = sys.dim();
    let mut k = Vec::with_capacity(2 * n * n + 8);
    k.push(n as u64);
    for m in [&sys.e, &sys.f] {
        for i in 0..n {
            for j in 0..n {
                // +0.0 and -0.0 are the same entry.
                k.push((m[(i, j)] + 0.0).to_bits());
            }
        }
    }
    if let Target::Mode(d) = target {
        for v in [d.eta1, d.eta2, d.b, d.center.re, d.center.im, d.radius] {
            k.push((v + 0.0).to_bits());
        }
        k.push(u64::from(d.real));
    }
    k
}

/// The block searched first: the smallest exact margin (ties: the first). A block unstable
/// without delay counts as margin 0.
pub fn likely_binding(blocks: &[BlockTask]) -> Option<usize> {
    (0..blocks.len()).min_by(|&a, &b| {
        order_key(&blocks[a])
            .total_cmp(&order_key(&blocks[b]))
            .then(a.cmp(&b))
    })
}

fn order_key(b: &BlockTask) -> f64 {
    match b.bound {
        KnownBound::ExactMargin(t) => t,
        KnownBound::Unbounded => f64::INFINITY,
        KnownBound::DelayFreeUnstable => 0.0,
    }
}

/// Certifies every block (see the module documentation for the order of work).
/// `progress(block, count, delay, result)` is called after every solve.
pub fn certify_blocks(
    blocks: &[BlockTask],
    criterion: &dyn Criterion,
    settings: &SearchSettings,
    stop: &Stop,
    progress: &(dyn Fn(usize, usize, f64, &ProbeResult) + Sync),
) -> BlocksCertification {
    let first = |i: usize, b: &BlockTask| {
        certify_as(
            b.system,
            criterion,
            b.bound,
            settings,
            stop,
            &b.target,
            &|k, tau, r| progress(i, k, tau, r),
        )
    };
    certify_blocks_from(blocks, criterion, settings, stop, &first, progress)
}

/// [`certify_blocks`] with the first block (the likely binding one) searched by `first`.
pub fn certify_blocks_from(
    blocks: &[BlockTask],
    criterion: &dyn Criterion,
    settings: &SearchSettings,
    stop: &Stop,
    first: FirstSearch,
    progress: &(dyn Fn(usize, usize, f64, &ProbeResult) + Sync),
) -> BlocksCertification {
    let n = blocks.len();
    if n == 0 {
        return BlocksCertification {
            blocks: Vec::new(),
            certified: 0.0,
            binding: None,
            solves: 0,
        };
    }
    // Identical blocks share one certification.
    let mut first_of: HashMap<Vec<u64>, usize> = HashMap::new();
    let representative: Vec<usize> = blocks
        .iter()
        .enumerate()
        .map(|(i, b)| *first_of.entry(key(b.system, &b.target)).or_insert(i))
        .collect();
    let unique: Vec<usize> = (0..n).filter(|&i| representative[i] == i).collect();

    // Any block unstable without delay: nothing is certifiable, no solve needed.
    let mut results: Vec<Option<Certification>> = vec![None; n];
    let unstable = unique
        .iter()
        .copied()
        .find(|&i| blocks[i].bound == KnownBound::DelayFreeUnstable);
    let mut order = unique.clone();
    order.sort_by(|&a, &b| {
        order_key(&blocks[a])
            .total_cmp(&order_key(&blocks[b]))
            .then(a.cmp(&b))
    });
    let mut solves = 0;
    // The block whose own bisection set the current candidate delay: the binding block when
    // others tie with it (they were only checked at its delay).
    let mut setter = 0;
    if let Some(u) = unstable {
        results[u] = Some(certify_as(
            blocks[u].system,
            criterion,
            KnownBound::DelayFreeUnstable,
            settings,
            stop,
            &blocks[u].target,
            &|_, _, _| {},
        ));
    } else {
        // 2. The likely binding block (the same as `likely_binding`: a block identical to an
        // earlier one has the same margin, so the first of the smallest is a representative).
        let f = order[0];
        debug_assert_eq!(Some(f), likely_binding(blocks));
        let c = first(f, &blocks[f]);
        solves += c.search.probes;
        let mut h = c.certified_delay();
        results[f] = Some(c);
        setter = f;
        let mut pending: Vec<usize> = order[1..].to_vec();
        while h > 0.0 && !pending.is_empty() {
            // 3. Every pending block at h, in parallel (already in margin order).
            let checked: Vec<(usize, Certification)> = pending
                .par_iter()
                .map(|&i| {
                    let c = single_probe(blocks[i].system, criterion, h, stop, &blocks[i].target);
                    if let Some((_, r)) = c.search.trace.first() {
                        progress(i, 1, h, r);
                    }
                    (i, c)
                })
                .collect();
            solves += checked.iter().map(|(_, c)| c.search.probes).sum::<usize>();
            let mut failed = Vec::new();
            for (i, c) in checked {
                if c.certificate.is_none() {
                    failed.push(i);
                }
                results[i] = Some(absorb(results[i].take(), c));
            }
            if failed.is_empty() || stop.now() {
                break;
            }
            // 4. Bisect, below h, the failed block with the smallest exact margin.
            let g = failed[0];
            let bound = match blocks[g].bound {
                KnownBound::ExactMargin(t) => KnownBound::ExactMargin(t.min(h)),
                _ => KnownBound::ExactMargin(h),
            };
            let c = certify_as(
                blocks[g].system,
                criterion,
                bound,
                settings,
                stop,
                &blocks[g].target,
                &|k, tau, r| progress(g, k, tau, r),
            );
            solves += c.search.probes;
            h = c.certified_delay();
            results[g] = Some(absorb(results[g].take(), c));
            setter = g;
            pending = failed[1..].to_vec();
        }
    }
    // Copies for identical blocks; blocks never reached (after an unstable one, or when the
    // first block certified nothing) get an empty search.
    let empty = || Certification {
        criterion: criterion.spec(),
        search: SearchOutcome {
            lower: 0.0,
            upper: 0.0,
            probes: 0,
            trace: Vec::new(),
            inconclusive: Vec::new(),
            converged: false,
            stopped: stop.now(),
        },
        certificate: None,
        rejections: Vec::new(),
        refused: Vec::new(),
    };
    let blocks_out: Vec<Certification> = (0..n)
        .map(|i| results[representative[i]].clone().unwrap_or_else(empty))
        .collect();
    let (binding, certified) = match unstable {
        Some(u) => (u, 0.0),
        None => {
            let min = blocks_out
                .iter()
                .map(Certification::certified_delay)
                .fold(f64::INFINITY, f64::min);
            let first_min = blocks_out
                .iter()
                .position(|c| c.certified_delay() == min)
                .unwrap_or(0);
            if blocks_out[setter].certified_delay() == min {
                (setter, min)
            } else {
                (first_min, min)
            }
        }
    };
    BlocksCertification {
        blocks: blocks_out,
        certified: if certified.is_finite() {
            certified
        } else {
            0.0
        },
        binding: Some(binding),
        solves,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::criteria::eq66::Eq66;
    use crate::criteria::proven_search::certify;
    use crate::model::Formulation;
    use faer::mat;

    fn second_order(c: f64, k: f64) -> DelaySystem {
        // s^2 + c s + k e^{-s tau}: E = [[0, 1], [0, -c]], F = [[0, 0], [-k, 0]].
        DelaySystem {
            e: mat![[0.0, 1.0], [0.0, -c]],
            f: mat![[0.0, 0.0], [-k, 0.0]],
            formulation: Formulation::General,
        }
    }

    /// Closed-form margin of `s^2 + c s + k e^{-s tau}` (docs/math.md section 7).
    fn margin(c: f64, k: f64) -> f64 {
        let w2 = ((c.powi(4) + 4.0 * k * k).sqrt() - c * c) / 2.0;
        let w = w2.sqrt();
        (c / w).atan() / w
    }

    #[test]
    fn the_minimum_over_blocks_with_few_solves_and_identical_blocks_solved_once() {
        // Three distinct modes (the binding one is the stiffest) and a repeated one.
        let modes = [(1.5, 0.6), (2.5, 1.8), (1.5, 0.6), (3.0, 0.5)];
        let systems: Vec<DelaySystem> = modes.iter().map(|&(c, k)| second_order(c, k)).collect();
        let blocks: Vec<BlockTask> = systems
            .iter()
            .zip(modes)
            .map(|(s, (c, k))| BlockTask {
                system: s,
                bound: KnownBound::ExactMargin(margin(c, k)),
                target: Target::System,
            })
            .collect();
        let s = SearchSettings {
            tolerance: 1e-3,
            ..SearchSettings::default()
        };
        let all = certify_blocks(
            &blocks,
            &Eq66::default(),
            &s,
            &Stop::never(),
            &|_, _, _, _| {},
        );
        // The same answer as certifying each block on its own.
        let alone: Vec<f64> = systems
            .iter()
            .zip(&blocks)
            .map(|(sys, b)| {
                certify(
                    sys,
                    &Eq66::default(),
                    b.bound,
                    &s,
                    &Stop::never(),
                    &|_, _, _| {},
                )
                .certified_delay()
            })
            .collect();
        let want = alone.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(all.complete());
        assert!(
            (all.certified - want).abs() <= 1e-3 * want.min(1.0) + 1e-12,
            "blocks {} vs alone {want} ({alone:?})",
            all.certified
        );
        for (i, b) in all.blocks.iter().enumerate() {
            assert!(b.certified_delay() >= all.certified, "block {i}");
            assert!(
                b.certified_delay() < margin(modes[i].0, modes[i].1),
                "block {i} above its exact margin"
            );
        }
        // The repeated block is block 0's certification, not a second search.
        assert_eq!(all.blocks[2].search.trace, all.blocks[0].search.trace);
        let separate: usize = alone.len() * 10;
        assert!(all.solves < separate, "{} solves", all.solves);
    }

    #[test]
    fn an_unstable_block_certifies_nothing_without_solving() {
        let stable = second_order(1.0, 0.5);
        let unstable = DelaySystem {
            e: mat![[0.1]],
            f: mat![[0.0]],
            formulation: Formulation::General,
        };
        let blocks = [
            BlockTask {
                system: &stable,
                bound: KnownBound::ExactMargin(margin(1.0, 0.5)),
                target: Target::System,
            },
            BlockTask {
                system: &unstable,
                bound: KnownBound::DelayFreeUnstable,
                target: Target::System,
            },
        ];
        let r = certify_blocks(
            &blocks,
            &Eq66::default(),
            &SearchSettings::default(),
            &Stop::never(),
            &|_, _, _, _| {},
        );
        assert_eq!(r.certified, 0.0);
        assert_eq!(r.solves, 0);
        assert_eq!(r.binding, Some(1));
    }
}
