//! The verdict of a certify run (docs/formats.md, "verdict"), as a pure function of what the
//! search established, so that every rule is a unit test.
//!
//! A proof is a proof: a certified delay that meets the requirement is `certified` whatever else
//! happened. Everything else must be *settled* to be reported as a "no": a block's search
//! settles a miss at delay `d` when it closed its bracket to the tolerance, or decided the
//! criterion infeasible at a delay `<= d` (feasibility is monotone in the delay for every
//! criterion shipped, docs/math.md section 4), or when `d` is at or beyond the block's exact
//! margin (no sound certificate reaches it). A miss that no block settles — the run was stopped,
//! a probe below `d` was undecided, or every probe was undecided and the search ran out of
//! probes — is `inconclusive`: a longer or luckier search might have met the requirement.

use crate::criteria::block_search::BlocksCertification;
use crate::criteria::proven_search::KnownBound;
use crate::report::Verdict;

/// What one block's search established.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockFacts {
    /// Its largest proven delay (0 when none).
    pub certified: f64,
    /// Its bracket closed to the search tolerance.
    pub converged: bool,
    /// The smallest delay the solver decided is not certifiable (infinity when none).
    pub decided_no: f64,
    /// The smallest delay no certificate can reach: its exact margin, 0 when it is unstable
    /// without delay, infinity when unbounded or unknown.
    pub limit: f64,
    /// Undecided probes below `decided_no` (above it they change no answer).
    pub undecided: Vec<f64>,
}

impl BlockFacts {
    /// A miss at delay `d` is settled by this block: it certifies less than `d`, and nothing in
    /// `(certified, d]` could be certified (bracket closed, a decided "no" at or below `d`, or `d`
    /// beyond what any certificate reaches).
    fn settles_miss(&self, d: f64) -> bool {
        self.certified < d && (self.converged || self.decided_no <= d || self.limit <= d)
    }

    /// An undecided probe at or below `d` could have changed the answer.
    fn undecided_at_or_below(&self, d: f64) -> bool {
        self.undecided.iter().any(|t| *t <= d)
    }
}

/// Everything the verdict is decided from.
#[derive(Clone, Debug, PartialEq)]
pub struct VerdictFacts {
    /// One entry per block of the certificate's split.
    pub blocks: Vec<BlockFacts>,
    /// The certified delay of the whole (the smallest block delay; 0 when none).
    pub certified: f64,
    /// The required delay, when there is one.
    pub required: Option<f64>,
    /// The run was stopped early (time limit, interrupt).
    pub stopped: bool,
    /// Stability without delay could not be decided (a proven certificate would settle it).
    pub delay_free_undecided: bool,
}

impl VerdictFacts {
    /// The facts of a finished search: each block's certification and what is known of its
    /// exact margin (`bounds`, in the blocks' order).
    pub fn of(
        certification: &BlocksCertification,
        bounds: &[KnownBound],
        required: Option<f64>,
        stopped: bool,
        delay_free_undecided: bool,
    ) -> VerdictFacts {
        let blocks = certification
            .blocks
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let decided_no = c.search.smallest_decided_infeasible();
                BlockFacts {
                    certified: c.certified_delay(),
                    converged: c.search.converged,
                    decided_no,
                    limit: match bounds.get(k) {
                        Some(KnownBound::ExactMargin(t)) => *t,
                        Some(KnownBound::DelayFreeUnstable) => 0.0,
                        Some(KnownBound::Unbounded) | None => f64::INFINITY,
                    },
                    undecided: c
                        .search
                        .inconclusive
                        .iter()
                        .map(|(t, _)| *t)
                        .filter(|t| *t < decided_no)
                        .collect(),
                }
            })
            .collect();
        VerdictFacts {
            blocks,
            certified: certification.certified,
            required,
            stopped,
            delay_free_undecided,
        }
    }
}

