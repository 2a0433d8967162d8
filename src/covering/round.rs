//! Upper bounds computed in binary64: every function here returns a number that is proven to be
//! at least the exact real value it names, so that a bound built from them stays a bound.
//!
//! The rounding model is IEEE 754 binary64 with round to nearest (what Rust's `f64` operators
//! do; no operation here is fused or reordered by the compiler). For a basic operation with a
//! finite result, `fl(a op b) = (a op b)(1 + d)` with `|d| <= u = 2^-53` when it does not
//! underflow, and `|fl(x) - x| <= u |x|` in either form (Higham, *Accuracy and Stability of
//! Numerical Algorithms*, 2nd ed., Theorem 2.2 and eq. 2.5). Underflow to a subnormal adds an
//! absolute error of at most `2^-1075` per multiplication (additions of subnormals are exact);
//! [`TINY`] covers every such term of the sums below. The a-priori bound of a dot product of
//! length m evaluated in any order (Higham, section 3.1, eq. 3.5) is
//! `|fl(x.y) - x.y| <= gamma_m |x|.|y|`, `gamma_m = m u / (1 - m u)`.
//!
//! `next_up` of a rounded result is an upper bound of the exact value: round to nearest is
//! within half a unit in the last place, and `next_up` adds a whole one. An overflow gives
//! `+inf`, and any comparison `bound < limit` with an infinite or NaN bound is false, so an
//! overflow can only make a proof fail.

/// Unit roundoff of binary64.
pub const U: f64 = f64::EPSILON / 2.0;

/// An absolute term added to every Frobenius-norm bound and every series bound to cover
/// underflow: each product that underflows errs by at most `2^-1075`, so a sum of m squares
/// errs by at most `m 2^-1075`, and `sqrt(m 2^-1075) < 1e-150` for every `m < 10^140`.
pub const TINY: f64 = 1e-150;

/// An upper bound of `gamma_k = k u / (1 - k u)` (Higham, Lemma 3.1), infinite beyond
/// `k u = 10^-3`. For `k u <= 10^-3`, `1 / (1 - k u) <= 1.001001 < fl(1.002)`, and `k u` is
/// exact (`k < 2^53` times a power of two), so `gamma_k <= k u fl(1.002)`, rounded up.
pub fn gamma(k: usize) -> f64 {
    let ku = k as f64 * U;
    if ku.is_nan() || ku > 1e-3 {
        return f64::INFINITY;
    }
    mul_up(ku, 1.002)
}

/// An upper bound of `x / (1 - gamma_k)` for `x >= 0`: the exact value of a quantity whose
/// floating-point value `x` was computed with relative error at most `gamma_k` below it.
/// `1 / (1 - g) <= 1 + 2 g` for `g <= 1/2`.
pub fn inflate(x: f64, k: usize) -> f64 {
    let g = gamma(k);
    if g > 0.5 || x.is_nan() {
        return f64::INFINITY;
    }
    mul_up(x, add_up(1.0, mul_up(2.0, g)))
}

/// An upper bound of `a + b` for `a, b >= 0`.
pub fn add_up(a: f64, b: f64) -> f64 {
    (a + b).next_up()
}

/// An upper bound of `a b` for `a, b >= 0`.
pub fn mul_up(a: f64, b: f64) -> f64 {
    (a * b).next_up()
}

/// An upper bound of `sqrt(a)` for `a >= 0` (IEEE square root is correctly rounded).
pub fn sqrt_up(a: f64) -> f64 {
    a.sqrt().next_up()
}

/// An upper bound of the exact sum of `m` nonnegative terms whose floating-point sum (any
/// order) is `s`: the sum of nonnegative terms with at most `m - 1` roundings each is at least
/// `(1 - gamma_m)` times the exact sum, so `exact <= inflate(s, m)`; plus [`TINY`].
pub fn sum_up(s: f64, m: usize) -> f64 {
    add_up(inflate(s, m), TINY)
}

/// An upper bound of the Frobenius norm `sqrt(sum x_i^2)` of the values (each `x_i` exact).
pub fn fro_up(values: impl Iterator<Item = f64>) -> f64 {
    let mut s = 0.0f64;
    let mut m = 0usize;
    for x in values {
        s += x * x;
        m += 1;
    }
    fro_from_sum(s, m)
}

/// The Frobenius bound from a floating-point sum `s` of `m` squares `x_i * x_i` (each square
/// one rounding, then `m - 1` additions: `gamma_{m+1}` covers both).
pub fn fro_from_sum(s: f64, m: usize) -> f64 {
    if !s.is_finite() {
        return f64::INFINITY;
    }
    add_up(sqrt_up(sum_up(s, m + 1)), TINY)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_above_the_exact_values() {
        // 0.1 + 0.2 = 0.30000000000000001665... exactly (of the binary64 inputs); the rounded
        // sum is 0.30000000000000004441; next_up is above both.
        assert!(add_up(0.1, 0.2) > 0.1 + 0.2);
        let g = gamma(10);
        assert!(g > 10.0 * U / (1.0 - 10.0 * U) && g < 10.03 * U, "{g:e}");
        assert!(inflate(1.0, 10) > 1.0 + 10.0 * U);
        assert_eq!(gamma(usize::MAX), f64::INFINITY);
        let f = fro_up([3.0, 4.0].into_iter());
        assert!((5.0..5.000_000_001).contains(&f));
        assert_eq!(fro_up([f64::MAX, f64::MAX].into_iter()), f64::INFINITY);
        assert!(fro_up([f64::NAN].into_iter()).is_infinite());
        assert!(sum_up(f64::NAN, 2).is_infinite());
    }
}
