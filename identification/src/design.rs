//! design (next)
