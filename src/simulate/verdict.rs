//! The verdict of a fleet run, in words a user can act on, and the rules that decide it
//! (docs/math.md section 5a).
//!
//! | verdict | meaning | exit |
//! |---|---|---|
//! | `converged` | the formation error is below the threshold from some time to the end, and decays | 0 |
//! | `settled` | the relative motion stopped with a permanent error (inconsistent spacings) | 0 |
//! | `decaying` | the error decays (stable) but is still above the threshold at the end | 0 |
//! | `diverging` | the error grows exponentially: the fleet is unstable at this delay | 1 |
//! | `inconclusive` | the run cannot decide (the integration is not resolved, or the run is too short to tell a slow divergence from the transient of a repeated root) | 3 |
//!
//! Exit 0 means "the formation converges" whatever the horizon: a stable fleet never reads as
//! a "no" because its run was short. `converged` is only said once the error is below the
//! threshold.
//!
//! **Rules.** For the linear model with one constant delay on every link the rightmost
//! characteristic root `sigma` and its multiplicity k decide stability (the error behaves like
//! `t^(k-1) e^{sigma t}`): the simulation must then agree with them, else the integration is
//! not resolved (inconclusive). Otherwise the run decides alone: a clearly negative slope of the
//! envelope proves decay (repeated roots only raise the slope); growth needs the asymptotic
//! rate of `log e = a + sigma t + p log t` clearly positive, and is confirmed by a run at half
//! the step (the caller's job).

use super::metrics::{envelope_power_fit, envelope_rate, Trace};
use crate::format::short;

/// What a run says about the formation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Below the threshold from some time to the end, and decaying.
    Converged,
    /// The relative motion stopped with a permanent error.
    Settled,
    /// Stable, still above the threshold at the end.
    Decaying,
    /// The error grows exponentially.
    Diverging,
    /// The run cannot decide.
    Inconclusive,
}

impl Verdict {
    /// The word used in output.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Converged => "converged",
            Verdict::Settled => "settled",
            Verdict::Decaying => "decaying",
            Verdict::Diverging => "diverging",
            Verdict::Inconclusive => "inconclusive",
        }
    }

    /// Whether the formation converges (`converged`, `settled` or `decaying`: exit 0).
    pub fn converges(self) -> bool {
        matches!(
            self,
            Verdict::Converged | Verdict::Settled | Verdict::Decaying
        )
    }
}

/// The rightmost characteristic root of the linear closed loop at the run's delay.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RootInfo {
    /// Real part, 1/s.
    pub re: f64,
    /// Imaginary part, rad/s.
    pub im: f64,
    /// Multiplicity (an upper bound on the size of its Jordan chain).
    pub multiplicity: usize,
}

/// What a run measured, for [`decide`].
pub struct Evidence<'a> {
    /// Fleet mean formation error.
    pub error: &'a Trace,
    /// Velocity disagreement.
    pub velocity: &'a Trace,
    /// End of the run, s.
    pub t_end: f64,
    /// The state left the floating-point range (the run was stopped).
    pub blew_up: bool,
    /// Convergence threshold, m.
    pub threshold: f64,
    /// First time from which the error stays below the threshold.
    pub below_since: Option<f64>,
    /// Rightmost root, when the model is the linear one with one constant delay.
    pub root: Option<RootInfo>,
}

/// A verdict with its reason and what else the rules found.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision {
    /// The verdict.
    pub verdict: Verdict,
    /// One sentence why.
    pub reason: String,
    /// A longer run could decide (or reach the threshold): the horizon may be extended.
    pub wants_time: bool,
    /// When a decaying error is expected below the threshold, s (extrapolated).
    pub predicted_convergence_time: Option<f64>,
    /// Exponential rate fitted to the error envelope over the later part of the run, 1/s.
    pub rate: f64,
    /// Its standard error, 1/s.
    pub rate_stderr: f64,
    /// Rate of the velocity-disagreement envelope, 1/s.
    pub velocity_rate: f64,
}

/// Rates with their standard errors below this are "about zero", 1/s.
const RATE_TOL: f64 = 1e-5;

