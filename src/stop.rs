//! When a run must stop early: a deadline (`--time-limit`) and an interrupt flag (set on the
//! first Ctrl-C). Every long phase of a run (the split, the exact margin, the solves, the proofs,
//! the simulations) checks it, so `--time-limit` bounds the whole run and Ctrl-C ends any phase
//! promptly; a stopped search keeps every certificate it has already proven.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// A deadline and an interrupt flag (either may be absent).
#[derive(Clone, Debug, Default)]
pub struct Stop {
    /// Stop when this instant has passed.
    pub deadline: Option<Instant>,
    /// Stop when this flag is set.
    pub flag: Option<Arc<AtomicBool>>,
}

impl Stop {
    /// Never stops.
    pub fn never() -> Stop {
        Stop::default()
    }

    /// True when the run must stop now.
    pub fn now(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d) || self.interrupted()
    }

    /// True when the interrupt flag is set (as opposed to the deadline having passed).
    pub fn interrupted(&self) -> bool {
        self.flag
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Seconds left before the deadline (infinite without one).
    pub fn remaining(&self) -> f64 {
        self.deadline.map_or(f64::INFINITY, |d| {
            d.saturating_duration_since(Instant::now()).as_secs_f64()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops_on_the_flag_or_the_deadline() {
        assert!(!Stop::never().now());
        assert_eq!(Stop::never().remaining(), f64::INFINITY);
        let flag = Arc::new(AtomicBool::new(false));
        let s = Stop {
            deadline: None,
            flag: Some(flag.clone()),
        };
        assert!(!s.now());
        flag.store(true, Ordering::Relaxed);
        assert!(s.now() && s.interrupted());
        let past = Stop {
            deadline: Some(Instant::now()),
            flag: None,
        };
        assert!(past.now() && !past.interrupted());
    }
}
