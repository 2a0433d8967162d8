//! Validation of a fleet simulation request: the scenario and the caller's overrides become one
//! checked [`Plan`] (model, delay profile of every link, step, horizon, breakpoint grids), or an
//! error naming the setting (a flag, or a field of the file) and the fix. Nothing is
//! integrated here.
//!
//! **Step.** RK4 is used with the largest step that is at most (a) the requested step
//! (`--step` / `scenario.step`, default 0.05 s), (b) the fastest time scale of the closed
//! loop, `1 / rho` with `rho` a Gershgorin bound on the rates of eq. 47 (`eta2 (2 d_i + b_i)`
//! for the velocity coupling, `sqrt(2 eta1 d_i)` for the position coupling, the ship model's
//! `1 / tau_v`, `1 / tau_psi`): then `h |lambda| <= 1` for every mode, well inside RK4's
//! stability interval (`|h lambda| < 2.78` on the negative axis) and accurate; (c) the
//! shortest delay of any link (so the delayed data always comes from completed steps, when the
//! delays stay away from 0); (d) an eighth of a sine profile's period.
//!
//! **Caps.** The work of a run is about `steps x (states + links)`; a run that would exceed
//! [`WORK_CAP`] units is refused before it starts, naming the setting that makes it long, the
//! count, the cap (in integration steps for this fleet) and what to change. Recorded series are
//! capped at [`SAMPLE_CAP`] ship-samples (the CSV would be about 60 MB).

use super::super::coupling::{Coupling, Link};
use super::super::error::{Quantity, Setting, SimError};
use super::super::profiles::{Grid, LinkProfile};
use super::super::settings::{SimSettings, Spacing};
use crate::format::short;
use crate::model::scenario::delay_profile::DelayProfileSpec;
use crate::model::scenario::ModelKind;
use crate::model::scenario::Scenario;
use crate::model::Fleet;

/// Work cap of one fleet run: integration steps times (states + links). On the benchmark
/// machine 6 ships take about 1 microsecond per step for 32 units, so the cap is a few seconds.
pub const WORK_CAP: f64 = 6e7;

/// Cap on recorded ship-samples (rows times ships) of `--csv` / `--svg`.
pub const SAMPLE_CAP: f64 = 5e5;

/// The step used when neither `--step` nor the scenario asks for one, s.
const DEFAULT_STEP: f64 = 0.05;

/// What limits the step (for messages).
#[derive(Clone, Debug, PartialEq)]
pub(super) enum StepBound {
    /// The requested step.
    Requested(Setting),
    /// The fastest time scale of the closed loop (`rho`, 1/s, at ship `ship`).
    TimeScale { rho: f64, ship: usize },
    /// The shortest delay of any link.
    Delay(Setting, f64),
    /// A sine profile's period.
    Sine(Setting, f64),
}

/// A breakpoint grid and the setting it comes from.
#[derive(Clone, Debug)]
pub(super) struct SourcedGrid {
    pub grid: Grid,
    pub setting: Setting,
}

/// A checked simulation request.
#[derive(Clone)]
pub(super) struct Plan {
    pub model: ModelKind,
    pub profile: DelayProfileSpec,
    pub seed: u64,
    /// First horizon, s.
    pub duration: f64,
    /// Whether the run may go on beyond `duration` until its verdict is decided.
    pub extend: bool,
    pub threshold: f64,
    pub delay: f64,
    /// Integration step, s.
    pub h: f64,
    /// What set the step.
    pub bound: StepBound,
    /// Desired position of each ship relative to the formation centre, m.
    pub offsets: Vec<[f64; 2]>,
    pub coupling: Coupling,
    /// How far back any link can read, s (the history is pruned beyond).
    pub lookback: f64,
    /// Distinct breakpoint grids of the links.
    pub grids: Vec<SourcedGrid>,
    /// The delay when every link has the same constant one.
    pub constant_delay: Option<f64>,
    /// Largest number of steps the work cap allows.
    pub max_steps: f64,
    /// Largest horizon the sample cap allows when recording, s.
    pub max_recorded: f64,
    pub(super) duration_setting: Setting,
}

impl Plan {
    /// Integration steps a run to `t_end` takes (the step plus one per breakpoint).
    pub fn steps_to(&self, t_end: f64) -> f64 {
        t_end / self.h
            + self
                .grids
                .iter()
                .map(|g| g.grid.count_until(t_end))
                .sum::<f64>()
    }

