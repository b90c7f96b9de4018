//! The launcher's view of the hardware bridge's link: the newest [`LinkStatus`] and the worst
//! per-second latency window, for the summary. Absent (and never subscribed) on a simulated plant.

use bus::messages::{FaultCauses, LAYOUT_VERSION, LinkCounters, LinkStatus, PlantStatus};
use bus::{Bus, PortError, Subscriber};
use serde::Serialize;

/// Watches the `link` service.
pub struct LinkWatch {
    subscriber: Subscriber<LinkStatus>,
    seen: LinkSeen,
}

impl LinkWatch {
    /// Subscribes to the link status of `bus`'s system.
    pub fn new(bus: &Bus) -> Result<Self, bus::BusError> {
        Ok(Self {
            subscriber: bus.subscriber::<LinkStatus>(64)?,
            seen: LinkSeen::default(),
        })
    }

    /// Reads every status that arrived.
    pub fn update(&mut self) -> Result<(), PortError> {
        while let Some(l) = self.subscriber.receive()? {
            self.seen.take(&l);
        }
        Ok(())
    }

    /// What the summary says of the link (`None` if the bridge never published).
    pub fn summary(&self) -> Option<LinkSummary> {
        self.seen.summary()
    }
}

/// What the link statuses said over the run: the newest, and the worst per-second p99s.
#[derive(Debug, Clone, Copy, Default)]
struct LinkSeen {
    latest: Option<LinkStatus>,
    worst_publish_p99_ns: u64,
    worst_command_p99_ns: u64,
}

impl LinkSeen {
    /// Takes in one status (one of another layout version is ignored).
    fn take(&mut self, l: &LinkStatus) {
        if l.layout_version != LAYOUT_VERSION {
            return;
        }
        self.worst_publish_p99_ns = self.worst_publish_p99_ns.max(l.state_to_publish_p99_ns);
        self.worst_command_p99_ns = self.worst_command_p99_ns.max(l.state_to_command_p99_ns);
        self.latest = Some(*l);
    }

    fn summary(&self) -> Option<LinkSummary> {
        self.latest.map(|l| LinkSummary {
            drive_state: l.drive_state_name().to_owned(),
            counters: LinkCounters::from(&l),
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
    /// The link's counts at the end (their keys flat in the JSON: `received`, `lost`, ...).
    #[serde(flatten)]
    pub counters: LinkCounters,
    /// The latched fault's causes, by name (empty: no fault).
    pub fault_causes: Vec<String>,
    /// The worst one-second window's p99, datagram in → joint state published (µs).
    pub worst_state_to_publish_p99_us: f64,
    /// The worst one-second window's p99, datagram in → command datagram out (µs).
    pub worst_state_to_command_p99_us: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::messages::plant_status;

    fn status(received: u64, publish_p99_ns: u64, command_p99_ns: u64) -> LinkStatus {
        LinkStatus {
            layout_version: LAYOUT_VERSION,
            received,
            state_to_publish_p99_ns: publish_p99_ns,
            state_to_command_p99_ns: command_p99_ns,
            ..LinkStatus::default()
        }
    }

    #[test]
    fn the_summary_keeps_the_newest_counts_and_the_worst_window_of_the_run() {
        let mut seen = LinkSeen::default();
        assert!(seen.summary().is_none(), "no status: no link to report");
        seen.take(&status(1000, 40_000, 90_000));
        seen.take(&status(2000, 70_000, 60_000));
        let mut newest = status(3000, 20_000, 30_000);
        // Causes are sent from bit 0 (the cause index), not at the joint state's bit 8.
        newest.fault_causes = (plant_status::CAUSE_LINK_LOSS | plant_status::CAUSE_DEVICE_FAULT)
            >> plant_status::CAUSE_SHIFT;
        seen.take(&newest);
        // Another layout version: not read.
        seen.take(&LinkStatus {
            layout_version: LAYOUT_VERSION + 1,
            ..status(9999, 1_000_000, 1_000_000)
        });
        let s = seen.summary().unwrap();
        assert_eq!(s.counters.received, 3000);
        assert_eq!(s.worst_state_to_publish_p99_us, 70.0);
        assert_eq!(s.worst_state_to_command_p99_us, 90.0);
        assert_eq!(s.fault_causes, ["link loss", "device fault"]);
    }

    #[test]
    fn the_summary_s_json_keeps_the_counters_flat_in_the_order_of_the_wire_message() {
        let l = LinkStatus {
            received: 3000,
            lost: 4,
            duplicates: 1,
            reordered: 2,
            corrupt: 3,
            foreign: 6,
            consecutive_losses: 9,
            max_consecutive_losses: 7,
            clamped_ticks: 5,
            drive_state: 2,
            state_to_publish_p99_ns: 31_500,
            state_to_command_p99_ns: 72_000,
            ..status(0, 0, 0)
        };
        let mut seen = LinkSeen::default();
        seen.take(&l);
        let json = serde_json::to_string(&seen.summary().unwrap()).unwrap();
        assert_eq!(
            json,
            "{\"drive_state\":\"enabled\",\"received\":3000,\"lost\":4,\"duplicates\":1,\
             \"reordered\":2,\"corrupt\":3,\"foreign\":6,\"max_consecutive_losses\":7,\
             \"clamped_ticks\":5,\"fault_causes\":[],\"worst_state_to_publish_p99_us\":31.5,\
             \"worst_state_to_command_p99_us\":72.0}"
        );
    }
}
