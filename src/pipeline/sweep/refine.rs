//! The best cell of a map and its refinement by a compass search inside the grid's box.

use super::evaluate::{in_cell, Evaluator, Sample};
use super::{criterion_info, run_in_pool, Grid, SweepRequest};
use std::collections::HashMap;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use rayon::prelude::*;

use crate::criteria::Registry;
use crate::pipeline::{load, GainOverrides, LoadRequest, PipelineError};
use crate::report::sweep::MARGIN_ONLY;
use crate::report::sweep::{Best, BestBy, Cell, Refined, SweepReport};
use crate::spectral::MarginSettings;

/// The name of the local search of [`refine`].
pub const REFINE_METHOD: &str = "compass search";

/// The cell with the largest certified delay (or, with `--criterion none`, the largest finite
/// exact margin); ties go to the smallest index; `None` when no cell has a positive value.
pub fn best_cell(report: &SweepReport) -> Option<Best> {
    let by = if report.settings.criterion == MARGIN_ONLY {
        BestBy::ExactMargin
    } else {
        BestBy::CertifiedDelay
    };
    let value = |c: &Cell| match by {
        BestBy::CertifiedDelay => c.certified_delay,
        BestBy::ExactMargin => c.exact_margin.finite(),
    };
    let mut best: Option<(&Cell, f64)> = None;
    for c in &report.cells {
        if let Some(v) = value(c).filter(|v| *v > 0.0) {
            if best.is_none_or(|(_, b)| v > b) {
                best = Some((c, v));
            }
        }
    }
    best.map(|(c, v)| Best {
        by,
        index: c.index,
        eta1: c.eta1,
        eta2: c.eta2,
        pinning: c.pinning,
        value: v,
        refined: None,
    })
}

/// Largest number of new cells the refinement computes.
pub const REFINE_MAX_EVALUATIONS: usize = 48;

/// Smallest poll step of the refinement, in grid spacings.
pub const REFINE_MIN_STEP: f64 = 0.125;

