//! Closed-loop simulation under delay: a DDE integrator ([`dde`], RK4 with a cubic Hermite
//! history), the linear double-integrator fleet ([`linear`], math.md section 1) and the
//! nonlinear ship model of the paper ([`ship`], eqs. 30, 33, 48-51), both driven by the
//! consensus law of eq. 47 ([`coupling`]); delay profiles ([`profiles`]); metrics
//! ([`metrics`]); the certified system itself ([`system`]); CSV and SVG output ([`output`],
//! [`plot`]).
//!
//! Two entry points: [`simulate_system`] runs `w' = E w + F w(t - tau)` and measures its decay
//! rate (the cross-check of `certify`); [`simulate_fleet`] runs a fleet under a scenario and
//! measures formation error, convergence time and rates (`delaycert simulate`).

pub mod coupling;
pub mod dde;
pub mod linear;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod profiles;
pub mod ship;
pub mod system;

pub use system::{simulate_system, SystemRun, SystemRunOptions};

use std::fmt;

use crate::model::scenario::{DelayProfileSpec, ModelKind, Scenario};
use crate::model::Fleet;
use coupling::{Coupling, Link};
use dde::{DdeSystem, Flow, History, InitialHistory, StepControl};
use profiles::LinkProfile;

/// Errors of a simulation run.
#[derive(Debug)]
pub enum SimError {
    /// Invalid setting; the message names it and says how to fix it.
    InvalidSetting(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::InvalidSetting(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for SimError {}

/// Desired spacings `d_ij` (desired `p_i - p_j`) given directly, as the paper's `K^x, K^y`
/// matrices; used instead of offsets so that inconsistent spacings act on the controller as
/// printed (math.md section 9).
#[derive(Clone, Debug, PartialEq)]
pub struct Spacing {
    /// `K^x[i][j]`, metres.
    pub x: Vec<Vec<f64>>,
    /// `K^y[i][j]`, metres.
    pub y: Vec<Vec<f64>>,
}

impl Spacing {
    /// Least-squares positions (centred) for the spacings over all ordered pairs:
    /// `o_i = sum_j (K_ij - K_ji) / (2 n)`; exact for a consistent (antisymmetric, realisable)
    /// spacing.
    pub fn offsets(&self) -> Vec<[f64; 2]> {
        let n = self.x.len();
        (0..n)
            .map(|i| {
                let f = |k: &Vec<Vec<f64>>| {
                    (0..n).map(|j| k[i][j] - k[j][i]).sum::<f64>() / (2.0 * n as f64)
                };
                [f(&self.x), f(&self.y)]
            })
            .collect()
    }
}

/// Settings of [`simulate_fleet`] (command-line overrides of the scenario).
#[derive(Clone, Debug, Default)]
pub struct SimSettings {
    /// Model; `None`: the scenario's (default linear).
    pub model: Option<ModelKind>,
    /// Nominal constant delay, s (used by the `constant` and `loss` profiles).
    pub delay: f64,
    /// Delay profile; `None`: the scenario's, else `constant`.
    pub profile: Option<DelayProfileSpec>,
    /// Seed of random profiles; `None`: the scenario's (default 1).
    pub seed: Option<u64>,
    /// Simulated time, s; `None`: the scenario's (default 200).
    pub duration: Option<f64>,
    /// Nominal step, s; `None`: the scenario's (default 0.05).
    pub step: Option<f64>,
    /// Convergence threshold on the fleet formation error, m; `None`: the scenario's (0.1).
    pub threshold: Option<f64>,
    /// Raw desired spacings; `None`: `d_ij = o_i - o_j` from the fleet's offsets.
    pub spacing: Option<Spacing>,
    /// Keep the sampled time series (for CSV and SVG output).
    pub record: bool,
}

/// One ship's summary.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ShipSummary {
    /// Ship name.
    pub name: String,
    /// Formation error at the end, m.
    pub final_error: f64,
    /// Largest formation error during the run, m.
    pub max_error: f64,
}

/// Sampled time series of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Positions `[ship][sample]`, m.
    pub pos: Vec<Vec<[f64; 2]>>,
    /// Velocities `[ship][sample]`, m/s.
    pub vel: Vec<Vec<[f64; 2]>>,
    /// Headings `[ship][sample]`, rad.
    pub heading: Vec<Vec<f64>>,
    /// Formation errors `[ship][sample]`, m.
    pub error: Vec<Vec<f64>>,
    /// Fleet mean formation error, m.
    pub fleet_error: Vec<f64>,
    /// Velocity disagreement, m/s.
    pub velocity_disagreement: Vec<f64>,
    /// Heading disagreement, rad.
    pub heading_disagreement: Vec<f64>,
    /// Reference path (start + integral of the reference velocity), m.
    pub reference: Vec<[f64; 2]>,
}

/// Result of [`simulate_fleet`]; serialises to the `simulate --format json` object of
/// formats.md (plus extra fields).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SimOutcome {
    /// `linear` or `ship`.
    pub model: String,
    /// Delay simulated, s (mean delay of a varying profile).
    pub delay: f64,
    /// Delay profile, `--delay-profile` syntax.
    pub profile: String,
    /// Seed of random profiles.
    pub seed: u64,
    /// Simulated time, s (shorter when the run blew up and was stopped).
    pub duration: f64,
    /// True when the formation error decays (rate clearly negative, or numerical zero, or the
    /// relative motion has stopped with a constant residual), false when it grows.
    pub converged: bool,
    /// Fleet mean formation error at the end, m.
    pub final_error: f64,
    /// Fleet mean formation error at `t = 0`, m.
    pub initial_error: f64,
    /// Largest fleet mean formation error, m.
    pub max_error: f64,
    /// First time after which the fleet error stays below `threshold`, s (null: never).
    pub convergence_time: Option<f64>,
    /// First time after which the fleet error stays within 5 % (or 0.1 m) of its final value, s.
    pub settling_time: Option<f64>,
    /// Convergence threshold, m.
    pub threshold: f64,
    /// Exponential rate fitted to the fleet-error envelope over the later part of the run, 1/s.
    pub decay_rate: f64,
    /// Standard error of `decay_rate`, 1/s.
    pub rate_stderr: f64,
    /// Exponential rate of the velocity-disagreement envelope, 1/s.
    pub velocity_decay_rate: f64,
    /// Velocity disagreement at the end, m/s.
    pub velocity_disagreement: f64,
    /// Heading disagreement at the end, rad.
    pub heading_disagreement: f64,
    /// Lowest speed of any ship during the run, m/s (eq. 49 divides by it).
    pub min_speed: f64,
    /// Nominal integration step, s.
    pub step: f64,
    /// Integration steps taken.
    pub steps: usize,
    /// Per-ship summary.
    pub ships: Vec<ShipSummary>,
    /// Sampled time series (when recording was asked for).
    #[serde(skip)]
    pub series: Option<Series>,
}

