//! The one interface every fleet model implements ([`FleetModel`]), so that the fleet
//! simulation, the consensus law of eq. 47 and the observers never compute where a ship's
//! quantities sit in the state vector: each model owns its state layout. Two models implement
//! it: the double integrator of docs/math.md section 1 ([`super::linear`], exactly the certified
//! system) and the unicycle ship of paper eqs. 30, 33, 48-51 ([`super::ship`], docs/math.md section 8).

use super::dde::DdeSystem;
use crate::model::scenario::ModelKind;

/// Where a ship starts: position, speed over ground and heading at `t = 0`. Before `t = 0`
/// every ship is taken to have moved at this constant velocity (the history the delayed
/// positions read).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShipStart {
    /// Position `[x, y]`, metres (in the simulation's frame: see `fleet`).
    pub position: [f64; 2],
    /// Speed, m/s.
    pub speed: f64,
    /// Heading, radians (0 = +x axis, counter-clockwise).
    pub heading: f64,
}

impl ShipStart {
    /// The velocity `speed (cos heading, sin heading)`, m/s.
    pub fn velocity(&self) -> [f64; 2] {
        [
            self.speed * self.heading.cos(),
            self.speed * self.heading.sin(),
        ]
    }
}

/// A fleet model: a delay system over the whole fleet's state plus the map between that state
/// and each ship's physical quantities.
pub trait FleetModel: DdeSystem {
    /// Which model this is.
    fn kind(&self) -> ModelKind;
    /// Number of ships.
    fn ships(&self) -> usize;
    /// Writes ship `i`'s state at `t = 0` into `x0` and its time derivative before `t = 0`
    /// (constant velocity) into `slope`.
    fn start(&self, i: usize, start: &ShipStart, x0: &mut [f64], slope: &mut [f64]);
    /// Position of ship `i` in state `x`, metres.
    fn position(&self, x: &[f64], i: usize) -> [f64; 2];
    /// Velocity of ship `i` in state `x`, m/s.
    fn velocity(&self, x: &[f64], i: usize) -> [f64; 2];
    /// Heading of ship `i` in state `x`, radians in `(-pi, pi]`.
    fn heading(&self, x: &[f64], i: usize) -> f64;
}
