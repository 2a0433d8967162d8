//! What a fleet simulation measures after every step: each ship's formation error, the fleet
//! mean, velocity and heading disagreement, the lowest speed, and (when asked) the sampled time
//! series; it stops the run when the state leaves the floating-point range. Ship quantities are
//! read through the [`FleetModel`], never from the state layout. Memory stays bounded whatever
//! the length of the run: the fleet error and the velocity disagreement are kept as
//! [`Trace`]s, the series only when recording (capped by the plan).

use super::super::dde::Flow;
use super::super::fleet_model::FleetModel;
use super::super::metrics::{self, Trace};
use super::super::outcome::Series;
use crate::model::scenario::reference::Reference;

/// Bins kept per traced signal.
const TRACE_BINS: usize = 1 << 16;

/// Per-step measurements of a run.
pub(super) struct Observer<'a> {
    offsets: &'a [[f64; 2]],
    reference: &'a Reference,
    /// Start of the drawn reference path, relative to the simulation's origin.
    ref_start: [f64; 2],
    record: bool,
    sample_dt: f64,
    next_sample: f64,
    threshold: f64,
    pos: Vec<[f64; 2]>,
    vel: Vec<[f64; 2]>,
    /// Headings at the last observation, rad.
    pub heading: Vec<f64>,
    /// Per-ship formation errors at the last observation, m.
    pub errors: Vec<f64>,
    /// Largest formation error of each ship, m.
    pub ship_max: Vec<f64>,
    /// Lowest speed of any ship, m/s.
    pub min_speed: f64,
    /// Fleet mean formation error, m.
    pub error: Trace,
    /// Velocity disagreement, m/s.
    pub velocity: Trace,
    /// First time from which the fleet error has stayed below the threshold.
    pub below_since: Option<f64>,
    /// Whether the run was stopped because the state left the floating-point range.
    pub blew_up: bool,
    /// The sampled series (filled only when recording).
    pub series: Series,
}

impl<'a> Observer<'a> {
    /// An observer for the ships at `offsets`; `record` keeps a sample every `sample_dt`
    /// seconds, positions relative to `origin`.
    pub fn new(
        offsets: &'a [[f64; 2]],
        reference: &'a Reference,
        ref_start: [f64; 2],
        origin: [f64; 2],
        threshold: f64,
        record: bool,
        sample_dt: f64,
    ) -> Self {
        let n = offsets.len();
        Observer {
            offsets,
            reference,
            ref_start,
            record,
            sample_dt,
            next_sample: 0.0,
            threshold,
            pos: vec![[0.0; 2]; n],
            vel: vec![[0.0; 2]; n],
            heading: vec![0.0; n],
            errors: vec![0.0; n],
            ship_max: vec![0.0; n],
            min_speed: f64::INFINITY,
            error: Trace::new(TRACE_BINS),
            velocity: Trace::new(TRACE_BINS),
            below_since: None,
            blew_up: false,
            series: Series {
                pos: vec![Vec::new(); n],
                vel: vec![Vec::new(); n],
                heading: vec![Vec::new(); n],
                error: vec![Vec::new(); n],
                origin,
                ..Default::default()
            },
        }
    }

    /// Measures state `x` at time `t`; `Stop` when it left the floating-point range.
    pub fn observe(&mut self, model: &dyn FleetModel, t: f64, x: &[f64]) -> Flow {
        let n = self.pos.len();
        for i in 0..n {
            self.pos[i] = model.position(x, i);
            self.vel[i] = model.velocity(x, i);
            self.heading[i] = model.heading(x, i);
            self.min_speed = self.min_speed.min(self.vel[i][0].hypot(self.vel[i][1]));
        }
        metrics::formation_errors(&self.pos, self.offsets, &mut self.errors);
        let fleet_err = self.errors.iter().sum::<f64>() / n as f64;
        for i in 0..n {
            self.ship_max[i] = self.ship_max[i].max(self.errors[i]);
        }
        let vd = metrics::velocity_disagreement(&self.vel);
        self.error.push(t, fleet_err);
        self.velocity.push(t, vd);
        if fleet_err < self.threshold {
            self.below_since.get_or_insert(t);
        } else {
            self.below_since = None;
        }
        if self.record && t >= self.next_sample - 1e-9 {
            self.next_sample = t + self.sample_dt;
            let s = &mut self.series;
            s.t.push(t);
            for i in 0..n {
                s.pos[i].push(self.pos[i]);
                s.vel[i].push(self.vel[i]);
                s.heading[i].push(self.heading[i]);
                s.error[i].push(self.errors[i]);
            }
            s.fleet_error.push(fleet_err);
            s.velocity_disagreement.push(vd);
            s.heading_disagreement
                .push(metrics::heading_disagreement(&self.heading));
            let d = self.reference.displacement(t);
            s.reference
                .push([self.ref_start[0] + d[0], self.ref_start[1] + d[1]]);
        }
        if !(fleet_err.is_finite() && fleet_err < 1e12 && x.iter().all(|v| v.is_finite())) {
            self.blew_up = true;
            return Flow::Stop;
        }
        Flow::Continue
    }
}
