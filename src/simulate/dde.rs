//! A delay-differential-equation integrator: the classical fourth-order Runge-Kutta method
//! (RK4) with a dense-output history made of cubic Hermite pieces, for systems
//! `x'(t) = f(t, x(t), x(t - tau_1(t)), ...)` whose right-hand side reads the past through
//! [`History`].
//!
//! **Order.** Every accepted step stores the state and its derivative at the step end; the past
//! is the piecewise cubic Hermite interpolant of those knots (local error O(h^4)). RK4 with an
//! O(h^4) history gives a global error O(h^4) as long as no step straddles a point where the
//! solution is not smooth (Bellen & Zennaro, *Numerical Methods for Delay Differential
//! Equations*, 2003, ch. 4 and 6). The test `order_is_four_on_method_of_steps_solution`
//! measures an error ratio of about 16 when the step is halved.
//!
//! **Step control.** A fixed nominal step `h` that need not divide the delay, shortened to land
//! exactly on *breakpoints*: the caller lists the points where the solution loses smoothness
//! (for a constant delay `tau`: `tau, 2 tau, ...`, the propagated jump of the derivative at
//! `t = 0`; for piecewise-constant random delays: the resampling times). Without breakpoints the
//! order drops to two at every straddled discontinuity. Where the right-hand side itself jumps
//! at a breakpoint (a delay redrawn, a packet arriving, a sawtooth dropping to 0), the step that
//! ends there evaluates its last stage at the left limit ([`DdeSystem::rhs_left`]), and the knot
//! is stored twice, with the left and the right derivative, so that the Hermite piece before it
//! interpolates the left branch. When a queried past time lies beyond the
//! last complete history piece (a delay shorter than the step), the last piece is extrapolated;
//! callers keep `h <= min delay` whenever the delay is not tiny so that this never happens.

/// Which value a right-hand side takes at a time where a delay profile jumps: the limit from
/// the left (`t-`, the last stage of a step that ends on a breakpoint) or the value at `t`
/// itself (the right limit, every other evaluation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limit {
    /// Just before `t`.
    Left,
    /// At `t` (and just after it).
    At,
}

/// The solution before the start time `t0 = 0`: `x(t) = x0 + slope * t` for `t <= 0`
/// (constant when `slope` is zero, constant velocity for positions).
#[derive(Clone, Debug)]
pub struct InitialHistory {
    /// Value at `t = 0`.
    pub x0: Vec<f64>,
    /// Time derivative on `t < 0`.
    pub slope: Vec<f64>,
}

impl InitialHistory {
    /// Constant history `x(t) = x0` for `t <= 0`.
    pub fn constant(x0: Vec<f64>) -> Self {
        let slope = vec![0.0; x0.len()];
        InitialHistory { x0, slope }
    }
}

/// Where a past time falls in the history (see [`History::locate`]).
#[derive(Clone, Copy, Debug)]
pub enum Loc {
    /// Before the start: evaluate the initial history at this time.
    Initial(f64),
    /// Inside (or extrapolated beyond) piece `k` = knots `k, k+1`, with the Hermite weights.
    Piece { k: usize, w: [f64; 4] },
}

/// Dense output of the solution: knots `(t_k, x_k, x'_k)` joined by cubic Hermite pieces,
/// preceded by the [`InitialHistory`].
#[derive(Clone, Debug)]
pub struct History {
    dim: usize,
    initial: InitialHistory,
    t: Vec<f64>,
    x: Vec<f64>,
    dx: Vec<f64>,
    /// Number of knots whose derivative is known (pieces up to `complete - 1` are usable).
    complete: usize,
    /// First knot kept (older ones were pruned).
    start: usize,
}

