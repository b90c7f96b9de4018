//! The launcher's view of the hardware bridge's link: the newest [`LinkStatus`] and the worst
//! per-second latency window, for the summary. Absent (and never subscribed) on a simulated plant.

use bus::messages::{FaultCauses, LAYOUT_VERSION, LinkStatus, PlantStatus};
use bus::{Bus, PortError, Subscriber};
use serde::Serialize;

/// Watches the `link` service.
pub struct LinkWatch {
    subscriber: Subscriber<LinkStatus>,
    latest: Option<LinkStatus>,
    worst_publish_p99_ns: u64,
    worst_command_p99_ns: u64,
}

impl LinkWatch {
    /// Subscribes to the link status of `bus`'s system.
    pub fn new(bus: &Bus) -> Result<Self, bus::BusError> {
        Ok(Self {
            subscriber: bus.subscriber::<LinkStatus>(64)?,
            latest: None,
            worst_publish_p99_ns: 0,
            worst_command_p99_ns: 0,
        })
    }

    /// Reads every status that arrived.
    pub fn update(&mut self) -> Result<(), PortError> {
        while let Some(l) = self.subscriber.receive()? {
            if l.layout_version != LAYOUT_VERSION {
                continue;
            }
            self.worst_publish_p99_ns = self.worst_publish_p99_ns.max(l.state_to_publish_p99_ns);
            self.worst_command_p99_ns = self.worst_command_p99_ns.max(l.state_to_command_p99_ns);
            self.latest = Some(l);
        }
        Ok(())
    }

    /// What the summary says of the link (`None` if the bridge never published).
    pub fn summary(&self) -> Option<LinkSummary> {
        self.latest.map(|l| LinkSummary {
            drive_state: l.drive_state_name().to_owned(),
            received: l.received,
            lost: l.lost,
            duplicates: l.duplicates,
            reordered: l.reordered,
            corrupt: l.corrupt,
            foreign: l.foreign,
            max_consecutive_losses: l.max_consecutive_losses,
            clamped_ticks: l.clamped_ticks,
            fault_causes: PlantStatus::fault(FaultCauses::from_bits_retain(l.fault_causes))
                .cause_names()
                .map(str::to_owned)
                .collect(),
            worst_state_to_publish_p99_us: self.worst_publish_p99_ns as f64 / 1e3,
            worst_state_to_command_p99_us: self.worst_command_p99_ns as f64 / 1e3,
        })
    }
}

/// The bridge's link over the run, from its last status.
#[derive(Debug, Clone, Serialize)]
pub struct LinkSummary {
    /// Drive state at the end: disabled, ready, enabled, fault.
    pub drive_state: String,
    /// State datagrams received.
    pub received: u64,
    /// Lost (sequence gaps).
    pub lost: u64,
    /// Duplicates.
    pub duplicates: u64,
    /// Out of order.
    pub reordered: u64,
    /// Rejected: CRC, magic or length.
    pub corrupt: u64,
    /// Rejected: another protocol version.
    pub foreign: u64,
    /// Longest run of ticks without a state datagram.
    pub max_consecutive_losses: u64,
    /// Ticks a command was clamped to the voltage limit.
    pub clamped_ticks: u64,
    /// The latched fault's causes, by name (empty: no fault).
    pub fault_causes: Vec<String>,
    /// The worst one-second window's p99, datagram in → joint state published (µs).
    pub worst_state_to_publish_p99_us: f64,
    /// The worst one-second window's p99, datagram in → command datagram out (µs).
    pub worst_state_to_command_p99_us: f64,
}
