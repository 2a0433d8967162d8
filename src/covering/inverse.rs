//! An approximate inverse of a complex matrix, in floating point: Gauss-Jordan elimination with
//! partial pivoting, in place (Press et al., *Numerical Recipes*, 3rd ed., section 2.1, with
//! row pivoting only). Nothing about its accuracy is assumed: the box proof bounds the residual
//! `I - X G` of whatever this returns, so a poor inverse can only make a proof fail.
//!
//! The real and imaginary parts are kept in separate row-major arrays, so that the inner loop
//! (a complex multiple of one row subtracted from another) is four real vector operations the
//! compiler vectorises: about 2-5 times faster than an array of complex numbers at 39 and 99
//! states (measured on the development machine).

/// A complex `n x n` matrix as two row-major arrays.
#[derive(Clone, Debug, PartialEq)]
pub struct SplitMatrix {
    /// Real parts.
    pub re: Vec<f64>,
    /// Imaginary parts.
    pub im: Vec<f64>,
}

impl SplitMatrix {
    /// The zero matrix of size `n`.
    pub fn zeros(n: usize) -> SplitMatrix {
        SplitMatrix {
            re: vec![0.0; n * n],
            im: vec![0.0; n * n],
        }
    }
}

/// Overwrites `a` (`n x n`) with an approximate inverse; `false` when a pivot is zero or not
/// finite (singular to working precision), leaving `a` in an unspecified state. `swaps` is
/// scratch space of length at least `n`; `row` of length at least `2 n`.
pub fn invert_in_place(
    a: &mut SplitMatrix,
    n: usize,
    swaps: &mut [usize],
    row: &mut [f64],
) -> bool {
    let (re, im) = (&mut a.re, &mut a.im);
    for k in 0..n {
        let mut p = k;
        let mut best = re[k * n + k].abs() + im[k * n + k].abs();
        for i in k + 1..n {
            let v = re[i * n + k].abs() + im[i * n + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        swaps[k] = p;
        if p != k {
            for j in 0..n {
                re.swap(k * n + j, p * n + j);
                im.swap(k * n + j, p * n + j);
            }
        }
        let (pr, pi) = (re[k * n + k], im[k * n + k]);
        let d = pr * pr + pi * pi;
        let (ir, ii) = (pr / d, -pi / d);
        if !(ir.is_finite() && ii.is_finite()) {
            return false;
        }
        re[k * n + k] = 1.0;
        im[k * n + k] = 0.0;
        let (rk, ik) = row.split_at_mut(n);
        for j in 0..n {
            let (x, y) = (re[k * n + j], im[k * n + j]);
            rk[j] = x * ir - y * ii;
            ik[j] = x * ii + y * ir;
        }
        re[k * n..k * n + n].copy_from_slice(rk);
        im[k * n..k * n + n].copy_from_slice(&ik[..n]);
        for i in (0..n).filter(|&i| i != k) {
            let (mr, mi) = (re[i * n + k], im[i * n + k]);
            if mr == 0.0 && mi == 0.0 {
                continue;
            }
            re[i * n + k] = 0.0;
            im[i * n + k] = 0.0;
            let rr = &mut re[i * n..i * n + n];
            let ri = &mut im[i * n..i * n + n];
            for j in 0..n {
                rr[j] -= mr * rk[j] - mi * ik[j];
                ri[j] -= mr * ik[j] + mi * rk[j];
            }
        }
    }
    // Undo the row interchanges as column interchanges, in reverse order.
    for k in (0..n).rev() {
        let p = swaps[k];
        if p != k {
            for i in 0..n {
                re.swap(i * n + k, i * n + p);
                im.swap(i * n + k, i * n + p);
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64 as C64;

    fn at(a: &SplitMatrix, n: usize, i: usize, j: usize) -> C64 {
        C64::new(a.re[i * n + j], a.im[i * n + j])
    }

    fn invert(a: &SplitMatrix, n: usize) -> Option<SplitMatrix> {
        let mut x = a.clone();
        invert_in_place(&mut x, n, &mut vec![0; n], &mut vec![0.0; 2 * n]).then_some(x)
    }

    #[test]
    fn inverts_matrices_that_need_pivoting() {
        // A zero leading entry forces a row interchange; the result must still be the inverse.
        let n = 5;
        let mut a = SplitMatrix::zeros(n);
        for i in 0..n {
            for j in 0..n {
                if (i, j) != (0, 0) {
                    a.re[i * n + j] = ((3 * i + 5 * j) % 7) as f64 - 2.0;
                    a.im[i * n + j] = (i as f64 - j as f64) * 0.5;
                }
            }
        }
        let x = invert(&a, n).unwrap();
        for i in 0..n {
            for j in 0..n {
                let p: C64 = (0..n).map(|k| at(&x, n, i, k) * at(&a, n, k, j)).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((p - want).norm() < 1e-12, "{i},{j}: {p}");
            }
        }
    }

    #[test]
    fn a_singular_or_non_finite_matrix_is_refused() {
        let ones = SplitMatrix {
            re: vec![1.0; 4],
            im: vec![0.0; 4],
        };
        assert!(invert(&ones, 2).is_none());
        let nan = SplitMatrix {
            re: vec![f64::NAN, 0.0, 0.0, 1.0],
            im: vec![0.0; 4],
        };
        assert!(invert(&nan, 2).is_none());
        assert!(invert(&SplitMatrix::zeros(0), 0).is_some());
    }
}
