//! `[runtime]`: how the process set runs — mode, placement of each process on the cores,
//! priorities, memory locking, timeouts.

use config_rules::{InvalidKey, Rule, count_in_range, in_range};
use serde::{Deserialize, Serialize};

use crate::realtime::{Policy, RealtimeRequest};

/// How the loop is clocked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Wall clock: the plant ticks at 1/period on absolute deadlines.
    Realtime,
    /// The plant advances a tick only when the command for the current one has arrived: as fast as
    /// the machine allows, and deterministic (equal to the offline run bit for bit).
    Lockstep,
}

impl Mode {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Realtime => "realtime",
            Self::Lockstep => "lockstep",
        }
    }
}

/// Where and how one process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Core to pin the process's loop thread to.
    pub core: usize,
    /// Scheduling policy.
    pub policy: Policy,
    /// SCHED_FIFO priority (1..=99); ignored under `other`.
    #[serde(default)]
    pub priority: i32,
}

impl Placement {
    fn validate(&self) -> Rule {
        if self.policy == Policy::Fifo {
            count_in_range("priority", self.priority, 1, 99)?;
        }
        count_in_range("core", self.core, 0, 1023)
    }
}

/// The `[runtime]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuntimeConfig {
    /// `realtime` or `lockstep`.
    pub mode: Mode,
    /// Lock every process's memory (mlockall) so the loop never page-faults.
    pub lock_memory: bool,
    /// Timer slack of the loop threads (ns).
    pub timer_slack_ns: u64,
    /// How many ticks ahead of the plant the planner keeps its references.
    pub reference_lead_ticks: u32,
    /// How long the launcher waits for every process to come up (s).
    pub startup_timeout_s: f64,
    /// A process whose heartbeat is older than this is hung (s).
    pub heartbeat_timeout_s: f64,
    /// In lockstep, a peer that answers nothing for this long is gone (s).
    pub lockstep_timeout_s: f64,
    /// Run a bare absolute-deadline timer loop beside the set to measure the machine's floor.
    pub measure_floor: bool,
    /// The planner.
    pub planner: Placement,
    /// The controller.
    pub controller: Placement,
    /// The plant or the hardware bridge.
    pub plant: Placement,
    /// The monitor.
    pub monitor: Placement,
    /// The launcher itself (supervision, recording, the floor loop runs on the plant's core).
    pub launcher: Placement,
}

impl RuntimeConfig {
    /// Checks the section; keys relative to `[runtime]`.
    pub fn validate(&self) -> Rule {
        count_in_range("reference_lead_ticks", self.reference_lead_ticks, 1, 2048)?;
        count_in_range("timer_slack_ns", self.timer_slack_ns, 0, 1_000_000)?;
        in_range("startup_timeout_s", self.startup_timeout_s, 0.1, 600.0)?;
        in_range("heartbeat_timeout_s", self.heartbeat_timeout_s, 0.05, 60.0)?;
        in_range("lockstep_timeout_s", self.lockstep_timeout_s, 0.05, 600.0)?;
        for (key, p) in [
            ("planner", &self.planner),
            ("controller", &self.controller),
            ("plant", &self.plant),
            ("monitor", &self.monitor),
            ("launcher", &self.launcher),
        ] {
            p.validate().map_err(|e: InvalidKey| e.within(key))?;
        }
        Ok(())
    }

    /// The real-time request of a process placed at `p`.
    pub fn request(&self, p: &Placement) -> RealtimeRequest {
        RealtimeRequest {
            core: Some(p.core),
            policy: p.policy,
            priority: p.priority,
            lock_memory: self.lock_memory,
            timer_slack_ns: self.timer_slack_ns,
        }
    }
}
