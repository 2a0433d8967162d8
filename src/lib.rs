//! # delaycert
//!
//! Certifies, with proof, how much constant communication delay a multi-ship consensus
//! formation controller survives.
//!
//! The closed loop of Tao et al. (2025, J. Mar. Sci. Eng. 13(3):549), eqs. 47 and 52, is written
//! as the linear delay system `w' = E w + F w(t - tau)` in reduced (disagreement) coordinates
//! (see `docs/math.md`, section 3). The paper's Lyapunov-Krasovskii condition, eq. 66,
//!
//! ```text
//! N1 = (E+F)^T P + P (E+F) + tau E^T R E + Q
//! M  = [[ N1,            P F,      tau E^T R F     ],
//!       [ F^T P,        -R / tau,  0               ],
//!       [ tau F^T R E,   0,        tau F^T R F - Q ]]      P, Q, R > 0,  M < 0
//! ```
//!
//! proves stability for every constant delay in `[0, tau]`. delaycert searches for the largest
//! such `tau` with the Clarabel SDP solver ([`criteria`]), computes the exact delay margin that
//! no certificate can exceed ([`spectral`]), cross-checks both by simulating the formation
//! ([`simulate`]), and re-verifies the reported certificate in exact arithmetic without the solver
//! ([`proof`], driven by [`pipeline::verify`]).
//!
//! ## Layers
//!
//! A module imports only the modules above it in this list (checked by the test
//! `layering` in `tests/integration/`, which reads every `crate::` path of the sources):
//!
//! - [`exact`]: binary64 numbers as dyadic rationals, the positive-definiteness proof;
//! - [`format`]: short forms of numbers for messages;
//! - [`resources`]: the machine's memory and the default `--max-memory`;
//! - [`stop`]: the deadline and interrupt every long phase checks;
//! - [`model`]: topology files, validation, the fleet, general systems, the matrices E and F;
//! - [`structure`]: the exact split of a fleet into components and Laplacian modes (factors of
//!   the characteristic function, and the certificate's blocks), rigorous eigenvalue enclosures;
//! - [`spectral`]: exact delay margin, crossings, rightmost characteristic roots, the decision
//!   of stability at `tau = 0`;
//! - [`simulate`]: delay-differential-equation integrator, linear and ship models;
//! - [`covering`]: the frequency-domain proof of a constant-delay interval (D-subdivision
//!   covering of the frequency-phase region, built and independently checked);
//! - [`conditions`]: the exact conditions a certificate is proven by (shared vocabulary of the
//!   criteria and the proof);
//! - [`proof`]: the solver-free proof of those conditions, for a system or a mode disk;
//! - [`criteria`]: one module per stability theorem (eq. 66 first) and the delay searches;
//! - [`report`]: the serde types of every JSON file the tool writes;
//! - [`plot`]: every figure (gain maps, stability chart) as SVG, and PNG through resvg;
//! - [`pipeline`]: the jobs (`certify`, `verify`, `sweep`, `merge`, loading), typed request in,
//!   typed run out; the binary's command line sits on top of it.

pub mod exact;
pub mod format;
pub mod resources;
pub mod stop;

pub mod model;
pub mod structure;

pub mod spectral;

pub mod simulate;

pub mod covering;

pub mod conditions;
pub mod proof;

pub mod criteria;

pub mod report;

pub mod plot;

pub mod pipeline;