impl History {
    /// A history with no step taken yet; the first knot is `t = 0`, `x = initial.x0`.
    pub fn new(initial: InitialHistory) -> Self {
        let dim = initial.x0.len();
        let mut h = History {
            dim,
            t: Vec::new(),
            x: Vec::new(),
            dx: Vec::new(),
            complete: 0,
            start: 0,
            initial,
        };
        let x0 = h.initial.x0.clone();
        h.push_knot(0.0, &x0);
        h
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Time of the last knot.
    pub fn last_time(&self) -> f64 {
        *self.t.last().expect("history always has a knot")
    }

    fn push_knot(&mut self, t: f64, x: &[f64]) {
        self.t.push(t);
        self.x.extend_from_slice(x);
        self.dx.extend(std::iter::repeat_n(0.0, self.dim));
    }

    fn set_last_derivative(&mut self, dx: &[f64]) {
        let n = self.t.len() - 1;
        self.dx[n * self.dim..(n + 1) * self.dim].copy_from_slice(dx);
        self.complete = self.t.len();
    }

    /// Finds where time `tq` lies: before 0 (initial history), in a complete piece, or beyond
    /// the last complete piece (extrapolated from it).
    pub fn locate(&self, tq: f64) -> Loc {
        if tq <= 0.0 || self.complete < 2 {
            return Loc::Initial(tq);
        }
        let last = self.complete - 1; // last knot with a derivative
        let k = if tq >= self.t[last] {
            last - 1
        } else {
            // t[start..=last] sorted; find k with t[k] <= tq < t[k+1].
            let slice = &self.t[self.start..=last];
            let idx = slice.partition_point(|&s| s <= tq);
            if idx == 0 {
                // Pruned away: fall back to the oldest kept piece (callers prune with slack).
                self.start
            } else {
                self.start + idx - 1
            }
        };
        let (t0, t1) = (self.t[k], self.t[k + 1]);
        let h = t1 - t0;
        if h <= 0.0 {
            // A breakpoint knot stored twice (left and right derivative) is the last piece:
            // extrapolate linearly from it with the right derivative.
            return Loc::Piece {
                k,
                w: [0.0, 0.0, 1.0, tq - t1],
            };
        }
        let s = (tq - t0) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = (s3 - 2.0 * s2 + s) * h;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = (s3 - s2) * h;
        Loc::Piece {
            k,
            w: [h00, h10, h01, h11],
        }
    }

    /// Component `i` of the solution at a located time.
    #[inline(always)]
    pub fn value_at(&self, loc: &Loc, i: usize) -> f64 {
        match *loc {
            Loc::Initial(tq) => self.initial.x0[i] + self.initial.slope[i] * tq,
            Loc::Piece { k, w } => {
                let a = k * self.dim + i;
                let b = a + self.dim;
                w[0] * self.x[a] + w[1] * self.dx[a] + w[2] * self.x[b] + w[3] * self.dx[b]
            }
        }
    }

    /// Component `i` of the solution at time `tq`.
    pub fn value(&self, tq: f64, i: usize) -> f64 {
        let loc = self.locate(tq);
        self.value_at(&loc, i)
    }

    /// The whole state at time `tq`, written into `out`.
    pub fn value_into(&self, tq: f64, out: &mut [f64]) {
        let loc = self.locate(tq);
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.value_at(&loc, i);
        }
    }

    /// Multiplies the whole stored solution (initial history included) by `factor`; valid for
    /// linear homogeneous systems, used to keep long runs inside the floating-point range.
    pub fn scale(&mut self, factor: f64) {
        for v in self.x.iter_mut().chain(self.dx.iter_mut()) {
            *v *= factor;
        }
        for v in self
            .initial
            .x0
            .iter_mut()
            .chain(self.initial.slope.iter_mut())
        {
            *v *= factor;
        }
    }

    /// Forgets pieces that end before `t_keep` (the oldest time any delay can still reach).
    pub fn prune_before(&mut self, t_keep: f64) {
        if self.complete < 3 {
            return;
        }
        while self.start + 2 < self.complete && self.t[self.start + 1] < t_keep {
            self.start += 1;
        }
        // Compact when at least half of the storage is dead.
        if self.start > 64 && self.start * 2 > self.t.len() {
            let s = self.start;
            self.t.drain(..s);
            self.x.drain(..s * self.dim);
            self.dx.drain(..s * self.dim);
            self.complete -= s;
            self.start = 0;
        }
    }
}

