//! Simulation of a general linear delay system `w' = E w + F w(t - tau)` (the certified system
//! itself), used by `certify` to cross-check a certificate: from a fixed nonzero constant
//! history the run measures the exponential rate of `|w(t)|`, which must match the real part of
//! the rightmost characteristic root once the other modes have died out.
//!
//! The system is linear and homogeneous, so the run rescales the state and its history whenever
//! `|w|` leaves `[1e-100, 1e100]` and keeps the logarithm of the scale: long runs neither
//! underflow nor overflow, and the measured rate is not limited by a numerical floor. Only the
//! history a delay can reach is kept.
//!
//! **Step.** From the system's time scales: `h = min(1 / rho, tau)` with `rho` the largest row
//! sum of `|E| + |F|` (a bound on every characteristic root in the right half-plane and on the
//! eigenvalues of E, so `h |lambda| <= 1`, inside RK4's stability interval). RK4 damps an
//! oscillation of frequency omega by about `(omega h)^6 / 144` per step, so the run measures the
//! oscillation of its dominant mode and, when `omega h > 0.3` (a rate error above about
//! `2e-5 omega`), runs again with `h = 0.3 / omega`.
//!
//! **Horizon.** `30 / |expected rate|` clamped to `[max(200, 60 tau), max_duration]` (400 s
//! without a hint), within the work cap.

use super::dde::{self, DdeSystem, Flow, History, InitialHistory, StepControl};
use super::error::{Quantity, Setting, SimError};
use super::metrics::envelope_rate;
use super::profiles::unit;
use super::verdict::Verdict;
use crate::format::short;
use crate::model::DelaySystem;

/// Work cap of one run: integration steps times (states + nonzeros of E and F).
pub const SYSTEM_WORK_CAP: f64 = 6e7;

/// Largest `omega h` accepted for the dominant oscillation (see the module doc).
const MAX_PHASE_PER_STEP: f64 = 0.3;

/// Options of [`simulate_system`].
#[derive(Clone, Debug)]
pub struct SystemRunOptions {
    /// Simulated time, s (`--duration`). Default `None`: automatic, `30 / |expected_rate|`
    /// clamped to `[max(200, 60 tau), max_duration]` (400 s without a hint).
    pub duration: Option<f64>,
    /// Expected rate (e.g. the rightmost root's real part), 1/s; only used to choose the duration.
    pub expected_rate: Option<f64>,
    /// Cap of the automatic duration, s (default 20,000).
    pub max_duration: f64,
    /// Largest step, s (`--step`). Default `None`: from the time scales (see the module doc);
    /// never above the delay.
    pub step: Option<f64>,
    /// The rate is fitted on `[fit_from * T, T]` (default 0.5).
    pub fit_from: f64,
    /// `converged` needs the rate below `-rate_tolerance` (default 1e-6 1/s) and below
    /// `-2` standard errors of the fit.
    pub rate_tolerance: f64,
}

impl Default for SystemRunOptions {
    fn default() -> Self {
        SystemRunOptions {
            duration: None,
            expected_rate: None,
            max_duration: 20_000.0,
            step: None,
            fit_from: 0.5,
            rate_tolerance: 1e-6,
        }
    }
}

/// Outcome of [`simulate_system`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SystemRun {
    /// `converged` (the rate is clearly negative), `diverging` (clearly positive) or
    /// `inconclusive` (neither, or the integration failed).
    pub verdict: Verdict,
    /// Whether the fitted rate is clearly negative.
    pub converged: bool,
    /// Exponential rate of the envelope of `|w(t)|`, 1/s.
    pub decay_rate: f64,
    /// Standard error of the rate fit, 1/s.
    pub rate_stderr: f64,
    /// `|w(T)| / |w(0)|` (may underflow to 0 or overflow to infinity for long runs).
    pub final_norm: f64,
    /// `ln(|w(T)| / |w(0)|)`, finite even when `final_norm` is not representable.
    pub log_final_norm: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Integration step, s.
    pub step: f64,
    /// Number of steps taken (of the final run).
    pub steps: usize,
}

