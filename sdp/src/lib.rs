//! # sdp: linear matrix inequalities over Clarabel
//!
//! Symmetric matrix variables, linear matrix expressions, block LMIs, strict feasibility, and
//! lowering to Clarabel's PSD cones. Knows nothing about ships.
