//! Rigorous eigenvalues of a circulant `L_CC` (a ring whose every ship hears the ships at the
//! same offsets with the same weights: rings with chords at fixed offsets), without an
//! eigensolver and without trusting a library's `cos` and `sin`.
//!
//! A circulant `C[i][j] = c_{(j - i) mod n}` is diagonalised by the Fourier basis: its
//! eigenvalues are exactly `lambda_k = sum_m c_m w^{m k}`, `w = e^{2 pi j / n}`, k = 0..n-1, each
//! counted once (Davis, *Circulant Matrices*, 1979, thm. 3.2.2). So each computed `lambda_k`
//! needs only a rigorous bound of its own rounding: the powers `w^{m k}` are enclosed by
//! [`unit_root`] (exact octant reduction of the angle in integers, Taylor series of `cos` and
//! `sin` on `[0, pi/4]` with every operation rounded outwards and the Lagrange remainder
//! added; interval arithmetic as in Tucker, *Validated Numerics*, 2011, ch. 3), and the sum is
//! formed in interval arithmetic. The cost is `O(n t)` for `t` nonzeros per row, against
//! `O(n^3)` for an eigendecomposition.
//!
//! `lambda_k` is exactly real when `c` is symmetric (`c_m = c_{n-m}`: the sines cancel in
//! pairs) or when `2 k = 0 mod n` (every angle a multiple of pi).

use faer::Mat;
use num_complex::Complex64 as C64;

/// A closed interval `[lo, hi]` of reals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    fn point(x: f64) -> Interval {
        Interval { lo: x, hi: x }
    }

    /// `self + o`, rounded outwards (IEEE addition is correctly rounded, so one step of
    /// `next_down`/`next_up` contains the exact sum).
    fn add(self, o: Interval) -> Interval {
        Interval {
            lo: (self.lo + o.lo).next_down(),
            hi: (self.hi + o.hi).next_up(),
        }
    }

    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }

    /// `c * self` for an exact scalar `c`, rounded outwards.
    fn scale(self, c: f64) -> Interval {
        let (a, b) = if c >= 0.0 {
            (c * self.lo, c * self.hi)
        } else {
            (c * self.hi, c * self.lo)
        };
        Interval {
            lo: a.next_down(),
            hi: b.next_up(),
        }
    }

    /// Product of two intervals of nonnegative numbers, rounded outwards.
    fn mul_nonneg(self, o: Interval) -> Interval {
        Interval {
            lo: (self.lo * o.lo).next_down().max(0.0),
            hi: (self.hi * o.hi).next_up(),
        }
    }

    /// `self / d` for an exact positive `d` and `self >= 0`, rounded outwards.
    fn div_pos(self, d: f64) -> Interval {
        Interval {
            lo: (self.lo / d).next_down().max(0.0),
            hi: (self.hi / d).next_up(),
        }
    }

    /// The midpoint and an upper bound of the half-width.
    pub fn mid_rad(self) -> (f64, f64) {
        let mid = 0.5 * self.lo + 0.5 * self.hi;
        let rad = (self.hi - mid).max(mid - self.lo).next_up();
        (mid, rad.max(0.0))
    }
}

/// Terms of the Taylor series used: the remainder after `x^21` is below `0.8^22 / 22!`,
/// about `7e-24`, for `x <= 0.8 > pi / 4`.
const TERMS: usize = 11;

/// `cos x` and `sin x` for every `x` in `[0, xmax]`, `xmax <= 0.8`, by the alternating Taylor
/// series with the remainder bound `x^(K+1) / (K+1)!` (Lagrange). Both are monotone on
/// `[0, pi/2]`, so the enclosures at the interval's ends enclose the whole range.
fn cos_sin(x: Interval) -> (Interval, Interval) {
    debug_assert!(x.lo >= 0.0 && x.hi <= 0.8);
    if x.hi == 0.0 {
        return (Interval::point(1.0), Interval::point(0.0));
    }
    let at = |x: f64| {
        // Terms x^k / k!, k = 0..2 TERMS + 1, each an enclosure.
        let xi = Interval::point(x);
        let mut term = Interval::point(1.0);
        let mut cos = Interval::point(0.0);
        let mut sin = Interval::point(0.0);
        for k in 0..2 * TERMS {
            let signed = if (k / 2) % 2 == 0 { term } else { term.neg() };
            if k % 2 == 0 {
                cos = cos.add(signed);
            } else {
                sin = sin.add(signed);
            }
            term = term.mul_nonneg(xi).div_pos((k + 1) as f64);
        }
        // `term` is now x^(2 TERMS) / (2 TERMS)!, a bound of both remainders (x <= 1).
        let r = Interval {
            lo: -term.hi,
            hi: term.hi,
        };
        (cos.add(r), sin.add(r))
    };
    let (c_hi_end, s_hi_end) = at(x.hi);
    let (c_lo_end, s_lo_end) = at(x.lo);
    (
        Interval {
            lo: c_hi_end.lo,
            hi: c_lo_end.hi.min(1.0),
        },
        Interval {
            lo: s_lo_end.lo.max(0.0),
            hi: s_hi_end.hi,
        },
    )
}

