//! The `scara` command.
fn main() {}
