//! The delay profiles a simulation can run, as the user writes them (`--delay-profile SPEC`,
//! `scenario.delay_profile`, `scenario.link_delays[k].profile`): their syntax, validation and
//! range. Evaluating a profile on a link over time is [`super::profiles`]' job.
//!
//! The time-varying profiles are the delays that a constant-delay certificate (eq. 66, docs/math.md
//! section 4) does not cover (docs/math.md section 4b): they are here to see what such delays do.
//! Two of them stay in `[0, H]` by construction and exercise the two classes of time-varying
//! delay a certificate can cover: `sawtooth:H:PERIOD` (`tau(t) = H frac(t / PERIOD)`; with
//! `H = PERIOD` it is sampling with a zero-order hold, `tau(t) = t - t_k`, the standard example
//! of a delay with `tau' = 1`) and `switching:LO:HI:DWELL[:SEED]` (piecewise constant, redrawn
//! uniformly in `[LO, HI]` every `DWELL` seconds: arbitrary jumps).

use std::fmt;
use std::str::FromStr;

/// How the communication delay behaves in a simulation (`--delay-profile` syntax in brackets).
/// Random profiles draw from a seeded generator: the same seed gives the same run.
#[derive(Clone, Debug, PartialEq)]
pub enum DelayProfileSpec {
    /// `constant`: the `--delay` value on every link.
    Constant,
    /// `fixed:S`: the constant delay S on this link (for `link_delays`).
    Fixed(f64),
    /// `uniform:A:B:T`: one delay shared by all links, drawn uniformly in `[A, B]` and redrawn
    /// every `T` s (the paper's Case II: `uniform:0.7:1.2:1`).
    Uniform { low: f64, high: f64, period: f64 },
    /// `sine:MEAN:AMP:PERIOD`: `MEAN + AMP sin(2 pi t / PERIOD)` on every link.
    Sine { mean: f64, amp: f64, period: f64 },
    /// `per-link:A:B` (each link its own constant delay drawn in `[A, B]`) or `per-link:A:B:T`
    /// (each link its own delay, redrawn every `T` s independently).
    PerLink {
        low: f64,
        high: f64,
        period: Option<f64>,
    },
    /// `loss:P` or `loss:P:T`: packets sent every `T` s (default 0.1) arrive after the
    /// `--delay` value; each is lost with probability `P`, and the receiver holds the last
    /// packet that arrived.
    Loss { probability: f64, period: f64 },
    /// `sawtooth:H:PERIOD`: `tau(t) = H frac(t / PERIOD)` on every link, rising from 0 to `H`
    /// in each period and dropping back to 0 (with `H = PERIOD`: sampled data, `tau = t - t_k`).
    Sawtooth { height: f64, period: f64 },
    /// `switching:LO:HI:DWELL[:SEED]`: one delay shared by all links, piecewise constant,
    /// redrawn uniformly in `[LO, HI]` every `DWELL` s from its own seed (default: the run's
    /// `--seed`), so that a cross-check replays the same switching signal whatever else varies.
    Switching {
        low: f64,
        high: f64,
        dwell: f64,
        seed: Option<u64>,
    },
}

impl DelayProfileSpec {
    /// Smallest delay the profile can produce, given the nominal `--delay` value.
    pub fn min_delay(&self, nominal: f64) -> f64 {
        match *self {
            DelayProfileSpec::Constant | DelayProfileSpec::Loss { .. } => nominal,
            DelayProfileSpec::Fixed(s) => s,
            DelayProfileSpec::Uniform { low, .. } | DelayProfileSpec::PerLink { low, .. } => low,
            DelayProfileSpec::Sine { mean, amp, .. } => (mean - amp.abs()).max(0.0),
            DelayProfileSpec::Sawtooth { .. } => 0.0,
            DelayProfileSpec::Switching { low, .. } => low,
        }
    }

    /// Largest delay the profile can produce (for loss the transport delay; the hold comes on top, see `LinkProfile::max_lookback`).
    pub fn max_delay(&self, nominal: f64) -> f64 {
        match *self {
            DelayProfileSpec::Constant | DelayProfileSpec::Loss { .. } => nominal,
            DelayProfileSpec::Fixed(s) => s,
            DelayProfileSpec::Uniform { high, .. } | DelayProfileSpec::PerLink { high, .. } => high,
            DelayProfileSpec::Sine { mean, amp, .. } => mean + amp.abs(),
            DelayProfileSpec::Sawtooth { height, .. } => height,
            DelayProfileSpec::Switching { high, .. } => high,
        }
    }

