//! The reference (virtual leader) motion of a scenario: the velocity `v_o(t)` that the pinned
//! ships track in eq. 47 (paper Cases I-III: constant, circular and sinusoidal paths) and its
//! closed-form integral, used only to draw the reference path. Eq. 47 has no reference
//! position term, so `start` places the drawn path and nothing else.

/// Shape of the reference motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ReferenceKind {
    /// Constant velocity `speed (cos heading, sin heading)`.
    #[default]
    Constant,
    /// Constant speed, heading `heading + turn_rate t` (circular motion).
    Circle,
    /// Path `x_R = x_rate t`, `y_R = amplitude sin(omega t)`, rotated by `heading`.
    Sine,
}

/// The reference (virtual leader) motion the pinned ships track.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Shape of the motion (default `constant`).
    pub kind: ReferenceKind,
    /// Reference speed `v_o`, m/s (constant and circle; default 1).
    pub speed: f64,
    /// Reference heading, radians (initial heading for circle, path rotation for sine; default 0).
    pub heading: f64,
    /// Turn rate of the circle, rad/s (default 0.01).
    pub turn_rate: f64,
    /// Along-track rate of the sine path, m/s (default 1).
    pub x_rate: f64,
    /// Amplitude of the sine path, m (default 20).
    pub amplitude: f64,
    /// Angular frequency of the sine path, rad/s (default 0.05).
    pub omega: f64,
    /// Where the drawn reference path starts, m (default: the mean initial position).
    pub start: Option<[f64; 2]>,
}

impl Default for Reference {
    fn default() -> Self {
        Reference {
            kind: ReferenceKind::Constant,
            speed: default_ref_speed(),
            heading: 0.0,
            turn_rate: default_turn_rate(),
            x_rate: default_x_rate(),
            amplitude: default_amplitude(),
            omega: default_omega(),
            start: None,
        }
    }
}

impl Reference {
    /// Reference velocity `v_o(t)`, m/s.
    pub fn velocity(&self, t: f64) -> [f64; 2] {
        match self.kind {
            ReferenceKind::Constant => [
                self.speed * self.heading.cos(),
                self.speed * self.heading.sin(),
            ],
            ReferenceKind::Circle => {
                let h = self.heading + self.turn_rate * t;
                [self.speed * h.cos(), self.speed * h.sin()]
            }
            ReferenceKind::Sine => {
                let (vx, vy) = (
                    self.x_rate,
                    self.amplitude * self.omega * (self.omega * t).cos(),
                );
                let (c, s) = (self.heading.cos(), self.heading.sin());
                [c * vx - s * vy, s * vx + c * vy]
            }
        }
    }

    /// Reference position relative to its start, `int_0^t v_o`, m (closed form).
    pub fn displacement(&self, t: f64) -> [f64; 2] {
        match self.kind {
            ReferenceKind::Constant => [
                self.speed * t * self.heading.cos(),
                self.speed * t * self.heading.sin(),
            ],
            ReferenceKind::Circle => {
                let w = self.turn_rate;
                if w.abs() < 1e-12 {
                    return [
                        self.speed * t * self.heading.cos(),
                        self.speed * t * self.heading.sin(),
                    ];
                }
                let (h0, h1) = (self.heading, self.heading + w * t);
                [
                    self.speed / w * (h1.sin() - h0.sin()),
                    -self.speed / w * (h1.cos() - h0.cos()),
                ]
            }
            ReferenceKind::Sine => {
                let (dx, dy) = (self.x_rate * t, self.amplitude * (self.omega * t).sin());
                let (c, s) = (self.heading.cos(), self.heading.sin());
                [c * dx - s * dy, s * dx + c * dy]
            }
        }
    }
}

fn default_ref_speed() -> f64 {
    1.0
}
fn default_turn_rate() -> f64 {
    0.01
}
fn default_x_rate() -> f64 {
    1.0
}
fn default_amplitude() -> f64 {
    20.0
}
fn default_omega() -> f64 {
    0.05
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_displacement_is_the_integral_of_the_velocity() {
        let r = Reference {
            kind: ReferenceKind::Circle,
            speed: 1.5,
            heading: 0.3,
            turn_rate: 0.02,
            ..Default::default()
        };
        let (mut x, mut y, n) = (0.0, 0.0, 20000);
        let dt = 100.0 / n as f64;
        for k in 0..n {
            let v = r.velocity((k as f64 + 0.5) * dt);
            x += v[0] * dt;
            y += v[1] * dt;
        }
        let d = r.displacement(100.0);
        assert!(
            (d[0] - x).abs() < 1e-6 && (d[1] - y).abs() < 1e-6,
            "{d:?} vs {x}, {y}"
        );
    }
}
