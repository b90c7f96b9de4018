//! The launcher's decisions on plain data, apart from the processes they are about: which exit
//! or silence of which member fails the run and how the failure reads, when start-up is over or
//! has failed, the order the set is stopped in, and the figures the summary derives from the
//! heartbeats and the joint states. The supervisor (`supervise.rs`) gathers the data and acts.

use bus::messages::{Health, LifeState, Role};
use bus::realtime::RealtimeReport;

use super::summary::FaultSummary;
use runtime::pairing::FaultLog;

/// The order the set is stopped in: the plant goes safe first, the monitor (a reader) last.
pub(super) const STOP_ORDER: [Role; 4] =
    [Role::Plant, Role::Controller, Role::Planner, Role::Monitor];

/// What a loop member's (planner, controller, plant) exit means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum MemberExit {
    /// It ended cleanly after its own or the plant's finish: the run goes on to its end.
    Expected,
    /// It died, or ended before the run did: the run fails.
    FailsTheRun,
}

/// A loop member exited with `success`; `finished` if it had said so, `plant_done` if the plant
/// had (whose final sample ends every loop).
pub(super) fn member_exit(success: bool, finished: bool, plant_done: bool) -> MemberExit {
    if success && (finished || plant_done) {
        MemberExit::Expected
    } else {
        MemberExit::FailsTheRun
    }
}

/// What the monitor's exit means: a reader, its death never touches the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum MonitorExit {
    /// It was recording and failed: the recording asked for is lost, and the run fails.
    FailsTheRun,
    /// It went before the run's end: said once, the set runs on.
    Warn,
    /// Nothing to say (it ended with the run, or cleanly after the plant).
    Quiet,
}

/// The monitor exited with `success`, `recording` or not, before or after the plant's end.
pub(super) fn monitor_exit(recording: bool, success: bool, plant_done: bool) -> MonitorExit {
    if recording && !success {
        MonitorExit::FailsTheRun
    } else if plant_done {
        MonitorExit::Quiet
    } else {
        MonitorExit::Warn
    }
}

/// A loop member's exit as the failure line says it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct ExitReport<'a> {
    /// Who.
    pub role: Role,
    /// Its process id.
    pub pid: u32,
    /// How it ended ("exited with code 1", "killed by signal 9").
    pub how: String,
    /// Whether it exited with an exit code (not by a signal) other than 0: its last words
    /// explain it.
    pub exited_with_error: bool,
    /// Whether every process had come up.
    pub started: bool,
    /// The newest joint state's tick the launcher saw.
    pub last_tick: Option<u64>,
    /// Its last lines of standard error.
    pub tail: &'a [String],
}

/// "controller (pid 42) exited with code 1 during start-up at tick 7; its last words: …".
pub(super) fn exit_failure(e: &ExitReport<'_>) -> String {
    let when = if e.started { "" } else { " during start-up" };
    let mut msg = format!("{} (pid {}) {}{when}", e.role.name(), e.pid, e.how);
    if let Some(tick) = e.last_tick {
        msg.push_str(&format!(" at tick {tick}"));
    }
    if !e.tail.is_empty() && e.exited_with_error {
        msg.push_str(&format!("; its last words: {}", e.tail.join(" | ")));
    }
    msg
}

/// Where start-up stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum StartUp {
    /// The plant is running: every process is up.
    Up,
    /// Not yet, within the start-up timeout.
    Waiting,
    /// The timeout passed without the plant running: the run fails.
    TimedOut,
}

/// Start-up, from whether the plant runs and whether the timeout has passed.
pub(super) fn start_up(plant_running: bool, past_deadline: bool) -> StartUp {
    match (plant_running, past_deadline) {
        (true, _) => StartUp::Up,
        (false, false) => StartUp::Waiting,
        (false, true) => StartUp::TimedOut,
    }
}

/// The failure of a set that did not come up within `timeout_s`: the members `not_ready`, and
/// for a bridge the device address it waits for.
pub(super) fn startup_failure(
    timeout_s: f64,
    not_ready: &[&str],
    bridge_device: Option<&str>,
) -> String {
    let hint = bridge_device.map_or_else(String::new, |addr| {
        format!(
            "; the bridge waits for its device at {addr}: is the board (or `scara device-emulator`) running?"
        )
    });
    format!(
        "the set did not come up within {timeout_s} s (not ready: {}){hint}",
        if not_ready.is_empty() {
            "none; the plant never started".to_owned()
        } else {
            not_ready.join(", ")
        }
    )
}

/// How long a loop member has been silent, if longer than `timeout_ns` while it has not
/// finished (its last heartbeat `h`, the time `now_ns`): it hung.
pub(super) fn hung_for_ns(h: &Health, now_ns: u64, timeout_ns: u64) -> Option<u64> {
    let silent_ns = now_ns.saturating_sub(h.t_ns);
    let live = LifeState::from_code(h.state).is_some_and(|s| s < LifeState::Finished);
    (live && silent_ns > timeout_ns).then_some(silent_ns)
}

