//! The dense BLAS/LAPACK routines that Clarabel's PSD cones call, provided as Fortran-ABI
//! `extern "C"` symbols backed by faer, so that the default build needs nothing but the Rust
//! toolchain (no system BLAS/LAPACK).
//!
//! Clarabel 0.11 reaches BLAS/LAPACK through the `blas`/`lapack` crates, whose `-sys` crates
//! only *declare* `dsyevr_`, `dpotrf_`, ... and leave them to be resolved at link time. This
//! module defines them. Each routine implements exactly the argument combinations Clarabel's
//! generic code uses (read from `clarabel-0.11.1/src/algebra/dense/blas/*.rs`) and reports any
//! other combination as an error (`info < 0`, or an abort with a message for routines without
//! `info`), never by silently computing something else:
//!
//! | routine  | Clarabel's arguments                                         |
//! |----------|--------------------------------------------------------------|
//! | `dsyevr` | jobz `N`/`V`, range `A`, uplo `U`, workspace queries          |
//! | `dpotrf` | uplo `L`                                                     |
//! | `dpotrs` | uplo `L`                                                     |
//! | `dgesdd` | jobz `S`, workspace queries                                  |
//! | `dgesvd` | jobu = jobvt = `S`, workspace queries                        |
//! | `dgemm`  | transa, transb in `N`/`T`                                    |
//! | `dgemv`  | trans `N`/`T`, incx = incy = 1                               |
//! | `dsymv`  | uplo `U`/`L`, incx = incy = 1                                |
//! | `dsyrk`  | uplo `U`/`L`, trans `N`/`T`                                  |
//! | `dsyr2k` | uplo `U`, trans `N`                                          |
//! | `dgesv`  | general (LU with partial pivoting, LAPACK pivot convention)  |
//!
//! The single-precision variants (`ssyevr_`, ...) are referenced by Clarabel's generic code
//! (it implements its float trait for `f32` too) and must exist for the link to succeed; this
//! crate solves in `f64` only, so they abort with a message naming the routine.
//!
//! Static-link pitfall: the linker only pulls this object file out of the rlib when something
//! references it, and Clarabel's references come *after* this crate on the link line.
//! [`force_link`] takes the address of every symbol and is called on every solve path, so the
//! symbols are always linked (a plain `cargo test` of the solve path proves it).
//!
//! With the `openblas` cargo feature this module is compiled out and the system OpenBLAS
//! provides the same symbols (`apt-get install libopenblas-dev`, then
//! `cargo test --release -p sdp --features openblas`).

mod blas;
mod lapack;
mod single;

/// Reference every provided symbol so that the linker keeps this object file (see the module
/// documentation). Cheap: it only takes addresses. Called from every solve path.
#[inline(never)]
pub fn force_link() {
    let symbols: [*const (); 11] = [
        lapack::dsyevr_ as *const (),
        lapack::dpotrf_ as *const (),
        lapack::dpotrs_ as *const (),
        lapack::dgesdd_ as *const (),
        lapack::dgesvd_ as *const (),
        lapack::dgesv_ as *const (),
        blas::dgemm_ as *const (),
        blas::dgemv_ as *const (),
        blas::dsymv_ as *const (),
        blas::dsyrk_ as *const (),
        blas::dsyr2k_ as *const (),
    ];
    std::hint::black_box(symbols);
    single::force_link();
}

/// Abort the process with a message: used for unsupported arguments of routines that have no
/// `info` output (BLAS), where returning would silently give a wrong product.
pub(crate) fn unsupported(routine: &str, what: String) -> ! {
    eprintln!(
        "sdp (faer-backed BLAS/LAPACK): {routine} called with unsupported arguments: {what}. \
         Only the argument combinations Clarabel 0.11 uses are implemented; build with \
         `--features openblas` to use a full BLAS."
    );
    std::process::abort()
}

#[cfg(test)]
mod tests;