fn invalid(m: impl Into<String>) -> SimError {
    SimError::InvalidSetting(m.into())
}

/// Builds eq. 47 for the fleet: one link per nonzero `a_ij`, each with its delay profile.
fn build_coupling(
    fleet: &Fleet,
    scenario: &Scenario,
    profile: &DelayProfileSpec,
    delay: f64,
    seed: u64,
    spacing: Option<&Spacing>,
    offsets: &[[f64; 2]],
) -> Result<Coupling, SimError> {
    let n = fleet.len();
    let mut overrides = Vec::new();
    for (k, ld) in scenario.link_delays.iter().enumerate() {
        let from = ld.from.resolve(&fleet.names);
        let to = ld.to.resolve(&fleet.names);
        let (Some(from), Some(to)) = (from, to) else {
            return Err(invalid(format!(
                "scenario.link_delays[{k}]: ship {:?} or {:?} is not in `ships` ({}); use a name or a 1-based index",
                ld.from,
                ld.to,
                fleet.names.join(", ")
            )));
        };
        if fleet.adjacency[(to, from)] <= 0.0 {
            return Err(invalid(format!(
                "scenario.link_delays[{k}]: {} does not receive from {} in the graph; name an existing link",
                fleet.names[to], fleet.names[from]
            )));
        }
        overrides.push((to, from, ld.profile.clone()));
    }
    let mut links = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let a = fleet.adjacency[(i, j)];
            if i == j || a <= 0.0 {
                continue;
            }
            let spec = overrides
                .iter()
                .rev()
                .find(|o| o.0 == i && o.1 == j)
                .map(|o| &o.2)
                .unwrap_or(profile);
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
        }
    }
    Ok(Coupling {
        n,
        links,
        eta1: fleet.eta1,
        eta2: fleet.eta2,
        pinning: fleet.pinning.clone(),
        reference: scenario.reference.clone(),
    })
}