/// "plant (pid 42) hung: no heartbeat for 1200 ms".
pub(super) fn hung_failure(role: Role, pid: u32, silent_ns: u64) -> String {
    format!(
        "{} (pid {pid}) hung: no heartbeat for {:.0} ms",
        role.name(),
        silent_ns as f64 / 1e6
    )
}

/// Whether a heartbeat says its process has started its loop (the start of its CPU window).
pub(super) fn is_running(h: &Health) -> bool {
    LifeState::from_code(h.state).is_some_and(|s| s >= LifeState::Running)
}

/// Whether to let the monitor end by itself at the run's final sample (after its last lines)
/// before stopping it: only at a run's own end, not on a failure or an operator's stop.
pub(super) fn monitor_ends_by_itself(failed: bool, user_stop: bool) -> bool {
    !failed && !user_stop
}

/// CPU use (percent of one core) between the first heartbeat of its loop and the last one.
pub(super) fn cpu_percent(first_running: Option<&Health>, last: Option<&Health>) -> f64 {
    match (first_running, last) {
        (Some(a), Some(b)) if b.t_ns > a.t_ns => {
            b.cpu_time_ns.saturating_sub(a.cpu_time_ns) as f64 / (b.t_ns - a.t_ns) as f64 * 100.0
        }
        _ => 0.0,
    }
}

/// The placement a heartbeat reports.
pub(super) fn placement(h: &Health) -> RealtimeReport {
    RealtimeReport {
        core: h.core,
        policy: h.policy,
        priority: h.priority,
        memory_locked: h.memory_locked != 0,
        timer_slack_ns: 0,
    }
}

/// The plant side's latched fault, from its joint states' fault log (and its heartbeat's count
/// of faulted ticks, should the states have been lost to the recorder: then the command gate's
/// timeout, the one fault the plant latches by itself).
pub(super) fn fault_summary(log: &FaultLog, faulted_ticks: u64) -> Option<FaultSummary> {
    if log.latched > 0 {
        return Some(FaultSummary {
            causes: log.causes().into_iter().map(str::to_owned).collect(),
            first_tick: log.first_tick,
            latched: log.latched,
            cleared: log.cleared,
            latched_at_end: log.active,
        });
    }
    (faulted_ticks > 0).then(|| FaultSummary {
        causes: vec!["command timeout".to_owned()],
        first_tick: None,
        latched: 1,
        cleared: 0,
        latched_at_end: true,
    })
}

