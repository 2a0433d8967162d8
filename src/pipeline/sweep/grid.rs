//! The grid of a sweep: its axes (`--eta1 A:B:N`, `log:`, one value), the cells they span
//! and their gains, and the shards (`--shard K/N`) that split it over machines.

use crate::pipeline::PipelineError;
use crate::report::sweep::{Axis, GridInfo, Spacing};

/// Grids larger than this need `force` (`--force`).
pub const MAX_CELLS_UNFORCED: u64 = 1_000_000;

/// No grid may be larger than this, forced or not: its cells would not fit in memory.
pub const MAX_CELLS: u64 = 100_000_000;

/// Which gain an axis sweeps: names the flag in messages and sets the admissible values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gain {
    /// `--eta1` (> 0).
    Eta1,
    /// `--eta2` (> 0).
    Eta2,
    /// `--pinning` (>= 0).
    Pinning,
}

impl Gain {
    /// The flag (`--eta1`).
    pub fn flag(self) -> &'static str {
        match self {
            Gain::Eta1 => "--eta1",
            Gain::Eta2 => "--eta2",
            Gain::Pinning => "--pinning",
        }
    }
}

const AXIS_FORMS: &str =
    "expected A:B:N (N values from A to B), log:A:B:N (log spacing) or one value X";

impl Axis {
    /// One value.
    pub fn single(x: f64) -> Axis {
        Axis {
            from: x,
            to: x,
            count: 1,
            spacing: Spacing::Linear,
        }
    }

    /// Parses `A:B:N`, `log:A:B:N` or `X` for `gain`, and validates it ([`Axis::validate`]).
    pub fn parse(gain: Gain, text: &str) -> Result<Axis, PipelineError> {
        let flag = gain.flag();
        let bad = |why: String| PipelineError::request(format!("{flag} {text}"), why);
        let t = text.trim();
        let (spacing, body) = match t.strip_prefix("log:") {
            Some(rest) => (Spacing::Log, rest),
            None => (Spacing::Linear, t),
        };
        let parts: Vec<&str> = body.split(':').collect();
        let number = |s: &str, what: &str| -> Result<f64, PipelineError> {
            s.trim()
                .parse::<f64>()
                .map_err(|_| bad(format!("{what} `{s}` is not a number; {AXIS_FORMS}")))
        };
        let axis = match parts.as_slice() {
            [x] if spacing == Spacing::Linear && !x.trim().is_empty() => {
                Axis::single(number(x, "the value")?)
            }
            [a, b, n] => {
                let count = n.trim().parse::<usize>().map_err(|_| {
                    bad(format!(
                        "the count N = `{n}` is not a whole number; {AXIS_FORMS}"
                    ))
                })?;
                Axis {
                    from: number(a, "the start A")?,
                    to: number(b, "the end B")?,
                    count,
                    spacing,
                }
            }
            _ => return Err(bad(AXIS_FORMS.to_string())),
        };
        axis.validate(gain)
            .map_err(|why| PipelineError::request(format!("{flag} {text}"), why))?;
        Ok(axis)
    }

    /// Checks the axis for `gain`: finite values in the gain's range, N >= 1, a range that is
    /// neither reversed nor empty, positive ends for log spacing. The message says the fix.
    pub fn validate(&self, gain: Gain) -> Result<(), String> {
        let (a, b, n) = (self.from, self.to, self.count);
        if !(a.is_finite() && b.is_finite()) {
            return Err(format!("the ends must be finite numbers, got {a} and {b}"));
        }
        if n == 0 {
            return Err("N = 0 gives no value; give N >= 1 (N = 1: one value)".into());
        }
        if n == 1 && a != b {
            return Err(format!(
                "N = 1 gives one value but the range {a}..{b} has two ends; give the value alone \
                 (e.g. {a}) or N >= 2"
            ));
        }
        if n > 1 && b < a {
            return Err(format!(
                "the range is reversed ({a} > {b}); write it from the smaller to the larger value, \
                 {b}:{a}:{n}"
            ));
        }
        if n > 1 && b == a {
            return Err(format!(
                "the range {a}:{b} is empty (both ends equal) but asks for N = {n} values; widen \
                 it or give the value alone"
            ));
        }
        match gain {
            Gain::Eta1 | Gain::Eta2 if a <= 0.0 => Err(format!(
                "gains must be > 0 (eq. 47 needs a positive coupling gain), but the range starts at {a}"
            )),
            Gain::Pinning if a < 0.0 => Err(format!(
                "pinning gains must be >= 0, but the range starts at {a}"
            )),
            _ if self.spacing == Spacing::Log && a <= 0.0 => Err(format!(
                "log spacing needs a positive start, got {a}; start above 0 or use linear spacing"
            )),
            _ => Ok(()),
        }
    }

    /// The value at fractional position `t` in `[0, count - 1]` (integer `t`: the t-th value;
    /// the ends are exact).
    pub fn value(&self, t: f64) -> f64 {
        if self.count <= 1 || t <= 0.0 {
            return self.from;
        }
        let last = (self.count - 1) as f64;
        if t >= last {
            return self.to;
        }
        let u = t / last;
        match self.spacing {
            Spacing::Linear => self.from + (self.to - self.from) * u,
            Spacing::Log => (self.from.ln() + (self.to.ln() - self.from.ln()) * u).exp(),
        }
    }