    /// The longest horizon the caps allow, s (for extending a run).
    pub fn max_horizon(&self) -> f64 {
        // steps_to is increasing: bisect on it.
        let (mut lo, mut hi) = (self.duration, self.duration);
        while self.steps_to(hi) <= self.max_steps && hi < 1e9 {
            lo = hi;
            hi *= 2.0;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.steps_to(mid) <= self.max_steps {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo.min(self.max_recorded)
    }
}

fn positive(setting: Setting, v: f64, what: &str) -> Result<f64, SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SimError::invalid(
            setting,
            format!("is {}", short(v)),
            format!("give a positive number of {what}"),
        ))
    }
}

/// Checks the request and builds the plan.
pub(super) fn validate(
    fleet: &Fleet,
    scenario: &Scenario,
    settings: &SimSettings,
) -> Result<Plan, SimError> {
    let file = scenario.source.as_deref();
    let field = |f: &str| Setting::field(file, f);
    let n = fleet.len();
    if n < 2 {
        return Err(SimError::invalid(
            field("graph"),
            format!("has {n} ship"),
            "a formation needs at least two ships",
        ));
    }
    // A scenario built in code has not been through the file's checks.
    scenario
        .validate(n)
        .map_err(|e| SimError::invalid(field(e.field()), e.message(), "fix the scenario"))?;
    let model = settings.model.unwrap_or(scenario.model);
    let (profile, profile_setting) = match (&settings.profile, &scenario.delay_profile) {
        (Some(p), _) => (p.clone(), Setting::Flag("--delay-profile")),
        (None, Some(p)) => (p.clone(), field("scenario.delay_profile")),
        (None, None) => (DelayProfileSpec::Constant, Setting::Flag("--delay")),
    };
    let seed = settings.seed.unwrap_or(scenario.seed);
    let (duration, duration_setting) = match settings.duration {
        Some(d) => (d, Setting::Flag("--duration")),
        None => (scenario.duration, field("scenario.duration")),
    };
    let duration = positive(duration_setting.clone(), duration, "seconds")?;
    let extend = settings.duration.is_none() && !scenario.duration_given;
    let threshold = match settings.threshold {
        Some(t) => positive(Setting::Flag("--threshold"), t, "metres")?,
        None => positive(field("scenario.threshold"), scenario.threshold, "metres")?,
    };
    let delay = settings.delay;
    if !(delay.is_finite() && delay >= 0.0) {
        return Err(SimError::invalid(
            Setting::Flag("--delay"),
            format!("is {}", short(delay)),
            "give a number of seconds >= 0",
        ));
    }
    let (requested, step_setting) = match settings.step {
        Some(h) => (h, Setting::Flag("--step")),
        None => (scenario.step, field("scenario.step")),
    };
    let requested = positive(step_setting.clone(), requested, "seconds")?;
    if settings.record {
        positive(
            field("scenario.sample_interval"),
            scenario.sample_interval,
            "seconds",
        )?;
    }
    if let Some(s) = &settings.spacing {
        if s.x.len() != n || s.y.len() != n || s.x.iter().chain(&s.y).any(|r| r.len() != n) {
            return Err(SimError::invalid(
                field("formation.spacing"),
                "K^x and K^y do not match the graph",
                format!("give two {n} x {n} matrices"),
            ));
        }
    }
    let offsets: Vec<[f64; 2]> = match (&fleet.offsets, &settings.spacing) {
        (Some(o), _) => o.clone(),
        (None, Some(s)) => s.offsets(),
        (None, None) => vec![[0.0, 0.0]; n],
    };
    let (coupling, link_settings) = build_coupling(
        fleet,
        scenario,
        &profile,
        &profile_setting,
        delay,
        seed,
        settings.spacing.as_ref(),
        &offsets,
    )?;

    // The step: the smallest of the bounds (see the module doc).
    let (rho, ship) = fastest_rate(fleet, model, scenario);
    let mut bounds: Vec<(f64, StepBound)> = vec![(1.0 / rho, StepBound::TimeScale { rho, ship })];
    for (l, setting) in coupling.links.iter().zip(&link_settings) {
        let tau = l.profile.min_delay();
        if tau > 0.0 {
            let s = if l.profile.spec().uses_nominal() {
                Setting::Flag("--delay")
            } else {
                setting.clone()
            };
            bounds.push((tau, StepBound::Delay(s, tau)));
        }
        if let DelayProfileSpec::Sine { period, .. } = *l.profile.spec() {
            bounds.push((period / 8.0, StepBound::Sine(setting.clone(), period)));
        }
    }
    let (h, bound) = bounds.into_iter().fold(
        (requested, StepBound::Requested(step_setting.clone())),
        |best, b| if b.0 < best.0 { b } else { best },
    );

    let lookback = coupling
        .links
        .iter()
        .map(|l| l.profile.max_lookback())
        .fold(0.0, f64::max)
        + 2.0 * h;
    let mut grids: Vec<SourcedGrid> = Vec::new();
    for (l, setting) in coupling.links.iter().zip(&link_settings) {
        if let Some(g) = l.profile.grid() {
            if !grids.iter().any(|s| s.grid == g) {
                grids.push(SourcedGrid {
                    grid: g,
                    setting: setting.clone(),
                });
            }
        }
    }
    let constant_delay = {
        let mut d = coupling.links.iter().map(|l| l.profile.constant_delay());
        match d.next().flatten() {
            Some(first) if d.all(|x| x == Some(first)) => Some(first),
            _ => None,
        }
    };
    let units = (4 * n + coupling.links.len()) as f64;
    let max_steps = WORK_CAP / units;
    let max_recorded = if settings.record {
        SAMPLE_CAP / n as f64 * scenario.sample_interval
    } else {
        f64::INFINITY
    };
    let plan = Plan {
        model,
        profile,
        seed,
        duration,
        extend,
        threshold,
        delay,
        h,
        bound,
        offsets,
        coupling,
        lookback,
        grids,
        constant_delay,
        max_steps,
        max_recorded,
        duration_setting,
    };
    check_caps(&plan, file, settings.record, scenario.sample_interval)?;
    Ok(plan)
}

