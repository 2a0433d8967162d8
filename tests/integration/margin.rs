//! Integration tests for `margin`.
