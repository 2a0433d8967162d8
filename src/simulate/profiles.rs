//! Delay profiles in a simulation: for each link (ship i receives from ship j) the time stamp of
//! the data ship i uses at time t. A constant delay gives `t - tau`; time-varying delays give
//! `t - tau_ij(t)`; packet loss holds the last packet that arrived.
//!
//! Random profiles are *stateless*: the delay of link `l` on resampling interval `k` is a hash of
//! `(seed, l, k)` ([`unit()`], SplitMix64 finaliser; Steele, Lea & Flood, OOPSLA 2014), so a run is
//! reproducible whatever steps the integrator takes, and the same seed gives the same run.
//!
//! Each profile also says where the integrator must land ([`Grid`]) and how far back it reads,
//! so that the history can be pruned and the step count known before a run starts.

use super::dde::Limit;
use crate::model::scenario::delay_profile::DelayProfileSpec;

/// SplitMix64 output function applied to one 64-bit word.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in `[0, 1)` determined by `(seed, stream, index)`.
pub fn unit(seed: u64, stream: u64, index: u64) -> f64 {
    let h = splitmix64(
        splitmix64(splitmix64(seed) ^ stream.wrapping_mul(0xD6E8_FEB8_6659_FD93)) ^ index,
    );
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Packets a receiver looks back for under `loss`: after this many consecutive losses it uses
/// the oldest of them (probability `P^HOLD`; the history is pruned beyond, see
/// [`LinkProfile::max_lookback`]).
pub const LOSS_HOLD: u64 = 200;

/// A regular grid of times `offset + k period`, `k = first, first + 1, ..` (up to `last`):
/// where the data a link delivers jumps or loses smoothness. The integrator lands on them (see
/// `dde`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Time of `k = 0`, s.
    pub offset: f64,
    /// Spacing, s (> 0).
    pub period: f64,
    /// First index.
    pub first: u64,
    /// Last index (`None`: unbounded).
    pub last: Option<u64>,
}

impl Grid {
    /// The first grid time strictly after `t`, if any (none when the grid cannot advance past
    /// `t` in floating point, e.g. a period far below the resolution of `t`).
    pub fn next_after(&self, t: f64) -> Option<f64> {
        let first = self.first as f64;
        let mut k = (((t - self.offset) / self.period).floor() + 1.0).max(first);
        let mut b = self.offset + k * self.period;
        for _ in 0..4 {
            if b > t {
                break;
            }
            k += 1.0;
            b = self.offset + k * self.period;
        }
        let beyond = matches!(self.last, Some(last) if k > last as f64);
        (b > t && b.is_finite() && !beyond).then_some(b)
    }

    /// How many grid times lie in `(0, t_end]` (as a float: it may be astronomically large).
    pub fn count_until(&self, t_end: f64) -> f64 {
        let hi = ((t_end - self.offset) / self.period).floor();
        let hi = match self.last {
            Some(last) => hi.min(last as f64),
            None => hi,
        };
        let lo = (self.first as f64).max((-self.offset / self.period).floor() + 1.0);
        (hi - lo + 1.0).max(0.0)
    }
}

/// The index k of the interval `[offset + k period, offset + (k + 1) period)` holding `t`, or
/// with [`Limit::Left`] the one holding `t-` (the same multiplication as [`Grid`], so a breakpoint the
/// integrator landed on is on the boundary exactly). Negative times give 0.
fn interval(t: f64, offset: f64, period: f64, limit: Limit) -> u64 {
    let at = |k: f64| offset + k * period;
    let mut k = ((t - offset) / period).floor().max(0.0);
    let inside = |k: f64| match limit {
        Limit::Left => at(k) < t,
        Limit::At => at(k) <= t,
    };
    while k > 0.0 && !inside(k) {
        k -= 1.0;
    }
    while inside(k + 1.0) {
        k += 1.0;
    }
    k as u64
}

/// The delay behaviour of one link, ready to evaluate.
#[derive(Clone, Debug)]
pub struct LinkProfile {
    spec: DelayProfileSpec,
    nominal: f64,
    seed: u64,
    /// Random stream of this link (links sharing one random delay use the same stream).
    stream: u64,
    /// For `per-link:A:B`: the link's constant delay.
    fixed: f64,
}