    /// Mean delay of the profile (reported as the run's `delay`).
    pub fn mean_delay(&self, nominal: f64) -> f64 {
        match *self {
            DelayProfileSpec::Uniform { low, high, .. }
            | DelayProfileSpec::PerLink { low, high, .. }
            | DelayProfileSpec::Switching { low, high, .. } => 0.5 * (low + high),
            DelayProfileSpec::Sine { mean, .. } => mean,
            DelayProfileSpec::Sawtooth { height, .. } => 0.5 * height,
            _ => self.min_delay(nominal),
        }
    }

    /// Checks the ranges (what the `--delay-profile` parser checks), for a profile built in
    /// code: `Err` says what is wrong.
    pub fn check(&self) -> Result<(), String> {
        if [self.min_delay(0.0), self.max_delay(0.0)]
            .iter()
            .any(|v| !v.is_finite())
        {
            return Err("numbers must be finite".into());
        }
        match self {
            DelayProfileSpec::Fixed(d) if *d < 0.0 => return Err("the delay must be >= 0".into()),
            DelayProfileSpec::Uniform { low, high, period }
            | DelayProfileSpec::PerLink {
                low,
                high,
                period: Some(period),
            } if !(0.0 <= *low && low <= high && *period > 0.0) => {
                return Err("need 0 <= A <= B and T > 0".into())
            }
            DelayProfileSpec::PerLink {
                low,
                high,
                period: None,
            } if !(0.0 <= *low && low <= high) => return Err("need 0 <= A <= B".into()),
            DelayProfileSpec::Sine { mean, amp, period }
                if !(*period > 0.0 && mean - amp.abs() >= 0.0) =>
            {
                return Err("need PERIOD > 0 and MEAN >= |AMP| (a delay cannot be negative)".into())
            }
            DelayProfileSpec::Loss {
                probability,
                period,
            } if !((0.0..1.0).contains(probability) && *period > 0.0) => {
                return Err("need 0 <= P < 1 and T > 0".into())
            }
            DelayProfileSpec::Sawtooth { height, period } if !(*height >= 0.0 && *period > 0.0) => {
                return Err("need H >= 0 and PERIOD > 0".into())
            }
            DelayProfileSpec::Switching {
                low, high, dwell, ..
            } if !(0.0 <= *low && low <= high && *dwell > 0.0) => {
                return Err("need 0 <= LO <= HI and DWELL > 0".into())
            }
            _ => {}
        }
        Ok(())
    }

    /// Whether the profile reads the `--delay` value.
    pub fn uses_nominal(&self) -> bool {
        matches!(
            self,
            DelayProfileSpec::Constant | DelayProfileSpec::Loss { .. }
        )
    }
}

impl fmt::Display for DelayProfileSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DelayProfileSpec::Constant => write!(f, "constant"),
            DelayProfileSpec::Fixed(s) => write!(f, "fixed:{s}"),
            DelayProfileSpec::Uniform { low, high, period } => {
                write!(f, "uniform:{low}:{high}:{period}")
            }
            DelayProfileSpec::Sine { mean, amp, period } => write!(f, "sine:{mean}:{amp}:{period}"),
            DelayProfileSpec::PerLink {
                low,
                high,
                period: None,
            } => write!(f, "per-link:{low}:{high}"),
            DelayProfileSpec::PerLink {
                low,
                high,
                period: Some(p),
            } => write!(f, "per-link:{low}:{high}:{p}"),
            DelayProfileSpec::Loss {
                probability,
                period,
            } => write!(f, "loss:{probability}:{period}"),
            DelayProfileSpec::Sawtooth { height, period } => {
                write!(f, "sawtooth:{height}:{period}")
            }
            DelayProfileSpec::Switching {
                low,
                high,
                dwell,
                seed: None,
            } => write!(f, "switching:{low}:{high}:{dwell}"),
            DelayProfileSpec::Switching {
                low,
                high,
                dwell,
                seed: Some(k),
            } => write!(f, "switching:{low}:{high}:{dwell}:{k}"),
        }
    }
}

