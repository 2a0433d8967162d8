//! Residual tests of the faer-backed routines against naive loops and defining identities
//! (`A v = lambda v`, `L L^T = A`, `U S V^T = A`, `A X = B`), never against stored outputs.

use super::blas::*;
use super::lapack::*;
use std::os::raw::{c_char, c_int};

fn c(ch: u8) -> c_char {
    ch as c_char
}

/// Deterministic test matrix, column-major `rows x cols`.
fn data(rows: usize, cols: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..rows * cols)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
        .collect()
}

fn sym(n: usize, seed: u64, shift: f64) -> Vec<f64> {
    let a = data(n, n, seed);
    let mut s = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            s[i + j * n] = a[i + j * n] + a[j + i * n] + if i == j { shift } else { 0.0 };
        }
    }
    s
}

#[test]
fn dgemm_all_transposes_match_naive_product_and_beta_zero_ignores_nan() {
    let (m, n, k) = (5usize, 4usize, 6usize);
    for (ta, tb) in [(b'N', b'N'), (b'N', b'T'), (b'T', b'N'), (b'T', b'T')] {
        let a = data(
            if ta == b'N' { m } else { k },
            if ta == b'N' { k } else { m },
            1,
        );
        let b = data(
            if tb == b'N' { k } else { n },
            if tb == b'N' { n } else { k },
            2,
        );
        let (lda, ldb) = (
            if ta == b'N' { m } else { k } as c_int,
            if tb == b'N' { k } else { n } as c_int,
        );
        let aa = |i: usize, p: usize| {
            if ta == b'N' {
                a[i + p * m]
            } else {
                a[p + i * k]
            }
        };
        let bb = |p: usize, j: usize| {
            if tb == b'N' {
                b[p + j * k]
            } else {
                b[j + p * n]
            }
        };
        for beta in [0.0, 0.5] {
            let c0 = data(m, n, 3);
            let mut cm: Vec<f64> = if beta == 0.0 {
                vec![f64::NAN; m * n]
            } else {
                c0.clone()
            };
            let (mi, ni, ki, ldc) = (m as c_int, n as c_int, k as c_int, m as c_int);
            unsafe {
                dgemm_(
                    &c(ta),
                    &c(tb),
                    &mi,
                    &ni,
                    &ki,
                    &1.5,
                    a.as_ptr(),
                    &lda,
                    b.as_ptr(),
                    &ldb,
                    &beta,
                    cm.as_mut_ptr(),
                    &ldc,
                )
            };
            for j in 0..n {
                for i in 0..m {
                    let want = 1.5 * (0..k).map(|p| aa(i, p) * bb(p, j)).sum::<f64>()
                        + if beta == 0.0 {
                            0.0
                        } else {
                            beta * c0[i + j * m]
                        };
                    assert!(
                        (cm[i + j * m] - want).abs() < 1e-13,
                        "{} {} beta {beta}",
                        ta as char,
                        tb as char
                    );
                }
            }
        }
    }
}

#[test]
fn dsyevr_gives_ascending_eigenpairs_with_small_residual() {
    let n = 7usize;
    let a = sym(n, 4, 0.0);
    let ni = n as c_int;
    let (mut w, mut z) = (vec![0.0; n], vec![0.0; n * n]);
    let (mut m, mut info) = (0, 0);
    let (mut work, mut iwork, mut isuppz) = (vec![0.0; 1], vec![0; 1], vec![0; 2 * n]);
    let mut acopy = a.clone();
    // Workspace query, then the solve, as Clarabel does.
    for lw in [-1, 1] {
        unsafe {
            dsyevr_(
                &c(b'V'),
                &c(b'A'),
                &c(b'U'),
                &ni,
                acopy.as_mut_ptr(),
                &ni,
                &0.0,
                &0.0,
                &0,
                &0,
                &-1.0,
                &mut m,
                w.as_mut_ptr(),
                z.as_mut_ptr(),
                &ni,
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &lw,
                iwork.as_mut_ptr(),
                &lw,
                &mut info,
            )
        };
        assert_eq!(info, 0);
    }
    assert_eq!(m, n as c_int);
    assert!(w.windows(2).all(|p| p[0] <= p[1]));
    for j in 0..n {
        for i in 0..n {
            let av: f64 = (0..n).map(|p| a[i + p * n] * z[p + j * n]).sum();
            assert!(
                (av - w[j] * z[i + j * n]).abs() < 1e-12,
                "residual of pair {j}"
            );
        }
        let norm: f64 = (0..n).map(|i| z[i + j * n].powi(2)).sum();
        assert!((norm - 1.0).abs() < 1e-12);
    }
    // Unsupported combination: range 'V' is refused with info = -2.
    unsafe {
        dsyevr_(
            &c(b'N'),
            &c(b'V'),
            &c(b'U'),
            &ni,
            acopy.as_mut_ptr(),
            &ni,
            &0.0,
            &0.0,
            &0,
            &0,
            &-1.0,
            &mut m,
            w.as_mut_ptr(),
            z.as_mut_ptr(),
            &ni,
            isuppz.as_mut_ptr(),
            work.as_mut_ptr(),
            &1,
            iwork.as_mut_ptr(),
            &1,
            &mut info,
        )
    };
    assert_eq!(info, -2);
}

