//! Commissioning cores (work in progress).
