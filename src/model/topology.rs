//! Reading topology files (formats.md): the `graph` forms, `controller`, `formation`,
//! `delay`, `scenario`, and the general `system: {E, F}` form, with validation.

use super::{ModelError, Topology};

/// Reads and validates a topology file.
pub fn load(path: &str) -> Result<Topology, ModelError> {
    Err(ModelError::Invalid { path: path.into(), field: "graph".into(), message: "not implemented yet".into() })
}
