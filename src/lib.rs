//! The `scara` package: configuration loading, the offline composition of the cores, traces,
//! tables and plots — the wiring behind the `scara` command.
//!
//! The control, planning, plant and metric logic lives in the core crates (`controller`,
//! `trajectory-planner`, `plant-sim`, `monitor`); this package only composes them and moves data
//! between them, files and the terminal.

pub mod config;
pub mod offline;
pub mod open_loop;
pub mod process;
pub mod recording;
pub mod report;
pub mod run_dir;
pub mod table;
pub mod trace_csv;
