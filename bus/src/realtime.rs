//! The real-time setup of a process: pin to a core, SCHED_FIFO at a priority, lock memory, 1 ns
//! timer slack — and a report of what was actually obtained. Where a feature is not permitted the
//! process says so once (a warning) and runs on; nothing here is fatal.

use serde::{Deserialize, Serialize};

/// Scheduling policy requested for a process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Policy {
    /// SCHED_OTHER, the default time-sharing policy.
    Other,
    /// SCHED_FIFO at a real-time priority.
    Fifo,
}

/// What a process asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealtimeRequest {
    /// Core to pin to (`None`: leave the affinity alone).
    pub core: Option<usize>,
    /// Scheduling policy.
    pub policy: Policy,
    /// SCHED_FIFO priority (1..=99), used with `Policy::Fifo`.
    pub priority: i32,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`: no page faults in the loop.
    pub lock_memory: bool,
    /// Timer slack (ns); normal threads default to 50 µs, which blurs a 1 ms tick.
    pub timer_slack_ns: u64,
}

/// What a process actually got, read back from the kernel after the request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RealtimeReport {
    /// The core the thread is allowed on if exactly one, else -1.
    pub core: i32,
    /// The policy now held (`SCHED_OTHER` = 0, `SCHED_FIFO` = 1, ...).
    pub policy: i32,
    /// The real-time priority now held (0 under SCHED_OTHER).
    pub priority: i32,
    /// Whether the memory is locked.
    pub memory_locked: bool,
    /// The timer slack now in force (ns).
    pub timer_slack_ns: u64,
}

impl RealtimeReport {
    /// "SCHED_FIFO 80", "SCHED_OTHER", ...
    pub fn policy_name(&self) -> String {
        match self.policy {
            libc::SCHED_FIFO => format!("SCHED_FIFO {}", self.priority),
            libc::SCHED_RR => format!("SCHED_RR {}", self.priority),
            libc::SCHED_OTHER => "SCHED_OTHER".to_owned(),
            p => format!("policy {p}"),
        }
    }
}

/// Applies `req` to the calling thread (and, for memory, the process). Returns what was obtained
/// and one warning per feature that was refused.
pub fn apply(req: &RealtimeRequest) -> (RealtimeReport, Vec<String>) {
    let mut warnings = Vec::new();
    if let Some(core) = req.core {
        let cores = online_cores();
        if core >= cores {
            warnings.push(format!(
                "core {core} does not exist on this machine ({cores} cores): not pinned"
            ));
        } else if !core_affinity::set_for_current(core_affinity::CoreId { id: core }) {
            warnings.push(format!(
                "cannot pin to core {core}: not permitted; running unpinned"
            ));
        }
    }
    if req.timer_slack_ns > 0 && !set_timer_slack(req.timer_slack_ns) {
        warnings.push("cannot set the timer slack; keeping the default".to_owned());
    }
    if req.lock_memory && !lock_memory() {
        warnings.push(format!(
            "mlockall not permitted ({}); memory stays pageable",
            std::io::Error::last_os_error()
        ));
    }
    if req.policy == Policy::Fifo
        && let Err(e) = set_fifo(req.priority)
    {
        warnings.push(format!(
            "SCHED_FIFO {} not permitted ({e}); running under SCHED_OTHER",
            req.priority
        ));
    }
    (current(), warnings)
}

/// Cores the machine has online (not just those this thread may use).
pub fn online_cores() -> usize {
    // SAFETY: sysconf has no pointer arguments.
    #[allow(unsafe_code)]
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    usize::try_from(n).unwrap_or(1).max(1)
}

/// What the calling thread holds now.
pub fn current() -> RealtimeReport {
    #[allow(unsafe_code)]
    // SAFETY: plain syscalls on the calling thread with valid out-pointers.
    unsafe {
        let policy = libc::sched_getscheduler(0);
        let mut param = libc::sched_param { sched_priority: 0 };
        libc::sched_getparam(0, &mut param);
        let slack = libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0);
        RealtimeReport {
            core: pinned_core(),
            policy,
            priority: param.sched_priority,
            memory_locked: memory_locked(),
            timer_slack_ns: slack.max(0) as u64,
        }
    }
}

fn pinned_core() -> i32 {
    #[allow(unsafe_code)]
    // SAFETY: `set` is a valid cpu_set_t the kernel fills in.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return -1;
        }
        let cores: Vec<i32> = (0..libc::CPU_SETSIZE)
            .filter(|&c| libc::CPU_ISSET(c as usize, &set))
            .collect();
        match cores.as_slice() {
            [one] => *one,
            _ => -1,
        }
    }
}

fn memory_locked() -> bool {
    // VmLck in /proc/self/status is the locked memory; > 0 after a successful mlockall.
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmLck:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<u64>().ok())
            })
        })
        .is_some_and(|kb| kb > 0)
}

fn set_timer_slack(ns: u64) -> bool {
    #[allow(unsafe_code)]
    // SAFETY: PR_SET_TIMERSLACK takes the slack as an unsigned long.
    unsafe {
        libc::prctl(libc::PR_SET_TIMERSLACK, ns as libc::c_ulong, 0, 0, 0) == 0
    }
}

fn lock_memory() -> bool {
    #[allow(unsafe_code)]
    // SAFETY: mlockall has no pointer arguments.
    unsafe {
        libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) == 0
    }
}

fn set_fifo(priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    #[allow(unsafe_code)]
    // SAFETY: `param` is a valid sched_param for the calling thread (pid 0).
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nonexistent_core_is_a_warning_not_an_error() {
        let (report, warnings) = apply(&RealtimeRequest {
            core: Some(10_000),
            policy: Policy::Other,
            priority: 0,
            lock_memory: false,
            timer_slack_ns: 0,
        });
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("core 10000"));
        assert_eq!(report.policy, libc::SCHED_OTHER);
    }

    #[test]
    fn pinning_and_slack_are_read_back() {
        // In a thread of its own, so the test harness's threads are untouched.
        std::thread::spawn(|| {
            let (report, warnings) = apply(&RealtimeRequest {
                core: Some(0),
                policy: Policy::Other,
                priority: 0,
                lock_memory: false,
                timer_slack_ns: 1,
            });
            assert!(warnings.is_empty(), "{warnings:?}");
            assert_eq!(report.core, 0);
            assert_eq!(report.timer_slack_ns, 1);
            assert_eq!(report.policy_name(), "SCHED_OTHER");
        })
        .join()
        .unwrap();
    }
}