/// Syntax help shown in profile errors.
pub const PROFILE_SYNTAX: &str = "constant | fixed:S | uniform:A:B:T | sine:MEAN:AMP:PERIOD | \
per-link:A:B[:T] | loss:P[:T] | sawtooth:H:PERIOD | switching:LO:HI:DWELL[:SEED]  (seconds; P a \
probability in [0, 1); SEED an integer)";

impl FromStr for DelayProfileSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.trim().split(':').collect();
        // The optional fourth field of `switching` is an integer seed, not seconds.
        let (parts, seed) = match parts.as_slice() {
            ["switching", _, _, _, k] => match k.trim().parse::<u64>() {
                Ok(k) => (&parts[..4], Some(k)),
                Err(_) => {
                    return Err(format!(
                        "delay profile `{s}`: the seed `{k}` is not a whole number >= 0; syntax: {PROFILE_SYNTAX}"
                    ))
                }
            },
            _ => (&parts[..], None),
        };
        let nums: Result<Vec<f64>, String> = parts[1..]
            .iter()
            .map(|p| {
                p.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("`{p}` in `{s}` is not a number"))
            })
            .collect();
        let nums = nums?;
        let bad = |why: &str| {
            Err(format!(
                "delay profile `{s}`: {why}; syntax: {PROFILE_SYNTAX}"
            ))
        };
        if nums.iter().any(|v| !v.is_finite()) {
            return bad("numbers must be finite");
        }
        let spec = match (parts[0], nums.as_slice()) {
            ("constant", []) => DelayProfileSpec::Constant,
            ("fixed", [d]) => DelayProfileSpec::Fixed(*d),
            ("uniform", [a, b, t]) => DelayProfileSpec::Uniform {
                low: *a,
                high: *b,
                period: *t,
            },
            ("sine", [m, a, p]) => DelayProfileSpec::Sine {
                mean: *m,
                amp: *a,
                period: *p,
            },
            ("per-link", [a, b]) => DelayProfileSpec::PerLink {
                low: *a,
                high: *b,
                period: None,
            },
            ("per-link", [a, b, t]) => DelayProfileSpec::PerLink {
                low: *a,
                high: *b,
                period: Some(*t),
            },
            ("loss", [p]) => DelayProfileSpec::Loss {
                probability: *p,
                period: 0.1,
            },
            ("loss", [p, t]) => DelayProfileSpec::Loss {
                probability: *p,
                period: *t,
            },
            ("sawtooth", [h, p]) => DelayProfileSpec::Sawtooth {
                height: *h,
                period: *p,
            },
            ("switching", [a, b, d]) => DelayProfileSpec::Switching {
                low: *a,
                high: *b,
                dwell: *d,
                seed,
            },
            (
                "constant" | "fixed" | "uniform" | "sine" | "per-link" | "loss" | "sawtooth"
                | "switching",
                _,
            ) => return bad("wrong number of numbers"),
            _ => return bad("unknown kind"),
        };
        spec.check()
            .map_err(|why| format!("delay profile `{s}`: {why}; syntax: {PROFILE_SYNTAX}"))?;
        Ok(spec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_syntax_round_trips() {
        for s in [
            "constant",
            "fixed:0.5",
            "uniform:0.7:1.2:1",
            "sine:1:0.2:10",
            "per-link:0.5:1",
            "per-link:0.5:1:2",
            "loss:0.3:0.1",
            "sawtooth:0.5:0.5",
            "switching:0:1.2:0.3",
            "switching:0:1.2:0.3:42",
        ] {
            let p: DelayProfileSpec = s.parse().unwrap();
            assert_eq!(p.to_string().parse::<DelayProfileSpec>().unwrap(), p);
        }
        assert!("sine:0.1:0.5:10".parse::<DelayProfileSpec>().is_err());
        assert!("loss:1.0".parse::<DelayProfileSpec>().is_err());
        assert!("warp:1".parse::<DelayProfileSpec>().is_err());
        assert!("sawtooth:-1:1".parse::<DelayProfileSpec>().is_err());
        assert!("sawtooth:1:0".parse::<DelayProfileSpec>().is_err());
        assert!("switching:1:0.5:1".parse::<DelayProfileSpec>().is_err());
        assert!("switching:0:1:1:-3".parse::<DelayProfileSpec>().is_err());
        assert!("switching:0:1:1:2.5".parse::<DelayProfileSpec>().is_err());
    }
}