/// The floor loop's priority: below the control pair's (`plant_priority` and the one under it),
/// never below 1.
pub(super) fn floor_priority(plant_priority: i32) -> i32 {
    (plant_priority - 2).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::messages::plant_status;

    fn heartbeat(state: LifeState, t_ns: u64, cpu_time_ns: u64) -> Health {
        Health {
            state: state as u32,
            t_ns,
            cpu_time_ns,
            ..Health::default()
        }
    }

    #[test]
    fn the_plant_is_stopped_first_and_the_monitor_last() {
        assert_eq!(STOP_ORDER[0], Role::Plant);
        assert_eq!(STOP_ORDER[STOP_ORDER.len() - 1], Role::Monitor);
        // Every member of a set, once.
        for role in [Role::Plant, Role::Controller, Role::Planner, Role::Monitor] {
            assert_eq!(STOP_ORDER.iter().filter(|r| **r == role).count(), 1);
        }
        // The monitor waits for its own end only at a run's own end.
        assert!(monitor_ends_by_itself(false, false));
        assert!(!monitor_ends_by_itself(true, false));
        assert!(!monitor_ends_by_itself(false, true));
    }

    #[test]
    fn a_loop_member_may_end_only_cleanly_after_its_or_the_plants_finish() {
        assert_eq!(member_exit(true, true, false), MemberExit::Expected);
        assert_eq!(member_exit(true, false, true), MemberExit::Expected);
        // Clean, but before the run ended: the loop lost a member.
        assert_eq!(member_exit(true, false, false), MemberExit::FailsTheRun);
        // A crash fails the run even after the plant's end.
        assert_eq!(member_exit(false, true, true), MemberExit::FailsTheRun);
        assert_eq!(member_exit(false, false, false), MemberExit::FailsTheRun);
    }

    #[test]
    fn the_monitor_fails_the_run_only_when_it_was_recording() {
        assert_eq!(monitor_exit(true, false, false), MonitorExit::FailsTheRun);
        assert_eq!(monitor_exit(true, false, true), MonitorExit::FailsTheRun);
        assert_eq!(monitor_exit(false, false, false), MonitorExit::Warn);
        assert_eq!(monitor_exit(true, true, false), MonitorExit::Warn);
        assert_eq!(monitor_exit(false, false, true), MonitorExit::Quiet);
        assert_eq!(monitor_exit(true, true, true), MonitorExit::Quiet);
    }

    #[test]
    fn an_exit_failure_names_the_process_when_and_its_last_words_only_for_an_error_code() {
        let tail = ["bad key".to_owned(), "bye".to_owned()];
        let mut e = ExitReport {
            role: Role::Controller,
            pid: 42,
            how: "exited with code 1".to_owned(),
            exited_with_error: true,
            started: false,
            last_tick: None,
            tail: &tail,
        };
        assert_eq!(
            exit_failure(&e),
            "controller (pid 42) exited with code 1 during start-up; its last words: bad key | bye"
        );
        e.started = true;
        e.last_tick = Some(1008);
        e.exited_with_error = false;
        e.how = "killed by signal 9 (SIGKILL)".to_owned();
        assert_eq!(
            exit_failure(&e),
            "controller (pid 42) killed by signal 9 (SIGKILL) at tick 1008"
        );
    }

    #[test]
    fn start_up_is_over_when_the_plant_runs_and_failed_past_the_timeout() {
        assert_eq!(start_up(true, false), StartUp::Up);
        assert_eq!(start_up(true, true), StartUp::Up);
        assert_eq!(start_up(false, false), StartUp::Waiting);
        assert_eq!(start_up(false, true), StartUp::TimedOut);
        assert_eq!(
            startup_failure(5.0, &["plant", "controller"], None),
            "the set did not come up within 5 s (not ready: plant, controller)"
        );
        assert_eq!(
            startup_failure(2.5, &[], Some("127.0.0.1:9100")),
            "the set did not come up within 2.5 s (not ready: none; the plant never started); \
             the bridge waits for its device at 127.0.0.1:9100: is the board (or `scara device-emulator`) running?"
        );
    }

    #[test]
    fn a_member_hangs_when_silent_past_the_timeout_before_it_finished() {
        let timeout_ns = 500_000_000;
        let h = heartbeat(LifeState::Running, 1_000_000_000, 0);
        assert_eq!(hung_for_ns(&h, 1_400_000_000, timeout_ns), None);
        assert_eq!(hung_for_ns(&h, 1_500_000_000, timeout_ns), None);
        assert_eq!(
            hung_for_ns(&h, 1_600_000_000, timeout_ns),
            Some(600_000_000)
        );
        // Ready (waiting for the set) counts; finished does not: it has nothing more to say.
        let ready = heartbeat(LifeState::Ready, 0, 0);
        assert!(hung_for_ns(&ready, 2 * timeout_ns, timeout_ns).is_some());
        let finished = heartbeat(LifeState::Finished, 0, 0);
        assert_eq!(hung_for_ns(&finished, 10 * timeout_ns, timeout_ns), None);
        // A heartbeat stamped after `now` (another clock's read) is no silence.
        assert_eq!(hung_for_ns(&h, 0, timeout_ns), None);
        assert_eq!(
            hung_failure(Role::Plant, 7, 1_234_000_000),
            "plant (pid 7) hung: no heartbeat for 1234 ms"
        );
    }

    #[test]
    fn cpu_use_is_taken_over_the_loop_from_its_first_running_heartbeat() {
        assert!(!is_running(&heartbeat(LifeState::Ready, 0, 0)));
        assert!(is_running(&heartbeat(LifeState::Running, 0, 0)));
        assert!(is_running(&heartbeat(LifeState::Finished, 0, 0)));
        let first = heartbeat(LifeState::Running, 1_000_000_000, 200_000_000);
        let last = heartbeat(LifeState::Finished, 3_000_000_000, 700_000_000);
        assert_eq!(cpu_percent(Some(&first), Some(&last)), 25.0);
        assert_eq!(cpu_percent(None, Some(&last)), 0.0);
        assert_eq!(cpu_percent(Some(&last), Some(&first)), 0.0);
    }

    #[test]
    fn the_fault_comes_from_the_states_else_from_the_faulted_tick_count() {
        let mut log = FaultLog::default();
        assert_eq!(fault_summary(&log, 0), None);
        log.observe(10, 0);
        log.observe(11, plant_status::FAULT | plant_status::CAUSE_POSITION_LIMIT);
        log.observe(12, 0);
        let f = fault_summary(&log, 99).unwrap();
        assert_eq!(f.causes, ["position limit"]);
        assert_eq!(f.first_tick, Some(11));
        assert_eq!((f.latched, f.cleared, f.latched_at_end), (1, 1, false));
        // The states lost to the recorder: the plant's own count says a fault was latched.
        let f = fault_summary(&FaultLog::default(), 3).unwrap();
        assert_eq!(f.causes, ["command timeout"]);
        assert!(f.latched_at_end);
    }

    #[test]
    fn the_floor_runs_two_priorities_below_the_plant_and_never_below_one() {
        assert_eq!(floor_priority(80), 78);
        assert_eq!(floor_priority(3), 1);
        assert_eq!(floor_priority(1), 1);
    }
}
