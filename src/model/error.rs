//! Typed errors for reading and validating topology files. Each variant carries the file, the
//! field (a JSON path), and enough context for a message that says how to fix the input.

use std::fmt;

/// Everything that can be wrong with a topology file.
#[derive(Debug)]
pub enum ModelError {
    /// The file could not be read.
    Io { path: String, source: std::io::Error },
    /// A field is invalid. `field` is a JSON path (`controller.eta1`, `graph.adjacency[2][3]`).
    Invalid { path: String, field: String, message: String },
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::Io { path, source } => write!(f, "{path}: cannot read file: {source}"),
            ModelError::Invalid { path, field, message } => write!(f, "{path}: {field}: {message}"),
        }
    }
}

impl std::error::Error for ModelError {}
