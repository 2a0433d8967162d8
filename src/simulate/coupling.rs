//! The consensus control law of paper eq. 47, shared by the linear and the ship model:
//!
//! ```text
//! u_i = -eta1 sum_j a_ij [p_i(s_ij) - p_j(s_ij) - d_ij] - eta2 sum_j a_ij [q_i(t) - q_j(t)]
//!       - eta2 b_i [q_i(t) - v_o(t)]
//! ```
//!
//! with `s_ij` the time stamp of the position data ship i uses from ship j (`t - tau` for a
//! constant delay; see [`super::profiles`]), `d_ij` the desired `p_i - p_j`, and the
//! velocities exchanged without delay, as in eq. 47 and docs/math.md section 1. The law reads
//! delayed positions from the history through the state slots the fleet model names; it knows
//! nothing of the models' state layouts.

use super::dde::{History, Limit, Loc};
use super::profiles::LinkProfile;
use crate::model::scenario::reference::Reference;

/// One directed link: ship `to` receives the position of ship `from`.
#[derive(Clone, Debug)]
pub struct Link {
    /// Receiving ship (row of the adjacency matrix).
    pub to: usize,
    /// Sending ship (column).
    pub from: usize,
    /// Weight `a_ij > 0`.
    pub weight: f64,
    /// Desired `p_to - p_from`, metres.
    pub spacing: [f64; 2],
    /// Delay behaviour of this link.
    pub profile: LinkProfile,
}

/// Eq. 47 for a whole fleet.
#[derive(Clone, Debug)]
pub struct Coupling {
    /// Number of ships.
    pub n: usize,
    /// The links, grouped by nothing in particular.
    pub links: Vec<Link>,
    /// Position gain `eta1`.
    pub eta1: f64,
    /// Velocity gain `eta2`.
    pub eta2: f64,
    /// Pinning gains `b_i`.
    pub pinning: Vec<f64>,
    /// Reference motion (its velocity `v_o(t)`).
    pub reference: Reference,
}

impl Coupling {
    /// Writes the commanded accelerations `u[i]` at time `t` (with [`Limit::Left`]: just before `t`,
    /// where a piecewise delay profile jumps), given the current positions `pos[i]` and
    /// velocities `vel[i]`, the history, and `slots(i)`: the two state components that hold
    /// ship i's position (read from the history for delayed data).
    #[allow(clippy::too_many_arguments)]
    pub fn accelerations(
        &self,
        t: f64,
        limit: Limit,
        pos: &[[f64; 2]],
        vel: &[[f64; 2]],
        hist: &History,
        slots: impl Fn(usize) -> [usize; 2],
        u: &mut [[f64; 2]],
    ) {
        let vo = self.reference.velocity(t);
        for i in 0..self.n {
            let b = self.pinning[i];
            u[i][0] = -self.eta2 * b * (vel[i][0] - vo[0]);
            u[i][1] = -self.eta2 * b * (vel[i][1] - vo[1]);
        }
        let mut cache: Option<(f64, Loc)> = None;
        for l in &self.links {
            let s = l.profile.source_time_side(t, limit);
            let (pi, pj) = if s >= t - 1e-12 {
                // No delay: the current state.
                (pos[l.to], pos[l.from])
            } else {
                let loc = match cache {
                    Some((cs, loc)) if cs == s => loc,
                    _ => {
                        let loc = hist.locate(s);
                        cache = Some((s, loc));
                        loc
                    }
                };
                let (a, b) = (slots(l.to), slots(l.from));
                (
                    [hist.value_at(&loc, a[0]), hist.value_at(&loc, a[1])],
                    [hist.value_at(&loc, b[0]), hist.value_at(&loc, b[1])],
                )
            };
            let (i, j, a) = (l.to, l.from, l.weight);
            u[i][0] -= a
                * (self.eta1 * (pi[0] - pj[0] - l.spacing[0])
                    + self.eta2 * (vel[i][0] - vel[j][0]));
            u[i][1] -= a
                * (self.eta1 * (pi[1] - pj[1] - l.spacing[1])
                    + self.eta2 * (vel[i][1] - vel[j][1]));
        }
    }
}
