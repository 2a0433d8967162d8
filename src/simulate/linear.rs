//! The linear fleet model: a double integrator per axis (paper eq. 13 with the control of
//! eq. 47; math.md section 1), exactly the system the certificate is about:
//! `p_i' = q_i`, `q_i' = u_i`. State of ship i: `[x, y, vx, vy]` at `4 i .. 4 i + 4`.

use super::coupling::Coupling;
use super::dde::{DdeSystem, History};

/// Double-integrator fleet under eq. 47.
pub struct LinearFleet {
    /// The control law.
    pub coupling: Coupling,
    vel: Vec<f64>,
    u: Vec<f64>,
}

impl LinearFleet {
    /// Wraps a control law.
    pub fn new(coupling: Coupling) -> Self {
        let n = coupling.n;
        LinearFleet {
            coupling,
            vel: vec![0.0; 2 * n],
            u: vec![0.0; 2 * n],
        }
    }
}

impl DdeSystem for LinearFleet {
    fn dim(&self) -> usize {
        4 * self.coupling.n
    }

    fn rhs(&mut self, t: f64, x: &[f64], hist: &History, dx: &mut [f64]) {
        let n = self.coupling.n;
        for i in 0..n {
            self.vel[2 * i] = x[4 * i + 2];
            self.vel[2 * i + 1] = x[4 * i + 3];
        }
        self.coupling
            .accelerations(t, x, &self.vel, hist, &mut self.u);
        for i in 0..n {
            dx[4 * i] = x[4 * i + 2];
            dx[4 * i + 1] = x[4 * i + 3];
            dx[4 * i + 2] = self.u[2 * i];
            dx[4 * i + 3] = self.u[2 * i + 1];
        }
    }
}
