//! `e^{-j theta}` with a rigorous error bound, without trusting the platform's `sin` and `cos`
//! (which IEEE 754 does not require to be correctly rounded, and whose accuracy differs between
//! libm implementations).
//!
//! 1. **Reduction.** `k = round(theta / pi)` (a floating-point choice) and `r ~ theta - k pi`,
//!    computed as `(theta - k PI_HI) - k PI_LO` with `PI_HI = fl(pi)` and `PI_LO = fl(pi - PI_HI)`
//!    (Cody & Waite, *Software Manual for the Elementary Functions*, 1980, ch. 4). Each of the four
//!    operations errs by at most `u` times its result's magnitude, and
//!    `|pi - PI_HI - PI_LO| < 1e-32` (it is `3.0e-33`), so
//!    `|theta - k pi - r| <= u (|k PI_HI| + |d| + |k PI_LO| + |r|) + |k| 1e-32 = e_r`.
//!    Then `e^{-j theta} = (-1)^k e^{-j (theta - k pi)}` and, `e^{-j x}` being 1-Lipschitz,
//!    `|e^{-j (theta - k pi)} - e^{-j r}| <= e_r`.
//! 2. **Series.** For `|r| <= 1.6` (always: `|r| <= pi/2 + e_r`), `cos r` and `sin r` are summed
//!    to the terms of degree 22 and 23. The remainders of the alternating series are below
//!    `1.6^24 / 24! < 1.3e-19` and `1.6^25 / 25! < 8.2e-21`. Each term
//!    `t_i = t_{i-1} (-r^2) / ((2i - 1) 2i)` (or `/ (2i (2i + 1))`) carries at most `3i <= 33`
//!    relative roundings (one of `r^2`, shared, and two per step), so
//!    `|t_i - exact_i| <= gamma_33 |exact_i|`; the 12 terms are summed with at most 11 roundings,
//!    `gamma_11 sum |t_i|`. With `sum |exact_i| <= cosh(1.6) < 2.6` (or `sinh`), the error of each
//!    of `cos r` and `sin r` is at most `2.6 (gamma_33 + gamma_11 (1 + gamma_33)) + 1e-18`.
//!
//! The result is within `e_r + e_cos + e_sin` (about `3e-14` for `theta <= 2 pi`) of
//! `e^{-j theta}`; an input outside the range where the bound is proven returns the centre 0 and
//! the trivial radius 1 (every point of the unit circle is within 1 of 0).

use num_complex::Complex64 as C64;

use super::round::{add_up, gamma, mul_up, TINY, U};

/// `fl(pi)`.
const PI_HI: f64 = std::f64::consts::PI;
/// `fl(pi - PI_HI)`.
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;
/// `|pi - PI_HI - PI_LO| < PI_REST`.
const PI_REST: f64 = 1e-32;
/// Largest `|theta|` reduced (beyond it `k` would not be an exact integer in binary64).
pub const MAX_PHASE: f64 = 1e12;
/// Terms of each series after the first.
const TERMS: usize = 11;
/// Bound of both series' remainders for `|r| <= 1.6`.
const REMAINDER: f64 = 1e-18;
/// `cosh(1.6) = 2.5775 < 2.6`, `sinh(1.6) = 2.3756 < 2.6`.
const SERIES_SCALE: f64 = 2.6;

/// `e^{-j theta}` for a binary64 `theta`, and a rigorous bound `e` with
/// `|e^{-j theta} - z| <= e` for the exact real number `theta`.
pub fn cis_neg(theta: f64) -> (C64, f64) {
    if !theta.is_finite() || theta.abs() > MAX_PHASE {
        return (C64::new(0.0, 0.0), 1.0);
    }
    let k = (theta / PI_HI).round();
    let a = k * PI_HI;
    let d = theta - a;
    let b = k * PI_LO;
    let r = d - b;
    let sum_abs = add_up(add_up(a.abs(), d.abs()), add_up(b.abs(), r.abs()));
    let e_r = add_up(
        mul_up(mul_up(U, 1.0 + 4.0 * U), sum_abs),
        add_up(mul_up(k.abs(), PI_REST), TINY),
    );
    if r.abs() > 1.6 - e_r {
        return (C64::new(0.0, 0.0), 1.0);
    }
    let s = -(r * r);
    let (mut tc, mut ts) = (1.0f64, r);
    let (mut c, mut sn) = (1.0f64, r);
    for i in 1..=TERMS {
        let m = 2.0 * i as f64;
        tc = tc * s / ((m - 1.0) * m);
        ts = ts * s / (m * (m + 1.0));
        c += tc;
        sn += ts;
    }
    let g33 = gamma(3 * TERMS);
    let g11 = gamma(TERMS);
    let per = add_up(
        mul_up(SERIES_SCALE, add_up(g33, mul_up(g11, 1.0 + g33))),
        add_up(REMAINDER, TINY),
    );
    let err = add_up(e_r, mul_up(2.0, per));
    // e^{-j r} = cos r - j sin r; (-1)^k is exact.
    let sign = if (k as i64) % 2 == 0 { 1.0 } else { -1.0 };
    (C64::new(sign * c, -sign * sn), err)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the platform's sin/cos (accurate to about an ulp on every libm in use), with the
    /// proven radius: the bound must hold and must be small.
    #[test]
    fn agrees_with_libm_within_the_proven_radius() {
        let mut worst = 0.0f64;
        for i in 0..=20_000 {
            let theta = i as f64 * 7.0e-4 + if i % 3 == 0 { 1e-300 } else { 0.0 };
            let (z, e) = cis_neg(theta);
            let want = C64::new(theta.cos(), -theta.sin());
            let dist = (z - want).norm();
            assert!(dist <= e, "theta {theta}: |z - libm| = {dist:e} > {e:e}");
            assert!(e < 1e-13, "theta {theta}: radius {e:e}");
            worst = worst.max(dist);
        }
        assert!(worst < 1e-15, "{worst:e}");
        // Large phases (the delay chart) and negative ones stay bounded.
        for &theta in &[1e3, 12345.678, 1e6, -2.5, -1e4] {
            let (z, e) = cis_neg(theta);
            let want = C64::new(theta.cos(), -theta.sin());
            assert!((z - want).norm() <= e, "{theta}");
            assert!(e < 1e-9, "{theta}: {e:e}");
        }
    }

    #[test]
    fn out_of_range_inputs_get_the_trivial_disk() {
        for theta in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e300] {
            assert_eq!(cis_neg(theta), (C64::new(0.0, 0.0), 1.0));
        }
    }

    /// Known values: e^{-j pi/2} = -j, e^{-j pi} = -1 (pi as a binary64 is not pi, so the
    /// results differ from the exact values by about 1.2e-16, within the radius).
    #[test]
    fn known_points() {
        let (z, e) = cis_neg(std::f64::consts::FRAC_PI_2);
        assert!((z - C64::new(0.0, -1.0)).norm() <= e + 1e-16);
        let (z, e) = cis_neg(std::f64::consts::PI);
        assert!((z - C64::new(-1.0, 0.0)).norm() <= e + 1e-16);
        let (z, e) = cis_neg(0.0);
        assert_eq!(z, C64::new(1.0, 0.0));
        assert!(e < 1e-13);
    }
}
