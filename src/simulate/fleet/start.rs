//! The initial state of a fleet simulation: each ship's start (the scenario's, or a
//! deterministic default spread around the formation slots) and the history before `t = 0`
//! (every ship moving at its initial velocity), written through the model's own layout, in
//! the frame of the fleet's mean start position (see `fleet`).

use super::super::dde::InitialHistory;
use super::super::fleet_model::{FleetModel, ShipStart};
use crate::format::short;
use crate::model::scenario::Scenario;

/// Each ship's start: the scenario's `initial`, or the default start.
pub(super) fn ship_starts(n: usize, offsets: &[[f64; 2]], scenario: &Scenario) -> Vec<ShipStart> {
    match &scenario.initial {
        Some(v) => v
            .iter()
            .map(|s| ShipStart {
                position: s.position,
                speed: s.speed,
                heading: s.heading,
            })
            .collect(),
        None => default_starts(n, offsets, scenario),
    }
}

/// Default start when the scenario gives none: ships around their formation slots at 10-20 m,
/// speeds and headings spread around the reference (deterministic).
fn default_starts(n: usize, offsets: &[[f64; 2]], scenario: &Scenario) -> Vec<ShipStart> {
    let vo = scenario.reference.velocity(0.0);
    let speed = vo[0].hypot(vo[1]).max(0.5);
    let heading = vo[1].atan2(vo[0]);
    (0..n)
        .map(|i| {
            let th = 2.0 * std::f64::consts::PI * i as f64 / n as f64 + 0.5;
            let r = 10.0 + 5.0 * (i % 3) as f64;
            ShipStart {
                position: [offsets[i][0] + r * th.cos(), offsets[i][1] + r * th.sin()],
                speed: speed * (1.0 + 0.2 * (i as f64 + 1.0).sin()),
                heading: heading + 0.4 * (1.7 * i as f64 + 0.3).sin(),
            }
        })
        .collect()
}

/// The state at `t = 0` and the constant-velocity history before it.
pub(super) fn initial_history(model: &dyn FleetModel, starts: &[ShipStart]) -> InitialHistory {
    let dim = model.dim();
    let mut x0 = vec![0.0; dim];
    let mut slope = vec![0.0; dim];
    for (i, s) in starts.iter().enumerate() {
        model.start(i, s, &mut x0, &mut slope);
    }
    InitialHistory { x0, slope }
}

/// Where the drawn reference path starts: the scenario's `reference.start`, else the mean
/// initial position.
pub(super) fn reference_start(starts: &[ShipStart], scenario: &Scenario) -> [f64; 2] {
    let n = starts.len() as f64;
    scenario.reference.start.unwrap_or_else(|| {
        starts.iter().fold([0.0, 0.0], |a, s| {
            [a[0] + s.position[0] / n, a[1] + s.position[1] / n]
        })
    })
}

/// The fleet's mean start position: the origin of the simulation's frame.
pub(super) fn origin(starts: &[ShipStart]) -> [f64; 2] {
    let n = starts.len() as f64;
    starts.iter().fold([0.0, 0.0], |a, s| {
        [a[0] + s.position[0] / n, a[1] + s.position[1] / n]
    })
}

/// The starts in the frame of `origin`.
pub(super) fn relative(starts: &[ShipStart], origin: [f64; 2]) -> Vec<ShipStart> {
    starts
        .iter()
        .map(|s| ShipStart {
            position: [s.position[0] - origin[0], s.position[1] - origin[1]],
            ..*s
        })
        .collect()
}

/// A note when the start positions are so far from 0 that a double resolves them only to a
/// sizeable fraction of the threshold (the run itself is exact in its frame; the file's
/// numbers and the written positions are not).
pub(super) fn precision_note(starts: &[ShipStart], threshold: f64) -> Option<String> {
    let far = starts
        .iter()
        .flat_map(|s| s.position)
        .map(f64::abs)
        .fold(0.0, f64::max);
    let resolution = far * f64::EPSILON;
    (resolution > 0.01 * threshold).then(|| {
        format!(
            "positions near {} m are resolved only to {} m in double precision: the simulation runs relative to the fleet's mean start position, so the formation is resolved, but the positions in the file and in the CSV/SVG output carry that rounding",
            short(far),
            short(resolution)
        )
    })
}
