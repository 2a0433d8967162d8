//! Integration tests for `simulate`.