/// Enclosures of `cos(2 pi j / n)` and `sin(2 pi j / n)` for `0 <= j < n`.
pub fn unit_root(j: usize, n: usize) -> (Interval, Interval) {
    let j = j % n;
    // theta = (pi / 4) (o + rem / n) with the octant o in 0..8, exactly in integers.
    let (o, rem) = ((8 * j) / n, (8 * j) % n);
    // phi = (pi / 4) (a / n) in [0, pi / 4]; odd octants count from their far end.
    let a = if o % 2 == 0 { rem } else { n - rem };
    let phi = if a == 0 {
        Interval::point(0.0)
    } else {
        let q = a as f64 / n as f64;
        let q = Interval {
            lo: q.next_down(),
            hi: q.next_up(),
        };
        let quarter = Interval {
            lo: std::f64::consts::FRAC_PI_4.next_down(),
            hi: std::f64::consts::FRAC_PI_4.next_up(),
        };
        let p = quarter.mul_nonneg(q);
        Interval {
            lo: p.lo,
            hi: p.hi.min(0.8),
        }
    };
    let (c, s) = cos_sin(phi);
    match o {
        0 => (c, s),
        1 => (s, c),
        2 => (s.neg(), c),
        3 => (c.neg(), s),
        4 => (c.neg(), s.neg()),
        5 => (s.neg(), c.neg()),
        6 => (s, c.neg()),
        _ => (c, s.neg()),
    }
}

/// The first row `c` of `l` when `l` is circulant in its own order (`l[i][j] = c[(j - i) mod n]`
/// exactly), else `None`.
pub fn first_row(l: &Mat<f64>) -> Option<Vec<f64>> {
    let n = l.nrows();
    for i in 1..n {
        for j in 0..n {
            if l[(i, j)] != l[(0, (j + n - i) % n)] {
                return None;
            }
        }
    }
    Some((0..n).map(|j| l[(0, j)]).collect())
}

/// One eigenvalue `lambda_k` of a circulant: a centre, a proven radius, and whether it is
/// exactly real.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CirculantEigenvalue {
    /// The centre (real part and imaginary part the midpoints of their enclosures; 0
    /// imaginary part when exactly real).
    pub center: C64,
    /// `|lambda_k - center| <= radius`, proven.
    pub radius: f64,
    /// `lambda_k` is exactly real.
    pub real: bool,
}

/// Every eigenvalue of the circulant with first row `c`, `lambda_k` for k = 0..n-1.
pub fn eigenvalues(c: &[f64]) -> Vec<CirculantEigenvalue> {
    let n = c.len();
    let terms: Vec<(usize, f64)> = c
        .iter()
        .enumerate()
        .filter(|(_, &x)| x != 0.0)
        .map(|(m, &x)| (m, x))
        .collect();
    let symmetric = (1..n).all(|m| c[m] == c[n - m]);
    (0..n)
        .map(|k| {
            let mut re = Interval::point(0.0);
            let mut im = Interval::point(0.0);
            for &(m, x) in &terms {
                let (cos, sin) = unit_root((m % n) * (k % n) % n, n);
                re = re.add(cos.scale(x));
                im = im.add(sin.scale(x));
            }
            let real = symmetric || (2 * k) % n == 0;
            let (re_mid, re_rad) = re.mid_rad();
            let (im_mid, im_rad) = im.mid_rad();
            let (im_c, im_r) = if real {
                (0.0, im.lo.abs().max(im.hi.abs()))
            } else {
                (im_mid, im_rad)
            };
            CirculantEigenvalue {
                center: C64::new(re_mid, im_c),
                radius: (re_rad + im_r).next_up(),
                real,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_unit_root_enclosures_contain_the_library_values_and_are_tight() {
        for n in [1usize, 2, 3, 7, 8, 12, 1000, 4999] {
            for j in (0..n).step_by((n / 50).max(1)) {
                let (c, s) = unit_root(j, n);
                let t = 2.0 * PI * j as f64 / n as f64;
                // The library value at the rounded angle is within about 2 ulp(theta) of the
                // truth; the enclosure holds it up to that and is never wider than 1e-14.
                let tol = 4.0 * f64::EPSILON * (1.0 + t);
                assert!(
                    c.lo - tol <= t.cos() && t.cos() <= c.hi + tol,
                    "cos {j}/{n}: {c:?}"
                );
                assert!(
                    s.lo - tol <= t.sin() && t.sin() <= s.hi + tol,
                    "sin {j}/{n}: {s:?}"
                );
                assert!(c.hi - c.lo < 1e-14 && s.hi - s.lo < 1e-14, "{c:?} {s:?}");
            }
        }
        // Exact points: 1, i, -1, -i.
        assert_eq!(unit_root(0, 4).1, Interval::point(0.0));
        let (c, s) = unit_root(2, 4);
        assert!(c.lo <= -1.0 && -1.0 <= c.hi && s == Interval::point(0.0));
        let (c, _) = unit_root(1, 4);
        assert!(c.lo <= 0.0 && 0.0 <= c.hi);
    }

    #[test]
    fn a_directed_ring_has_eigenvalues_one_minus_roots_of_unity() {
        // Each ship hears the next: c_0 = 1, c_1 = -1; lambda_k = 1 - w^k.
        let n = 12;
        let mut c = vec![0.0; n];
        c[0] = 1.0;
        c[1] = -1.0;
        let ev = eigenvalues(&c);
        for (k, e) in ev.iter().enumerate() {
            let t = 2.0 * PI * k as f64 / n as f64;
            let want = C64::new(1.0 - t.cos(), -t.sin());
            assert!((e.center - want).norm() <= e.radius + 1e-15, "{k}: {e:?}");
            assert!(e.radius < 1e-14);
        }
        assert!(ev[0].real && ev[6].real && !ev[1].real);
        assert!(
            ev[0].center.norm() <= ev[0].radius,
            "the zero is enclosed: {:?}",
            ev[0]
        );
    }
}