#[test]
fn dpotrf_dpotrs_factor_and_solve() {
    let n = 6usize;
    let ni = n as c_int;
    let a = sym(n, 5, 8.0); // diagonally dominant, positive definite
    let mut l = a.clone();
    let mut info = 0;
    unsafe { dpotrf_(&c(b'L'), &ni, l.as_mut_ptr(), &ni, &mut info) };
    assert_eq!(info, 0);
    for j in 0..n {
        for i in j..n {
            let llt: f64 = (0..=j).map(|p| l[i + p * n] * l[j + p * n]).sum();
            assert!((llt - a[i + j * n]).abs() < 1e-12);
        }
    }
    let b = data(n, 2, 6);
    let mut x = b.clone();
    unsafe {
        dpotrs_(
            &c(b'L'),
            &ni,
            &2,
            l.as_ptr(),
            &ni,
            x.as_mut_ptr(),
            &ni,
            &mut info,
        )
    };
    assert_eq!(info, 0);
    for r in 0..2 {
        for i in 0..n {
            let ax: f64 = (0..n).map(|p| a[i + p * n] * x[p + r * n]).sum();
            assert!((ax - b[i + r * n]).abs() < 1e-12);
        }
    }
    let mut indefinite = sym(n, 7, -8.0);
    unsafe { dpotrf_(&c(b'L'), &ni, indefinite.as_mut_ptr(), &ni, &mut info) };
    assert!(info > 0);
    unsafe { dpotrf_(&c(b'U'), &ni, l.as_mut_ptr(), &ni, &mut info) };
    assert_eq!(info, -1);
}

#[test]
fn dgesdd_and_dgesvd_reconstruct_the_matrix() {
    for (m, n) in [(5usize, 4usize), (4, 6), (5, 5)] {
        let k = m.min(n);
        let a = data(m, n, 8);
        for use_gesdd in [true, false] {
            let mut acopy = a.clone();
            let (mut s, mut u, mut vt) = (vec![0.0; k], vec![0.0; m * k], vec![0.0; k * n]);
            let (mut work, mut iwork) = (vec![0.0; 1], vec![0; 8 * k]);
            let (mi, ni, ki) = (m as c_int, n as c_int, k as c_int);
            let mut info = 0;
            for lw in [-1, 1] {
                unsafe {
                    if use_gesdd {
                        dgesdd_(
                            &c(b'S'),
                            &mi,
                            &ni,
                            acopy.as_mut_ptr(),
                            &mi,
                            s.as_mut_ptr(),
                            u.as_mut_ptr(),
                            &mi,
                            vt.as_mut_ptr(),
                            &ki,
                            work.as_mut_ptr(),
                            &lw,
                            iwork.as_mut_ptr(),
                            &mut info,
                        )
                    } else {
                        dgesvd_(
                            &c(b'S'),
                            &c(b'S'),
                            &mi,
                            &ni,
                            acopy.as_mut_ptr(),
                            &mi,
                            s.as_mut_ptr(),
                            u.as_mut_ptr(),
                            &mi,
                            vt.as_mut_ptr(),
                            &ki,
                            work.as_mut_ptr(),
                            &lw,
                            &mut info,
                        )
                    }
                }
                assert_eq!(info, 0);
            }
            assert!(s.windows(2).all(|p| p[0] >= p[1]) && s[k - 1] >= 0.0);
            for j in 0..n {
                for i in 0..m {
                    let usv: f64 = (0..k).map(|p| u[i + p * m] * s[p] * vt[p + j * k]).sum();
                    assert!(
                        (usv - a[i + j * m]).abs() < 1e-12,
                        "{m}x{n} gesdd={use_gesdd}"
                    );
                }
            }
        }
    }
}

