//! The delayed closed loop `w' = E w + F w(t - tau)` of a fleet: reduced (disagreement)
//! coordinates (math.md section 3) and the paper's literal eq. 54.

use super::{DelaySystem, Fleet, Formulation};

/// Builds E and F for `fleet` in the given formulation (`Reduced` or `Paper`).
pub fn closed_loop(fleet: &Fleet, formulation: Formulation) -> DelaySystem {
    let _ = (fleet, formulation);
    unimplemented!("closed loop not implemented yet")
}
