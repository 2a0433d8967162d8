//! The one decision of stability at `tau = 0` (is `E + F` Hurwitz?), shared by every command:
//! `inspect` and the report's `system` summary, `margin` and `certify`. It is made block by block
//! on the exact split of [`crate::structure`] (the characteristic polynomial of `E + F` is the
//! product of the blocks'), exactly wherever the numbers allow, and says so; it never guesses.
//!
//! Per block, with `A = E_k + F_k` formed exactly from the binary64 entries (dyadic rationals):
//! - a block kept with the translation root `s = 0` (the paper's literal coordinates): not
//!   stable, by `L 1 = 0` (docs/math.md section 2);
//! - up to [`EXACT_MAX_DIM`] states (every velocity and mode block, small components and
//!   general systems): the Routh-Hurwitz criterion on the characteristic polynomial computed in
//!   exact integer arithmetic ([`super::hurwitz`]); scale-free, so a slow but stable mode
//!   `s^2 + 3e6 s + 2` is stable however small its abscissa;
//! - a larger component with symmetric `L_CC`: stable by the damping theorem for
//!   `s^2 x + s C x + K x = 0` with `C = eta2 (L_CC + B_C)` positive definite and
//!   `K = eta1 L_CC` positive semidefinite (`x^* C x > 0`, `x^* K x >= 0` give
//!   `Re s < 0` except for the root `s = 0` of `K 1 = 0`, which the reduced coordinates remove;
//!   the fleet's validation guarantees the definiteness);
//! - up to [`LYAPUNOV_MAX_DIM`] states: a Lyapunov equation solved in floating point and proven
//!   (or its inertia used to prove instability) in exact arithmetic ([`super::lyapunov`]);
//!   failing both, an exact singularity test finds a root `s = 0`;
//! - anything else is inconclusive, with the reason.
//!
//! A mode block is built from a floating-point eigenvalue `mu` of `L_CC` (unless its component
//! has one ship). Its verdict is exact for that `mu`, and is only reported if the same verdict
//! holds at the corners of the box `mu +- error` (the eigenvalue's error estimate): otherwise
//! the mode is too close to the stability boundary for its eigenvalue estimate and the answer is
//! inconclusive. (A real `mu` of these Laplacians is positive, so real modes are always stable;
//! only complex modes of directed components can be unstable at `tau = 0`.)

use serde::Serialize;

use super::hurwitz;
use super::lyapunov::{self, LyapunovProof};
use super::mode::short_c;
use crate::exact::DyadicMatrix;
use crate::model::DelaySystem;
use crate::structure::factors::mode_system;
use crate::structure::{Factor, FactorKind, Structure};

/// Largest block decided by the exact characteristic polynomial.
pub const EXACT_MAX_DIM: usize = 8;

/// Largest block decided by an exact Lyapunov proof.
pub const LYAPUNOV_MAX_DIM: usize = 250;

/// The three-way answer about `tau = 0`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "lowercase")]
pub enum DelayFreeStability {
    /// `E + F` is Hurwitz; `proof` says how that was decided.
    Stable {
        /// How it was decided (which exact tests, on how many blocks).
        proof: String,
    },
    /// `E + F` is not Hurwitz (a root with `Re s >= 0`); `proof` names the block and the test.
    Unstable {
        /// The block and the exact test that decided it.
        proof: String,
    },
    /// Could not be decided without guessing; `reason` says why and what would help.
    Inconclusive {
        /// Why, and what would help.
        reason: String,
    },
}

impl DelayFreeStability {
    /// `stable`, `unstable` or `inconclusive`.
    pub fn as_str(&self) -> &'static str {
        match self {
            DelayFreeStability::Stable { .. } => "stable",
            DelayFreeStability::Unstable { .. } => "unstable",
            DelayFreeStability::Inconclusive { .. } => "inconclusive",
        }
    }

    /// True when decided stable.
    pub fn is_stable(&self) -> bool {
        matches!(self, DelayFreeStability::Stable { .. })
    }

    /// The proof or the reason.
    pub fn detail(&self) -> &str {
        match self {
            DelayFreeStability::Stable { proof } | DelayFreeStability::Unstable { proof } => proof,
            DelayFreeStability::Inconclusive { reason } => reason,
        }
    }
}

