//! When a run must stop early: a deadline (`--time-limit`) and an interrupt flag (set on the
//! first Ctrl-C). Every long phase of a run (the split, the exact margin, the solves, the proofs,
//! the simulations) checks it, so `--time-limit` bounds the whole run and Ctrl-C ends any phase
//! promptly; a stopped search keeps every certificate it has already proven.
//!
//! [`run_bounded`] is how a routine that has no iteration cap of its own (or whose cap is far
//! beyond any useful time, like a QR iteration capped at `30 n^2` sweeps) is run: on a worker
//! thread, waited for in slices of [`POLL`], and abandoned when the stop fires or its own time
//! bound passes. The bound is on the worker's own CPU time where Linux tells it
//! (`/proc/self/task/TID/stat`, utime + stime in clock ticks of 1/100 s), so that a loaded
//! machine, which slows every thread, does not make a sound computation look like a hang;
//! elsewhere on wall-clock time. An abandoned worker keeps its core until it ends or the
//! process exits; the caller gets a typed answer at once and takes its safe path.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};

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

    /// A stop at `deadline` or when `flag` is set.
    pub fn new(deadline: Option<Instant>, flag: Option<Arc<AtomicBool>>) -> Stop {
        Stop { deadline, flag }
    }

    /// Why the computation must stop now, if it must.
    pub fn check(&self) -> Result<(), Halted> {
        if self.interrupted() {
            return Err(Halted::Interrupted);
        }
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            return Err(Halted::Deadline);
        }
        Ok(())
    }

    /// Seconds left before the deadline (infinite without one).
    pub fn remaining(&self) -> f64 {
        self.deadline.map_or(f64::INFINITY, |d| {
            d.saturating_duration_since(Instant::now()).as_secs_f64()
        })
    }
}

/// How often a waiting caller looks at the flag: the first Ctrl-C is seen within this.
pub const POLL: Duration = Duration::from_millis(50);

/// Why a bounded computation gave no answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Halted {
    /// The flag was set (an interrupt).
    Interrupted,
    /// The deadline passed (the time limit).
    Deadline,
    /// The computation's own time bound passed (it did not finish in a time far beyond what
    /// its size needs: it is taken as not converging).
    TimeBound {
        /// The bound, seconds.
        seconds: f64,
    },
}

/// The `stat` file of the calling thread (`/proc/thread-self` links to `PID/task/TID`,
/// relative to `/proc`), where Linux has one.
fn thread_stat() -> Option<std::path::PathBuf> {
    let link = std::fs::read_link("/proc/thread-self").ok()?;
    Some(std::path::Path::new("/proc").join(link).join("stat"))
}

/// CPU seconds used by the thread whose `stat` file is `path` (`None` when unreadable).
fn cpu_seconds(path: &std::path::Path) -> Option<f64> {
    let text = std::fs::read_to_string(path).ok()?;
    // After the command name in parentheses: state, then 10 fields, then utime and stime.
    let rest = &text[text.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    // USER_HZ, the unit of these fields, is 100 on every Linux ABI.
    Some((utime + stime) / 100.0)
}

/// Runs `work` on a worker thread and waits for it until it returns, `halt` fires, or it has
/// used `bound` of CPU time (of wall-clock time where its CPU time cannot be read). The worker
/// is detached when abandoned (Rust cannot end a thread from outside).
pub fn run_bounded<T: Send + 'static>(
    work: impl FnOnce() -> T + Send + 'static,
    bound: Duration,
    halt: &Stop,
) -> Result<T, Halted> {
    halt.check()?;
    let (tx, rx) = mpsc::channel();
    let (tx_stat, rx_stat) = mpsc::channel();
    let spawned = std::thread::Builder::new()
        .name("bounded".into())
        .spawn(move || {
            let stat = thread_stat();
            let _ = tx_stat.send(stat);
            let _ = tx.send(work());
        });
    if spawned.is_err() {
        // No thread to be had: the caller's safe path, as for a computation that did not end.
        return Err(Halted::TimeBound { seconds: 0.0 });
    }
    let stat = rx_stat.recv().ok().flatten();
    let start = Instant::now();
    let used = || {
        stat.as_deref()
            .and_then(cpu_seconds)
            .unwrap_or_else(|| start.elapsed().as_secs_f64())
    };
    // A rayon worker that blocked here could starve the pool the work itself uses (faer
    // parallelises through rayon's global pool): a deadlock once every worker waits. So a rayon
    // worker runs the pool's pending jobs while it waits, and only sleeps when there are none.
    let in_pool = rayon::current_thread_index().is_some();
    let mut next_check = Instant::now() + POLL;
    loop {
        let slice = if in_pool {
            match rayon::yield_now() {
                Some(rayon::Yield::Executed) => Duration::ZERO,
                _ => Duration::from_millis(1),
            }
        } else {
            POLL
        };
        match rx.recv_timeout(slice) {
            Ok(v) => return Ok(v),
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                // The worker panicked: no answer, like a computation that did not converge.
                return Err(Halted::TimeBound { seconds: 0.0 });
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
        }
        if Instant::now() >= next_check {
            next_check = Instant::now() + POLL;
            halt.check()?;
            if used() >= bound.as_secs_f64() {
                return Err(Halted::TimeBound {
                    seconds: bound.as_secs_f64(),
                });
            }
        }
    }
}

