//! Integration tests for `certify`.
