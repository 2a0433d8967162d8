//! The search for the largest delay a criterion certifies.
//!
//! Feasibility of eq. 66 is monotone in the delay (docs/math.md section 4: a certificate at `h` is a
//! certificate for every delay in `(0, h]`), so the certified set is an interval `(0, tau_cert)`
//! and bracketing is exact. The search keeps a bracket `[lower, upper]` where `lower` is the
//! largest delay whose certificate has been *proven* by [`crate::proof`] (never merely claimed by
//! the solver) and `upper` is the smallest delay that was not certified. When the exact delay
//! margin `tau*` is known it is the initial `upper`: no sound certificate reaches it, so that end
//! of the bracket costs no solve.
//!
//! The search is bisection, generalised to k-section when several cores are available: each
//! round solves k probes at once (one thread each; the SDP solves are independent), which cuts
//! the bracket by k + 1 per round instead of 2. With 2 cores the Fig. 2 search takes 10 rounds
//! instead of 15 bisection steps, so 20 solves in the wall time of 10.
//! Interpolating the solver's strictness margin `t(tau)` was
//! tried (regula falsi, Illinois, secant and parabola through the proven points) and needed
//! more solves than bisection on the Fig. 2 and classic examples (19-23 against 15): on the
//! infeasible side the optimal margin is about 0 whatever the delay, and on the feasible side
//! its slope keeps steepening up to the root, so every extrapolation overshoots.

/// What one probe of the criterion at a delay found.
#[derive(Clone, Debug, PartialEq)]
pub enum ProbeResult {
    /// Certified and the certificate proven. `margin` is the solver's strictness margin minus
    /// the acceptance threshold (positive), for progress displays.
    Proven { margin: f64 },
    /// Not certified. `margin` is the solver's optimum minus the acceptance threshold
    /// (non-positive) when known, for progress displays.
    NotCertified { margin: Option<f64> },
    /// The solver could not decide, even after a retry with tightened settings. The search
    /// treats the delay as not certified (which can only lower the certified delay, never
    /// raise it) and records it, so the caller can tell a proven "no" from an undecided one.
    Inconclusive { detail: String },
    /// The run was told to stop (time limit, interrupt) before or during this probe: the search
    /// ends with what it has proven so far.
    Stopped,
}

impl ProbeResult {
    /// The outcome in words, for progress lines (`certified (solver margin 1.2e-3)`).
    pub fn describe(&self) -> String {
        match self {
            ProbeResult::Proven { margin } => format!("certified (solver margin {margin:.3e})"),
            ProbeResult::NotCertified { .. } => "not certified".to_string(),
            ProbeResult::Inconclusive { detail } => format!("inconclusive ({detail})"),
            ProbeResult::Stopped => "stopped".to_string(),
        }
    }
}

/// Settings of the bracket search.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchSettings {
    /// Stop when `upper - lower <= tolerance * min(1, upper)` seconds: absolute for delays of a
    /// second or more, relative for tiny margins. Default 1e-4.
    pub tolerance: f64,
    /// Upper end used when the exact margin is infinite or unknown: the search doubles from
    /// [`SearchSettings::initial_guess`] up to this delay, seconds. Default 100.
    pub max_delay: f64,
    /// First probe when no finite upper bound is known, seconds. Default 1.
    pub initial_guess: f64,
    /// Hard cap on the number of probes. Default 60.
    pub max_probes: usize,
    /// Delays below this are not searched: when nothing is proven above it, the certified delay
    /// is 0. Seconds, default 1e-6.
    pub min_delay: f64,
    /// Probes solved at once in each bracketing round (k probes split the bracket into k + 1
    /// parts). Default 2 (this machine class has 2 cores; a fixed default keeps reports
    /// identical across machines); 1 is plain bisection.
    pub parallel: usize,
}

impl Default for SearchSettings {
    fn default() -> Self {
        SearchSettings {
            tolerance: 1e-4,
            max_delay: 100.0,
            initial_guess: 1.0,
            max_probes: 60,
            min_delay: 1e-6,
            parallel: 2,
        }
    }
}

