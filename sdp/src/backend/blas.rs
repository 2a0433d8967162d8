//! BLAS level 2 and 3 routines (`dgemm`, `dgemv`, `dsymv`, `dsyrk`, `dsyr2k`) over faer,
//! with the Fortran calling convention (every argument by pointer, column-major storage).

use super::unsupported;
use faer::linalg::matmul::matmul;
use faer::reborrow::ReborrowMut;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use std::os::raw::{c_char, c_int};

/// A column-major `rows x cols` view of Fortran storage with leading dimension `ld`.
///
/// Safety: `ptr` must point to at least `ld * (cols - 1) + rows` valid elements when both
/// dimensions are positive.
pub(crate) unsafe fn view<'a>(
    ptr: *const f64,
    rows: usize,
    cols: usize,
    ld: usize,
) -> MatRef<'a, f64> {
    if rows == 0 || cols == 0 {
        return MatRef::from_raw_parts(
            std::ptr::NonNull::<f64>::dangling().as_ptr(),
            rows,
            cols,
            1,
            1,
        );
    }
    MatRef::from_raw_parts(ptr, rows, cols, 1, ld as isize)
}

/// Mutable counterpart of [`view`].
pub(crate) unsafe fn view_mut<'a>(
    ptr: *mut f64,
    rows: usize,
    cols: usize,
    ld: usize,
) -> MatMut<'a, f64> {
    if rows == 0 || cols == 0 {
        return MatMut::from_raw_parts_mut(
            std::ptr::NonNull::<f64>::dangling().as_ptr(),
            rows,
            cols,
            1,
            1,
        );
    }
    MatMut::from_raw_parts_mut(ptr, rows, cols, 1, ld as isize)
}

/// Read a Fortran character argument, upper-cased.
unsafe fn ch(c: *const c_char) -> u8 {
    (*c as u8).to_ascii_uppercase()
}

/// Check the dimensions of a BLAS call; abort on a negative size or a too-small leading
/// dimension (the reference BLAS calls `xerbla` and stops in the same situation).
fn check_dims(routine: &str, dims: &[(&str, c_int)], lds: &[(&str, c_int, c_int)]) {
    for (name, v) in dims {
        if *v < 0 {
            unsupported(routine, format!("{name} = {v} < 0"));
        }
    }
    for (name, ld, min) in lds {
        if *ld < (*min).max(1) {
            unsupported(routine, format!("{name} = {ld} < max(1, {min})"));
        }
    }
}

/// `C <- beta C` on the whole matrix, with BLAS semantics (`beta = 0` overwrites, so NaN in
/// the unset output never propagates).
fn scale(mut c: MatMut<'_, f64>, beta: f64) {
    if beta == 1.0 {
        return;
    }
    for j in 0..c.ncols() {
        for i in 0..c.nrows() {
            c[(i, j)] = if beta == 0.0 { 0.0 } else { beta * c[(i, j)] };
        }
    }
}

/// `C <- alpha op(A) op(B) + beta C` (general matrix product).
///
/// # Safety
/// Fortran BLAS contract: valid pointers and dimensions.
#[no_mangle]
pub unsafe extern "C" fn dgemm_(
    transa: *const c_char,
    transb: *const c_char,
    m: *const c_int,
    n: *const c_int,
    k: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    b: *const f64,
    ldb: *const c_int,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
) {
    let (ta, tb) = (ch(transa), ch(transb));
    let (m, n, k) = (*m, *n, *k);
    if !matches!(ta, b'N' | b'T') || !matches!(tb, b'N' | b'T') {
        unsupported(
            "dgemm",
            format!("transa = {}, transb = {}", ta as char, tb as char),
        );
    }
    let (arows, brows) = (
        if ta == b'N' { m } else { k },
        if tb == b'N' { k } else { n },
    );
    check_dims(
        "dgemm",
        &[("m", m), ("n", n), ("k", k)],
        &[("lda", *lda, arows), ("ldb", *ldb, brows), ("ldc", *ldc, m)],
    );
    let (m, n, k) = (m as usize, n as usize, k as usize);
    if m == 0 || n == 0 {
        return;
    }
    let mut cm = view_mut(c, m, n, *ldc as usize);
    let (alpha, beta) = (*alpha, *beta);
    if k == 0 || alpha == 0.0 {
        scale(cm, beta);
        return;
    }
    let am = if ta == b'N' {
        view(a, m, k, *lda as usize)
    } else {
        view(a, k, m, *lda as usize).transpose()
    };
    let bm = if tb == b'N' {
        view(b, k, n, *ldb as usize)
    } else {
        view(b, n, k, *ldb as usize).transpose()
    };
    let accum = if beta == 0.0 {
        Accum::Replace
    } else {
        scale(cm.rb_mut(), beta);
        Accum::Add
    };
    matmul(cm, accum, am, bm, alpha, Par::Seq);
}