/// A right-hand side `x' = f(t, x, past)`.
pub trait DdeSystem {
    /// State dimension.
    fn dim(&self) -> usize;
    /// Writes `f(t, x, past)` into `dx`. `hist` holds the solution up to the current step start.
    fn rhs(&mut self, t: f64, x: &[f64], hist: &History, dx: &mut [f64]);
    /// As [`Self::rhs`] at the left limit `t-`: where `f` jumps at a breakpoint `t` (a delay
    /// redrawn, a packet arriving), the value just before it. Default: `rhs` (continuous `f`).
    fn rhs_left(&mut self, t: f64, x: &[f64], hist: &History, dx: &mut [f64]) {
        self.rhs(t, x, hist, dx)
    }
}

/// Step-size control of [`integrate`].
#[derive(Clone, Debug)]
pub struct StepControl {
    /// Nominal step, seconds.
    pub h: f64,
    /// Sorted times the integrator must land on exactly (discontinuities of the solution's
    /// derivatives).
    pub breakpoints: Vec<f64>,
}

/// Propagated-discontinuity breakpoints of a constant delay: `k tau` for `k = 1..=order`
/// (the jump of the derivative at `t = 0` is smoothed by one order per delay interval, so after
/// `order` intervals it no longer limits RK4), restricted to `(0, t_end]`.
pub fn delay_breakpoints(tau: f64, order: usize, t_end: f64) -> Vec<f64> {
    if tau <= 0.0 {
        return Vec::new();
    }
    (1..=order)
        .map(|k| k as f64 * tau)
        .filter(|&t| t <= t_end)
        .collect()
}

/// The observer of a run: called after every step with the system, the time, the state and
/// the history (which it may rescale or prune).
pub type Observe<'a, S> = dyn FnMut(&S, f64, &[f64], &mut History) -> Flow + 'a;

/// What the observer wants after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Keep integrating.
    Continue,
    /// Stop now (e.g. the state left the floating-point range).
    Stop,
}

/// An RK4 integration in progress: it can be advanced to a later end time, so that a caller
/// can extend a run (e.g. until the slowest mode shows) without starting over.
#[derive(Clone, Debug)]
pub struct Integrator {
    t: f64,
    x: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    steps: usize,
    /// The next breakpoint after `t`, when known (`None` inside: none left).
    next_bp: Option<Option<f64>>,
}

impl Integrator {
    /// Starts at `t = 0` from the history's initial value (evaluates the derivative there).
    pub fn new<S: DdeSystem + ?Sized>(sys: &mut S, hist: &mut History) -> Self {
        let n = sys.dim();
        debug_assert_eq!(n, hist.dim());
        let x = hist.initial.x0.clone();
        let mut k1 = vec![0.0; n];
        sys.rhs(0.0, &x, hist, &mut k1);
        hist.set_last_derivative(&k1);
        Integrator {
            t: 0.0,
            x,
            k1,
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
            steps: 0,
            next_bp: None,
        }
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Steps taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Current state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Integrates to `t_end` with nominal step `h`, landing on every time `next_breakpoint(t)`
    /// returns (the first breakpoint strictly after `t`, `None` when there is none). After every
    /// step, `observe(sys, t, x, hist)` is called; it may rescale or prune the history and may
    /// stop the run, which this returns.
    pub fn advance<S: DdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        hist: &mut History,
        t_end: f64,
        h: f64,
        next_breakpoint: &mut dyn FnMut(f64) -> Option<f64>,
        observe: &mut Observe<'_, S>,
    ) -> Flow {
        let n = self.x.len();
        let eps = 1e-12 * t_end.max(1.0);
        while self.t < t_end - eps {
            let t = self.t;
            let bp = match self.next_bp {
                Some(Some(b)) if b > t + eps => Some(b),
                Some(None) => None,
                _ => {
                    let b = next_breakpoint(t + eps);
                    self.next_bp = Some(b);
                    b
                }
            };
            let mut t_next = t + h;
            if t_next >= t_end - eps {
                t_next = t_end;
            }
            // A breakpoint within rounding of the step's end is landed on, never stepped over.
            let mut landed = false;
            if let Some(b) = bp {
                if b <= t_next + eps {
                    t_next = b;
                    landed = true;
                }
            }
            let h = t_next - t;
            let (x, k1, k2, k3, k4, tmp) = (
                &mut self.x,
                &mut self.k1,
                &mut self.k2,
                &mut self.k3,
                &mut self.k4,
                &mut self.tmp,
            );
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * h * k1[i];
            }
            sys.rhs(t + 0.5 * h, tmp, hist, k2);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * h * k2[i];
            }
            sys.rhs(t + 0.5 * h, tmp, hist, k3);
            for i in 0..n {
                tmp[i] = x[i] + h * k3[i];
            }
            // The last stage of a step ending on a breakpoint sees the left limit.
            if landed {
                sys.rhs_left(t_next, tmp, hist, k4);
            } else {
                sys.rhs(t_next, tmp, hist, k4);
            }
            for i in 0..n {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            self.t = t_next;
            self.steps += 1;
            if landed {
                // The left branch of the derivative ends the piece before the breakpoint.
                hist.push_knot(t_next, x);
                sys.rhs_left(t_next, x, hist, k4);
                hist.set_last_derivative(k4);
            }
            hist.push_knot(t_next, x);
            // The derivative at the new knot (first stage of the next step) completes the piece.
            sys.rhs(t_next, x, hist, k1);
            hist.set_last_derivative(k1);
            if observe(sys, t_next, x, hist) == Flow::Stop {
                return Flow::Stop;
            }
            // The observer may have rescaled the history: keep x and k1 consistent with it.
            let last = hist.t.len() - 1;
            x.copy_from_slice(&hist.x[last * n..(last + 1) * n]);
            k1.copy_from_slice(&hist.dx[last * n..(last + 1) * n]);
        }
        Flow::Continue
    }
}

