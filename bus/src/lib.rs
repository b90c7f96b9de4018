//! The bus of the SCARA process set: the fixed-size messages, the service names (prefixed by the
//! system name, so two sets can run side by side), the iceoryx2 wiring (publish/subscribe plus an
//! event per stream to wake the reader: no sleeping and polling), heartbeats, and the real-time
//! setup of a process (core pinning, SCHED_FIFO, mlockall, timer slack, absolute-deadline ticks).
//!
//! This crate must never depend on the control, planning, plant or metric cores: it moves their
//! data, it does not compute it.

pub mod alloc_counter;
pub mod clock;
pub mod config;
pub mod messages;
pub mod operator;
pub mod operator_files;
pub mod ports;
pub mod realtime;
pub mod services;
pub mod stop;
pub mod ticker;
pub mod wait;

pub use config::{Mode, Placement, RuntimeConfig};
pub use ports::{Bus, PortError, Publisher, Subscriber};
pub use stop::StopFlag;

/// Setting up a bus resource failed: which one, and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{resource}: {problem}")]
pub struct BusError {
    /// The node or service.
    pub resource: String,
    /// What went wrong.
    pub problem: String,
}

impl BusError {
    pub(crate) fn new(resource: &str, problem: String) -> Self {
        Self {
            resource: resource.to_owned(),
            problem,
        }
    }
}