/// Compass search (Kolda, Lewis & Torczon, SIAM Review 45(3), 2003) from the best cell, inside
/// the grid's box.
///
/// The certified delay is the result of a bisection to a tolerance: a step function of the
/// gains at that scale, with no usable gradient, and each evaluation is a whole certification.
/// A pattern search needs only comparisons, stays in the box by skipping polls outside it,
/// polls its 2d points at once (in parallel), and its first polls are the best cell's grid
/// neighbours, which cost nothing. It is deterministic, so a merged sweep refines to the same
/// point as the unsharded one.
///
/// Coordinates are fractional grid positions (the axis's own spacing, linear or log); the poll
/// step starts at one grid spacing, a poll is accepted when it improves by more than the
/// search tolerance, otherwise the step halves, down to [`REFINE_MIN_STEP`] or after
/// [`REFINE_MAX_EVALUATIONS`] evaluations. Returns the refined point, whether it was stopped,
/// and soundness failures.
pub(super) fn refine(
    eval: &Evaluator,
    grid: &Grid,
    cells: &[Cell],
    best: &Best,
) -> Result<(Option<Refined>, bool, Vec<String>), PipelineError> {
    let counts = grid.counts();
    let dims: Vec<usize> = (0..3).filter(|&d| counts[d] > 1).collect();
    if dims.is_empty() {
        return Ok((None, false, Vec::new()));
    }
    let pos = grid.position(best.index);
    let mut x = [pos[0] as f64, pos[1] as f64, pos[2] as f64];
    let on_grid: HashMap<u64, &Cell> = cells.iter().map(|c| (c.index, c)).collect();
    let key = |t: &[f64; 3]| t.map(f64::to_bits);
    let mut cache: HashMap<[u64; 3], Sample> = HashMap::new();
    let sample_of_cell = |c: &Cell| Sample {
        exact_margin: c.exact_margin,
        certified_delay: c.certified_delay,
        ratio: c.ratio,
        meets_requirement: c.meets_requirement,
        binding: c.binding.clone(),
        verdict: c.verdict,
        note: c.note.clone(),
        soundness: Vec::new(),
        stopped: false,
    };
    let Some(start) = on_grid.get(&best.index) else {
        return Ok((None, false, Vec::new()));
    };
    cache.insert(key(&x), sample_of_cell(start));
    let mut fx = best.value;
    let mut step = 1.0;
    let mut evaluations = 0usize;
    let mut soundness = Vec::new();
    let tol = eval.request.base.search.tolerance;
    let mut polled = step;
    while step >= REFINE_MIN_STEP && evaluations < REFINE_MAX_EVALUATIONS {
        polled = step;
        let mut polls = Vec::new();
        for &d in &dims {
            for sign in [-1.0, 1.0] {
                let mut t = x;
                t[d] += sign * step;
                if t[d] >= 0.0 && t[d] <= (counts[d] - 1) as f64 {
                    polls.push(t);
                }
            }
        }
        // Grid points are known; the rest is computed in parallel.
        let mut todo = Vec::new();
        for t in &polls {
            if cache.contains_key(&key(t)) {
                continue;
            }
            let integral = t.iter().all(|v| v.fract() == 0.0);
            let cell = integral
                .then(|| grid.index([t[0] as usize, t[1] as usize, t[2] as usize]))
                .and_then(|i| on_grid.get(&i));
            match cell {
                Some(c) => {
                    cache.insert(key(t), sample_of_cell(c));
                }
                None => todo.push(*t),
            }
        }
        todo.truncate(REFINE_MAX_EVALUATIONS - evaluations);
        let computed: Vec<([f64; 3], Sample)> = todo
            .par_iter()
            .map(|t| {
                let g = grid.gains_at(*t);
                eval.evaluate(&g)
                    .map(|s| (*t, s))
                    .map_err(|e| in_cell(&g, e))
            })
            .collect::<Result<_, _>>()?;
        evaluations += computed.len();
        for (t, s) in computed {
            if s.stopped || eval.interrupted() {
                return Ok((None, true, soundness));
            }
            let g = grid.gains_at(t);
            soundness.extend(
                s.soundness
                    .iter()
                    .map(|m| format!("refinement at eta1 = {}, eta2 = {}: {m}", g.eta1, g.eta2)),
            );
            cache.insert(key(&t), s);
        }
        let mut moved = false;
        let threshold = fx + tol * fx.min(1.0);
        let mut best_poll: Option<([f64; 3], f64)> = None;
        for t in &polls {
            if let Some(v) = cache.get(&key(t)).and_then(|s| eval.objective(s)) {
                if v > threshold && best_poll.is_none_or(|(_, b)| v > b) {
                    best_poll = Some((*t, v));
                }
            }
        }
        if let Some((t, v)) = best_poll {
            x = t;
            fx = v;
            moved = true;
        }
        if !moved {
            step /= 2.0;
        }
    }
    let s = &cache[&key(&x)];
    let g = grid.gains_at(x);
    Ok((
        Some(Refined {
            method: REFINE_METHOD.into(),
            evaluations,
            step: polled,
            eta1: g.eta1,
            eta2: g.eta2,
            pinning: eval.pinning_of(&g),
            exact_margin: s.exact_margin,
            certified_delay: s.certified_delay,
            ratio: s.ratio,
            meets_requirement: s.meets_requirement,
            binding: s.binding.clone(),
            verdict: s.verdict,
        }),
        false,
        soundness,
    ))
}

/// Refines the best cell of a complete report (a merged sweep whose settings ask for it): loads
/// the input again (its sha256 must match), and runs the same search as the unsharded sweep.
pub fn refine_report(
    report: &mut SweepReport,
    request: &SweepRequest,
    registry: &Registry,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<Vec<String>, PipelineError> {
    let (_, _, criterion_settings) = criterion_info(request, registry)?;
    if criterion_settings != report.settings.criterion_settings {
        return Err(PipelineError::request(
            "merge",
            format!(
                "the criterion `{}` built here records the settings {criterion_settings} but the \
                 parts record {}; refine with the delaycert that computed the parts, or run the \
                 sweep unsharded with --best",
                report.settings.criterion, report.settings.criterion_settings
            ),
        ));
    }
    let loaded = load(&LoadRequest {
        overrides: GainOverrides::default(),
        ..request.base.load.clone()
    })?;
    if loaded.topology.sha256 != report.input.sha256 {
        return Err(PipelineError::request(
            "--input",
            format!(
                "{} has sha256 {} but the parts were computed from a file with sha256 {}; give \
                 the same input file",
                request.base.load.path, loaded.topology.sha256, report.input.sha256
            ),
        ));
    }
    let margin_settings = MarginSettings {
        confirm: report.settings.margin_confirmed,
        ..MarginSettings::default()
    };
    let eval = Evaluator {
        request,
        registry,
        interrupt,
        margin_settings,
        loaded,
    };
    let Some(best) = report.best.as_mut() else {
        return Ok(Vec::new());
    };
    let (refined, stopped, notes) = run_in_pool(request.jobs, || {
        refine(&eval, &request.grid, &report.cells, best)
    })?;
    if stopped {
        return Err(PipelineError::request(
            "merge",
            "interrupted during the refinement of the best cell; nothing written",
        ));
    }
    best.refined = refined;
    Ok(notes)
}