/// `y <- alpha op(A) x + beta y` (general matrix-vector product), unit strides only.
///
/// # Safety
/// Fortran BLAS contract: valid pointers and dimensions.
#[no_mangle]
pub unsafe extern "C" fn dgemv_(
    trans: *const c_char,
    m: *const c_int,
    n: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    x: *const f64,
    incx: *const c_int,
    beta: *const f64,
    y: *mut f64,
    incy: *const c_int,
) {
    let t = ch(trans);
    if !matches!(t, b'N' | b'T') || *incx != 1 || *incy != 1 {
        unsupported(
            "dgemv",
            format!("trans = {}, incx = {}, incy = {}", t as char, *incx, *incy),
        );
    }
    check_dims("dgemv", &[("m", *m), ("n", *n)], &[("lda", *lda, *m)]);
    let (m, n) = (*m as usize, *n as usize);
    let am = view(a, m, n, *lda as usize);
    let (xlen, ylen) = if t == b'N' { (n, m) } else { (m, n) };
    if ylen == 0 {
        return;
    }
    let ys = std::slice::from_raw_parts_mut(y, ylen);
    let xs = if xlen == 0 {
        &[][..]
    } else {
        std::slice::from_raw_parts(x, xlen)
    };
    let (alpha, beta) = (*alpha, *beta);
    for (i, yi) in ys.iter_mut().enumerate() {
        let mut acc = 0.0;
        if alpha != 0.0 {
            for (j, xj) in xs.iter().enumerate() {
                acc += if t == b'N' { am[(i, j)] } else { am[(j, i)] } * xj;
            }
        }
        *yi = if beta == 0.0 {
            alpha * acc
        } else {
            alpha * acc + beta * *yi
        };
    }
}

/// `y <- alpha A x + beta y` with A symmetric, stored in its `uplo` triangle; unit strides.
///
/// # Safety
/// Fortran BLAS contract: valid pointers and dimensions.
#[no_mangle]
pub unsafe extern "C" fn dsymv_(
    uplo: *const c_char,
    n: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    x: *const f64,
    incx: *const c_int,
    beta: *const f64,
    y: *mut f64,
    incy: *const c_int,
) {
    let u = ch(uplo);
    if !matches!(u, b'U' | b'L') || *incx != 1 || *incy != 1 {
        unsupported(
            "dsymv",
            format!("uplo = {}, incx = {}, incy = {}", u as char, *incx, *incy),
        );
    }
    check_dims("dsymv", &[("n", *n)], &[("lda", *lda, *n)]);
    let n = *n as usize;
    if n == 0 {
        return;
    }
    let am = view(a, n, n, *lda as usize);
    let xs = std::slice::from_raw_parts(x, n);
    let ys = std::slice::from_raw_parts_mut(y, n);
    let (alpha, beta) = (*alpha, *beta);
    let entry = |i: usize, j: usize| {
        let (r, c) = if (u == b'U') == (i <= j) {
            (i, j)
        } else {
            (j, i)
        };
        am[(r, c)]
    };
    for (i, yi) in ys.iter_mut().enumerate() {
        let acc: f64 = if alpha == 0.0 {
            0.0
        } else {
            (0..n).map(|j| entry(i, j) * xs[j]).sum()
        };
        *yi = if beta == 0.0 {
            alpha * acc
        } else {
            alpha * acc + beta * *yi
        };
    }
}

