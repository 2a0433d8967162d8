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
//! ([`verify`]).
//!
//! Layers (dependencies flow one way: the binary's command line -> everything, `criteria` -> `sdp` + `model`):
//! - [`model`]: topology files, validation, the matrices E and F;
//! - [`criteria`]: one module per stability theorem (eq. 66 first) and the delay search;
//! - [`covering`]: the frequency-domain proof of a delay interval (D-subdivision covering);
//! - [`structure`]: the exact split of a fleet into components and modes (small blocks);
//! - [`spectral`]: exact delay margin, crossings, rightmost characteristic roots;
//! - [`simulate`]: delay-differential-equation integrator, linear and ship models;
//! - [`verify`]: solver-free proof that a stored certificate is valid;
//! - [`report`]: the serde types of the JSON report (`delaycert.report/1`);
//! - [`plot`]: every figure (gain maps, stability chart) as SVG, and PNG through resvg;

pub mod covering;
pub mod criteria;
pub mod exact;
pub mod model;
pub mod pipeline;
pub mod plot;
pub mod report;
pub mod resources;
pub mod simulate;
pub mod spectral;
pub mod structure;
pub mod verify;
