//! The coordinates of a covering's boxes, and what a box means in each (docs/math.md
//! section 5b).
//!
//! - [`Chart::Delay`]: boxes in `(omega, tau)` over `[0, Omega] x [0, h]`, the form of the
//!   theorem. Over a box, `|e^{-j omega tau} - e^{-j omega_c tau_c}| <= |omega tau - omega_c
//!   tau_c| <= d_omega (tau_c + d_tau) + omega_c d_tau` (`|e^{-ja} - e^{-jb}| <= |a - b|`), so the
//!   phase's variation grows with the frequency.
//! - [`Chart::Phase`] (the default): boxes in `(omega, theta)`, `theta = omega tau` the phase of
//!   the delayed term. For a fixed `omega`, `{e^{-j omega tau} : tau in [0, h]}` is the arc of
//!   phases `[0, min(omega h, 2 pi)]`, so it suffices to cover
//!   `{(omega, theta) : 0 <= omega <= Omega, 0 <= theta <= min(omega h, 2 pi)}`. The root
//!   rectangle is `[0, Omega] x [0, Theta]` with `Theta = min(up(Omega h), 2 pi rounded up)`; a
//!   box with `theta_lo > up(omega_hi h)` lies above the line `theta = omega h` and is
//!   [`super::tree::Node::Outside`] (nothing to prove). The variation over a box is just
//!   `d_theta`, independent of the frequency, and every frequency above `2 pi / h` needs one
//!   period of phase instead of `omega h / (2 pi)` of them.
//!
//! In both charts a box whose disk in z would have a radius of at least 1 is proven for the
//! whole unit disk `|z| <= 1` instead (centre 0, radius 1): every delay at once, at high
//! frequencies where `j omega I - E` dominates `F`.

use serde::{Deserialize, Serialize};

use super::boxproof::{BoxBound, ZBall};
use super::cis::cis_neg;
use super::round::{add_up, mul_up, U};
use super::tree::{Node, Rect};
use num_complex::Complex64 as C64;

/// `2 pi` rounded up: `fl(2 pi) = 6.283185307179586232 < 2 pi`, and its successor is above.
pub const TWO_PI_UP: f64 = 6.283_185_307_179_587;

/// The coordinates of the boxes (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Chart {
    /// `(omega, theta)`, `theta = omega tau`, over the region below `theta = omega h`.
    #[default]
    Phase,
    /// `(omega, tau)` over `[0, Omega] x [0, h]`.
    Delay,
}

/// A box's centre and half-widths, and the disk of `z` it needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxGeometry {
    /// Centre frequency.
    pub omega_c: f64,
    /// Frequency half-width, rounded up.
    pub d_omega: f64,
    /// The values of `z = e^{-j theta}` the box covers.
    pub z: ZBall,
    /// Of the disk's radius, the part due to the frequency half-width (delay chart), and the
    /// part due to the second half-width (for the split choice only).
    pub z_parts: (f64, f64),
}

/// Centre and an upper bound of the half-width of `[a, b]` (`a <= b`).
fn center(a: f64, b: f64) -> (f64, f64) {
    let c = a + (b - a) * 0.5;
    let r = (b - c).abs().next_up().max((c - a).abs().next_up());
    (c, r)
}

impl Chart {
    /// The root rectangle for the frequency bound `omega` and the delay `h`.
    pub fn root(self, omega: f64, h: f64) -> Rect {
        let top = match self {
            Chart::Phase => mul_up(omega, h).min(TWO_PI_UP),
            Chart::Delay => h,
        };
        Rect {
            omega: (0.0, omega),
            second: (0.0, top),
        }
    }

