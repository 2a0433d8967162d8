//! Integration tests: one entry point, one module per area, all driving the real binary or the
//! library's public API.

mod common;

mod certify;
mod criteria;
mod criterion_plugin;
mod decompose;
mod inspect;
mod layering;
mod margin;
mod model;
mod mutation;
mod reports;
mod repro_certify;
mod repro_model;
mod repro_simulate;
mod repro_spectral;
mod repro_structure;
mod simulate;
mod sweep;
mod verify;
mod verify_decomposed;
