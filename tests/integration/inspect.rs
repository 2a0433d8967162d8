//! Integration tests for `inspect`.