/// Refuses a first horizon beyond the caps, naming what makes the run long.
fn check_caps(
    plan: &Plan,
    file: Option<&str>,
    record: bool,
    sample_interval: f64,
) -> Result<(), SimError> {
    let t = plan.duration;
    let steps = plan.steps_to(t);
    if steps > plan.max_steps {
        let by_step = t / plan.h;
        let shorter = format!(
            "or a shorter duration (at most {} s at this step)",
            short(plan.max_steps * plan.h)
        );
        // The largest grid, when it dominates.
        let worst = plan
            .grids
            .iter()
            .max_by(|a, b| a.grid.count_until(t).total_cmp(&b.grid.count_until(t)));
        if let Some(g) = worst.filter(|g| g.grid.count_until(t) > by_step) {
            let period = g.grid.period;
            return Err(SimError::TooLong {
                setting: g.setting.clone(),
                quantity: Quantity::Steps,
                count: steps,
                cap: plan.max_steps,
                because: format!(
                    "the delay changes every {} s and the integrator lands on each change: {} changes in {} s",
                    short(period),
                    short(g.grid.count_until(t)),
                    short(t)
                ),
                fix: format!(
                    "give a period of at least {} s, or a shorter duration",
                    short(t / plan.max_steps * 2.0)
                ),
            });
        }
        let (setting, because, fix) = match &plan.bound {
            StepBound::Requested(s) if plan.h < DEFAULT_STEP => (
                s.clone(),
                format!("a step of {} s over {} s", short(plan.h), short(t)),
                format!(
                    "give a step of at least {} s, {shorter}",
                    short(t / plan.max_steps)
                ),
            ),
            StepBound::TimeScale { rho, ship } => (
                Setting::field(file, "controller"),
                format!(
                    "the fastest time scale of the closed loop is {} s (a rate of {} 1/s at ship {}), so the step is {} s over {} s",
                    short(1.0 / rho),
                    short(*rho),
                    ship + 1,
                    short(plan.h),
                    short(t)
                ),
                format!("give smaller gains, {shorter}"),
            ),
            StepBound::Delay(s, tau) => (
                s.clone(),
                format!(
                    "the step may not exceed the shortest delay, {} s, over {} s",
                    short(*tau),
                    short(t)
                ),
                format!(
                    "give a longer delay, a profile whose delay starts at 0 if delays this short are negligible, {shorter}"
                ),
            ),
            StepBound::Sine(s, period) => (
                s.clone(),
                format!(
                    "the step resolves the sine profile's period {} s in eight steps, over {} s",
                    short(*period),
                    short(t)
                ),
                format!("give a longer period, {shorter}"),
            ),
            StepBound::Requested(_) => (
                plan.duration_setting.clone(),
                format!("{} s at a step of {} s", short(t), short(plan.h)),
                format!(
                    "give a duration of at most {} s",
                    short(plan.max_steps * plan.h)
                ),
            ),
        };
        return Err(SimError::TooLong {
            setting,
            quantity: Quantity::Steps,
            count: steps,
            cap: plan.max_steps,
            because,
            fix,
        });
    }
    if record && t > plan.max_recorded {
        let n = plan.offsets.len() as f64;
        return Err(SimError::TooLong {
            setting: Setting::field(file, "scenario.sample_interval"),
            quantity: Quantity::Samples,
            count: t / sample_interval * n,
            cap: SAMPLE_CAP,
            because: format!(
                "a sample every {} s for {} ships over {} s",
                short(sample_interval),
                n,
                short(t)
            ),
            fix: format!(
                "give a sample interval of at least {} s, a shorter --duration, or leave out --csv and --svg (the series is recorded only for them)",
                short(t * n / SAMPLE_CAP)
            ),
        });
    }
    Ok(())
}

