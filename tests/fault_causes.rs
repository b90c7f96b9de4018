//! The bridge's fault bits (`hardware-bridge/src/fault.rs`, `fault_bits`) and the cause names the
//! bus gives them (`bus/src/messages.rs`, `plant_status::FAULT_CAUSES`, what the monitor and
//! `scara launch` show) are two lists kept in two crates that do not know each other: bit `i` of
//! the one is name `i` of the other. This ties them, so a kind added, removed or reordered on one
//! side and not on the other fails here.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use bus::messages::plant_status::{self, CAUSE_SHIFT, FAULT_CAUSES};
use hardware_bridge::{BridgeFault, fault_bits};

/// Every kind of bridge fault and the cause name a reader of the bus must see for it.
fn kinds() -> [(BridgeFault, &'static str); 7] {
    [
        (
            BridgeFault::PositionLimit {
                axis: 1,
                q_rad: 3.0,
            },
            "position limit",
        ),
        (
            BridgeFault::VelocityLimit {
                axis: 2,
                qd_rad_s: 9.0,
            },
            "velocity limit",
        ),
        (BridgeFault::EncoderMismatch { axis: 1 }, "encoder mismatch"),
        (BridgeFault::LinkLoss { consecutive: 11 }, "link loss"),
        (BridgeFault::Device { bits: 0 }, "device fault"),
        (BridgeFault::EnableTimeout, "enable timeout"),
        (BridgeFault::CommandTimeout, "command timeout"),
    ]
}

#[test]
fn each_bridge_fault_reads_back_on_the_bus_as_its_own_cause_name() {
    for (fault, name) in kinds() {
        // As the bridge shell publishes it: the joint state's status (runtime/src/bridge.rs) ...
        let status = plant_status::FAULT | (fault.bit() << CAUSE_SHIFT);
        assert_eq!(
            plant_status::causes(status).collect::<Vec<_>>(),
            [name],
            "{fault:?} (bit {:#x}) in JointState.status",
            fault.bit()
        );
        // ... and LinkStatus.fault_causes, unshifted (launcher/src/link.rs shifts it back).
        let link = fault.bit();
        assert_eq!(
            plant_status::causes(link << CAUSE_SHIFT).collect::<Vec<_>>(),
            [name],
            "{fault:?} in LinkStatus.fault_causes"
        );
    }
}

#[test]
fn every_fault_bit_has_a_name_and_every_live_name_a_bit() {
    let kinds = kinds();
    assert_eq!(
        kinds.iter().fold(0, |m, (f, _)| m | f.bit()),
        fault_bits::ALL,
        "the list above misses a kind"
    );
    let bits = fault_bits::ALL.count_ones() as usize;
    assert_eq!(
        fault_bits::ALL,
        (1 << bits) - 1,
        "the bits are 0..{bits}, no gap"
    );
    assert!(
        bits <= FAULT_CAUSES.len(),
        "{bits} fault bits, {} cause names",
        FAULT_CAUSES.len()
    );
    // The names past the bridge's bits are retired ones, kept for the layout: only "stopped"
    // (bit 15, a stop is `STOPPED` now, not a fault).
    assert_eq!(FAULT_CAUSES[bits..], ["stopped"]);
    // The status word has room for every cause: bits 8..=15, below no other flag.
    assert!(CAUSE_SHIFT as usize + FAULT_CAUSES.len() <= 32);
    assert_eq!(plant_status::STOPPED >> CAUSE_SHIFT, 0);
}
