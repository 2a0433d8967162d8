//! Bisection for the largest delay that a criterion certifies.