#[test]
fn dgesv_solves_with_partial_pivoting() {
    let n = 6usize;
    let ni = n as c_int;
    let mut a = data(n, n, 9);
    a[0] = 0.0; // force a pivot
    let a0 = a.clone();
    let b = data(n, 3, 10);
    let mut x = b.clone();
    let mut ipiv = vec![0; n];
    let mut info = 0;
    unsafe {
        dgesv_(
            &ni,
            &3,
            a.as_mut_ptr(),
            &ni,
            ipiv.as_mut_ptr(),
            x.as_mut_ptr(),
            &ni,
            &mut info,
        )
    };
    assert_eq!(info, 0);
    assert_ne!(ipiv[0], 1);
    for r in 0..3 {
        for i in 0..n {
            let ax: f64 = (0..n).map(|p| a0[i + p * n] * x[p + r * n]).sum();
            assert!((ax - b[i + r * n]).abs() < 1e-11);
        }
    }
}

#[test]
fn dsyrk_dsyr2k_dsymv_dgemv_match_naive_loops() {
    let (n, k) = (5usize, 3usize);
    let (ni, ki) = (n as c_int, k as c_int);
    let a = data(n, k, 11);
    let b = data(n, k, 12);
    // syrk, trans N, lower: only the lower triangle is written.
    let mut cm = vec![7.0; n * n];
    unsafe {
        dsyrk_(
            &c(b'L'),
            &c(b'N'),
            &ni,
            &ki,
            &2.0,
            a.as_ptr(),
            &ni,
            &0.0,
            cm.as_mut_ptr(),
            &ni,
        )
    };
    for j in 0..n {
        for i in 0..n {
            let want = if i >= j {
                2.0 * (0..k).map(|p| a[i + p * n] * a[j + p * n]).sum::<f64>()
            } else {
                7.0
            };
            assert!((cm[i + j * n] - want).abs() < 1e-13);
        }
    }
    // syr2k, upper, N.
    let mut cm = vec![1.0; n * n];
    unsafe {
        dsyr2k_(
            &c(b'U'),
            &c(b'N'),
            &ni,
            &ki,
            &0.5,
            a.as_ptr(),
            &ni,
            b.as_ptr(),
            &ni,
            &1.0,
            cm.as_mut_ptr(),
            &ni,
        )
    };
    for j in 0..n {
        for i in 0..=j {
            let want = 0.5
                * (0..k)
                    .map(|p| a[i + p * n] * b[j + p * n] + b[i + p * n] * a[j + p * n])
                    .sum::<f64>()
                + 1.0;
            assert!((cm[i + j * n] - want).abs() < 1e-13);
        }
    }
    // symv from the upper triangle, gemv transposed.
    let s = sym(n, 13, 0.0);
    let x = data(n, 1, 14);
    let mut y = vec![f64::NAN; n];
    unsafe {
        dsymv_(
            &c(b'U'),
            &ni,
            &1.0,
            s.as_ptr(),
            &ni,
            x.as_ptr(),
            &1,
            &0.0,
            y.as_mut_ptr(),
            &1,
        )
    };
    for i in 0..n {
        let want: f64 = (0..n).map(|p| s[i + p * n] * x[p]).sum();
        assert!((y[i] - want).abs() < 1e-13);
    }
    let xk = data(n, 1, 15);
    let mut yk = vec![1.0; k];
    unsafe {
        dgemv_(
            &c(b'T'),
            &ni,
            &ki,
            &1.0,
            a.as_ptr(),
            &ni,
            xk.as_ptr(),
            &1,
            &2.0,
            yk.as_mut_ptr(),
            &1,
        )
    };
    for j in 0..k {
        let want: f64 = (0..n).map(|p| a[p + j * n] * xk[p]).sum::<f64>() + 2.0;
        assert!((yk[j] - want).abs() < 1e-13);
    }
}