/// Integrates `sys` from `t = 0` (state `hist`'s initial value) to `t_end` with RK4 and the
/// given step control. After every accepted step, `observe(sys, t, x, hist)` is called; it may
/// rescale or prune the history and may stop the run. Returns the number of steps and the final
/// time.
pub fn integrate<S: DdeSystem + ?Sized>(
    sys: &mut S,
    hist: &mut History,
    t_end: f64,
    control: &StepControl,
    mut observe: impl FnMut(&S, f64, &[f64], &mut History) -> Flow,
) -> (usize, f64) {
    let mut run = Integrator::new(sys, hist);
    let bps = &control.breakpoints;
    let mut next = |t: f64| {
        let k = bps.partition_point(|&b| b <= t);
        bps.get(k).copied()
    };
    run.advance(sys, hist, t_end, control.h, &mut next, &mut observe);
    (run.steps, run.t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `x' = -x(t - 1)`, one delay.
    struct Scalar {
        tau: f64,
    }
    impl DdeSystem for Scalar {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, _x: &[f64], hist: &History, dx: &mut [f64]) {
            dx[0] = -hist.value(t - self.tau, 0);
        }
    }

    /// Method-of-steps solution of `x' = -x(t - 1)`, `x = 1` on `t <= 0`:
    /// `x(t) = sum_{k=0}^{floor(t)+1} (-1)^k (t - k + 1)^k / k!` (terms with `t - k + 1 > 0`).
    fn exact(t: f64) -> f64 {
        let mut s = 0.0;
        let mut fact = 1.0;
        for k in 0..=(t.floor() as usize + 1) {
            if k > 0 {
                fact *= k as f64;
            }
            let u = t - k as f64 + 1.0;
            if u > 0.0 {
                s += (-1f64).powi(k as i32) * u.powi(k as i32) / fact;
            }
        }
        s
    }

    fn solve(h: f64, t_end: f64, bps: bool) -> f64 {
        let mut hist = History::new(InitialHistory::constant(vec![1.0]));
        let control = StepControl {
            h,
            breakpoints: if bps {
                (1..=20).map(|k| k as f64).collect()
            } else {
                vec![]
            },
        };
        let mut sys = Scalar { tau: 1.0 };
        let (_, t) = integrate(&mut sys, &mut hist, t_end, &control, |_, _, _, _| {
            Flow::Continue
        });
        assert!((t - t_end).abs() < 1e-12);
        hist.value(t_end, 0)
    }

    #[test]
    fn exact_solution_has_the_method_of_steps_values() {
        // x(1) = 0, x(2) = -1/2, x(3) = -1/6 (hand computation of the polynomial pieces).
        assert!((exact(1.0) - 0.0).abs() < 1e-15);
        assert!((exact(2.0) + 0.5).abs() < 1e-15);
        assert!((exact(3.0) + 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn exact_on_zero_to_three_with_a_step_that_does_not_divide_the_delay() {
        // On [0, 3] the solution is piecewise polynomial of degree <= 3: RK4 with the Hermite
        // cubic history reproduces it to rounding, even with h = 0.3 (1/h not an integer).
        for &h in &[0.3, 0.07] {
            let err = (solve(h, 3.0, true) - exact(3.0)).abs();
            assert!(err < 1e-13, "h = {h}: error {err:e}");
        }
    }

    #[test]
    fn order_is_four_on_method_of_steps_solution() {
        // On [0, 8] the pieces reach degree 9, so the error is truncation: halving h must divide
        // it by about 2^4 = 16.
        let hs = [0.3, 0.15, 0.075, 0.0375];
        let errs: Vec<f64> = hs
            .iter()
            .map(|&h| (solve(h, 8.0, true) - exact(8.0)).abs())
            .collect();
        eprintln!("x' = -x(t-1) at t = 8, h = {hs:?}: errors {errs:?}");
        for w in errs.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (12.0..22.0).contains(&ratio),
                "errors {errs:?}: ratio {ratio}"
            );
        }
    }

    #[test]
    fn without_breakpoints_the_order_drops() {
        // Straddling t = 1 (derivative kink of the delayed term) costs order: the error ratio on
        // halving is well below 16. This is why the integrator lands on breakpoints.
        let hs = [0.3, 0.15, 0.075, 0.0375];
        let errs: Vec<f64> = hs
            .iter()
            .map(|&h| (solve(h, 8.0, false) - exact(8.0)).abs())
            .collect();
        eprintln!("without breakpoints, h = {hs:?}: errors {errs:?}");
        let with = (solve(0.0375, 8.0, true) - exact(8.0)).abs();
        assert!(
            errs[3] > 10.0 * with,
            "without {:e}, with {with:e}",
            errs[3]
        );
        // Geometric mean of the three halving ratios (measured about 9, against about 15.5 with
        // breakpoints).
        let mean_ratio = (errs[0] / errs[3]).powf(1.0 / 3.0);
        assert!(mean_ratio < 12.0, "mean ratio {mean_ratio}");
    }

    #[test]
    fn history_interpolates_cubics_exactly_and_prunes() {
        struct Cubic;
        impl DdeSystem for Cubic {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&mut self, t: f64, _x: &[f64], _h: &History, dx: &mut [f64]) {
                dx[0] = 3.0 * t * t;
            }
        }
        let mut hist = History::new(InitialHistory::constant(vec![0.0]));
        let control = StepControl {
            h: 0.37,
            breakpoints: vec![],
        };
        integrate(&mut Cubic, &mut hist, 10.0, &control, |_, t, _, h| {
            h.prune_before(t - 2.0);
            Flow::Continue
        });
        for &tq in &[8.1, 9.05, 9.99] {
            assert!((hist.value(tq, 0) - tq * tq * tq).abs() < 1e-9);
        }
        assert!(hist.start > 15, "pruning kept knots from {}", hist.start);
    }

    #[test]
    fn a_run_extended_to_a_breakpoint_lands_on_it() {
        // Regression: advancing to t_end = 3.6 (a breakpoint) in steps of 1.2 / 7 ended at
        // 3.5999999999999988, within rounding below it; the next advance then took the
        // breakpoint as passed and stepped over it.
        let mut sys = Scalar { tau: 1.0 };
        let mut hist = History::new(InitialHistory::constant(vec![1.0]));
        let mut run = Integrator::new(&mut sys, &mut hist);
        let bps: Vec<f64> = (1..=5).map(|k| k as f64 * 1.2).collect();
        let mut next = |t: f64| bps.iter().copied().find(|&b| b > t);
        let mut times = Vec::new();
        let mut observe = |_: &Scalar, t: f64, _: &[f64], _: &mut History| {
            times.push(t);
            Flow::Continue
        };
        for &goal in &bps {
            run.advance(
                &mut sys,
                &mut hist,
                goal,
                1.2 / 7.0,
                &mut next,
                &mut observe,
            );
        }
        for b in &bps {
            assert!(times.contains(b), "never landed on {b}: {times:?}");
        }
    }
}