/// Default start when the scenario gives none: ships around their formation slots at 10-20 m,
/// speeds and headings spread around the reference (deterministic).
fn default_initial(
    n: usize,
    offsets: &[[f64; 2]],
    scenario: &Scenario,
) -> Vec<([f64; 2], f64, f64)> {
    let vo = scenario.reference.velocity(0.0);
    let speed = vo[0].hypot(vo[1]).max(0.5);
    let heading = vo[1].atan2(vo[0]);
    (0..n)
        .map(|i| {
            let th = 2.0 * std::f64::consts::PI * i as f64 / n as f64 + 0.5;
            let r = 10.0 + 5.0 * (i % 3) as f64;
            let p = [offsets[i][0] + r * th.cos(), offsets[i][1] + r * th.sin()];
            (
                p,
                speed * (1.0 + 0.2 * (i as f64 + 1.0).sin()),
                heading + 0.4 * (1.7 * i as f64 + 0.3).sin(),
            )
        })
        .collect()
}

/// Simulates a fleet (linear or ship model) under the scenario and settings.
pub fn simulate_fleet(
    fleet: &Fleet,
    scenario: &Scenario,
    settings: &SimSettings,
) -> Result<SimOutcome, SimError> {
    let n = fleet.len();
    if n < 2 {
        return Err(invalid(
            "a fleet needs at least two ships to simulate a formation",
        ));
    }
    let model = settings.model.unwrap_or(scenario.model);
    let profile = settings
        .profile
        .clone()
        .or_else(|| scenario.delay_profile.clone())
        .unwrap_or(DelayProfileSpec::Constant);
    let seed = settings.seed.unwrap_or(scenario.seed);
    let duration = settings.duration.unwrap_or(scenario.duration);
    let threshold = settings.threshold.unwrap_or(scenario.threshold);
    let delay = settings.delay;
    if !(delay.is_finite() && delay >= 0.0) {
        return Err(invalid(format!(
            "--delay must be a number of seconds >= 0, got {delay}"
        )));
    }
    if !(duration.is_finite() && duration > 0.0 && duration <= 1e6) {
        return Err(invalid(format!(
            "--duration must be in (0, 1e6] seconds, got {duration}"
        )));
    }
    if !(threshold.is_finite() && threshold > 0.0) {
        return Err(invalid(format!(
            "--threshold must be a positive number of metres, got {threshold}"
        )));
    }
    let mut h = settings.step.unwrap_or(scenario.step);
    if !(h.is_finite() && h > 0.0 && duration / h <= 2e7) {
        return Err(invalid(format!(
            "--step must be positive and give at most 2e7 steps, got {h}"
        )));
    }
    if let Some(s) = &settings.spacing {
        if s.x.len() != n || s.y.len() != n || s.x.iter().chain(&s.y).any(|r| r.len() != n) {
            return Err(invalid(format!(
                "formation.spacing: K^x and K^y must be {n} x {n}"
            )));
        }
    }
    let offsets: Vec<[f64; 2]> = match (&fleet.offsets, &settings.spacing) {
        (Some(o), _) => o.clone(),
        (None, Some(s)) => s.offsets(),
        (None, None) => vec![[0.0, 0.0]; n],
    };
    let coupling = build_coupling(
        fleet,
        scenario,
        &profile,
        delay,
        seed,
        settings.spacing.as_ref(),
        &offsets,
    )?;
    let tau_min = coupling
        .links
        .iter()
        .map(|l| l.profile.min_delay())
        .fold(f64::INFINITY, f64::min);
    if tau_min > 0.0 && tau_min < h {
        h = tau_min.max(h / 8.0);
    }
    let lookback = coupling
        .links
        .iter()
        .map(|l| l.profile.max_lookback())
        .fold(0.0, f64::max)
        + 2.0 * h;
    let mut breakpoints = Vec::new();
    for l in &coupling.links {
        l.profile.breakpoints(duration, &mut breakpoints);
    }
    breakpoints.sort_by(|a, b| a.total_cmp(b));
    breakpoints.dedup_by(|a, b| (*a - *b).abs() < 1e-12);

    let init: Vec<([f64; 2], f64, f64)> = match &scenario.initial {
        Some(v) => v.iter().map(|s| (s.position, s.speed, s.heading)).collect(),
        None => default_initial(n, &offsets, scenario),
    };
    let mut x0 = vec![0.0; 4 * n];
    let mut slope = vec![0.0; 4 * n];
    for (i, &(p, v, psi)) in init.iter().enumerate() {
        let q = [v * psi.cos(), v * psi.sin()];
        x0[4 * i] = p[0];
        x0[4 * i + 1] = p[1];
        // Before t = 0 every ship moved at its initial velocity.
        slope[4 * i] = q[0];
        slope[4 * i + 1] = q[1];
        match model {
            ModelKind::Linear => {
                x0[4 * i + 2] = q[0];
                x0[4 * i + 3] = q[1];
            }
            ModelKind::Ship => {
                x0[4 * i + 2] = v;
                x0[4 * i + 3] = psi;
            }
        }
    }
    let control = StepControl { h, breakpoints };
    let mut sys: Box<dyn DdeSystem> = match model {
        ModelKind::Linear => Box::new(linear::LinearFleet::new(coupling)),
        ModelKind::Ship => Box::new(ship::ShipFleet::new(coupling, scenario.ship.clone())),
    };
    let mut hist = History::new(InitialHistory {
        x0: x0.clone(),
        slope,
    });

    let ref_start = scenario.reference.start.unwrap_or_else(|| {
        init.iter().fold([0.0, 0.0], |a, s| {
            [a[0] + s.0[0] / n as f64, a[1] + s.0[1] / n as f64]
        })
    });
    let sample_dt = scenario.sample_interval;
    let mut series = Series {
        pos: vec![Vec::new(); n],
        vel: vec![Vec::new(); n],
        heading: vec![Vec::new(); n],
        error: vec![Vec::new(); n],
        ..Default::default()
    };
    let (mut ts, mut errs, mut vdis) = (Vec::new(), Vec::new(), Vec::new());
    let mut ship_max = vec![0.0f64; n];
    let mut errors = vec![0.0; n];
    let mut pos = vec![[0.0; 2]; n];
    let mut vel = vec![[0.0; 2]; n];
    let mut heading = vec![0.0; n];
    let mut min_speed = f64::INFINITY;
    let mut next_sample = 0.0;
    let mut blew_up = false;
    let mut observe = |t: f64, x: &[f64]| -> Flow {
        for i in 0..n {
            pos[i] = [x[4 * i], x[4 * i + 1]];
            match model {
                ModelKind::Linear => {
                    vel[i] = [x[4 * i + 2], x[4 * i + 3]];
                    heading[i] = vel[i][1].atan2(vel[i][0]);
                }
                ModelKind::Ship => {
                    let (v, psi) = (x[4 * i + 2], x[4 * i + 3]);
                    vel[i] = [v * psi.cos(), v * psi.sin()];
                    heading[i] = ship::wrap_angle(psi);
                }
            }
            min_speed = min_speed.min(vel[i][0].hypot(vel[i][1]));
        }
        metrics::formation_errors(&pos, &offsets, &mut errors);
        let fleet_err = errors.iter().sum::<f64>() / n as f64;
        for i in 0..n {
            ship_max[i] = ship_max[i].max(errors[i]);
        }
        let vd = metrics::velocity_disagreement(&vel);
        ts.push(t);
        errs.push(fleet_err);
        vdis.push(vd);
        if settings.record && t >= next_sample - 1e-9 {
            next_sample = t + sample_dt;
            series.t.push(t);
            for i in 0..n {
                series.pos[i].push(pos[i]);
                series.vel[i].push(vel[i]);
                series.heading[i].push(heading[i]);
                series.error[i].push(errors[i]);
            }
            series.fleet_error.push(fleet_err);
            series.velocity_disagreement.push(vd);
            series
                .heading_disagreement
                .push(metrics::heading_disagreement(&heading));
            let d = scenario.reference.displacement(t);
            series
                .reference
                .push([ref_start[0] + d[0], ref_start[1] + d[1]]);
        }
        if !(fleet_err.is_finite() && fleet_err < 1e12 && x.iter().all(|v| v.is_finite())) {
            blew_up = true;
            return Flow::Stop;
        }
        Flow::Continue
    };
    observe(0.0, &x0);
    let (steps, t_end) = dde::integrate(&mut *sys, &mut hist, duration, &control, |t, x, hist| {
        // Keep only the past a delay can reach (memory stays bounded for long or large runs).
        hist.prune_before(t - lookback);
        observe(t, x)
    });
    drop(observe);
    let final_heading = metrics::heading_disagreement(&heading);

    let initial_error = errs[0];
    let final_error = *errs.last().unwrap_or(&f64::NAN);
    let max_error = errs.iter().copied().fold(0.0, f64::max);
    let scale = max_error.max(1.0);
    let err_zero = !blew_up && final_error < 1e-9 * scale;
    let fit = |vals: &[f64]| -> (f64, f64) {
        let floor = 1e-9 * vals.iter().copied().fold(0.0, f64::max).max(1.0);
        let t_eff = vals
            .iter()
            .rposition(|&v| v > floor)
            .map_or(t_end, |k| ts[k]);
        let logs: Vec<f64> = vals.iter().map(|v| v.ln()).collect();
        match metrics::envelope_rate(&ts, &logs, 0.5 * t_eff, t_eff, 12) {
            Some(f) => (f.rate, f.stderr),
            None => (f64::NAN, f64::NAN),
        }
    };
    let (rate, stderr) = fit(&errs);
    let (vrate, vstderr) = fit(&vdis);
    let tol = 1e-5;
    let clearly_negative = |r: f64, se: f64| r < -tol && r + 2.0 * se < 0.0;
    let vd_final = *vdis.last().unwrap_or(&f64::NAN);
    let vd_zero = vd_final < 1e-9 * vdis.iter().copied().fold(0.0, f64::max).max(1.0);
    // A residual error from inconsistent spacings: the relative motion stops (velocity
    // disagreement decays) while the error levels off (rate about zero).
    let settled =
        (vd_zero || clearly_negative(vrate, vstderr)) && rate.abs() < (1e-3f64).max(3.0 * stderr);
    let converged = !blew_up && (err_zero || clearly_negative(rate, stderr) || settled);
    let convergence_time = metrics::time_below_for_good(&ts, &errs, threshold);
    let band: Vec<f64> = errs.iter().map(|e| (e - final_error).abs()).collect();
    let settling_time = if blew_up {
        None
    } else {
        metrics::time_below_for_good(&ts, &band, (0.05 * final_error).max(0.1) + 1e-12)
    };
    let ships = fleet
        .names
        .iter()
        .enumerate()
        .map(|(i, name)| ShipSummary {
            name: name.clone(),
            final_error: errors[i],
            max_error: ship_max[i],
        })
        .collect();
    Ok(SimOutcome {
        model: model.as_str().into(),
        delay: profile.mean_delay(delay),
        profile: profile.to_string(),
        seed,
        duration: t_end,
        converged,
        final_error,
        initial_error,
        max_error,
        convergence_time,
        settling_time,
        threshold,
        decay_rate: rate,
        rate_stderr: stderr,
        velocity_decay_rate: vrate,
        velocity_disagreement: vd_final,
        heading_disagreement: final_heading,
        min_speed,
        step: h,
        steps,
        ships,
        series: settings.record.then_some(series),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::scenario::InitialState;
    use faer::Mat;

    fn fleet(adj: &[Vec<f64>], b: f64) -> Fleet {
        let n = adj.len();
        let a = Mat::from_fn(n, n, |i, j| adj[i][j]);
        Fleet::from_adjacency(a, 0.73, 1.02, vec![b; n]).expect("valid test fleet")
    }

    fn undirected(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<f64>> {
        let mut a = vec![vec![0.0; n]; n];
        for &(i, j) in edges {
            a[i][j] = 1.0;
            a[j][i] = 1.0;
        }
        a
    }

    /// Exact delay margin of `s^2 + c s + k e^{-s tau}` (c, k > 0), math.md sections 5 and 7:
    /// `omega^2 = (sqrt(c^4 + 4 k^2) - c^2) / 2`, `tau* = arctan(c / omega) / omega`.
    fn mode_margin(c: f64, k: f64) -> f64 {
        let w = ((c.powi(4) + 4.0 * k * k).sqrt() - c * c).sqrt() / std::f64::consts::SQRT_2;
        (c / w).atan() / w
    }

    /// tau* of a fleet with `B = b I` and real Laplacian eigenvalues `mu` (modal factorisation).
    fn fleet_margin(mu: &[f64], eta1: f64, eta2: f64, b: f64) -> f64 {
        mu.iter()
            .filter(|&&m| m > 1e-12)
            .map(|&m| mode_margin(eta2 * (m + b), eta1 * m))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn mode_margin_matches_the_root_on_the_imaginary_axis() {
        // At tau*, s = j omega solves s^2 + c s + k e^{-s tau} = 0.
        let (c, k) = (1.02 * 2.8, 0.73 * 2.0);
        let tau = mode_margin(c, k);
        let w = ((c.powi(4) + 4.0 * k * k).sqrt() - c * c).sqrt() / std::f64::consts::SQRT_2;
        let s = num_complex::Complex64::new(0.0, w);
        let r = s * s + c * s + k * (-s * tau).exp();
        assert!(r.norm() < 1e-12, "{r}");
    }

    #[test]
    fn converges_below_and_diverges_above_the_exact_margin_on_six_topologies() {
        use std::f64::consts::PI;
        let (eta1, eta2, b) = (0.73, 1.02, 0.8);
        let ring6: Vec<(usize, usize)> = (0..6).map(|i| (i, (i + 1) % 6)).collect();
        let mut chain = vec![vec![0.0; 4]; 4];
        for i in 1..4 {
            chain[i][i - 1] = 1.0; // each ship receives from the one ahead
        }
        let cases: Vec<(&str, Vec<Vec<f64>>, Vec<f64>)> = vec![
            (
                "ring-6",
                undirected(6, &ring6),
                (0..6)
                    .map(|k| 2.0 - 2.0 * (2.0 * PI * k as f64 / 6.0).cos())
                    .collect(),
            ),
            (
                "complete-4",
                undirected(4, &[(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]),
                vec![0.0, 4.0, 4.0, 4.0],
            ),
            (
                "star-5",
                undirected(5, &[(0, 1), (0, 2), (0, 3), (0, 4)]),
                vec![0.0, 1.0, 1.0, 1.0, 5.0],
            ),
            (
                "path-4",
                undirected(4, &[(0, 1), (1, 2), (2, 3)]),
                (0..4)
                    .map(|k| 2.0 - 2.0 * (PI * k as f64 / 4.0).cos())
                    .collect(),
            ),
            (
                "diamond-4",
                undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]),
                vec![0.0, 2.0, 2.0, 4.0],
            ),
            ("directed-chain-4", chain, vec![0.0, 1.0, 1.0, 1.0]),
        ];
        for (name, adj, mu) in cases {
            let f = fleet(&adj, b);
            let tau_star = fleet_margin(&mu, eta1, eta2, b);
            let sc = Scenario {
                duration: 800.0,
                ..Default::default()
            };
            for (factor, expect) in [(0.95, true), (1.05, false)] {
                let s = SimSettings {
                    delay: factor * tau_star,
                    ..Default::default()
                };
                let o = simulate_fleet(&f, &sc, &s).unwrap();
                eprintln!("{name}: tau* = {tau_star:.6}, at {factor} tau*: rate {:.5} +- {:.1e}, final error {:.3e}", o.decay_rate, o.rate_stderr, o.final_error);
                assert_eq!(
                    o.converged,
                    expect,
                    "{name} at {factor} tau* = {}: {o:?}",
                    factor * tau_star
                );
                assert_eq!(o.decay_rate < 0.0, expect, "{name}: rate {}", o.decay_rate);
            }
        }
    }

    #[test]
    fn ship_model_matches_linear_model_when_no_limit_binds() {
        let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
        let f = Fleet {
            offsets: Some(vec![[0.0, 10.0], [10.0, 0.0], [0.0, -10.0], [-10.0, 0.0]]),
            ..f
        };
        let init = [
            ([36.0, -5.0], 1.6, 0.59),
            ([20.0, 8.0], 1.8, 0.38),
            ([7.0, -2.0], 2.0, 1.02),
            ([23.0, -8.0], 1.7, 0.89),
        ];
        let sc = Scenario {
            initial: Some(
                init.iter()
                    .map(|&(p, v, h)| InitialState {
                        position: p,
                        speed: v,
                        heading: h,
                    })
                    .collect(),
            ),
            reference: crate::model::scenario::Reference {
                speed: 1.5,
                heading: 0.785,
                ..Default::default()
            },
            duration: 100.0,
            ..Default::default()
        };
        // The two models integrate different states ((v, psi) against (vx, vy)), so they agree
        // to the integration error: O(h^4), i.e. the gap shrinks about 16 times per halving.
        let gap = |h: f64| {
            let mut s = SimSettings {
                delay: 0.8,
                record: true,
                step: Some(h),
                ..Default::default()
            };
            let lin = simulate_fleet(&f, &sc, &s).unwrap();
            s.model = Some(ModelKind::Ship);
            let shp = simulate_fleet(&f, &sc, &s).unwrap();
            assert!(
                shp.min_speed > 0.3,
                "speed came near zero: {}",
                shp.min_speed
            );
            let (a, b) = (lin.series.unwrap(), shp.series.unwrap());
            let mut worst = 0.0f64;
            for i in 0..4 {
                for (p, q) in a.pos[i].iter().zip(&b.pos[i]) {
                    worst = worst.max((p[0] - q[0]).hypot(p[1] - q[1]));
                }
            }
            worst
        };
        let gaps = [gap(0.05), gap(0.025), gap(0.0125)];
        eprintln!("ship vs linear: largest position difference over 100 s for h = 0.05, 0.025, 0.0125: {gaps:?} m");
        assert!(
            gaps[0] / gaps[1] > 10.0 && gaps[1] / gaps[2] > 10.0,
            "gap does not shrink at order 4: {gaps:?}"
        );
        assert!(
            gaps[2] < 5e-5,
            "ship and linear differ by {} m at h = 0.0125",
            gaps[2]
        );
    }

    #[test]
    fn ship_limits_change_the_run() {
        // A turn-rate limit binds during the initial manoeuvre: the ship model departs from the
        // linear one but still converges (the limit only slows the transient).
        let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
        let mut sc = Scenario {
            duration: 300.0,
            ..Default::default()
        };
        let s = SimSettings {
            delay: 0.5,
            model: Some(ModelKind::Ship),
            ..Default::default()
        };
        let free = simulate_fleet(&f, &sc, &s).unwrap();
        sc.ship.turn_rate_max = Some(0.1);
        sc.ship.speed_max = Some(3.0);
        let limited = simulate_fleet(&f, &sc, &s).unwrap();
        assert!(free.converged && limited.converged, "{free:?}\n{limited:?}");
        assert!(limited.max_error > free.max_error || limited.settling_time > free.settling_time);
    }

    #[test]
    fn same_seed_gives_the_same_random_delay_run() {
        let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
        let sc = Scenario {
            duration: 60.0,
            ..Default::default()
        };
        for spec in [
            "uniform:0.7:1.2:1",
            "per-link:0.2:1.0:0.5",
            "per-link:0.2:1.0",
            "loss:0.3:0.1",
        ] {
            let s = SimSettings {
                delay: 0.5,
                profile: Some(spec.parse().unwrap()),
                seed: Some(7),
                record: true,
                ..Default::default()
            };
            let a = simulate_fleet(&f, &sc, &s).unwrap();
            let b = simulate_fleet(&f, &sc, &s).unwrap();
            assert_eq!(a, b, "{spec}: two runs with seed 7 differ");
            let c = simulate_fleet(
                &f,
                &sc,
                &SimSettings {
                    seed: Some(8),
                    ..s.clone()
                },
            )
            .unwrap();
            assert_ne!(
                a.series.unwrap().pos,
                c.series.unwrap().pos,
                "{spec}: seeds 7 and 8 gave the same run"
            );
        }
    }

    #[test]
    fn time_varying_delays_within_the_margin_converge() {
        // Diamond: tau* = 2.45 s (constant delay). Every profile below stays under 1.2 s.
        let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
        let sc = Scenario {
            duration: 200.0,
            ..Default::default()
        };
        for spec in [
            "uniform:0.7:1.2:1",
            "sine:0.9:0.3:15",
            "per-link:0.3:1.2:2",
            "loss:0.2:0.1",
        ] {
            let s = SimSettings {
                delay: 0.8,
                profile: Some(spec.parse().unwrap()),
                ..Default::default()
            };
            let o = simulate_fleet(&f, &sc, &s).unwrap();
            assert!(o.converged && o.final_error < 1e-3, "{spec}: {o:?}");
        }
    }

    #[test]
    fn inconsistent_spacing_settles_with_a_residual() {
        // The printed Case I K^x (math.md section 9): not antisymmetric, so eq. 47 cannot reach
        // zero error; the run settles (velocities agree) with a permanent error.
        let kx = vec![
            vec![0.0, 75.0, 0.0, 75.0],
            vec![-75.0, 0.0, 0.0, -75.0],
            vec![-75.0, 0.0, 0.0, -75.0],
            vec![0.0, 75.0, 75.0, 0.0],
        ];
        let ky = vec![
            vec![0.0, 0.0, 59.0, 59.0],
            vec![0.0, 0.0, 59.0, 59.0],
            vec![-59.0, -59.0, 0.0, 0.0],
            vec![-59.0, -59.0, 0.0, 0.0],
        ];
        let f = fleet(&undirected(4, &[(0, 1), (1, 2), (2, 3), (3, 0)]), 0.8);
        let sp = Spacing { x: kx, y: ky };
        let sc = Scenario {
            duration: 200.0,
            ..Default::default()
        };
        let o = simulate_fleet(
            &f,
            &sc,
            &SimSettings {
                delay: 0.2,
                spacing: Some(sp),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(o.converged, "{o:?}");
        assert!(o.final_error > 1.0 && o.convergence_time.is_none(), "{o:?}");
        assert!(o.velocity_disagreement < 1e-6);
    }

    #[test]
    fn consistent_spacing_gives_its_offsets() {
        let o = [[1.0, 2.0], [-3.0, 0.5], [2.0, -2.5]];
        let k = |a: usize| {
            (0..3)
                .map(|i| (0..3).map(|j| o[i][a] - o[j][a]).collect())
                .collect()
        };
        let sp = Spacing { x: k(0), y: k(1) };
        for (p, q) in sp.offsets().iter().zip(&o) {
            assert!((p[0] - q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12);
        }
    }
}
