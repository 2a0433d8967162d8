//! The ship model's parameters and limits as a scenario gives them (`scenario.ship`); the model
//! itself is `crate::simulate::ship`.

/// Parameters and limits of the ship model (paper eqs. 30, 33, 48-51).
#[derive(Clone, Debug, PartialEq)]
pub struct ShipParams {
    /// Speed response time constant `tau_v` of eq. 33, s (default 1).
    pub tau_v: f64,
    /// Heading response time constant `tau_psi` of eq. 30, s (default 1).
    pub tau_psi: f64,
    /// Lowest commanded speed, m/s (default: none).
    pub speed_min: Option<f64>,
    /// Highest commanded speed, m/s (default: none).
    pub speed_max: Option<f64>,
    /// Largest |v'|, m/s^2 (default: none).
    pub accel_max: Option<f64>,
    /// Largest |psi'|, rad/s (default: none).
    pub turn_rate_max: Option<f64>,
    /// Eq. 49 divides by v: below this |v| (m/s) it divides by the guard instead (default 0.05).
    pub speed_guard: f64,
    /// `c_i` of eq. 50, the pull of the speed toward the reference speed (default 0: off).
    pub speed_gain: f64,
    /// `b_i` of eq. 51, the pull of the heading toward the reference heading (default 0: off).
    pub heading_gain: f64,
}

impl Default for ShipParams {
    fn default() -> Self {
        ShipParams {
            tau_v: default_tau(),
            tau_psi: default_tau(),
            speed_min: None,
            speed_max: None,
            accel_max: None,
            turn_rate_max: None,
            speed_guard: default_guard(),
            speed_gain: 0.0,
            heading_gain: 0.0,
        }
    }
}

fn default_tau() -> f64 {
    1.0
}
fn default_guard() -> f64 {
    0.05
}
