//! The fleet simulation behind `delaycert simulate`: a fleet (linear double integrator or ship
//! model, both under the consensus law of eq. 47) run under the file's scenario and the
//! caller's overrides, measured for formation error, convergence time and decay rates, and
//! given a verdict ([`super::verdict`]).
//!
//! One run is five steps, one module each: `plan` validates the request (step, caps),
//! `start` builds the initial state, the integration loop below steps the model
//! ([`super::dde`]), `observe` measures every step, `summary` assembles the outcome.
//!
//! **Frame.** The state holds positions relative to the fleet's mean start position: eq. 47
//! only uses differences of positions and the reference velocity, so the translated run is the
//! same run, and ships far from the origin (1e17 m, where a double resolves 16 m) keep their
//! metre-level formation resolved.
//!
//! **Horizon.** When neither `--duration` nor `scenario.duration` is given, a run whose verdict
//! is still open after the default 200 s (decaying but above the threshold, or too short to
//! tell a transient from a divergence) goes on, to the predicted convergence time or twice as
//! long, until it is decided or reaches the work cap: the slowest mode shows.
//!
//! **Confirmation.** Without a characteristic root to compare with (ship model, time-varying
//! delays), a divergence is confirmed by the same run at half the step; if that run does not
//! diverge, the verdict is `inconclusive` (the integration is not resolved).

mod observe;
mod plan;
mod spectrum;
mod start;
mod summary;
#[cfg(test)]
mod tests;

pub use plan::{SAMPLE_CAP, WORK_CAP};
pub use spectrum::rightmost as rightmost_root;

use super::dde::{Flow, History, Integrator};
use super::error::SimError;
use super::fleet_model::FleetModel;
use super::linear::LinearFleet;
use super::outcome::SimOutcome;
use super::settings::SimSettings;
use super::ship::ShipFleet;
use super::verdict::{self, Evidence, RootInfo, Verdict};
use crate::format::short;
use crate::model::scenario::ModelKind;
use crate::model::scenario::Scenario;
use crate::model::Fleet;
use summary::Run;

/// Simulates a fleet (linear or ship model) under the scenario and settings.
pub fn simulate_fleet(
    fleet: &Fleet,
    scenario: &Scenario,
    settings: &SimSettings,
) -> Result<SimOutcome, SimError> {
    let plan = plan::validate(fleet, scenario, settings)?;
    Ok(simulate_plan(fleet, scenario, settings, plan))
}

/// Runs a checked plan (tests force a step through it).
fn simulate_plan(
    fleet: &Fleet,
    scenario: &Scenario,
    settings: &SimSettings,
    plan: plan::Plan,
) -> SimOutcome {
    let root = match (plan.model, plan.constant_delay) {
        (ModelKind::Linear, Some(tau)) => spectrum::rightmost(fleet, tau),
        _ => None,
    };
    let mut run = run(scenario, &plan, plan.h, root, settings.record, plan.extend);
    if root.is_none() && run.decision.verdict == Verdict::Diverging {
        confirm_divergence(scenario, &plan, &mut run);
    }
    summary::summarise(fleet, &plan, run, root, settings.record)
}

/// As [`simulate_fleet`] with the step forced to `h` (no time-scale or delay bound): the way
/// to make the integrator fail on purpose.
#[cfg(test)]
fn simulate_with_step(
    fleet: &Fleet,
    scenario: &Scenario,
    settings: &SimSettings,
    h: f64,
) -> Result<SimOutcome, SimError> {
    let plan = plan::validate(fleet, scenario, settings)?;
    let plan = plan::Plan { h, ..plan };
    Ok(simulate_plan(fleet, scenario, settings, plan))
}

