//! Steps 4 and 5 of a certify run, the checks that would expose a bug in delaycert: no block
//! (and not the whole) certified beyond its exact margin, and simulations that must converge at
//! the certified delay and diverge just beyond the exact margin.

use std::time::Instant;

use super::CertifyRequest;
use crate::criteria::block_search::{likely_binding, BlockTask, BlocksCertification};
use crate::criteria::proven_search::KnownBound;
use crate::model::{DelaySystem, Formulation, Plant};
use crate::pipeline::decomposed::{self, Planned};
use crate::pipeline::{PipelineError, Progress, ProgressEvent};
use crate::report::CrossCheck;
use crate::simulate::{simulate_system, SimError, SystemRunOptions};
use crate::spectral;
use crate::stop::Stop;
use crate::structure::{Decomposition, Structure};

/// What a simulation at a delay must show.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Expect {
    /// Converge: the delay is certified (a divergence is a soundness bug).
    Converges,
    /// Diverge: the delay is beyond the exact margin.
    Diverges,
}

/// The split a run certified over, for naming its blocks.
#[derive(Clone, Copy)]
pub struct Blocks<'a> {
    /// The certificate's split.
    pub decomposition: &'a Decomposition,
    /// The exact split it was built from.
    pub structure: &'a Structure,
    /// The fleet or general system.
    pub plant: &'a Plant,
}

impl Blocks<'_> {
    fn describe(&self, k: usize) -> String {
        decomposed::describe(&self.decomposition.blocks[k], self.structure, self.plant)
    }
}

/// A finished search, as the checks read it.
#[derive(Clone, Copy)]
pub struct Searched<'a> {
    /// The request (does it ask for simulations?).
    pub request: &'a CertifyRequest,
    /// The whole closed loop.
    pub sys: &'a DelaySystem,
    /// The split it was certified over.
    pub blocks: Blocks<'a>,
    /// Each block's system, bound and proof target, as the search had them.
    pub tasks: &'a [BlockTask<'a>],
    /// Each block's exact-margin bracket.
    pub planned: &'a [Planned],
    /// The search and the certificates.
    pub certification: &'a BlocksCertification,
    /// The whole's exact margin, as the search assumed it.
    pub bound: KnownBound,
    /// The run's time limit and interrupt: a stopped simulation is left out.
    pub stop: &'a Stop,
}

/// Failed soundness checks on the bracket: the whole above its exact margin, a block above its
/// own. Each is a bug in delaycert.
pub fn soundness(s: &Searched) -> Vec<String> {
    let (certification, blocks) = (s.certification, s.blocks);
    let certified = certification.certified;
    let mut out = Vec::new();
    if let KnownBound::ExactMargin(t) = s.bound {
        if certified > t {
            out.push(format!(
                "certified delay {certified} s exceeds the exact delay margin {t} s"
            ));
        }
    }
    for (k, (c, p)) in certification.blocks.iter().zip(s.planned).enumerate() {
        if let KnownBound::ExactMargin(t) = p.bound {
            let h = c.certified_delay();
            if h > t {
                out.push(format!(
                    "block {k} ({}) certified at {h} s, beyond its exact delay margin {t} s",
                    blocks.describe(k)
                ));
            }
        }
    }
    out
}

/// The simulation cross-checks and their wall time (ms). Undecomposed: the whole closed loop.
/// Decomposed: the blocks that decide the answer (the binding one at the certified delay, the
/// one with the smallest exact margin just beyond that margin), 2 or 4 states for a mode: the
/// whole loop of the Fig. 2 fleet costs 0.9 s to simulate against 25 ms for its two blocks, and a
/// dense simulation of thousands of states more than the whole certificate. That the blocks
/// compose to the closed loop is tested apart (the characteristic functions multiply to the
/// whole's). A divergence at the certified delay is pushed onto `soundness`.
pub fn crosscheck(
    s: &Searched,
    soundness: &mut Vec<String>,
    progress: Progress,
) -> Result<(Vec<CrossCheck>, f64), PipelineError> {
    let (sys, blocks, certification) = (s.sys, s.blocks, s.certification);
    let t = Instant::now();
    let mut out = Vec::new();
    if !s.request.simulate || sys.formulation == Formulation::Paper {
        return Ok((out, 0.0));
    }
    let whole = blocks.decomposition.blocks.len() <= 1;
    let system_of = |k: Option<usize>| -> (&DelaySystem, String) {
        match k {
            Some(k) if !whole => (
                &blocks.decomposition.blocks[k].system,
                format!("linear, block {k}: {}", blocks.describe(k)),
            ),
            _ => (sys, "linear".into()),
        }
    };
    let certified = certification.certified;
    let mut planned = Vec::new();
    if certified > 0.0 {
        planned.push((certification.binding, certified, Expect::Converges));
    }
    if let KnownBound::ExactMargin(m) = s.bound {
        planned.push((likely_binding(s.tasks), 1.05 * m, Expect::Diverges));
    }
    for (block, delay, expect) in planned {
        let (sys, model) = system_of(block);
        match simulate(sys, model, delay, expect, s.stop, progress) {
            Ok((check, diverged)) => {
                soundness.extend(diverged);
                out.push(check);
            }
            // Stopped (time limit, interrupt): the cross-check is not run, not failed.
            Err(SimError::Stopped) => break,
            Err(e) => return Err(e.into()),
        }
    }
    Ok((out, t.elapsed().as_secs_f64() * 1e3))
}

/// One cross-check: `system` at `delay`, its measured rate next to the rightmost root's, and the
/// soundness failure when it diverges at a certified delay.
fn simulate(
    system: &DelaySystem,
    model: String,
    delay: f64,
    expect: Expect,
    stop: &Stop,
    progress: Progress,
) -> Result<(CrossCheck, Option<String>), SimError> {
    progress(&ProgressEvent::Stage(format!(
        "simulating {model} at {delay} s"
    )));
    let root = spectral::rightmost_roots(system, delay, 1)
        .ok()
        .and_then(|r| r.first().map(|z| z.re));
    let opts = SystemRunOptions {
        expected_rate: root,
        stop: stop.clone(),
        ..SystemRunOptions::default()
    };
    let run = simulate_system(system, delay, &opts)?;
    let diverged = (expect == Expect::Converges && !run.converged).then(|| {
        format!(
            "the {model} diverges at the certified delay {delay} s (measured rate {:+.3e} 1/s)",
            run.decay_rate
        )
    });
    let check = CrossCheck {
        model,
        delay,
        converged: run.converged,
        decay_rate: run.decay_rate,
        rightmost_root_real: root,
        as_expected: Some(run.converged == (expect == Expect::Converges)),
    };
    Ok((check, diverged))
}