impl LinkProfile {
    /// Builds the profile of link number `link` (0-based, used only to pick the random stream).
    pub fn new(spec: &DelayProfileSpec, nominal: f64, seed: u64, link: usize) -> Self {
        let stream = match spec {
            // One shared random delay for the whole fleet.
            DelayProfileSpec::Uniform { .. } => u64::MAX,
            DelayProfileSpec::Switching { .. } => u64::MAX - 1,
            _ => link as u64,
        };
        let seed = match *spec {
            DelayProfileSpec::Switching { seed: Some(k), .. } => k,
            _ => seed,
        };
        let fixed = match *spec {
            DelayProfileSpec::PerLink {
                low,
                high,
                period: None,
            } => low + (high - low) * unit(seed, stream, 0),
            DelayProfileSpec::Fixed(s) => s,
            _ => nominal,
        };
        LinkProfile {
            spec: spec.clone(),
            nominal,
            seed,
            stream,
            fixed,
        }
    }

    /// The profile this link follows.
    pub fn spec(&self) -> &DelayProfileSpec {
        &self.spec
    }

    /// The delay when it is one constant for the whole run (`constant`, `fixed`, `per-link:A:B`),
    /// else `None`.
    pub fn constant_delay(&self) -> Option<f64> {
        match self.spec {
            DelayProfileSpec::Constant
            | DelayProfileSpec::Fixed(_)
            | DelayProfileSpec::PerLink { period: None, .. } => Some(self.fixed),
            _ => None,
        }
    }

    /// Smallest delay this link can have, s.
    pub fn min_delay(&self) -> f64 {
        match self.spec {
            DelayProfileSpec::PerLink { period: None, .. } | DelayProfileSpec::Fixed(_) => {
                self.fixed
            }
            ref spec => spec.min_delay(self.nominal),
        }
    }

    /// How far back in time this link can reach, s (the largest delay; for packet loss plus a
    /// hold of [`LOSS_HOLD`] packet periods).
    pub fn max_lookback(&self) -> f64 {
        match self.spec {
            DelayProfileSpec::Loss { period, .. } => self.nominal + (LOSS_HOLD + 1) as f64 * period,
            DelayProfileSpec::PerLink { period: None, .. } | DelayProfileSpec::Fixed(_) => {
                self.fixed
            }
            ref spec => spec.max_delay(self.nominal),
        }
    }

    /// The delay `tau_ij(t)` at time `t` (for loss: the transport delay, without the hold).
    pub fn delay(&self, t: f64) -> f64 {
        self.delay_side(t, Limit::At)
    }

    /// The delay at `t`, or with [`Limit::Left`] just before `t` (where a piecewise profile jumps).
    pub fn delay_side(&self, t: f64, limit: Limit) -> f64 {
        match self.spec {
            DelayProfileSpec::Constant | DelayProfileSpec::Loss { .. } => self.nominal,
            DelayProfileSpec::Fixed(_) | DelayProfileSpec::PerLink { period: None, .. } => {
                self.fixed
            }
            DelayProfileSpec::Uniform { low, high, period }
            | DelayProfileSpec::PerLink {
                low,
                high,
                period: Some(period),
            }
            | DelayProfileSpec::Switching {
                low,
                high,
                dwell: period,
                ..
            } => {
                let k = interval(t, 0.0, period, limit);
                low + (high - low) * unit(self.seed, self.stream, k)
            }
            DelayProfileSpec::Sine { mean, amp, period } => {
                mean + amp * (2.0 * std::f64::consts::PI * t / period).sin()
            }
            DelayProfileSpec::Sawtooth { height, period } => {
                if t <= 0.0 {
                    return 0.0;
                }
                let k = interval(t, 0.0, period, limit) as f64;
                height * ((t - k * period) / period).clamp(0.0, 1.0)
            }
        }
    }

    /// The time stamp of the data the receiver uses at time `t`.
    pub fn source_time(&self, t: f64) -> f64 {
        self.source_time_side(t, Limit::At)
    }

    /// The time stamp of the data used at `t`, or with [`Limit::Left`] just before `t` (where it jumps).
    pub fn source_time_side(&self, t: f64, limit: Limit) -> f64 {
        match self.spec {
            DelayProfileSpec::Loss {
                probability,
                period,
            } => {
                // Packet k is sent at k T and arrives at k T + tau; lost with probability P.
                if t - self.nominal < 0.0 || (limit == Limit::Left && t - self.nominal <= 0.0) {
                    // Nothing sent yet after the start: the pre-start history (sampled at k T < 0
                    // is not modelled; use the delayed value).
                    return t - self.nominal;
                }
                let mut k = interval(t, self.nominal, period, limit);
                for _ in 0..LOSS_HOLD {
                    if unit(self.seed, self.stream, k) >= probability {
                        return k as f64 * period;
                    }
                    if k == 0 {
                        // Every packet since the start was lost: the pre-start history.
                        return -self.nominal;
                    }
                    k -= 1;
                }
                k as f64 * period
            }
            _ => t - self.delay_side(t, limit),
        }
    }

