//! The errors of a simulation: what a caller asked for that cannot be run (a setting out of
//! range, a ship or link that does not exist, a run too long to finish in the time a user
//! waits for). Each names the setting (a command-line flag, or a field of the topology file
//! with the file) and says how to fix it. An inconclusive or diverging run is not an error: it
//! is the run's verdict.

use std::fmt;

use crate::format::short;

/// Where a rejected value came from.
#[derive(Clone, Debug, PartialEq)]
pub enum Setting {
    /// A command-line flag, e.g. `--step`.
    Flag(&'static str),
    /// A field of the topology file, e.g. `scenario.step` (a JSON path); the file when known.
    Field {
        /// The file.
        file: Option<String>,
        /// The JSON path.
        field: String,
    },
    /// An argument of a library call (no file, no flag), e.g. `tau`.
    Argument(&'static str),
}

impl Setting {
    /// A field of `file` (when known).
    pub fn field(file: Option<&str>, field: impl Into<String>) -> Setting {
        Setting::Field {
            file: file.map(str::to_string),
            field: field.into(),
        }
    }
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Setting::Flag(flag) => write!(f, "{flag}"),
            Setting::Field {
                file: Some(file),
                field,
            } => write!(f, "{file}: {field}"),
            Setting::Field { file: None, field } => write!(f, "{field}"),
            Setting::Argument(a) => write!(f, "argument `{a}`"),
        }
    }
}

/// What a too-long run would need too many of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Integration steps.
    Steps,
    /// Recorded ship-samples (rows of the series times ships).
    Samples,
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Quantity::Steps => "integration steps",
            Quantity::Samples => "recorded ship-samples",
        })
    }
}

/// Errors of a simulation run.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// A value is out of range or inconsistent with the fleet.
    Invalid {
        /// Where the value came from.
        setting: Setting,
        /// What is wrong.
        problem: String,
        /// How to fix it.
        fix: String,
    },
    /// The run would take more work than the cap allows (steps, history breakpoints, samples).
    TooLong {
        /// The setting that makes the run long.
        setting: Setting,
        /// What is counted.
        quantity: Quantity,
        /// How many the run would need.
        count: f64,
        /// The cap.
        cap: f64,
        /// Why the count is what it is (the numbers it comes from).
        because: String,
        /// What to change.
        fix: String,
    },
}

impl SimError {
    /// Shorthand for [`SimError::Invalid`].
    pub fn invalid(setting: Setting, problem: impl Into<String>, fix: impl Into<String>) -> Self {
        SimError::Invalid {
            setting,
            problem: problem.into(),
            fix: fix.into(),
        }
    }

    /// Names `file` for a file field that carries no file yet (the command line knows the path,
    /// the library may not).
    pub fn in_file(mut self, path: &str) -> Self {
        let setting = match &mut self {
            SimError::Invalid { setting, .. } | SimError::TooLong { setting, .. } => setting,
        };
        if let Setting::Field {
            file: file @ None, ..
        } = setting
        {
            *file = Some(path.to_string());
        }
        self
    }

    /// The setting the error is about.
    pub fn setting(&self) -> &Setting {
        match self {
            SimError::Invalid { setting, .. } | SimError::TooLong { setting, .. } => setting,
        }
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Invalid {
                setting,
                problem,
                fix,
            } => write!(f, "{setting}: {problem}; {fix}"),
            SimError::TooLong {
                setting,
                quantity,
                count,
                cap,
                because,
                fix,
            } => write!(
                f,
                "{setting}: the run would need {} {quantity} ({because}), more than the cap of {} {quantity}; {fix}",
                short(*count),
                short(*cap)
            ),
        }
    }
}

impl std::error::Error for SimError {}
