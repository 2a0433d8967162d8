//! SDPA export (todo).
