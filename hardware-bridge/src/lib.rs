//! The hardware bridge's pure core: what stands between the controller's commands and the arm's
//! servo-controller board.
//!
//! The bridge process takes the simulated plant's place on the bus and talks to the board over UDP
//! with the protocol of `device-link`: the board is the clock master and sends a state datagram
//! every 1 ms; the bridge answers each with a command datagram carrying the voltage to apply until
//! the next one. This crate is everything in that answer that can be decided over plain data:
//!
//! - [`calibration`]: motor encoder counts ↔ joint angles and velocities (and back, for the
//!   device emulator);
//! - [`drive`]: the CiA 402-style drive state machine (Disabled, Ready, Enabled, Fault) and the
//!   control bits it sends;
//! - [`safety`]: voltage clamping, position and velocity limits, encoder plausibility — the layer
//!   that does not trust the controller;
//! - [`link`]: link statistics from sequence numbers, and the link-loss fault;
//! - [`fault`]: why the output went to zero, in words and as a status bit;
//! - [`core`]: [`BridgeCore`], their composition, called by the shell once per datagram;
//! - [`config`]: the `[plant.bridge]` section ([`BridgeConfig`]) and its rules;
//! - [`emulated_device`]: the board side, for the device emulator: its drive rules and the faults
//!   the emulator injects;
//! - [`encoder_board`]: the board's velocity field, for the device emulator: a backward
//!   difference of the counts it reports, as an encoder board gives it.
//!
//! The process shell owns the socket, the clock and the bus: it decodes datagrams, passes the
//! controller's command through the plant's late-command gate, calls [`BridgeCore`], and sends
//! and publishes what it returns. [`BridgeCore::on_state`] allocates nothing and never panics.
//!
//! This crate must never depend on the bus, iceoryx2, sockets (`std::net` beyond parsing an
//! address in validation), clocks (`std::time`), threads, files or printing: deterministic step
//! functions over plain data only.

pub mod calibration;
pub mod config;
pub mod core;
pub mod drive;
pub mod emulated_device;
pub mod encoder_board;
pub mod fault;
pub mod link;
pub mod safety;

pub use self::core::{BridgeCore, BridgeTick};
pub use calibration::{AxisCalibration, Calibration};
pub use config::{BridgeConfig, DEVICE_PERIOD_US, EmulatorConfig};
pub use drive::{Drive, DriveState};
pub use encoder_board::EncoderBoard;
pub use fault::{BridgeFault, fault_bits};
pub use link::{Arrival, LinkCounters, LinkStats};
pub use safety::{SafetyLayer, SafetyLimits, SafetyOutput};