    /// Every value, in order.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i as f64)).collect()
    }

    /// `A:B:N` (or `log:A:B:N`, or `X`) as the user would type it.
    pub fn spec(&self) -> String {
        match (self.count, self.spacing) {
            (1, _) => format!("{}", self.from),
            (_, Spacing::Linear) => format!("{}:{}:{}", self.from, self.to, self.count),
            (_, Spacing::Log) => format!("log:{}:{}:{}", self.from, self.to, self.count),
        }
    }
}

/// The grid of gains.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// `--eta1` (the file's value when not swept).
    pub eta1: Axis,
    /// `--eta2` (the file's value when not swept).
    pub eta2: Axis,
    /// `--pinning`: a uniform pinning gain for every ship; `None` keeps the file's pinning.
    pub pinning: Option<Axis>,
}

/// The gains of one cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellGains {
    /// Position-coupling gain.
    pub eta1: f64,
    /// Velocity-coupling gain.
    pub eta2: f64,
    /// Uniform pinning, when swept.
    pub pinning: Option<f64>,
}

impl Grid {
    /// Number of cells, or `None` when the product overflows.
    pub fn cells(&self) -> Option<u64> {
        let p = self.pinning.as_ref().map_or(1, |a| a.count as u64);
        (self.eta1.count as u64)
            .checked_mul(self.eta2.count as u64)?
            .checked_mul(p)
    }

    /// The positions `(i1, i2, ip)` of cell `index` (eta1 fastest).
    pub fn position(&self, index: u64) -> [usize; 3] {
        let n1 = self.eta1.count.max(1) as u64;
        let n2 = self.eta2.count.max(1) as u64;
        [
            (index % n1) as usize,
            ((index / n1) % n2) as usize,
            (index / (n1 * n2)) as usize,
        ]
    }

    /// The gains at fractional positions `t = [t1, t2, tp]`.
    pub fn gains_at(&self, t: [f64; 3]) -> CellGains {
        CellGains {
            eta1: self.eta1.value(t[0]),
            eta2: self.eta2.value(t[1]),
            pinning: self.pinning.as_ref().map(|a| a.value(t[2])),
        }
    }

    /// The gains of cell `index`.
    pub fn gains(&self, index: u64) -> CellGains {
        let [i, j, k] = self.position(index);
        self.gains_at([i as f64, j as f64, k as f64])
    }

    /// The index of the cell at integer positions.
    pub fn index(&self, pos: [usize; 3]) -> u64 {
        let n1 = self.eta1.count as u64;
        let n2 = self.eta2.count as u64;
        pos[0] as u64 + n1 * (pos[1] as u64 + n2 * pos[2] as u64)
    }

    pub(super) fn counts(&self) -> [usize; 3] {
        [
            self.eta1.count,
            self.eta2.count,
            self.pinning.as_ref().map_or(1, |a| a.count),
        ]
    }
}

/// `--shard K/N`: the cells whose index is `K` modulo `N` (K is 0-based, as Kubernetes'
/// `JOB_COMPLETION_INDEX` and a Slurm array `--array=0-(N-1)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard number.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `K/N` with `0 <= K < N`.
    pub fn parse(text: &str) -> Result<Shard, PipelineError> {
        let what = format!("--shard {text}");
        let (k, n) = text.split_once('/').ok_or_else(|| {
            PipelineError::request(
                &what,
                "expected K/N (shard K of N, K counted from 0), e.g. 0/4",
            )
        })?;
        let parse = |s: &str, name: &str| {
            s.trim().parse::<usize>().map_err(|_| {
                PipelineError::request(
                    &what,
                    format!("{name} `{s}` is not a whole number; expected K/N, e.g. 0/4"),
                )
            })
        };
        let (index, count) = (parse(k, "K")?, parse(n, "N")?);
        if count == 0 {
            return Err(PipelineError::request(&what, "N = 0 shards; give N >= 1"));
        }
        if index >= count {
            return Err(PipelineError::request(
                &what,
                format!(
                    "shard index {index} is out of range: K counts from 0, so it must be 0 to {} \
                     for N = {count} (a Slurm array --array=0-{} or a Kubernetes Indexed Job of \
                     {count} completions gives exactly these)",
                    count - 1,
                    count - 1
                ),
            ));
        }
        Ok(Shard { index, count })
    }

    /// True when cell `index` belongs to this shard.
    pub fn holds(&self, index: u64) -> bool {
        index % self.count as u64 == self.index as u64
    }
}

/// The grid as the report records it.
pub fn grid_info(grid: &Grid, cells: u64) -> GridInfo {
    GridInfo {
        eta1: grid.eta1.clone(),
        eta2: grid.eta2.clone(),
        pinning: grid.pinning.clone(),
        cells,
    }
}

/// The grid a report records.
pub fn grid_of(info: &GridInfo) -> Grid {
    Grid {
        eta1: info.eta1.clone(),
        eta2: info.eta2.clone(),
        pinning: info.pinning.clone(),
    }
}
