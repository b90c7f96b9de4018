//! The `scara` package: configuration loading, the offline composition of the cores, and the `scara` command.
