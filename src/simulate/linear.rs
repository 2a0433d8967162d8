//! The linear fleet model: a double integrator per axis (paper eq. 13 with the control of
//! eq. 47; docs/math.md section 1), exactly the system the certificate is about:
//! `p_i' = q_i`, `q_i' = u_i`. This module owns its state layout: ship i is
//! `[x, y, vx, vy]` at `4 i .. 4 i + 4`; everything else goes through [`FleetModel`].

use super::coupling::Coupling;
use super::dde::{DdeSystem, History, Limit};
use super::fleet_model::{FleetModel, ShipStart};
use crate::model::scenario::ModelKind;

/// States per ship: `x, y, vx, vy`.
const PER_SHIP: usize = 4;
const X: usize = 0;
const Y: usize = 1;
const VX: usize = 2;
const VY: usize = 3;

fn slot(i: usize, k: usize) -> usize {
    PER_SHIP * i + k
}

fn position_slots(i: usize) -> [usize; 2] {
    [slot(i, X), slot(i, Y)]
}

/// Double-integrator fleet under eq. 47.
pub struct LinearFleet {
    /// The control law.
    pub coupling: Coupling,
    pos: Vec<[f64; 2]>,
    vel: Vec<[f64; 2]>,
    u: Vec<[f64; 2]>,
}

impl LinearFleet {
    /// Wraps a control law.
    pub fn new(coupling: Coupling) -> Self {
        let n = coupling.n;
        LinearFleet {
            coupling,
            pos: vec![[0.0; 2]; n],
            vel: vec![[0.0; 2]; n],
            u: vec![[0.0; 2]; n],
        }
    }
}

impl DdeSystem for LinearFleet {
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

impl LinearFleet {
    /// The right-hand side at `t` (with [`Limit::Left`]: just before `t`).
    fn eval(&mut self, t: f64, limit: Limit, x: &[f64], hist: &History, dx: &mut [f64]) {
        let n = self.coupling.n;
        for i in 0..n {
            self.pos[i] = [x[slot(i, X)], x[slot(i, Y)]];
            self.vel[i] = [x[slot(i, VX)], x[slot(i, VY)]];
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
        for i in 0..n {
            dx[slot(i, X)] = self.vel[i][0];
            dx[slot(i, Y)] = self.vel[i][1];
            dx[slot(i, VX)] = self.u[i][0];
            dx[slot(i, VY)] = self.u[i][1];
        }
    }
}

impl FleetModel for LinearFleet {
    fn kind(&self) -> ModelKind {
        ModelKind::Linear
    }

    fn ships(&self) -> usize {
        self.coupling.n
    }

    fn start(&self, i: usize, start: &ShipStart, x0: &mut [f64], slope: &mut [f64]) {
        let q = start.velocity();
        x0[slot(i, X)] = start.position[0];
        x0[slot(i, Y)] = start.position[1];
        x0[slot(i, VX)] = q[0];
        x0[slot(i, VY)] = q[1];
        slope[slot(i, X)] = q[0];
        slope[slot(i, Y)] = q[1];
    }

    fn position(&self, x: &[f64], i: usize) -> [f64; 2] {
        [x[slot(i, X)], x[slot(i, Y)]]
    }

    fn velocity(&self, x: &[f64], i: usize) -> [f64; 2] {
        [x[slot(i, VX)], x[slot(i, VY)]]
    }

    fn heading(&self, x: &[f64], i: usize) -> f64 {
        x[slot(i, VY)].atan2(x[slot(i, VX)])
    }
}
