//! What can be wrong with a `scenario` section. Every variant carries the file (when known)
//! and the JSON path of the field (`scenario.initial[2].speed`), so that the message says
//! where to look and what to change.

use std::fmt;

/// What is wrong with a `scenario` section.
#[derive(Clone, Debug, PartialEq)]
pub enum ScenarioError {
    /// A value has the wrong JSON type (e.g. an array where an object belongs).
    WrongType {
        /// The file, when known.
        path: Option<String>,
        /// JSON path of the field.
        field: String,
        /// What belongs there.
        expected: &'static str,
        /// What was found (`an array`, `a string`, ...).
        found: &'static str,
    },
    /// A key the section does not have.
    UnknownField {
        /// The file, when known.
        path: Option<String>,
        /// JSON path of the unknown key.
        field: String,
        /// The keys the section has.
        known: &'static [&'static str],
    },
    /// A required key is absent.
    Missing {
        /// The file, when known.
        path: Option<String>,
        /// JSON path of the missing key.
        field: String,
        /// What to give.
        what: &'static str,
    },
    /// A value is out of range or malformed.
    Invalid {
        /// The file, when known.
        path: Option<String>,
        /// JSON path of the field.
        field: String,
        /// What is wrong and how to fix it.
        message: String,
    },
}

impl ScenarioError {
    /// Shorthand for [`ScenarioError::Invalid`] without a file.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError::Invalid {
            path: None,
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error, naming `file`.
    pub fn in_file(mut self, file: &str) -> Self {
        let p = match &mut self {
            ScenarioError::WrongType { path, .. }
            | ScenarioError::UnknownField { path, .. }
            | ScenarioError::Missing { path, .. }
            | ScenarioError::Invalid { path, .. } => path,
        };
        *p = Some(file.to_string());
        self
    }

    /// The file, when known.
    pub fn path(&self) -> Option<&str> {
        match self {
            ScenarioError::WrongType { path, .. }
            | ScenarioError::UnknownField { path, .. }
            | ScenarioError::Missing { path, .. }
            | ScenarioError::Invalid { path, .. } => path.as_deref(),
        }
    }

    /// JSON path of the field the error is about.
    pub fn field(&self) -> &str {
        match self {
            ScenarioError::WrongType { field, .. }
            | ScenarioError::UnknownField { field, .. }
            | ScenarioError::Missing { field, .. }
            | ScenarioError::Invalid { field, .. } => field,
        }
    }

    /// What is wrong and how to fix it (the message without file and field).
    pub fn message(&self) -> String {
        match self {
            ScenarioError::WrongType {
                expected, found, ..
            } => format!("is {found}; give {expected}"),
            ScenarioError::UnknownField { known, .. } => format!(
                "is not a field of this section; the fields are {}",
                known.join(", ")
            ),
            ScenarioError::Missing { what, .. } => format!("is missing; give {what}"),
            ScenarioError::Invalid { message, .. } => message.clone(),
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(p) = self.path() {
            write!(f, "{p}: ")?;
        }
        write!(f, "{}: {}", self.field(), self.message())
    }
}

impl std::error::Error for ScenarioError {}
