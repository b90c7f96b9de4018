//! The process shells of the set: each wires one core to the bus and the clock, and nothing else.
//! The planner streams the plan, the controller runs the law on each joint state, the plant is the
//! clock master; the monitor watches. The `launcher` crate brings them up, supervises them and
//! stops them in order.
//!
//! The shells live here rather than in the core crates because they need the whole system
//! configuration (names, placement, mode); the cores stay free of the bus.
//!
//! Dependency rule (enforced by `scripts/check-deps.sh`): it never depends on the `scara`
//! command's package or its command-line parser (`clap`): the binary parses, the runtime runs.

#![warn(clippy::too_many_lines)]

pub mod bridge;
pub mod controller;
pub mod due_command;
pub mod emulator;
pub mod exciter;
pub mod file_desk;
pub mod gains_desk;
pub mod health;

pub mod law_desk;
pub mod loop_log;
pub mod memory;
pub mod monitor;
pub mod operator_desk;
pub mod pairing;
pub mod planner;
pub mod planner_desk;
pub mod plant;
pub mod plant_loop;
pub mod plant_side;
pub mod run_plan;
pub mod runner;
pub mod startup;
pub mod udp;
