//! The process shells of the set: each wires one core to the bus and the clock, and nothing else.
//! The planner streams the plan, the controller runs the law on each joint state, the plant is the
//! clock master, and `launch` brings them up, supervises them and stops them in order.
//!
//! The shells live here rather than in the core crates because they need the whole system
//! configuration (names, placement, mode) that this package owns; the cores stay free of the bus.

pub mod bridge;
pub mod controller;
pub mod due_command;
pub mod emulator;
pub mod health;
pub mod launch;
pub mod loop_log;
pub mod monitor;
pub mod pairing;
pub mod planner;
pub mod plant;
pub mod plant_side;
pub mod runner;
pub mod startup;
pub mod udp;