/// A Gershgorin bound on the fastest rate of the closed loop, 1/s, and the ship where it
/// occurs (see the module doc).
fn fastest_rate(fleet: &Fleet, model: ModelKind, scenario: &Scenario) -> (f64, usize) {
    let n = fleet.len();
    let mut best = (1e-9, 0);
    for i in 0..n {
        let d: f64 = (0..n)
            .filter(|&j| j != i)
            .map(|j| fleet.adjacency[(i, j)].abs())
            .sum();
        let mut r = fleet.eta2 * (2.0 * d + fleet.pinning[i].abs()) + (2.0 * fleet.eta1 * d).sqrt();
        if model == ModelKind::Ship {
            let p = &scenario.ship;
            r += (1.0 / p.tau_v).max(1.0 / p.tau_psi)
                + p.speed_gain / p.tau_v
                + p.heading_gain / p.tau_psi;
        }
        if r > best.0 {
            best = (r, i);
        }
    }
    best
}

/// Builds eq. 47 for the fleet: one link per nonzero `a_ij`, each with its delay profile and
/// the setting that profile came from.
#[allow(clippy::too_many_arguments)]
fn build_coupling(
    fleet: &Fleet,
    scenario: &Scenario,
    profile: &DelayProfileSpec,
    profile_setting: &Setting,
    delay: f64,
    seed: u64,
    spacing: Option<&Spacing>,
    offsets: &[[f64; 2]],
) -> Result<(Coupling, Vec<Setting>), SimError> {
    let n = fleet.len();
    let file = scenario.source.as_deref();
    let ships = fleet.names.join(", ");
    let mut overrides = Vec::new();
    profile.check().map_err(|why| {
        SimError::invalid(
            profile_setting.clone(),
            format!("delay profile `{profile}`: {why}"),
            format!(
                "give a profile of the form {}",
                crate::model::scenario::delay_profile::PROFILE_SYNTAX
            ),
        )
    })?;
    for (k, ld) in scenario.link_delays.iter().enumerate() {
        let setting = Setting::field(file, format!("scenario.link_delays[{k}].profile"));
        ld.profile.check().map_err(|why| {
            SimError::invalid(
                setting.clone(),
                format!("delay profile `{}`: {why}", ld.profile),
                "give a valid profile",
            )
        })?;
        let resolve = |end: &str, r: &crate::model::scenario::ShipRef| {
            r.resolve(&fleet.names).ok_or_else(|| {
                SimError::invalid(
                    Setting::field(file, format!("scenario.link_delays[{k}].{end}")),
                    format!("{r} is not in `ships` ({ships})"),
                    format!("give a name from `ships` or a number from 1 to {n}"),
                )
            })
        };
        let from = resolve("from", &ld.from)?;
        let to = resolve("to", &ld.to)?;
        if to == from || fleet.adjacency[(to, from)] <= 0.0 {
            return Err(SimError::invalid(
                Setting::field(file, format!("scenario.link_delays[{k}]")),
                format!(
                    "{} does not receive from {} in the graph",
                    fleet.names[to], fleet.names[from]
                ),
                "name a link of the graph (`to` receives from `from`)",
            ));
        }
        overrides.push((to, from, ld.profile.clone(), setting));
    }
    let mut links = Vec::new();
    let mut settings = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let a = fleet.adjacency[(i, j)];
            if i == j || a <= 0.0 {
                continue;
            }
            let (spec, setting) = overrides
                .iter()
                .rev()
                .find(|o| o.0 == i && o.1 == j)
                .map(|o| (&o.2, &o.3))
                .unwrap_or((profile, profile_setting));
            let d = match spacing {
                Some(s) => [s.x[i][j], s.y[i][j]],
                None => [offsets[i][0] - offsets[j][0], offsets[i][1] - offsets[j][1]],
            };
            links.push(Link {
                to: i,
                from: j,
                weight: a,
                spacing: d,
                profile: LinkProfile::new(spec, delay, seed, links.len()),
            });
            settings.push(setting.clone());
        }
    }
    Ok((
        Coupling {
            n,
            links,
            eta1: fleet.eta1,
            eta2: fleet.eta2,
            pinning: fleet.pinning.clone(),
            reference: scenario.reference.clone(),
        },
        settings,
    ))
}