    /// The name of the second coordinate, for messages.
    pub fn second_name(self) -> &'static str {
        match self {
            Chart::Phase => "theta",
            Chart::Delay => "tau",
        }
    }

    /// True when every point of `r` lies outside the region to cover (phase chart: above the
    /// line `theta = omega h`, proven with `omega_hi h` rounded up). Never in the delay chart.
    pub fn outside(self, r: &Rect, h: f64) -> bool {
        match self {
            Chart::Phase => r.second.0 > mul_up(r.omega.1, h),
            Chart::Delay => false,
        }
    }

    /// The centre, half-widths and disk of `z` of the box `r` (module documentation).
    pub fn geometry(self, r: &Rect) -> BoxGeometry {
        let (omega_c, d_omega) = center(r.omega.0, r.omega.1);
        let (s_c, d_s) = center(r.second.0, r.second.1);
        let (theta_c, theta_err, from_omega, from_second) = match self {
            Chart::Phase => (s_c, 0.0, 0.0, d_s),
            Chart::Delay => {
                let theta = omega_c * s_c;
                (
                    theta,
                    mul_up(U, theta.abs()),
                    mul_up(d_omega, add_up(s_c.abs(), d_s)),
                    mul_up(omega_c.abs(), d_s),
                )
            }
        };
        let (zc, cis_err) = cis_neg(theta_c);
        let radius = add_up(add_up(from_omega, from_second), add_up(theta_err, cis_err));
        let z = if radius < 1.0 {
            ZBall { center: zc, radius }
        } else {
            ZBall {
                center: C64::new(0.0, 0.0),
                radius: 1.0,
            }
        };
        BoxGeometry {
            omega_c,
            d_omega,
            z,
            z_parts: (from_omega, from_second),
        }
    }

    /// The axis to split an unproven box along: the one whose half-width contributes more to
    /// the bound (`d_omega |X|` plus its share of the z radius times `|X F|`, against the second
    /// share); when `X` could not be formed, the side that is longer relative to the root.
    pub fn split_axis(self, g: &BoxGeometry, b: &BoxBound, r: &Rect, root: &Rect) -> Node {
        let w_omega = g.d_omega * b.x_norm + g.z_parts.0 * b.xf_norm;
        let w_second = g.z_parts.1 * b.xf_norm;
        if w_omega.is_finite() && w_second.is_finite() {
            if w_omega >= w_second {
                Node::SplitOmega
            } else {
                Node::SplitSecond
            }
        } else {
            let rel =
                |(a, b): (f64, f64), (c, d): (f64, f64)| (b - a) / (d - c).max(f64::MIN_POSITIVE);
            if rel(r.omega, root.omega) >= rel(r.second, root.second) {
                Node::SplitOmega
            } else {
                Node::SplitSecond
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_phase_chart_excludes_only_boxes_above_the_line() {
        let h = 2.0;
        let above = Rect {
            omega: (0.0, 1.0),
            second: (2.0f64.next_up().next_up(), 3.0),
        };
        assert!(Chart::Phase.outside(&above, h));
        // Touching the line theta = omega h at (1, 2): not outside.
        let touching = Rect {
            omega: (0.0, 1.0),
            second: (2.0, 3.0),
        };
        assert!(!Chart::Phase.outside(&touching, h));
        assert!(!Chart::Delay.outside(&above, h));
        let root = Chart::Phase.root(10.0, 2.0);
        assert_eq!(root.second.1, TWO_PI_UP);
        // 2 pi = 2 fl(pi) + 2.449e-16 + ..., below the successor of 2 fl(pi) (ulp 8.9e-16).
        let two_pi = std::hint::black_box(2.0 * std::f64::consts::PI);
        assert_eq!(TWO_PI_UP, two_pi.next_up());
        assert_eq!(Chart::Phase.root(1.0, 2.0).second.1, 2.0f64.next_up());
        assert_eq!(Chart::Delay.root(10.0, 2.0).second, (0.0, 2.0));
    }

    /// Every point of a box is within the disk its geometry claims (sampled densely).
    #[test]
    fn the_disk_of_z_contains_the_box() {
        for chart in [Chart::Phase, Chart::Delay] {
            let r = Rect {
                omega: (1.25, 1.5),
                second: (0.75, 0.875),
            };
            let g = chart.geometry(&r);
            for i in 0..=20 {
                for k in 0..=20 {
                    let w = r.omega.0 + (r.omega.1 - r.omega.0) * i as f64 / 20.0;
                    let s = r.second.0 + (r.second.1 - r.second.0) * k as f64 / 20.0;
                    let theta = if chart == Chart::Phase { s } else { w * s };
                    let z = C64::new(theta.cos(), -theta.sin());
                    assert!((z - g.z.center).norm() <= g.z.radius, "{chart:?} {w} {s}");
                    assert!((w - g.omega_c).abs() <= g.d_omega);
                }
            }
        }
        // A box spanning the whole circle is proven for the unit disk.
        let wide = Chart::Phase.geometry(&Rect {
            omega: (5.0, 6.0),
            second: (0.0, TWO_PI_UP),
        });
        assert_eq!(
            wide.z,
            ZBall {
                center: C64::new(0.0, 0.0),
                radius: 1.0
            }
        );
    }
}