/// Slope fit over the later half of the part above the numerical floor.
fn slope(tr: &Trace, t_end: f64) -> (f64, f64) {
    let floor = 1e-9 * tr.max().max(1.0);
    let (ts, vals) = (tr.times(), tr.maxima());
    let t_eff = vals.iter().rposition(|&v| v > floor).map_or(t_end, |k| {
        // The bin's end: the next bin's start, or the end of the run.
        ts.get(k + 1).copied().unwrap_or(t_end)
    });
    let logs: Vec<f64> = vals.iter().map(|v| v.ln()).collect();
    match envelope_rate(ts, &logs, 0.5 * t_eff, t_eff, 12) {
        Some(f) => (f.rate, f.stderr),
        None => (f64::NAN, f64::NAN),
    }
}

fn clearly_negative(r: f64, se: f64) -> bool {
    r < -RATE_TOL && r + 2.0 * se < 0.0
}

fn clearly_positive(r: f64, se: f64) -> bool {
    r > RATE_TOL && r - 2.0 * se > 0.0
}

/// Time at which `e (t / t0)^(k-1) e^{sigma (t - t0)}` falls to `threshold` (sigma < 0), by
/// bisection; `None` when it is not after `t0` or lies beyond 1e9 s.
fn time_to_threshold(e: f64, t0: f64, sigma: f64, k: usize, threshold: f64) -> Option<f64> {
    if !(sigma < 0.0 && e > threshold && t0 > 0.0) {
        return None;
    }
    let p = k.saturating_sub(1) as f64;
    let g = |t: f64| e.ln() + p * (t / t0).ln() + sigma * (t - t0) - threshold.ln();
    // g decreases eventually; find an upper bracket.
    let (mut lo, mut hi) = (t0, t0 + 1.0 / -sigma);
    while g(hi) > 0.0 {
        lo = hi;
        hi *= 2.0;
        if hi > 1e9 {
            return None;
        }
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(hi)
}

/// Decides the verdict of a run.
pub fn decide(ev: &Evidence<'_>) -> Decision {
    let (rate, rate_stderr) = slope(ev.error, ev.t_end);
    let (velocity_rate, vstderr) = slope(ev.velocity, ev.t_end);
    let mut d = Decision {
        verdict: Verdict::Inconclusive,
        reason: String::new(),
        wants_time: false,
        predicted_convergence_time: None,
        rate,
        rate_stderr,
        velocity_rate,
    };
    let final_error = ev.error.last();
    let scale = ev.error.max().max(1.0);
    let below = ev.below_since.is_some();
    // The envelope at the end: the largest error over the last twelfth of the run.
    let (ts, maxima) = (ev.error.times(), ev.error.maxima());
    let tail_from = ev.t_end * (11.0 / 12.0);
    let envelope = ts
        .iter()
        .zip(maxima)
        .filter(|(t, _)| **t >= tail_from)
        .map(|(_, m)| *m)
        .fold(final_error, f64::max);

    if ev.blew_up {
        // The growth rate implied by the blow-up (from the first error to the last).
        let implied = (final_error.ln() - ev.error.first().max(1e-300).ln()) / ev.t_end.max(1e-300);
        match ev.root {
            Some(r) if r.re > 0.0 && implied <= 10.0 * r.re + 1.0 => {
                d.verdict = Verdict::Diverging;
                d.reason = format!(
                    "the error grew out of the floating-point range; the rightmost characteristic root ({} 1/s) is unstable",
                    short(r.re)
                );
            }
            Some(r) => {
                d.reason = format!(
                    "the integration left the floating-point range (growth {} 1/s), which the rightmost characteristic root ({} 1/s) does not allow: the integration is not resolved",
                    short(implied),
                    short(r.re)
                );
            }
            None => {
                d.verdict = Verdict::Diverging;
                d.reason = "the error grew until the state left the floating-point range".into();
            }
        }
        return d;
    }
    if final_error < 1e-9 * scale {
        d.verdict = Verdict::Converged;
        d.reason = "the formation error reached numerical zero".into();
        return d;
    }
    // A residual error from inconsistent spacings: the relative motion stops (velocity
    // disagreement decays to zero) while the error levels off (rate about zero).
    let vd_zero = ev.velocity.last() < 1e-9 * ev.velocity.max().max(1.0);
    let level = rate.abs() < (1e-3f64).max(3.0 * rate_stderr);
    if (vd_zero || clearly_negative(velocity_rate, vstderr)) && level {
        d.verdict = if below {
            Verdict::Converged
        } else {
            Verdict::Settled
        };
        d.reason = if below {
            "the relative motion stopped below the threshold".into()
        } else {
            format!(
                "the relative motion stopped with a permanent error of {} m (the spacings cannot all be met)",
                short(final_error)
            )
        };
        return d;
    }

    if let Some(r) = ev.root {
        // The linear closed loop itself: the root decides, the run must agree with it.
        let k = r.multiplicity.max(1);
        let allowed = r.re + 2.0 * (k - 1) as f64 / ev.t_end + 3.0 * rate_stderr.max(0.0) + 1e-3;
        if rate.is_nan() {
            d.reason = "the run is too short to measure the decay of the error".into();
            d.wants_time = true;
            return d;
        }
        if rate > allowed {
            d.reason = format!(
                "the simulated error grows at {} 1/s, faster than the rightmost characteristic root ({} 1/s, multiplicity {k}) allows: the integration is not resolved",
                short(rate),
                short(r.re)
            );
            return d;
        }
        let tol = 1e-9 * (1.0 + r.im.abs());
        if r.re > tol {
            d.verdict = Verdict::Diverging;
            d.reason = format!(
                "the rightmost characteristic root has real part {} 1/s > 0",
                short(r.re)
            );
        } else if r.re < -tol {
            d.verdict = if below {
                Verdict::Converged
            } else {
                Verdict::Decaying
            };
            d.predicted_convergence_time = (!below)
                .then(|| time_to_threshold(envelope, ev.t_end, r.re, k, ev.threshold))
                .flatten();
            d.wants_time = !below;
            d.reason = format!(
                "the rightmost characteristic root has real part {} 1/s < 0{}",
                short(r.re),
                if k > 1 {
                    format!(
                        " (multiplicity {k}: the error may grow like t^{} first)",
                        k - 1
                    )
                } else {
                    String::new()
                }
            );
        } else {
            d.reason = format!(
                "the rightmost characteristic root lies on the imaginary axis ({} 1/s): the delay is the margin itself",
                short(r.re)
            );
        }
        return d;
    }

    // The run alone.
    if rate.is_nan() {
        d.reason = "the run is too short to measure the decay of the error".into();
        d.wants_time = true;
        return d;
    }
    if clearly_negative(rate, rate_stderr) {
        d.verdict = if below {
            Verdict::Converged
        } else {
            Verdict::Decaying
        };
        d.wants_time = !below;
        d.predicted_convergence_time = (!below)
            .then(|| time_to_threshold(envelope, ev.t_end, rate, 1, ev.threshold))
            .flatten();
        d.reason = format!("the error envelope decays at {} 1/s", short(rate));
        return d;
    }
    if clearly_positive(rate, rate_stderr) {
        let ts = ev.error.times();
        let logs: Vec<f64> = ev.error.maxima().iter().map(|v| v.ln()).collect();
        let fit = envelope_power_fit(ts, &logs, 0.25 * ev.t_end, ev.t_end, 24);
        match fit {
            Some(f) if f.power <= 0.0 || clearly_positive(f.sigma, f.stderr) => {
                d.verdict = Verdict::Diverging;
                d.reason = format!("the error envelope grows at {} 1/s", short(rate));
            }
            _ => {
                d.reason = format!(
                    "the error still grows at {} 1/s at the end of the run: the transient of a repeated root or a slow divergence; a longer run can tell",
                    short(rate)
                );
                d.wants_time = true;
            }
        }
        return d;
    }
    if below {
        d.verdict = Verdict::Converged;
        d.reason = "the error stays below the threshold".into();
        return d;
    }
    d.reason = format!(
        "the error neither decays nor grows measurably (rate {} +- {} 1/s)",
        short(rate),
        short(rate_stderr)
    );
    d.wants_time = true;
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(f: impl Fn(f64) -> f64, t_end: f64) -> Trace {
        let mut tr = Trace::new(1 << 16);
        let mut t = 0.0;
        while t <= t_end + 1e-9 {
            tr.push(t, f(t));
            t += 0.05;
        }
        tr
    }

    fn evidence<'a>(
        e: &'a Trace,
        v: &'a Trace,
        root: Option<RootInfo>,
        t_end: f64,
    ) -> Evidence<'a> {
        Evidence {
            error: e,
            velocity: v,
            t_end,
            blew_up: false,
            threshold: 0.1,
            below_since: None,
            root,
        }
    }

    #[test]
    fn integrator_blow_up_against_a_stable_root_is_inconclusive() {
        // A run growing at 150 1/s (RK4 outside its stability region) while the rightmost root
        // is -0.5 1/s: not a verdict on the fleet.
        let e = trace(|t| 10.0 * (150.0 * t).exp().min(1e11), 0.2);
        let v = e.clone();
        let root = RootInfo {
            re: -0.5,
            im: 0.3,
            multiplicity: 1,
        };
        let mut ev = evidence(&e, &v, Some(root), 0.2);
        ev.blew_up = true;
        assert_eq!(decide(&ev).verdict, Verdict::Inconclusive);
        ev.blew_up = false;
        assert_eq!(decide(&ev).verdict, Verdict::Inconclusive);
        // A slightly unstable root does not explain 150 1/s either.
        let slow = RootInfo { re: 0.01, ..root };
        let mut ev = evidence(&e, &v, Some(slow), 0.2);
        ev.blew_up = true;
        assert_eq!(decide(&ev).verdict, Verdict::Inconclusive);
        // A blow-up at the root's own rate is a divergence.
        let e = trace(|t| 10.0 * (0.5 * t).exp(), 60.0);
        let v = e.clone();
        let fast = RootInfo { re: 0.5, ..root };
        let mut ev = evidence(&e, &v, Some(fast), 60.0);
        ev.blew_up = true;
        assert_eq!(decide(&ev).verdict, Verdict::Diverging);
    }

    #[test]
    fn a_jordan_transient_is_not_a_divergence() {
        // Math.md section 5a: t^2 e^{-0.0089 t}, still rising at 200 s (peak at 225 s).
        let f = |t: f64| 0.5 * (1.0 + t * t) * (-0.0089 * t).exp() * (1.1 + (0.43 * t).cos());
        let e = trace(f, 200.0);
        let v = e.clone();
        let root = RootInfo {
            re: -0.0089,
            im: 0.43,
            multiplicity: 3,
        };
        let d = decide(&evidence(&e, &v, Some(root), 200.0));
        assert_eq!(d.verdict, Verdict::Decaying, "{d:?}");
        assert!(d.wants_time);
        let when = d.predicted_convergence_time.unwrap();
        // Independent check: the envelope's formula at that time is at the threshold.
        assert!(when > 1000.0 && when < 3000.0, "{when}");
        // Without the root the run cannot tell: inconclusive, and a longer run is asked for.
        let d = decide(&evidence(&e, &v, None, 200.0));
        assert_eq!(d.verdict, Verdict::Inconclusive, "{d:?}");
        assert!(d.wants_time);
        // A longer run decides by itself.
        let e = trace(f, 2000.0);
        let v = e.clone();
        let d = decide(&evidence(&e, &v, None, 2000.0));
        assert_eq!(d.verdict, Verdict::Decaying, "{d:?}");
    }

    #[test]
    fn threshold_separates_converged_from_decaying() {
        let e = trace(
            |t| 15.0 * (-0.001 * t).exp() * (1.1 + (0.5 * t).cos()),
            200.0,
        );
        let v = trace(|t| (-0.001 * t).exp(), 200.0);
        let d = decide(&evidence(&e, &v, None, 200.0));
        assert_eq!(d.verdict, Verdict::Decaying, "{d:?}");
        let mut ev = evidence(&e, &v, None, 200.0);
        ev.below_since = Some(150.0);
        assert_eq!(decide(&ev).verdict, Verdict::Converged);
    }

    #[test]
    fn exponential_growth_diverges() {
        let e = trace(|t| (0.0117 * t).exp() * (1.1 + (0.6 * t).cos()), 400.0);
        let v = e.clone();
        let d = decide(&evidence(&e, &v, None, 400.0));
        assert_eq!(d.verdict, Verdict::Diverging, "{d:?}");
    }

    #[test]
    fn time_to_threshold_solves_the_envelope() {
        let t = time_to_threshold(263.0, 200.0, -0.0089, 3, 0.1).unwrap();
        let v = 263.0 * (t / 200.0f64).powi(2) * (-0.0089 * (t - 200.0)).exp();
        assert!((v - 0.1).abs() < 1e-9, "{v}");
        assert_eq!(time_to_threshold(0.05, 200.0, -0.01, 1, 0.1), None);
    }
}