/// Integrates the plan with step `h`, extending the horizon when `extend` and the verdict asks
/// for it.
fn run<'a>(
    scenario: &'a Scenario,
    plan: &'a plan::Plan,
    h: f64,
    root: Option<RootInfo>,
    record: bool,
    extend: bool,
) -> Run<'a> {
    let mut notes = Vec::new();
    let starts = start::ship_starts(plan.offsets.len(), &plan.offsets, scenario);
    let origin = start::origin(&starts);
    if let Some(note) = start::precision_note(&starts, plan.threshold) {
        notes.push(note);
    }
    let ref_start = start::reference_start(&starts, scenario);
    let starts = start::relative(&starts, origin);
    let mut model: Box<dyn FleetModel> = match plan.model {
        ModelKind::Linear => Box::new(LinearFleet::new(plan.coupling.clone())),
        ModelKind::Ship => Box::new(ShipFleet::new(plan.coupling.clone(), scenario.ship.clone())),
    };
    let initial = start::initial_history(&*model, &starts);
    let x0 = initial.x0.clone();
    let mut hist = History::new(initial);
    let mut obs = observe::Observer::new(
        &plan.offsets,
        &scenario.reference,
        [ref_start[0] - origin[0], ref_start[1] - origin[1]],
        origin,
        plan.threshold,
        record,
        scenario.sample_interval,
    );
    obs.observe(&*model, 0.0, &x0);
    let mut integrator = Integrator::new(&mut *model, &mut hist);
    let lookback = plan.lookback;
    let mut next_breakpoint = |t: f64| {
        plan.grids
            .iter()
            .filter_map(|g| g.grid.next_after(t))
            .fold(None, |best: Option<f64>, b| {
                Some(best.map_or(b, |c| c.min(b)))
            })
    };
    let max_horizon = if extend {
        plan.max_horizon()
    } else {
        plan.duration
    };
    let mut goal = plan.duration;
    let decision = loop {
        let flow = integrator.advance(
            &mut *model,
            &mut hist,
            goal,
            h,
            &mut next_breakpoint,
            &mut |model, t, x, hist| {
                // Keep only the past a delay can reach (memory stays bounded).
                hist.prune_before(t - lookback);
                obs.observe(model, t, x)
            },
        );
        let decision = verdict::decide(&Evidence {
            error: &obs.error,
            velocity: &obs.velocity,
            t_end: integrator.time(),
            blew_up: obs.blew_up,
            threshold: plan.threshold,
            below_since: obs.below_since,
            root,
        });
        if flow == Flow::Stop || !extend || !decision.wants_time {
            break decision;
        }
        let next = match decision.predicted_convergence_time {
            Some(t) => (1.1 * t).max(1.25 * goal),
            None => 2.0 * goal,
        }
        .min(max_horizon);
        if next <= goal * (1.0 + 1e-9) {
            notes.push(format!(
                "the run stopped at {} s, the longest the work cap allows (about {} integration steps); give --duration to choose the horizon",
                short(goal),
                short(plan.max_steps)
            ));
            break decision;
        }
        goal = next;
    };
    Run {
        steps: integrator.steps(),
        t_end: integrator.time(),
        obs,
        decision,
        h,
        notes,
    }
}

/// Re-runs a diverging run at half the step over the same horizon; a run that then does not
/// diverge makes the verdict inconclusive.
fn confirm_divergence(scenario: &Scenario, plan: &plan::Plan, run: &mut Run<'_>) {
    let h = run.h / 2.0;
    let steps = run.t_end / h
        + plan
            .grids
            .iter()
            .map(|g| g.grid.count_until(run.t_end))
            .sum::<f64>();
    if steps > plan.max_steps {
        run.notes.push(format!(
            "the divergence was not confirmed at half the step ({} s): that run would exceed the work cap",
            short(h)
        ));
        return;
    }
    let check = {
        let fixed = plan::Plan {
            duration: run.t_end,
            ..plan.clone()
        };
        let r = self::run(scenario, &fixed, h, None, false, false);
        r.decision
    };
    // A divergence of the fleet grows at the same rate whatever the step (to the integration
    // error); an unstable integration grows at a rate that depends on it.
    let (r1, r2) = (run.decision.rate, check.rate);
    let agree = (r1 - r2).abs() <= 0.05 * r1.abs().max(r2.abs()) + 1e-4;
    if check.verdict == Verdict::Diverging && agree {
        run.notes.push(format!(
            "the divergence is confirmed by the same run at half the step ({} s)",
            short(h)
        ));
    } else {
        run.decision.verdict = Verdict::Inconclusive;
        run.decision.reason = format!(
            "at step {} s the error grows at {} 1/s, at {} s the run is {} (rate {} 1/s): the integration is not resolved; give a smaller --step",
            short(run.h),
            short(r1),
            short(h),
            check.verdict.as_str(),
            short(r2)
        );
    }
}
