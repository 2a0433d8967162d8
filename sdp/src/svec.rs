//! The packing convention of Clarabel's `PSDTriangleConeT(n)`, in one place: the upper
//! triangle of a symmetric `n x n` matrix packed by column (`(0,0), (0,1), (1,1), (0,2), ...`),
//! off-diagonal entries scaled by `sqrt 2` so that `svec(A) . svec(B) = tr(A B)`.

use faer::Mat;

/// Length of the packed vector of an `n x n` symmetric matrix: `n (n + 1) / 2`.
pub fn svec_len(n: usize) -> usize {
    n * (n + 1) / 2
}

/// Position of entry `(i, j)`, `i <= j`, in the packed vector.
#[inline]
pub fn svec_index(i: usize, j: usize) -> usize {
    debug_assert!(i <= j);
    j * (j + 1) / 2 + i
}

/// Scale of entry `(i, j)` in the packed vector: 1 on the diagonal, `sqrt 2` off it.
#[inline]
pub fn svec_scale(i: usize, j: usize) -> f64 {
    if i == j {
        1.0
    } else {
        std::f64::consts::SQRT_2
    }
}

/// Pack the upper triangle of `a` (the lower triangle is not read).
pub fn svec(a: &Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut v = vec![0.0; svec_len(n)];
    for j in 0..n {
        for i in 0..=j {
            v[svec_index(i, j)] = a[(i, j)] * svec_scale(i, j);
        }
    }
    v
}

/// Unpack a vector of length `n (n + 1) / 2` into a symmetric matrix; `None` if the length is
/// not triangular.
pub fn smat(v: &[f64]) -> Option<Mat<f64>> {
    let n = ((((8 * v.len() + 1) as f64).sqrt() - 1.0) / 2.0).round() as usize;
    if svec_len(n) != v.len() {
        return None;
    }
    let mut a = Mat::zeros(n, n);
    for j in 0..n {
        for i in 0..=j {
            let x = v[svec_index(i, j)] / svec_scale(i, j);
            a[(i, j)] = x;
            a[(j, i)] = x;
        }
    }
    Some(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sym(n: usize) -> Mat<f64> {
        Mat::from_fn(n, n, |i, j| 1.0 + (i * j) as f64 + 0.5 * (i + j) as f64)
    }

    #[test]
    fn svec_round_trip_is_identity() {
        for n in 0..7 {
            let a = sym(n);
            let back = smat(&svec(&a)).unwrap();
            // Exact on the diagonal; off-diagonal x * sqrt2 / sqrt2 may differ by one rounding.
            for j in 0..n {
                for i in 0..n {
                    let (x, y) = (a[(i, j)], back[(i, j)]);
                    let tol = if i == j {
                        0.0
                    } else {
                        2.0 * f64::EPSILON * x.abs()
                    };
                    assert!((x - y).abs() <= tol, "n = {n}, ({i},{j}): {x} vs {y}");
                }
            }
        }
    }

    #[test]
    fn svec_inner_product_is_trace_of_product() {
        let (a, b) = (
            sym(5),
            Mat::from_fn(5, 5, |i, j| {
                ((i + 2 * j) % 3) as f64 + ((j + 2 * i) % 3) as f64
            }),
        );
        let dot: f64 = svec(&a).iter().zip(svec(&b)).map(|(x, y)| x * y).sum();
        let ab = &a * &b;
        let tr: f64 = (0..5).map(|i| ab[(i, i)]).sum();
        assert!((dot - tr).abs() <= 1e-12 * tr.abs(), "{dot} vs {tr}");
    }

    #[test]
    fn svec_order_is_upper_triangle_by_column() {
        let a = Mat::from_fn(3, 3, |i, j| (10 * i.min(j) + i.max(j)) as f64);
        let s2 = std::f64::consts::SQRT_2;
        assert_eq!(
            svec(&a),
            vec![0.0, 1.0 * s2, 11.0, 2.0 * s2, 12.0 * s2, 22.0]
        );
    }

    #[test]
    fn smat_rejects_non_triangular_length() {
        assert!(smat(&[1.0, 2.0]).is_none());
    }
}
