//! Serde types of the JSON report `delaycert.report/1` (formats.md). Types only, no logic.