/// A block's verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Hurwitz.
    Stable,
    /// Not Hurwitz.
    Unstable,
    /// Not decided.
    Inconclusive,
}

/// The decision for one block.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockStability {
    /// The verdict.
    pub verdict: Verdict,
    /// How it was reached, or why not (one phrase).
    pub how: String,
    /// `s = 0` is a root (exactly).
    pub zero_root: bool,
    /// Number of roots in the open right half-plane at `tau = 0`, when known exactly or by
    /// proof (Routh's theorem, inertia).
    pub rhp: Option<usize>,
}

impl BlockStability {
    fn new(verdict: Verdict, how: impl Into<String>) -> Self {
        BlockStability {
            verdict,
            how: how.into(),
            zero_root: false,
            rhp: if verdict == Verdict::Stable {
                Some(0)
            } else {
                None
            },
        }
    }
}

fn exact_sum(sys: &DelaySystem) -> Option<DyadicMatrix> {
    let n = sys.dim();
    let mut e = Vec::with_capacity(n * n);
    let mut f = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (sys.e[(i, j)], sys.f[(i, j)]);
            if !(x.is_finite() && y.is_finite()) {
                return None;
            }
            e.push(x);
            f.push(y);
        }
    }
    Some(DyadicMatrix::from_f64(n, n, &e).add(&DyadicMatrix::from_f64(n, n, &f)))
}

fn exact_test(sys: &DelaySystem) -> Option<hurwitz::HurwitzTest> {
    exact_sum(sys).map(|a| hurwitz::test_matrix(&a))
}

/// The decision for one block of a fleet with gains `eta1`, `eta2` (unused for a general
/// system's blocks).
pub fn block_stability(block: &Factor, eta1: f64, eta2: f64) -> BlockStability {
    if block.translation_root {
        return BlockStability {
            zero_root: true,
            ..BlockStability::new(
                Verdict::Unstable,
                "s = 0 is a root at every delay: L 1 = 0, the free translation of the formation",
            )
        };
    }
    let sys = &block.system;
    let n = sys.dim();
    if n <= EXACT_MAX_DIM {
        let Some(t) = exact_test(sys) else {
            return BlockStability::new(
                Verdict::Inconclusive,
                "E or F has a non-finite entry (an input too large for double precision)",
            );
        };
        let mut out = BlockStability {
            verdict: if t.stable {
                Verdict::Stable
            } else {
                Verdict::Unstable
            },
            how: match t.failing_minor {
                None => "Routh-Hurwitz on the exact characteristic polynomial".into(),
                Some(k) => format!(
                    "Routh-Hurwitz on the exact characteristic polynomial: Hurwitz minor {k} is not positive"
                ),
            },
            zero_root: t.zero_root,
            rhp: t.rhp,
        };
        if let FactorKind::Mode { mu, b, error } = block.kind {
            if error > 0.0 && !robust(mu, b, error, eta1, eta2, t.stable) {
                out.verdict = Verdict::Inconclusive;
                out.how = format!(
                    "the stability boundary lies within the error estimate {error:.1e} of its eigenvalue"
                );
            }
        }
        return out;
    }
    if let FactorKind::Component { symmetric: true } = block.kind {
        return BlockStability::new(
            Verdict::Stable,
            "damping theorem: symmetric L_CC, C = eta2 (L_CC + B_C) > 0, K = eta1 L_CC >= 0",
        );
    }
    if n > LYAPUNOV_MAX_DIM {
        return BlockStability::new(
            Verdict::Inconclusive,
            format!(
                "a block of {n} states with unequal pinning and directed links is beyond the exact decision (limit {LYAPUNOV_MAX_DIM} states)"
            ),
        );
    }
    let Some(a) = exact_sum(sys) else {
        return BlockStability::new(
            Verdict::Inconclusive,
            "E or F has a non-finite entry (an input too large for double precision)",
        );
    };
    let af = &sys.e + &sys.f;
    match lyapunov::prove(&af, &a) {
        LyapunovProof::Stable => BlockStability::new(
            Verdict::Stable,
            "Lyapunov equation solved and proven in exact arithmetic",
        ),
        LyapunovProof::Unstable { rhp } => BlockStability {
            rhp: Some(rhp),
            ..BlockStability::new(
                Verdict::Unstable,
                "Lyapunov inertia proven in exact arithmetic: a root in the right half-plane",
            )
        },
        LyapunovProof::Unproven if hurwitz::is_singular(&a) => BlockStability {
            zero_root: true,
            ..BlockStability::new(Verdict::Unstable, "E + F is exactly singular: s = 0 is a root")
        },
        LyapunovProof::Unproven => BlockStability::new(
            Verdict::Inconclusive,
            format!(
                "neither stability nor instability of this {n}-state block could be proven: a root is at or very near the imaginary axis"
            ),
        ),
    }
}

