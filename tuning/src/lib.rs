//! Automatic tuning of the fuzzy-SMC (work in progress: filled in by the tuning work).