/// Compressed sparse rows of a dense matrix (structural zeros dropped).
struct Csr {
    start: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
}

impl Csr {
    fn new(m: &faer::Mat<f64>) -> Csr {
        let mut c = Csr {
            start: vec![0],
            col: Vec::new(),
            val: Vec::new(),
        };
        for i in 0..m.nrows() {
            for j in 0..m.ncols() {
                let v = m[(i, j)];
                if v != 0.0 {
                    c.col.push(j);
                    c.val.push(v);
                }
            }
            c.start.push(c.col.len());
        }
        c
    }
    fn row_abs_sum(&self, i: usize) -> f64 {
        self.val[self.start[i]..self.start[i + 1]]
            .iter()
            .map(|v| v.abs())
            .sum()
    }
    #[inline]
    fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for k in self.start[i]..self.start[i + 1] {
            s += self.val[k] * x[self.col[k]];
        }
        s
    }
}

struct Linear {
    e: Csr,
    f: Csr,
    tau: f64,
    delayed: Vec<f64>,
}

impl DdeSystem for Linear {
    fn dim(&self) -> usize {
        self.delayed.len()
    }
    fn rhs(&mut self, t: f64, x: &[f64], hist: &History, dx: &mut [f64]) {
        if self.tau > 0.0 {
            hist.value_into(t - self.tau, &mut self.delayed);
        } else {
            self.delayed.copy_from_slice(x);
        }
        for (i, d) in dx.iter_mut().enumerate() {
            *d = self.e.row_dot(i, x) + self.f.row_dot(i, &self.delayed);
        }
    }
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// What one integration measured.
struct Measured {
    ts: Vec<f64>,
    ls: Vec<f64>,
    last_log: f64,
    t_end: f64,
    steps: usize,
    failed: bool,
    /// Dominant angular frequency over the later half, rad/s (from sign changes).
    omega: f64,
}

fn integrate(
    model: &mut Linear,
    x0: &[f64],
    tau: f64,
    h: f64,
    duration: f64,
    fit_from: f64,
) -> Measured {
    let n = x0.len();
    let mut hist = History::new(InitialHistory::constant(x0.to_vec()));
    let control = StepControl {
        h,
        breakpoints: dde::delay_breakpoints(tau, 5, duration),
    };
    let mut log_scale = 0.0; // ln of the factor divided out of the stored solution
    let (mut ts, mut ls) = (Vec::new(), Vec::new());
    let sample = (duration / 20_000.0).max(h);
    let mut next_sample = 0.0;
    let mut last_log = 0.0;
    let mut failed = false;
    // Sign changes of each component over the later half (for the oscillation frequency).
    let half = fit_from * duration;
    let mut signs = vec![0i8; n];
    let mut changes = vec![0usize; n];
    let (steps, t_end) = dde::integrate(model, &mut hist, duration, &control, |_, t, x, hist| {
        let nx = norm(x);
        if !nx.is_finite() {
            failed = true;
            return Flow::Stop;
        }
        if t >= next_sample {
            ts.push(t);
            ls.push(nx.ln() + log_scale);
            next_sample = t + sample;
        }
        if t >= half {
            for (i, &v) in x.iter().enumerate() {
                let s = if v > 0.0 {
                    1
                } else if v < 0.0 {
                    -1
                } else {
                    0
                };
                if s != 0 {
                    if signs[i] != 0 && s != signs[i] {
                        changes[i] += 1;
                    }
                    signs[i] = s;
                }
            }
        }
        last_log = nx.ln() + log_scale;
        if nx > 1e100 || (nx < 1e-100 && nx > 0.0) {
            hist.scale(1.0 / nx);
            log_scale += nx.ln();
        }
        hist.prune_before(t - tau - 2.0 * h);
        Flow::Continue
    });
    let span = (t_end - half).max(1e-300);
    let omega = changes.iter().copied().max().unwrap_or(0) as f64 * std::f64::consts::PI / span;
    Measured {
        ts,
        ls,
        last_log,
        t_end,
        steps,
        failed,
        omega,
    }
}

/// Simulates `w' = E w + F w(t - tau)` from a fixed nonzero constant history (deterministic:
/// a pseudo-random unit vector with a fixed seed, so every mode is excited), long enough to
/// measure the envelope's exponential rate. Errors name the system as the field `system` of
/// no file (the caller adds it with [`SimError::in_file`]).
pub fn simulate_system(
    sys: &DelaySystem,
    tau: f64,
    opts: &SystemRunOptions,
) -> Result<SystemRun, SimError> {
    let n = sys.dim();
    let system = || Setting::field(None, "system");
    if n == 0 || sys.f.nrows() != n || sys.f.ncols() != n || sys.e.ncols() != n {
        return Err(SimError::invalid(
            system(),
            format!(
                "E is {}x{} and F is {}x{}",
                sys.e.nrows(),
                sys.e.ncols(),
                sys.f.nrows(),
                sys.f.ncols()
            ),
            "give square E and F of the same size",
        ));
    }
    if !(tau.is_finite() && tau >= 0.0) {
        return Err(SimError::invalid(
            Setting::Flag("--delay"),
            format!("is {}", short(tau)),
            "give a finite number of seconds >= 0",
        ));
    }
    let (e, f) = (Csr::new(&sys.e), Csr::new(&sys.f));
    if e.val.iter().chain(&f.val).any(|v| !v.is_finite()) {
        return Err(SimError::invalid(
            system(),
            "E or F has an entry that is not a finite number",
            "give finite entries",
        ));
    }
    let (rho, row) = (0..n)
        .map(|i| (e.row_abs_sum(i) + f.row_abs_sum(i), i))
        .fold((1e-9, 0), |a, b| if b.0 > a.0 { b } else { a });
    let mut h = match opts.step {
        Some(h) if !(h.is_finite() && h > 0.0) => {
            return Err(SimError::invalid(
                Setting::Flag("--step"),
                format!("is {}", short(h)),
                "give a positive number of seconds",
            ))
        }
        Some(h) => h.min(1.0 / rho),
        None => 1.0 / rho,
    };
    if tau > 0.0 {
        h = h.min(tau);
    }
    let units = (n + e.val.len() + f.val.len()) as f64;
    let max_steps = SYSTEM_WORK_CAP / units;
    let cap_t = max_steps * h;
    let duration = match opts.duration {
        Some(d) if !(d.is_finite() && d > 0.0) => {
            return Err(SimError::invalid(
                Setting::Flag("--duration"),
                format!("is {}", short(d)),
                "give a positive number of seconds",
            ))
        }
        Some(d) => d,
        None => {
            let lo = 200f64.max(60.0 * tau);
            let hi = opts.max_duration.max(lo);
            let auto = match opts.expected_rate {
                Some(r) if r.abs() > 0.0 => (30.0 / r.abs()).clamp(lo, hi),
                Some(_) => hi,
                None => 400f64.max(lo).min(hi),
            };
            // Within the cap, but never below the shortest useful run.
            auto.min(cap_t.max(lo))
        }
    };
    let steps = duration / h;
    if steps > max_steps {
        let (setting, because, fix) = if opts.duration.is_some() && h >= 1.0 / rho {
            (
                Setting::Flag("--duration"),
                format!("{} s at a step of {} s", short(duration), short(h)),
                format!("give a duration of at most {} s", short(cap_t)),
            )
        } else if opts.step.is_some() && h < 1.0 / rho {
            (
                Setting::Flag("--step"),
                format!("a step of {} s over {} s", short(h), short(duration)),
                format!("give a step of at least {} s", short(duration / max_steps)),
            )
        } else {
            (
                system(),
                format!(
                    "the fastest time scale of E and F is {} s (row {} of |E| + |F| sums to {} 1/s), so the step is {} s over {} s",
                    short(1.0 / rho),
                    row + 1,
                    short(rho),
                    short(h),
                    short(duration)
                ),
                format!(
                    "rescale time so that E and F have entries of similar size, or give --duration of at most {} s",
                    short(cap_t)
                ),
            )
        };
        return Err(SimError::TooLong {
            setting,
            quantity: Quantity::Steps,
            count: steps,
            cap: max_steps,
            because,
            fix,
        });
    }
    let x0: Vec<f64> = (0..n)
        .map(|i| unit(0x5EED, 0, i as u64) - 0.5 + 0.1)
        .collect();
    let n0 = norm(&x0);
    let x0: Vec<f64> = x0.iter().map(|v| v / n0).collect();
    let mut model = Linear {
        e,
        f,
        tau,
        delayed: vec![0.0; n],
    };
    let mut m = integrate(&mut model, &x0, tau, h, duration, opts.fit_from);
    // Resolve the dominant oscillation (see the module doc), once.
    if !m.failed && m.omega * h > MAX_PHASE_PER_STEP {
        let h2 = MAX_PHASE_PER_STEP / m.omega;
        if duration / h2 <= max_steps {
            h = h2;
            m = integrate(&mut model, &x0, tau, h, duration, opts.fit_from);
        }
    }
    let fit = envelope_rate(&m.ts, &m.ls, opts.fit_from * m.t_end, m.t_end, 12);
    let (rate, stderr) = fit.map_or((f64::NAN, f64::NAN), |f| (f.rate, f.stderr));
    let converged = !m.failed && rate < -opts.rate_tolerance && rate + 2.0 * stderr < 0.0;
    let diverging = !m.failed && rate > opts.rate_tolerance && rate - 2.0 * stderr > 0.0;
    let verdict = if converged {
        Verdict::Converged
    } else if diverging {
        Verdict::Diverging
    } else {
        Verdict::Inconclusive
    };
    Ok(SystemRun {
        verdict,
        converged,
        decay_rate: rate,
        rate_stderr: stderr,
        final_norm: m.last_log.exp(),
        log_final_norm: m.last_log,
        duration: m.t_end,
        step: h,
        steps: m.steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;
    use num_complex::Complex64;

    fn scalar(a: f64, b: f64) -> DelaySystem {
        DelaySystem {
            e: Mat::from_fn(1, 1, |_, _| a),
            f: Mat::from_fn(1, 1, |_, _| b),
            formulation: crate::model::Formulation::General,
        }
    }

    /// Rightmost root of `s = a + b e^{-s tau}` by Newton continuation in tau from the
    /// crossing at the exact margin, where `s = j omega` with `omega = sqrt(b^2 - a^2)` and
    /// `tau* = arccos(-a / b) / omega` (docs/math.md section 5; independent of the simulator).
    fn rightmost_root(a: f64, b: f64, tau: f64) -> Complex64 {
        let omega = (b * b - a * a).sqrt();
        let tau_star = (-a / b).acos() / omega;
        let mut s = Complex64::new(0.0, omega);
        let steps = 200;
        for k in 1..=steps {
            let tk = tau_star + (tau - tau_star) * k as f64 / steps as f64;
            for _ in 0..50 {
                let ex = (-s * tk).exp();
                let g = s - a - b * ex;
                let dg = 1.0 + b * tk * ex;
                let ds = g / dg;
                s -= ds;
                if ds.norm() < 1e-15 {
                    break;
                }
            }
        }
        s
    }

    #[test]
    fn rate_matches_the_lambert_w_root_of_x_prime_minus_x_delayed() {
        // x' = -x(t - tau): roots s = W_k(-tau) / tau, margin pi/2. The rightmost pair comes
        // from the crossing at tau = pi/2; Newton continuation gives it independently.
        for &tau in &[1.0, 1.4, 1.5, 1.65, 1.8] {
            let s = rightmost_root(0.0, -1.0, tau);
            let g = s + (-s * tau).exp();
            assert!(g.norm() < 1e-12, "root residual {g}");
            let run = simulate_system(
                &scalar(0.0, -1.0),
                tau,
                &SystemRunOptions {
                    expected_rate: Some(s.re),
                    ..Default::default()
                },
            )
            .unwrap();
            let err = (run.decay_rate - s.re).abs();
            eprintln!(
                "x' = -x(t - {tau}): measured rate {:.6} vs root {:.6} (T = {} s)",
                run.decay_rate, s.re, run.duration
            );
            assert!(
                err < 0.1 * s.re.abs() || err < 1e-3,
                "tau {tau}: measured {} vs root {}",
                run.decay_rate,
                s.re
            );
            assert_eq!(run.converged, s.re < 0.0, "tau {tau}: {run:?}");
        }
    }

    #[test]
    fn rate_matches_the_root_of_the_scalar_system_with_both_terms() {
        // x' = -0.5 x + -1.2 x(t - tau): tau* = arccos(0.5/1.2)/sqrt(1.44 - 0.25) = 1.0460...
        let (a, b) = (-0.5, -1.2);
        for &tau in &[0.95, 1.1, 1.3] {
            let s = rightmost_root(a, b, tau);
            let run = simulate_system(
                &scalar(a, b),
                tau,
                &SystemRunOptions {
                    expected_rate: Some(s.re),
                    ..Default::default()
                },
            )
            .unwrap();
            let err = (run.decay_rate - s.re).abs();
            eprintln!(
                "x' = -0.5x - 1.2x(t - {tau}): measured rate {:.6} vs root {:.6}",
                run.decay_rate, s.re
            );
            assert!(
                err < 0.1 * s.re.abs() || err < 1e-3,
                "tau {tau}: measured {} vs root {}",
                run.decay_rate,
                s.re
            );
        }
    }

    #[test]
    fn classic_two_by_two_converges_below_and_diverges_above_its_margin() {
        // Gu, Kharitonov & Chen (2003) p. 192: tau* = arccos(-0.9)/sqrt(0.19) = 6.1725813712.
        let tau_star = 6.172_581_371_2;
        let sys = DelaySystem {
            e: Mat::from_fn(2, 2, |i, j| [[-2.0, 0.0], [0.0, -0.9]][i][j]),
            f: Mat::from_fn(2, 2, |i, j| [[-1.0, 0.0], [-1.0, -1.0]][i][j]),
            formulation: crate::model::Formulation::General,
        };
        let below = simulate_system(&sys, 0.95 * tau_star, &SystemRunOptions::default()).unwrap();
        let above = simulate_system(&sys, 1.05 * tau_star, &SystemRunOptions::default()).unwrap();
        assert!(below.converged && below.decay_rate < 0.0, "{below:?}");
        assert!(!above.converged && above.decay_rate > 0.0, "{above:?}");
        // The mode s + 0.9 + e^{-s tau} decides; compare with its root.
        for (run, tau) in [(&below, 0.95 * tau_star), (&above, 1.05 * tau_star)] {
            let s = rightmost_root(-0.9, -1.0, tau);
            eprintln!(
                "classic 2x2 at {tau}: measured {:.6} vs root {:.6}",
                run.decay_rate, s.re
            );
            assert!(
                (run.decay_rate - s.re).abs() < 0.1 * s.re.abs().max(0.01),
                "{run:?} vs {s}"
            );
        }
    }

    #[test]
    fn rejects_bad_input() {
        assert!(simulate_system(&scalar(0.0, -1.0), -1.0, &SystemRunOptions::default()).is_err());
        assert!(
            simulate_system(&scalar(0.0, f64::NAN), 1.0, &SystemRunOptions::default()).is_err()
        );
    }
}
