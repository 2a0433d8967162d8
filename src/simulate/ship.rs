//! The nonlinear ship model of the paper: unicycle kinematics `x' = v cos psi`,
//! `y' = v sin psi` with the first-order speed response of eq. 33, `v' = (v^c - v) / tau_v`,
//! and heading response of eq. 30, `psi' = (psi^c - psi) / tau_psi`, driven by the commands of
//! eqs. 48-51 computed from the consensus accelerations `u^x, u^y` of eq. 47:
//!
//! ```text
//! v^c   = v - c_i (v - v^d) + tau_v (u^x cos psi + u^y sin psi)                (50)
//! psi^c = psi - b_i (psi - psi^q) + tau_psi / v (u^y cos psi - u^x sin psi)    (51)
//! ```
//!
//! With `c_i = b_i = 0` (eqs. 48-49) and no limit active, `d/dt (v cos psi) = u^x` and
//! `d/dt (v sin psi) = u^y` exactly (docs/math.md section 8): the ship model is the double integrator
//! while `v > 0`. Beyond that regime the model adds: commanded-speed limits (clamp of `v^c`),
//! an acceleration limit on `|v'|`, a turn-rate limit on `|psi'|`, and a guard for eq. 49's
//! division by `v` (below `speed_guard` it divides by the guard, keeping the sign of v).
//! This module owns its state layout: ship i is `[x, y, v, psi]` at `4 i .. 4 i + 4`; everything
//! else goes through [`FleetModel`].

use super::coupling::Coupling;
use super::dde::{DdeSystem, History, Limit};
use super::fleet_model::{FleetModel, ShipStart};
use crate::model::scenario::{ModelKind, ShipParams};

/// Wraps an angle to `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::PI;
    let mut r = (a + PI).rem_euclid(2.0 * PI) - PI;
    if r <= -PI {
        r += 2.0 * PI;
    }
    r
}

/// States per ship: `x, y, v, psi`.
const PER_SHIP: usize = 4;
const X: usize = 0;
const Y: usize = 1;
const V: usize = 2;
const PSI: usize = 3;

fn slot(i: usize, k: usize) -> usize {
    PER_SHIP * i + k
}

fn position_slots(i: usize) -> [usize; 2] {
    [slot(i, X), slot(i, Y)]
}

/// Unicycle fleet under eq. 47 and eqs. 48-51.
pub struct ShipFleet {
    /// The control law.
    pub coupling: Coupling,
    /// Time constants and limits.
    pub params: ShipParams,
    pos: Vec<[f64; 2]>,
    vel: Vec<[f64; 2]>,
    u: Vec<[f64; 2]>,
}

impl ShipFleet {
    /// Wraps a control law and ship parameters.
    pub fn new(coupling: Coupling, params: ShipParams) -> Self {
        let n = coupling.n;
        ShipFleet {
            coupling,
            params,
            pos: vec![[0.0; 2]; n],
            vel: vec![[0.0; 2]; n],
            u: vec![[0.0; 2]; n],
        }
    }
}

impl DdeSystem for ShipFleet {
    fn dim(&self) -> usize {
        PER_SHIP * self.coupling.n
    }

    fn rhs(&mut self, t: f64, x: &[f64], hist: &History, dx: &mut [f64]) {
        self.eval(t, Limit::At, x, hist, dx);
    }

    fn rhs_left(&mut self, t: f64, x: &[f64], hist: &History, dx: &mut [f64]) {
        self.eval(t, Limit::Left, x, hist, dx);
    }
}

impl ShipFleet {
    /// The right-hand side at `t` (with [`Limit::Left`]: just before `t`).
    fn eval(&mut self, t: f64, limit: Limit, x: &[f64], hist: &History, dx: &mut [f64]) {
        let n = self.coupling.n;
        for i in 0..n {
            let (v, psi) = (x[slot(i, V)], x[slot(i, PSI)]);
            self.pos[i] = [x[slot(i, X)], x[slot(i, Y)]];
            self.vel[i] = [v * psi.cos(), v * psi.sin()];
        }
        self.coupling.accelerations(
            t,
            limit,
            &self.pos,
            &self.vel,
            hist,
            position_slots,
            &mut self.u,
        );
        let p = &self.params;
        let vo = self.coupling.reference.velocity(t);
        let v_desired = (vo[0] * vo[0] + vo[1] * vo[1]).sqrt();
        let psi_desired = vo[1].atan2(vo[0]);
        for i in 0..n {
            let (v, psi) = (x[slot(i, V)], x[slot(i, PSI)]);
            let (c, s) = (psi.cos(), psi.sin());
            let [ux, uy] = self.u[i];
            // Eq. 50, then the commanded-speed limits.
            let mut vc = v - p.speed_gain * (v - v_desired) + p.tau_v * (ux * c + uy * s);
            if let Some(lo) = p.speed_min {
                vc = vc.max(lo);
            }
            if let Some(hi) = p.speed_max {
                vc = vc.min(hi);
            }
            // Eq. 33 and the acceleration limit.
            let mut vdot = (vc - v) / p.tau_v;
            if let Some(a) = p.accel_max {
                vdot = vdot.clamp(-a, a);
            }
            // Eq. 51 with the guarded division, then eq. 30 and the turn-rate limit.
            let vg = if v.abs() >= p.speed_guard {
                v
            } else {
                p.speed_guard.copysign(v)
            };
            let psic = psi - p.heading_gain * wrap_angle(psi - psi_desired)
                + p.tau_psi / vg * (uy * c - ux * s);
            let mut psidot = (psic - psi) / p.tau_psi;
            if let Some(r) = p.turn_rate_max {
                psidot = psidot.clamp(-r, r);
            }
            dx[slot(i, X)] = v * c;
            dx[slot(i, Y)] = v * s;
            dx[slot(i, V)] = vdot;
            dx[slot(i, PSI)] = psidot;
        }
    }
}

impl FleetModel for ShipFleet {
    fn kind(&self) -> ModelKind {
        ModelKind::Ship
    }

    fn ships(&self) -> usize {
        self.coupling.n
    }

    fn start(&self, i: usize, start: &ShipStart, x0: &mut [f64], slope: &mut [f64]) {
        let q = start.velocity();
        x0[slot(i, X)] = start.position[0];
        x0[slot(i, Y)] = start.position[1];
        x0[slot(i, V)] = start.speed;
        x0[slot(i, PSI)] = start.heading;
        slope[slot(i, X)] = q[0];
        slope[slot(i, Y)] = q[1];
    }

    fn position(&self, x: &[f64], i: usize) -> [f64; 2] {
        [x[slot(i, X)], x[slot(i, Y)]]
    }

    fn velocity(&self, x: &[f64], i: usize) -> [f64; 2] {
        let (v, psi) = (x[slot(i, V)], x[slot(i, PSI)]);
        [v * psi.cos(), v * psi.sin()]
    }

    fn heading(&self, x: &[f64], i: usize) -> f64 {
        wrap_angle(x[slot(i, PSI)])
    }
}

#[cfg(test)]
mod tests {
    use super::wrap_angle;

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        use std::f64::consts::PI;
        for &(a, w) in &[
            (0.0, 0.0),
            (3.0 * PI, PI),
            (-PI, PI),
            (7.0, 7.0 - 2.0 * PI),
            (-4.0, -4.0 + 2.0 * PI),
        ] {
            assert!(
                (wrap_angle(a) - w).abs() < 1e-12,
                "{a} -> {}",
                wrap_angle(a)
            );
        }
    }
}
