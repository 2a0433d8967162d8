//! Single-precision symbols (`ssyevr_`, `sgemm_`, ...). Clarabel's generic dense code is
//! instantiated for `f32` too, so the linker needs these names, but this crate only ever
//! solves in `f64`: each one aborts with a message naming the routine. Every Fortran argument
//! is a pointer, so each stub takes the routine's exact number of pointer arguments.

use std::os::raw::c_void;

type P = *const c_void;

macro_rules! f32_stub {
    ($name:ident, $($arg:ident),+) => {
        /// Not provided: aborts (this crate solves in double precision only).
        ///
        /// # Safety
        /// Never returns.
        #[no_mangle]
        pub unsafe extern "C" fn $name($($arg: P),+) {
            $(let _ = $arg;)+
            super::unsupported(
                stringify!($name),
                "single precision is not provided (sdp solves in f64)".to_string(),
            )
        }
    };
}

f32_stub!(
    ssyevr_, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14, a15, a16, a17, a18, a19,
    a20, a21
);
f32_stub!(spotrf_, a1, a2, a3, a4, a5);
f32_stub!(spotrs_, a1, a2, a3, a4, a5, a6, a7, a8);
f32_stub!(sgesdd_, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14);
f32_stub!(sgesvd_, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14);
f32_stub!(sgesv_, a1, a2, a3, a4, a5, a6, a7, a8);
f32_stub!(sgemm_, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13);
f32_stub!(sgemv_, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11);
f32_stub!(ssymv_, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10);
f32_stub!(ssyrk_, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10);
f32_stub!(ssyr2k_, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12);

/// Reference every stub so the linker keeps this object file.
#[inline(never)]
pub fn force_link() {
    let symbols: [*const (); 11] = [
        ssyevr_ as *const (),
        spotrf_ as *const (),
        spotrs_ as *const (),
        sgesdd_ as *const (),
        sgesvd_ as *const (),
        sgesv_ as *const (),
        sgemm_ as *const (),
        sgemv_ as *const (),
        ssymv_ as *const (),
        ssyrk_ as *const (),
        ssyr2k_ as *const (),
    ];
    std::hint::black_box(symbols);
}
