//! Integration tests for `model`.