/// Write `alpha * prod + beta * C` into the `uplo` triangle of C (the other triangle is not
/// touched, as in BLAS).
fn write_triangle(
    mut c: MatMut<'_, f64>,
    upper: bool,
    prod: MatRef<'_, f64>,
    alpha: f64,
    beta: f64,
) {
    let n = c.nrows();
    for j in 0..n {
        let rows = if upper { 0..j + 1 } else { j..n };
        for i in rows {
            let old = if beta == 0.0 { 0.0 } else { beta * c[(i, j)] };
            c[(i, j)] = alpha * prod[(i, j)] + old;
        }
    }
}

/// `C <- alpha op(A) op(A)^T + beta C` on the `uplo` triangle (symmetric rank-k update).
///
/// # Safety
/// Fortran BLAS contract: valid pointers and dimensions.
#[no_mangle]
pub unsafe extern "C" fn dsyrk_(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const c_int,
    k: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
) {
    let (u, t) = (ch(uplo), ch(trans));
    if !matches!(u, b'U' | b'L') || !matches!(t, b'N' | b'T') {
        unsupported(
            "dsyrk",
            format!("uplo = {}, trans = {}", u as char, t as char),
        );
    }
    let arows = if t == b'N' { *n } else { *k };
    check_dims(
        "dsyrk",
        &[("n", *n), ("k", *k)],
        &[("lda", *lda, arows), ("ldc", *ldc, *n)],
    );
    let (n, k) = (*n as usize, *k as usize);
    if n == 0 {
        return;
    }
    let am = if t == b'N' {
        view(a, n, k, *lda as usize)
    } else {
        view(a, k, n, *lda as usize).transpose()
    };
    let mut prod = Mat::<f64>::zeros(n, n);
    if k > 0 {
        matmul(
            prod.as_mut(),
            Accum::Replace,
            am,
            am.transpose(),
            1.0,
            Par::Seq,
        );
    }
    write_triangle(
        view_mut(c, n, n, *ldc as usize),
        u == b'U',
        prod.as_ref(),
        *alpha,
        *beta,
    );
}

/// `C <- alpha (A B^T + B A^T) + beta C` on the upper triangle (symmetric rank-2k update);
/// Clarabel uses only uplo `U`, trans `N`.
///
/// # Safety
/// Fortran BLAS contract: valid pointers and dimensions.
#[no_mangle]
pub unsafe extern "C" fn dsyr2k_(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const c_int,
    k: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    b: *const f64,
    ldb: *const c_int,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
) {
    let (u, t) = (ch(uplo), ch(trans));
    if u != b'U' || t != b'N' {
        unsupported(
            "dsyr2k",
            format!("uplo = {}, trans = {} (only U, N)", u as char, t as char),
        );
    }
    check_dims(
        "dsyr2k",
        &[("n", *n), ("k", *k)],
        &[("lda", *lda, *n), ("ldb", *ldb, *n), ("ldc", *ldc, *n)],
    );
    let (n, k) = (*n as usize, *k as usize);
    if n == 0 {
        return;
    }
    let am = view(a, n, k, *lda as usize);
    let bm = view(b, n, k, *ldb as usize);
    let mut prod = Mat::<f64>::zeros(n, n);
    if k > 0 {
        matmul(
            prod.as_mut(),
            Accum::Replace,
            am,
            bm.transpose(),
            1.0,
            Par::Seq,
        );
        matmul(prod.as_mut(), Accum::Add, bm, am.transpose(), 1.0, Par::Seq);
    }
    write_triangle(
        view_mut(c, n, n, *ldc as usize),
        true,
        prod.as_ref(),
        *alpha,
        *beta,
    );
}