/// Whether the mode's verdict is the same at the corners of `mu +- error` (real `mu`: the two
/// ends).
fn robust(
    mu: num_complex::Complex64,
    b: f64,
    error: f64,
    eta1: f64,
    eta2: f64,
    stable: bool,
) -> bool {
    let corners: Vec<num_complex::Complex64> = if mu.im == 0.0 {
        vec![mu - error, mu + error]
    } else {
        [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
            .iter()
            .map(|&(x, y)| mu + num_complex::Complex64::new(x * error, y * error))
            .collect()
    };
    corners.into_iter().all(|m| {
        let m = if mu.im != 0.0 && m.im <= 0.0 {
            num_complex::Complex64::new(m.re, 0.0)
        } else {
            m
        };
        exact_test(&mode_system(m, b, eta1, eta2)).is_some_and(|t| t.stable == stable)
    })
}

/// What a block is, for messages: `mode mu = 1.5 of component 3 (ship usv5)`.
pub fn describe_block(st: &Structure, block: &Factor, names: &[String]) -> String {
    let comp = if st.components.is_empty() {
        format!("block {} of the general system", block.index + 1)
    } else {
        st.describe_component(block.component, names)
    };
    match &block.kind {
        FactorKind::Velocity { b } => {
            format!("the consensus velocity q' = -eta2 {b} q of {comp}")
        }
        FactorKind::Mode { mu, .. } => format!("mode mu = {} of {comp}", short_c(*mu)),
        FactorKind::Component { .. } => format!("{comp} ({} states)", block.dim()),
        FactorKind::States { states } => format!("{comp} ({} states)", states.len()),
    }
}

/// The decision for the whole split, with every block's.
pub fn delay_free_stability(
    st: &Structure,
    per_block: &[BlockStability],
    names: &[String],
) -> DelayFreeStability {
    if let Some((b, d)) = st
        .factors
        .iter()
        .zip(per_block)
        .find(|(_, d)| d.verdict == Verdict::Unstable)
    {
        return DelayFreeStability::Unstable {
            proof: format!("{}: {}", describe_block(st, b, names), d.how),
        };
    }
    if let Some((b, d)) = st
        .factors
        .iter()
        .zip(per_block)
        .find(|(_, d)| d.verdict == Verdict::Inconclusive)
    {
        return DelayFreeStability::Inconclusive {
            reason: format!("{}: {}", describe_block(st, b, names), d.how),
        };
    }
    let mut ways: Vec<(String, usize)> = Vec::new();
    for d in per_block {
        let key = d.how.split(':').next().unwrap_or("").to_string();
        match ways.iter_mut().find(|(k, _)| *k == key) {
            Some((_, c)) => *c += 1,
            None => ways.push((key, 1)),
        }
    }
    let parts: Vec<String> = ways
        .iter()
        .map(|(k, c)| format!("{k} ({c} block{})", if *c == 1 { "" } else { "s" }))
        .collect();
    DelayFreeStability::Stable {
        proof: if parts.is_empty() {
            "no state".into()
        } else {
            parts.join("; ")
        },
    }
}