    /// The times in `(0, inf)` where the data this link delivers jumps or loses smoothness:
    /// `k tau` (k = 1..5) for a constant delay (the jump of the derivative at `t = 0`,
    /// smoothed by one order per delay interval), the redraw times of random delays, the
    /// packet arrivals of `loss`, the drops of `sawtooth`. `None`: nothing to land on.
    pub fn grid(&self) -> Option<Grid> {
        let multiples = |tau: f64| {
            (tau > 0.0).then_some(Grid {
                offset: 0.0,
                period: tau,
                first: 1,
                last: Some(5),
            })
        };
        let every = |period: f64| Grid {
            offset: 0.0,
            period,
            first: 1,
            last: None,
        };
        match self.spec {
            DelayProfileSpec::Constant
            | DelayProfileSpec::Fixed(_)
            | DelayProfileSpec::PerLink { period: None, .. } => multiples(self.fixed),
            DelayProfileSpec::Uniform { period, .. }
            | DelayProfileSpec::PerLink {
                period: Some(period),
                ..
            }
            | DelayProfileSpec::Switching { dwell: period, .. }
            | DelayProfileSpec::Sawtooth { period, .. } => Some(every(period)),
            DelayProfileSpec::Sine { mean, .. } => multiples(mean),
            DelayProfileSpec::Loss { period, .. } => Some(Grid {
                offset: self.nominal,
                period,
                first: 0,
                last: None,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::dde::{DdeSystem, Flow, History, InitialHistory, Integrator};
    use super::*;

    #[test]
    fn unit_is_uniform_and_deterministic() {
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|k| unit(7, 3, k)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        // Uniform on [0, 1): mean 1/2 (std error 0.0009), variance 1/12.
        assert!((mean - 0.5).abs() < 0.004, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "var {var}");
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
        assert_eq!(unit(7, 3, 5), unit(7, 3, 5));
        assert_ne!(unit(7, 3, 5), unit(8, 3, 5));
    }

    #[test]
    fn uniform_profile_stays_in_range_and_is_piecewise_constant() {
        let spec: DelayProfileSpec = "uniform:0.7:1.2:1".parse().unwrap();
        let a = LinkProfile::new(&spec, 0.0, 42, 0);
        let b = LinkProfile::new(&spec, 0.0, 42, 5);
        for k in 0..500 {
            let t = k as f64 * 0.37;
            let d = a.delay(t);
            assert!((0.7..=1.2).contains(&d));
            // One delay shared by all links; constant within [floor(t), floor(t) + 1).
            assert_eq!(d, b.delay(t));
            assert_eq!(d, a.delay(t.floor() + 0.999));
        }
    }

    #[test]
    fn loss_holds_the_last_packet() {
        let spec: DelayProfileSpec = "loss:0.5:0.1".parse().unwrap();
        let p = LinkProfile::new(&spec, 0.3, 9, 2);
        let mut held = 0;
        for k in 0..2000 {
            let t = 1.0 + k as f64 * 0.013;
            let s = p.source_time(t);
            // Never newer than the delay allows, always a packet time on the grid.
            assert!(s <= t - 0.3 + 1e-12);
            assert!(((s / 0.1) - (s / 0.1).round()).abs() < 1e-9);
            if s < t - 0.3 - 0.1 {
                held += 1;
            }
        }
        // With P = 0.5 about half of the time the newest packet was lost.
        assert!((600..1400).contains(&held), "held {held}");
    }

    #[test]
    fn sawtooth_and_switching_stay_in_range_on_both_sides_of_their_jumps() {
        let saw: DelayProfileSpec = "sawtooth:0.8:0.5".parse().unwrap();
        let sw: DelayProfileSpec = "switching:0.1:1.2:0.3:9".parse().unwrap();
        let (a, b) = (
            LinkProfile::new(&saw, 0.0, 1, 0),
            LinkProfile::new(&sw, 0.0, 1, 3),
        );
        let c = LinkProfile::new(&sw, 0.0, 2, 5);
        for k in 0..4000 {
            let t = k as f64 * 0.0123;
            for limit in [Limit::At, Limit::Left] {
                let d = a.delay_side(t, limit);
                assert!((0.0..=0.8).contains(&d), "sawtooth at {t}: {d}");
                let d = b.delay_side(t, limit);
                assert!((0.1..=1.2).contains(&d), "switching at {t}: {d}");
            }
            // Its own seed: the run's seed does not matter; one delay for every link.
            assert_eq!(b.delay(t), c.delay(t));
        }
        // At a drop: H just before, 0 just after.
        let g = a.grid().unwrap();
        let t = g.next_after(10.0).unwrap();
        assert!(
            (a.delay_side(t, Limit::Left) - 0.8).abs() < 1e-12 && a.delay_side(t, Limit::At) == 0.0
        );
        // Piecewise constant between redraws, redrawn at the grid times.
        let g = b.grid().unwrap();
        let t = g.next_after(5.0).unwrap();
        assert_eq!(b.delay_side(t, Limit::Left), b.delay(t - 0.1));
        assert_eq!(b.delay_side(t, Limit::At), b.delay(t + 0.1));
    }

    /// `x' = -a x(t - tau(t))` for one link's profile, with `x = 1` before 0.
    struct Scalar {
        a: f64,
        p: LinkProfile,
    }

    impl Scalar {
        fn eval(&self, t: f64, limit: Limit, x: &[f64], hist: &History, dx: &mut [f64]) {
            let s = self.p.source_time_side(t, limit);
            let v = if s >= t - 1e-12 {
                x[0]
            } else {
                hist.value(s, 0)
            };
            dx[0] = -self.a * v;
        }
    }

    impl DdeSystem for Scalar {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, x: &[f64], hist: &History, dx: &mut [f64]) {
            self.eval(t, Limit::At, x, hist, dx)
        }
        fn rhs_left(&mut self, t: f64, x: &[f64], hist: &History, dx: &mut [f64]) {
            self.eval(t, Limit::Left, x, hist, dx)
        }
    }

    /// Integrates the scalar test to `t_end`; returns the solution at the sample times `at`
    /// and the largest |x| on `[t_end / 2, t_end]`.
    fn scalar_run(a: f64, spec: &str, h: f64, t_end: f64, at: &[f64]) -> (Vec<f64>, f64) {
        let spec: DelayProfileSpec = spec.parse().unwrap();
        let mut sys = Scalar {
            a,
            p: LinkProfile::new(&spec, 0.0, 1, 0),
        };
        let grid = sys.p.grid();
        let mut hist = History::new(InitialHistory::constant(vec![1.0]));
        let mut run = Integrator::new(&mut sys, &mut hist);
        let (mut values, mut late_max) = (Vec::new(), 0.0f64);
        let mut next = |t: f64| grid.and_then(|g| g.next_after(t));
        let mut observe = |_: &Scalar, t: f64, x: &[f64], _: &mut History| {
            if t >= t_end / 2.0 {
                late_max = late_max.max(x[0].abs());
            }
            Flow::Continue
        };
        let mut goals: Vec<f64> = at.to_vec();
        goals.push(t_end);
        for g in goals {
            run.advance(&mut sys, &mut hist, g, h, &mut next, &mut observe);
            values.push(run.state()[0]);
        }
        values.pop();
        (values, late_max)
    }

    #[test]
    fn sampled_feedback_matches_its_exact_map() {
        // sawtooth:P:P is sampling: x' = -a x(t_k) on [t_k, t_k + P), so x(kP) = (1 - aP)^k
        // exactly; the solution is linear on each period, which RK4 reproduces to rounding.
        // (It caught the integrator stepping over a breakpoint a rounding error away.)
        let (a, p) = (1.0, 1.2);
        let at: Vec<f64> = (1..=20).map(|k| k as f64 * p).collect();
        let (x, _) = scalar_run(a, "sawtooth:1.2:1.2", p / 7.0, 25.0, &at);
        for (k, v) in x.iter().enumerate() {
            let exact = (1.0 - a * p).powi(k as i32 + 1);
            assert!((v - exact).abs() < 1e-12, "k = {}: {v} vs {exact}", k + 1);
        }
    }

    #[test]
    fn time_varying_delays_below_the_three_halves_bound_converge() {
        // Myshkis / Yorke 3/2 theorem (Yorke, J. Differential Equations 7, 1970):
        // x' = -a x(t - tau(t)) with 0 <= tau(t) <= H is asymptotically stable when a H < 3/2,
        // whatever tau(t) does. Here a H = 1.2 and 1.4.
        for (a, spec) in [
            (1.0, "sawtooth:1.2:1.2"),
            (1.0, "sawtooth:1.4:1.0"),
            (1.0, "switching:0:1.2:0.3"),
            (1.4, "switching:0.5:1:0.05:3"),
            (1.0, "switching:0:1.4:2:7"),
        ] {
            let (_, late) = scalar_run(a, spec, 0.01, 200.0, &[]);
            assert!(late < 1e-4, "{spec}: |x| up to {late} on [100, 200]");
        }
    }
}
