//! The launcher's claim on its system's services: it creates every one of them, with the set's
//! settings, before any process of the set starts, and holds them for the run. A service that is
//! already there was not created by this set and is refused — unless it has exactly the set's
//! settings and nothing but a `scara monitor` of this system (this very executable, waiting for
//! the set) is registered on it.

use std::os::unix::fs::MetadataExt;

use bus::Bus;
use bus::messages::Role;
use bus::services::{Holder, SetServices};

/// Creates the set's services; an error naming the service if one was not created by this set.
pub fn claim(bus: &Bus) -> anyhow::Result<SetServices> {
    let monitor = format!("{}-{}", bus.system(), Role::Monitor.name());
    let own = executable_of("self");
    let may_hold =
        |h: &Holder| h.name == monitor && own.is_some() && executable_of(&h.pid.to_string()) == own;
    Ok(bus.claim_services(&may_hold)?)
}

/// The (device, inode) of the executable process `pid` runs (`self`: this one), if readable.
fn executable_of(pid: &str) -> Option<(u64, u64)> {
    std::fs::metadata(format!("/proc/{pid}/exe"))
        .ok()
        .map(|m| (m.dev(), m.ino()))
}
