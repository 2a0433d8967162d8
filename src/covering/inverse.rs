//! An approximate inverse of a complex matrix, in floating point: Gauss-Jordan elimination with
//! partial pivoting, in place (Press et al., *Numerical Recipes*, 3rd ed., section 2.1, with
//! row pivoting only). Nothing about its accuracy is assumed: the box proof bounds the residual
//! `I - X G` of whatever this returns, so a poor inverse can only make a proof fail.

use num_complex::Complex64 as C64;

/// Overwrites the row-major `n x n` matrix `a` with an approximate inverse; `false` when a
/// pivot is zero or not finite (the matrix is singular to working precision), leaving `a` in an
/// unspecified state. `swaps` is scratch space of length at least `n`.
pub fn invert_in_place(a: &mut [C64], n: usize, swaps: &mut [usize]) -> bool {
    debug_assert!(a.len() >= n * n && swaps.len() >= n);
    let l1 = |z: C64| z.re.abs() + z.im.abs();
    for k in 0..n {
        let mut p = k;
        let mut best = l1(a[k * n + k]);
        for i in k + 1..n {
            let v = l1(a[i * n + k]);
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
                a.swap(k * n + j, p * n + j);
            }
        }
        let piv = C64::new(1.0, 0.0) / a[k * n + k];
        if !(piv.re.is_finite() && piv.im.is_finite()) {
            return false;
        }
        a[k * n + k] = C64::new(1.0, 0.0);
        for j in 0..n {
            a[k * n + j] *= piv;
        }
        let (before, rest) = a.split_at_mut(k * n);
        let (row_k, after) = rest.split_at_mut(n);
        for row in before.chunks_exact_mut(n).chain(after.chunks_exact_mut(n)) {
            let m = row[k];
            if m == C64::new(0.0, 0.0) {
                continue;
            }
            row[k] = C64::new(0.0, 0.0);
            for (x, y) in row.iter_mut().zip(row_k.iter()) {
                *x -= m * y;
            }
        }
    }
    // Undo the row interchanges as column interchanges, in reverse order.
    for k in (0..n).rev() {
        let p = swaps[k];
        if p != k {
            for i in 0..n {
                a.swap(i * n + k, i * n + p);
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn product(a: &[C64], b: &[C64], n: usize) -> Vec<C64> {
        let mut c = vec![C64::new(0.0, 0.0); n * n];
        for i in 0..n {
            for k in 0..n {
                for j in 0..n {
                    c[i * n + j] += a[i * n + k] * b[k * n + j];
                }
            }
        }
        c
    }

    #[test]
    fn inverts_matrices_that_need_pivoting() {
        // A zero leading entry forces a row interchange; the result must still be the inverse.
        let n = 4;
        let a: Vec<C64> = (0..n * n)
            .map(|k| {
                let (i, j) = (k / n, k % n);
                if i == j && i == 0 {
                    C64::new(0.0, 0.0)
                } else {
                    C64::new(
                        ((3 * i + 5 * j) % 7) as f64 - 2.0,
                        (i as f64 - j as f64) * 0.5,
                    )
                }
            })
            .collect();
        let mut x = a.clone();
        let mut swaps = vec![0; n];
        assert!(invert_in_place(&mut x, n, &mut swaps));
        let p = product(&x, &a, n);
        for i in 0..n {
            for j in 0..n {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (p[i * n + j] - want).norm() < 1e-12,
                    "{i},{j}: {}",
                    p[i * n + j]
                );
            }
        }
    }

    #[test]
    fn a_singular_or_non_finite_matrix_is_refused() {
        let mut s = vec![C64::new(1.0, 0.0); 4];
        assert!(!invert_in_place(&mut s, 2, &mut [0; 2]));
        let mut nan = vec![
            C64::new(f64::NAN, 0.0),
            C64::new(0.0, 0.0),
            C64::new(0.0, 0.0),
            C64::new(1.0, 0.0),
        ];
        assert!(!invert_in_place(&mut nan, 2, &mut [0; 2]));
        assert!(invert_in_place(&mut [], 0, &mut []));
    }
}
