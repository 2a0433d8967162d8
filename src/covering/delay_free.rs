//! The theorem's hypothesis at `tau = 0`: `E0 + F0` is Hurwitz, decided exactly (docs/math.md
//! section 5b). Without it a covering proves nothing: the stability-switch system
//! `E = [[0, 1], [-2, 0.1]]`, `F = [[0, 0], [1, 0]]` has no root on the imaginary axis for any
//! delay in `[0, 0.1]`, yet it is unstable there, because it is unstable at `tau = 0`.
//!
//! The decision is the one [`crate::spectral::stability`] makes for a general block, on the
//! exact sum of the binary64 entries: the Routh-Hurwitz criterion on the exact characteristic
//! polynomial up to [`EXACT_MAX_DIM`] states ([`crate::spectral::hurwitz`]), a Lyapunov equation
//! solved in floating point and proven in exact arithmetic up to [`LYAPUNOV_MAX_DIM`]
//! ([`crate::spectral::lyapunov`]). For a family, the nominal member is decided; the covering's
//! line `tau = 0` then carries stability to every member (no eigenvalue of `E + F` reaches the
//! imaginary axis along the connected family).

use faer::Mat;

use crate::exact::DyadicMatrix;
use crate::spectral::hurwitz;
use crate::spectral::lyapunov::{self, LyapunovProof};
use crate::spectral::stability::{EXACT_MAX_DIM, LYAPUNOV_MAX_DIM};

/// Proves `E + F` Hurwitz exactly; `Ok` says how, `Err` why not (not Hurwitz, or undecided).
/// The entries must be finite (the family was validated).
pub fn prove_hurwitz(e: &Mat<f64>, f: &Mat<f64>) -> Result<String, String> {
    let n = e.nrows();
    let flat = |m: &Mat<f64>| (0..n * n).map(|k| m[(k / n, k % n)]).collect::<Vec<_>>();
    let a = DyadicMatrix::from_f64(n, n, &flat(e)).add(&DyadicMatrix::from_f64(n, n, &flat(f)));
    if n <= EXACT_MAX_DIM {
        let t = hurwitz::test_matrix(&a);
        return if t.stable {
            Ok("Routh-Hurwitz on the exact characteristic polynomial of E + F".into())
        } else {
            Err(format!(
                "E + F is not Hurwitz (Routh-Hurwitz on its exact characteristic polynomial{}): the \
                 system is not stable without delay, and a frequency covering proves nothing then",
                match t.failing_minor {
                    Some(k) => format!(", Hurwitz minor {k} is not positive"),
                    None => String::new(),
                }
            ))
        };
    }
    if n > LYAPUNOV_MAX_DIM {
        return Err(format!(
            "E + F has {n} states, beyond the exact decision of its stability (limit \
             {LYAPUNOV_MAX_DIM}); decompose the system into smaller blocks"
        ));
    }
    let af = e + f;
    match lyapunov::prove(&af, &a) {
        LyapunovProof::Stable => {
            Ok("a Lyapunov equation of E + F solved and proven in exact arithmetic".into())
        }
        LyapunovProof::Unstable { .. } => Err(
            "E + F is not Hurwitz (Lyapunov inertia proven in exact arithmetic: a root in the \
             right half-plane): the system is not stable without delay"
                .into(),
        ),
        LyapunovProof::Unproven => Err(
            "E + F could not be proven Hurwitz (a root at or very near the imaginary axis)".into(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m2(a: [[f64; 2]; 2]) -> Mat<f64> {
        Mat::from_fn(2, 2, |i, j| a[i][j])
    }

    #[test]
    fn decides_small_and_larger_systems() {
        let f = m2([[0.0, 0.0], [1.0, 0.0]]);
        let switch = m2([[0.0, 1.0], [-2.0, 0.1]]);
        let e = prove_hurwitz(&switch, &f).unwrap_err();
        assert!(e.contains("not Hurwitz"), "{e}");
        let damped = m2([[0.0, 1.0], [-2.0, -0.1]]);
        assert!(prove_hurwitz(&damped, &f).is_ok());
        // 12 states: a stable chain, by the Lyapunov route.
        let n = 12;
        let e = Mat::from_fn(n, n, |i, j| {
            if i == j {
                -1.0
            } else if j == i + 1 {
                0.5
            } else {
                0.0
            }
        });
        let how = prove_hurwitz(&e, &Mat::zeros(n, n)).unwrap();
        assert!(how.contains("Lyapunov"), "{how}");
        let mut bad = e.clone();
        bad[(3, 3)] = 0.5;
        assert!(prove_hurwitz(&bad, &Mat::zeros(n, n)).is_err());
    }
}
