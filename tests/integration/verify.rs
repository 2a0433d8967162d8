//! Integration tests for `verify`.
