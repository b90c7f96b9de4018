//! The `scara` package: configuration loading, the offline composition of the cores, traces,
//! tables and plots — the wiring behind the `scara` command.
//!
//! The control, planning, plant and metric logic lives in the core crates (`controller`,
//! `trajectory-planner`, `plant-sim`, `monitor`); this package only composes them and moves data
//! between them, files and the terminal.

// Small functions (CONTRIBUTING): none over `too-many-lines-threshold` (clippy.toml, 80).
#![warn(clippy::too_many_lines)]

pub mod config;
pub mod offline;
pub mod open_loop;
pub mod process;
pub mod recording;
pub mod report;
pub mod run_dir;
pub mod table;
pub mod trace_csv;
