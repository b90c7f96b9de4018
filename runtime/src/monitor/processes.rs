//! The processes of the set as their heartbeats describe them: alive, state, placement, CPU use
//! over the last seconds.

use bus::clock::monotonic_ns;
use bus::messages::{Health, LAYOUT_VERSION, LifeState, Role};
use bus::realtime::RealtimeReport;

use super::view::ProcessRow;
use crate::health::PerRole;

/// Roles shown, in order.
pub const SHOWN: [Role; 4] = [Role::Plant, Role::Controller, Role::Planner, Role::Monitor];

/// Seconds over which CPU use is averaged.
const CPU_WINDOW_NS: u64 = 2_000_000_000;

#[derive(Debug, Clone, Copy, Default)]
struct Track {
    latest: Option<Health>,
    /// An older heartbeat, the start of the CPU window.
    anchor: Option<Health>,
    cpu_percent: f64,
}

/// Heartbeats per role.
#[derive(Debug, Clone, Default)]
pub struct Processes {
    tracks: PerRole<Track>,
}

impl Processes {
    /// Takes in one heartbeat.
    pub fn update(&mut self, h: &Health) {
        if h.layout_version != LAYOUT_VERSION {
            return;
        }
        let Some(role) = Role::from_code(h.role) else {
            return;
        };
        let t = &mut self.tracks[role];
        if t.latest.is_some_and(|l| l.pid != h.pid) {
            // A restarted process: start its CPU window again.
            t.anchor = None;
        }
        match t.anchor {
            Some(a) if h.t_ns > a.t_ns => {
                let dt = (h.t_ns - a.t_ns) as f64;
                t.cpu_percent = h.cpu_time_ns.saturating_sub(a.cpu_time_ns) as f64 / dt * 100.0;
                if h.t_ns - a.t_ns > CPU_WINDOW_NS {
                    t.anchor = t.latest;
                }
            }
            _ => t.anchor = Some(*h),
        }
        t.latest = Some(*h);
    }

    /// The table rows, with "alive" judged against `timeout_s`.
    pub fn rows(&self, timeout_s: f64) -> Vec<ProcessRow> {
        let now = monotonic_ns();
        SHOWN
            .iter()
            .map(|&role| {
                let t = &self.tracks[role];
                match t.latest {
                    None => ProcessRow {
                        name: role.name(),
                        alive: false,
                        pid: 0,
                        state: "unseen",
                        core: -1,
                        policy: "-".to_owned(),
                        cpu_percent: 0.0,
                        loop_allocations: 0,
                        heartbeat_age_ms: f64::INFINITY,
                    },
                    Some(h) => {
                        let age_ms = now.saturating_sub(h.t_ns) as f64 / 1e6;
                        let state = LifeState::from_code(h.state);
                        ProcessRow {
                            name: role.name(),
                            alive: age_ms < timeout_s * 1e3
                                && state.is_some_and(|s| s < LifeState::Finished),
                            pid: h.pid,
                            state: state.map_or("unknown", LifeState::name),
                            core: h.core,
                            policy: RealtimeReport {
                                core: h.core,
                                policy: h.policy,
                                priority: h.priority,
                                memory_locked: h.memory_locked != 0,
                                timer_slack_ns: 0,
                            }
                            .policy_name(),
                            cpu_percent: t.cpu_percent,
                            loop_allocations: h.loop_allocations,
                            heartbeat_age_ms: age_ms,
                        }
                    }
                }
            })
            .collect()
    }
}