/// The outcome of a search.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchOutcome {
    /// Largest proven delay (0 when none).
    pub lower: f64,
    /// Smallest delay not certified (the exact margin or `max_delay` when never probed above).
    pub upper: f64,
    /// Number of probes (SDP solves, retries not counted separately).
    pub probes: usize,
    /// Every probe in order: delay and result.
    pub trace: Vec<(f64, ProbeResult)>,
    /// Probes that stayed inconclusive (delay, solver detail); each closed the bracket from
    /// above without proving infeasibility.
    pub inconclusive: Vec<(f64, String)>,
    /// True when the bracket closed to the tolerance.
    pub converged: bool,
    /// True when the search ended early because the run was told to stop; `lower` is then
    /// still a proven delay, but the bracket did not close.
    #[doc(alias = "interrupted")]
    pub stopped: bool,
}

impl SearchOutcome {
    /// The search of a system unstable without delay: nothing certifiable, decided without a
    /// probe.
    pub fn settled_at_zero() -> SearchOutcome {
        SearchOutcome {
            lower: 0.0,
            upper: 0.0,
            probes: 0,
            trace: Vec::new(),
            inconclusive: Vec::new(),
            converged: true,
            stopped: false,
        }
    }

    /// The smallest probed delay that the solver decided is not certifiable (infinity when
    /// none). By monotonicity nothing above it can be certified, so an undecided probe above it
    /// changes no answer. Refused candidates (no margin) and undecided probes do not count.
    pub fn smallest_decided_infeasible(&self) -> f64 {
        self.trace
            .iter()
            .filter(|(_, r)| matches!(r, ProbeResult::NotCertified { margin: Some(_) }))
            .map(|(t, _)| *t)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Finds the largest delay `h` in `(0, upper_bound)` for which `probe(h)` is proven.
///
/// `upper_bound` is the exact delay margin when finite (not probed: no sound certificate reaches
/// it) or `None` (stable for every delay, or unknown): then the search doubles from
/// `initial_guess` while probes succeed, up to `max_delay`.
pub fn largest_certified_delay<F>(
    upper_bound: Option<f64>,
    settings: &SearchSettings,
    probe: F,
) -> SearchOutcome
where
    F: Fn(f64) -> ProbeResult + Sync,
{
    let mut trace: Vec<(f64, ProbeResult)> = Vec::new();
    let run = |tau: f64, trace: &mut Vec<(f64, ProbeResult)>| {
        let r = probe(tau);
        trace.push((tau, r.clone()));
        r
    };
    // Bracket ends with the margin value seen there (for interpolation).
    let mut lo = 0.0_f64;
    let mut hi: f64;
    let mut inconclusive: Vec<(f64, String)> = Vec::new();

    match upper_bound {
        Some(u) if u.is_finite() && u > 0.0 => hi = u,
        _ => {
            // Doubling phase: find a delay that is not certified, or reach max_delay.
            let mut tau = settings.initial_guess.min(settings.max_delay);
            hi = settings.max_delay;
            loop {
                if trace.len() >= settings.max_probes {
                    break;
                }
                match run(tau, &mut trace) {
                    ProbeResult::Proven { .. } => {
                        lo = tau;
                        if tau >= settings.max_delay {
                            break;
                        }
                        tau = (2.0 * tau).min(settings.max_delay);
                    }
                    ProbeResult::NotCertified { .. } => {
                        hi = tau;
                        break;
                    }
                    ProbeResult::Inconclusive { detail } => {
                        hi = tau;
                        inconclusive.push((tau, detail));
                        break;
                    }
                    ProbeResult::Stopped => {
                        trace.pop();
                        let probes = trace.len();
                        return SearchOutcome {
                            lower: lo,
                            upper: hi,
                            probes,
                            trace,
                            inconclusive,
                            converged: false,
                            stopped: true,
                        };
                    }
                }
            }
            if lo >= settings.max_delay {
                let probes = trace.len();
                return SearchOutcome {
                    lower: lo,
                    upper: hi,
                    probes,
                    trace,
                    inconclusive,
                    converged: true,
                    stopped: false,
                };
            }
        }
    }

    let tol_at = |hi: f64| settings.tolerance * hi.min(1.0);
    let width_ok = |lo: f64, hi: f64| hi - lo <= tol_at(hi) || hi <= settings.min_delay;
    let k = settings.parallel.max(1);
    while !width_ok(lo, hi) && trace.len() < settings.max_probes {
        // One round: k probes splitting the bracket into k + 1 equal parts, solved at once.
        let points: Vec<f64> = (1..=k)
            .map(|i| lo + (hi - lo) * i as f64 / (k + 1) as f64)
            .collect();
        let results: Vec<ProbeResult> = if k == 1 {
            vec![probe(points[0])]
        } else {
            std::thread::scope(|scope| {
                let handles: Vec<_> = points
                    .iter()
                    .map(|&t| {
                        let probe = &probe;
                        scope.spawn(move || probe(t))
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("a probe panicked"))
                    .collect()
            })
        };
        let stopped = results.iter().any(|r| matches!(r, ProbeResult::Stopped));
        // The largest proven delay is certified whatever the others say (a proof is a proof);
        // the smallest delay above it that was not proven closes the bracket from above.
        let new_lo = points
            .iter()
            .zip(&results)
            .filter(|(_, r)| matches!(r, ProbeResult::Proven { .. }))
            .map(|(t, _)| *t)
            .fold(lo, f64::max);
        let mut new_hi = hi;
        for (&t, r) in points.iter().zip(&results) {
            match r {
                ProbeResult::Stopped => continue,
                ProbeResult::Inconclusive { detail } => inconclusive.push((t, detail.clone())),
                _ => {}
            }
            if t > new_lo && !matches!(r, ProbeResult::Proven { .. }) {
                new_hi = new_hi.min(t);
            }
            trace.push((t, r.clone()));
        }
        lo = new_lo;
        hi = new_hi;
        if stopped {
            let probes = trace.len();
            return SearchOutcome {
                lower: lo,
                upper: hi,
                probes,
                trace,
                inconclusive,
                converged: false,
                stopped: true,
            };
        }
    }
    let converged = width_ok(lo, hi);
    let probes = trace.len();
    SearchOutcome {
        lower: lo,
        upper: hi,
        probes,
        trace,
        inconclusive,
        converged,
        stopped: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Margins shaped like eq. 66's: linear or convex towards the threshold at `h`, and a
    /// constant tiny negative value on the infeasible side.
    fn synthetic(h: f64, curved: bool) -> impl Fn(f64) -> ProbeResult {
        move |tau| {
            let x = (h - tau) / h;
            let m = if curved {
                1e-3 * x * (1.0 + 3.0 * x)
            } else {
                1e-3 * x
            };
            if tau < h {
                ProbeResult::Proven { margin: m }
            } else {
                ProbeResult::NotCertified {
                    margin: Some(-1e-7),
                }
            }
        }
    }

    /// A concave margin (square-root shape) towards the threshold at `h`.
    fn concave(h: f64) -> impl Fn(f64) -> ProbeResult {
        move |tau| {
            let x = (h - tau) / h;
            if tau < h {
                ProbeResult::Proven {
                    margin: 1e-3 * x.sqrt(),
                }
            } else {
                ProbeResult::NotCertified {
                    margin: Some(-1e-7),
                }
            }
        }
    }

    #[test]
    fn finds_the_threshold_within_tolerance_and_never_above_it() {
        for &(h, upper) in &[
            (1.7693, 2.5508),
            (0.998, 6.1726),
            (0.01, 0.05),
            (3.0, 3.0001),
        ] {
            for curved in [false, true] {
                let s = SearchSettings::default();
                let out = largest_certified_delay(Some(upper), &s, synthetic(h, curved));
                assert!(out.converged, "{h} {curved}: {out:?}");
                assert!(
                    out.lower < h && out.lower > 0.0,
                    "{h}: lower {} must be below the threshold",
                    out.lower
                );
                assert!(
                    out.upper >= h,
                    "{h}: upper {} must not be below the threshold",
                    out.upper
                );
                assert!(out.upper - out.lower <= s.tolerance * out.upper.min(1.0) + 1e-15);
            }
        }
    }

    #[test]
    fn k_section_needs_log_k_plus_1_of_the_bracket_over_the_tolerance() {
        // Bisection: ceil(log2(2.5508 / 1e-4)) = 15 probes; trisection with 2 probes a round:
        // ceil(log3(25508)) = 10 rounds, 20 probes. Same answer to the tolerance.
        let one = SearchSettings {
            parallel: 1,
            ..SearchSettings::default()
        };
        let two = SearchSettings {
            parallel: 2,
            ..SearchSettings::default()
        };
        let shapes: [fn(f64) -> ProbeResult; 3] = [
            |t| synthetic(1.7693, false)(t),
            |t| synthetic(1.7693, true)(t),
            |t| concave(1.7693)(t),
        ];
        for shape in shapes {
            let a = largest_certified_delay(Some(2.5508), &one, shape);
            let b = largest_certified_delay(Some(2.5508), &two, shape);
            assert!(
                a.converged && a.probes == 15,
                "{} probes: {:?}",
                a.probes,
                a.trace
            );
            assert!(
                b.converged && b.probes == 20,
                "{} probes: {:?}",
                b.probes,
                b.trace
            );
            assert!(a.lower < 1.7693 && b.lower < 1.7693 && a.upper >= 1.7693 && b.upper >= 1.7693);
            assert!((a.lower - b.lower).abs() <= 1e-4);
        }
    }

    #[test]
    fn without_margins_it_is_plain_bisection() {
        let probe = |tau: f64| {
            if tau < 1.0 {
                ProbeResult::Proven { margin: 1.0 }
            } else {
                ProbeResult::NotCertified { margin: None }
            }
        };
        let s = SearchSettings {
            parallel: 1,
            ..SearchSettings::default()
        };
        let out = largest_certified_delay(Some(2.0), &s, probe);
        assert!(out.converged && out.lower < 1.0 && out.upper >= 1.0);
        assert_eq!(out.probes, 15); // ceil(log2(2 / 1e-4))
    }

    #[test]
    fn no_upper_bound_doubles_then_brackets() {
        let s = SearchSettings::default();
        let out = largest_certified_delay(None, &s, synthetic(5.3, false));
        assert!(
            out.converged && out.lower < 5.3 && out.upper >= 5.3,
            "{out:?}"
        );
        assert_eq!(out.trace[0].0, 1.0);
    }

    #[test]
    fn certified_everywhere_stops_at_max_delay() {
        let s = SearchSettings {
            max_delay: 16.0,
            ..SearchSettings::default()
        };
        let out = largest_certified_delay(None, &s, |_| ProbeResult::Proven { margin: 1.0 });
        assert_eq!(out.lower, 16.0);
        assert_eq!(out.probes, 5); // 1, 2, 4, 8, 16
    }

    #[test]
    fn nothing_certified_gives_zero() {
        let out = largest_certified_delay(Some(1.0), &SearchSettings::default(), |_| {
            ProbeResult::NotCertified { margin: Some(-1.0) }
        });
        assert_eq!(out.lower, 0.0);
        assert!(out.converged);
    }

    #[test]
    fn a_stopped_probe_ends_the_search_with_what_was_proven() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let calls = AtomicUsize::new(0);
        let probe = |tau: f64| {
            if calls.fetch_add(1, Ordering::Relaxed) >= 4 {
                ProbeResult::Stopped
            } else if tau < 1.0 {
                ProbeResult::Proven { margin: 1.0 }
            } else {
                ProbeResult::NotCertified { margin: None }
            }
        };
        let s = SearchSettings {
            parallel: 1,
            ..SearchSettings::default()
        };
        let out = largest_certified_delay(Some(2.0), &s, probe);
        assert!(out.stopped && !out.converged);
        assert_eq!(out.probes, 4, "the stopped probe is not counted");
        assert!(
            out.lower > 0.0 && out.lower < 1.0 && out.upper >= 1.0,
            "{out:?}"
        );
    }

    #[test]
    fn an_inconclusive_probe_closes_the_bracket_from_above_and_is_recorded() {
        let probe = |tau: f64| {
            if tau < 0.6 {
                ProbeResult::Proven { margin: 1.0 }
            } else if tau < 0.9 {
                ProbeResult::Inconclusive {
                    detail: "max iterations".into(),
                }
            } else {
                ProbeResult::NotCertified { margin: None }
            }
        };
        let out = largest_certified_delay(Some(2.0), &SearchSettings::default(), probe);
        assert!(!out.inconclusive.is_empty());
        assert!(out.inconclusive.iter().all(|(t, _)| (0.6..0.9).contains(t)));
        assert!(out.converged);
        assert!(out.lower < 0.6 && out.upper >= 0.6);
    }
}