#[cfg(test)]
mod bounded_tests {
    use super::*;

    #[test]
    fn a_quick_computation_returns_its_value() {
        let r = run_bounded(|| 6 * 7, Duration::from_secs(5), &Stop::never());
        assert_eq!(r, Ok(42));
    }

    #[test]
    fn a_computation_that_never_ends_is_abandoned_at_its_bound() {
        let t = Instant::now();
        // It spins (uses CPU), as a looping QR iteration does.
        let r: Result<(), Halted> = run_bounded(
            || {
                let mut x = 0u64;
                loop {
                    x = std::hint::black_box(x.wrapping_add(1));
                }
            },
            Duration::from_millis(200),
            &Stop::never(),
        );
        assert!(matches!(r, Err(Halted::TimeBound { .. })), "{r:?}");
        assert!(t.elapsed() < Duration::from_secs(30), "{:?}", t.elapsed());
    }

    /// Every worker of a rayon pool waiting on work that itself needs the pool must not
    /// deadlock (the sweep's cells call bounded eigensolvers that parallelise through rayon).
    #[test]
    fn rayon_workers_waiting_on_pool_work_do_not_deadlock() {
        use rayon::prelude::*;
        let t = Instant::now();
        // Waiters on the global pool, work on the global pool: more waiters than workers.
        let sums: Vec<u64> = (0..8u64)
            .into_par_iter()
            .map(|k| {
                run_bounded(
                    move || (0..1000u64).into_par_iter().map(|x| x * k).sum::<u64>(),
                    Duration::from_secs(60),
                    &Stop::never(),
                )
                .unwrap()
            })
            .collect();
        assert_eq!(sums[3], 3 * 499_500);
        assert!(t.elapsed() < Duration::from_secs(30));
    }

    #[test]
    fn the_cpu_time_of_this_thread_is_read_where_linux_gives_it() {
        if let Some(p) = thread_stat().filter(|p| p.exists()) {
            let t = cpu_seconds(&p).expect("a readable stat line");
            assert!((0.0..1e6).contains(&t), "{t}");
        }
    }

    #[test]
    fn the_flag_and_the_deadline_end_the_wait_within_a_poll() {
        let flag = Arc::new(AtomicBool::new(false));
        let halt = Stop::new(None, Some(Arc::clone(&flag)));
        let setter = {
            let flag = Arc::clone(&flag);
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(100));
                flag.store(true, Ordering::Relaxed);
            })
        };
        let t = Instant::now();
        let r: Result<(), Halted> = run_bounded(
            || std::thread::sleep(Duration::from_secs(30)),
            Duration::from_secs(60),
            &halt,
        );
        setter.join().unwrap();
        assert_eq!(r, Err(Halted::Interrupted));
        assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
        let past = Stop::new(Some(Instant::now()), None);
        assert_eq!(
            run_bounded(|| 1, Duration::from_secs(1), &past),
            Err(Halted::Deadline)
        );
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