/// The verdict (module doc for the rules).
pub fn verdict(f: &VerdictFacts) -> Verdict {
    let proven = f.certified > 0.0;
    match f.required {
        Some(d) if proven && f.certified >= d => Verdict::Certified,
        Some(d) => {
            let settled = !f.stopped
                && !f.blocks.iter().any(|b| b.undecided_at_or_below(d))
                && f.blocks.iter().any(|b| b.settles_miss(d));
            match (settled, proven) {
                (false, _) => Verdict::Inconclusive,
                (true, true) => Verdict::RequirementNotMet,
                (true, false) => Verdict::NotCertified,
            }
        }
        None if proven => Verdict::Certified,
        None => {
            // Nothing proven: a "no" needs a block that settles nothing at all (any delay).
            let settled = !f.stopped
                && !f.delay_free_undecided
                && !f.blocks.iter().any(|b| !b.undecided.is_empty())
                && f.blocks.iter().any(|b| b.settles_miss(f64::MIN_POSITIVE));
            if settled {
                Verdict::NotCertified
            } else {
                Verdict::Inconclusive
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(certified: f64, converged: bool, decided_no: f64, limit: f64) -> BlockFacts {
        BlockFacts {
            certified,
            converged,
            decided_no,
            limit,
            undecided: Vec::new(),
        }
    }

    fn facts(blocks: Vec<BlockFacts>, required: Option<f64>) -> VerdictFacts {
        let certified = blocks
            .iter()
            .map(|b| b.certified)
            .fold(f64::INFINITY, f64::min);
        VerdictFacts {
            blocks,
            certified: if certified.is_finite() {
                certified
            } else {
                0.0
            },
            required,
            stopped: false,
            delay_free_undecided: false,
        }
    }

    #[test]
    fn a_met_requirement_is_certified_even_when_stopped() {
        let mut f = facts(vec![block(1.7, false, f64::INFINITY, 2.55)], Some(1.2));
        f.stopped = true;
        assert_eq!(verdict(&f), Verdict::Certified);
        assert_eq!(
            verdict(&facts(vec![block(1.7, true, 1.71, 2.55)], None)),
            Verdict::Certified
        );
    }

    #[test]
    fn a_converged_miss_is_requirement_not_met() {
        let f = facts(vec![block(1.7698, true, 1.7699, 2.55)], Some(2.0));
        assert_eq!(verdict(&f), Verdict::RequirementNotMet);
    }

    /// The reproducer `certify-all-undecided-verdict-not-certified.json`: every probe undecided,
    /// none decided infeasible, the probe cap reached far above the requirement.
    #[test]
    fn an_unsettled_miss_is_inconclusive() {
        let mut b = block(0.0, false, f64::INFINITY, 2e24);
        b.undecided = vec![9.6e9, 1.9e10];
        let f = facts(vec![b.clone()], Some(1.2));
        assert_eq!(verdict(&f), Verdict::Inconclusive);
        b.undecided.clear();
        assert_eq!(
            verdict(&facts(vec![b.clone()], Some(1.2))),
            Verdict::Inconclusive
        );
        assert_eq!(verdict(&facts(vec![b], None)), Verdict::Inconclusive);
    }

    #[test]
    fn a_decided_no_or_the_exact_margin_below_the_requirement_settles_it() {
        let decided = block(0.9, false, 1.0, 6.17);
        assert_eq!(
            verdict(&facts(vec![decided], Some(1.2))),
            Verdict::RequirementNotMet
        );
        let margin = block(1.7, false, f64::INFINITY, 2.55);
        assert_eq!(
            verdict(&facts(vec![margin], Some(3.0))),
            Verdict::RequirementNotMet
        );
        let unstable = block(0.0, false, f64::INFINITY, 0.0);
        assert_eq!(
            verdict(&facts(vec![unstable.clone()], Some(1.0))),
            Verdict::NotCertified
        );
        assert_eq!(verdict(&facts(vec![unstable], None)), Verdict::NotCertified);
    }

    #[test]
    fn an_undecided_probe_below_the_requirement_makes_it_inconclusive() {
        let mut b = block(1.0, true, 1.5, 6.17);
        b.undecided = vec![1.1];
        assert_eq!(
            verdict(&facts(vec![b.clone()], Some(1.2))),
            Verdict::Inconclusive
        );
        // Above the requirement it changes nothing.
        b.undecided = vec![1.3];
        assert_eq!(
            verdict(&facts(vec![b], Some(1.2))),
            Verdict::RequirementNotMet
        );
    }

    #[test]
    fn a_stopped_miss_is_inconclusive() {
        let mut f = facts(vec![block(1.0, true, 1.1, 6.17)], Some(1.2));
        f.stopped = true;
        assert_eq!(verdict(&f), Verdict::Inconclusive);
        let mut f = facts(vec![block(0.0, true, 1e-6, 6.17)], None);
        assert_eq!(verdict(&f), Verdict::NotCertified);
        f.stopped = true;
        assert_eq!(verdict(&f), Verdict::Inconclusive);
    }

    /// Stability at tau = 0 undecided and nothing proven: a certificate would have settled it.
    #[test]
    fn nothing_proven_with_delay_free_stability_undecided_is_inconclusive() {
        let mut f = facts(vec![block(0.0, true, 1e-6, f64::INFINITY)], None);
        f.delay_free_undecided = true;
        assert_eq!(verdict(&f), Verdict::Inconclusive);
    }

    /// Several blocks: one settled miss is enough, the others may be unsettled.
    #[test]
    fn one_settled_block_settles_the_fleet() {
        let settled = block(1.0, true, 1.01, 6.0);
        let open = block(5.0, false, f64::INFINITY, f64::INFINITY);
        assert_eq!(
            verdict(&facts(vec![open.clone(), settled], Some(1.2))),
            Verdict::RequirementNotMet
        );
        let open_low = block(1.0, false, f64::INFINITY, f64::INFINITY);
        assert_eq!(
            verdict(&facts(vec![open, open_low], Some(1.2))),
            Verdict::Inconclusive
        );
    }
}
