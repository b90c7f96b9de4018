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
    if req.lock_memory
        && let Err(e) = lock_memory()
    {
        warnings.push(format!(
            "mlockall not permitted ({e}); memory stays pageable"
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

/// Takes the calling thread out of real-time: SCHED_OTHER, and free to run on every core the
/// machine has online. For a helper thread (a logger) that may have been started from a thread
/// that went real-time already: it inherited its policy and its pinning. Best effort: lowering
/// the policy and widening the affinity need no privilege, a failure leaves the thread as it was.
pub fn leave_realtime() {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: `param` is a valid sched_param for the calling thread (pid 0).
    // Unsafe because neither rustix nor nix wraps sched_setscheduler.
    #[allow(unsafe_code)]
    let _ = unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) };
    let mut all = rustix::thread::CpuSet::new();
    for core in 0..online_cores().min(rustix::thread::CpuSet::MAX_CPU) {
        all.set(core);
    }
    let _ = rustix::thread::sched_setaffinity(None, &all);
}

/// Cores the machine has online (not just those this thread may use): the CPU list of
/// `/sys/devices/system/cpu/online`, which is what glibc's `sysconf(_SC_NPROCESSORS_ONLN)` reads;
/// where it cannot be read, the cores this thread may use.
pub fn online_cores() -> usize {
    std::fs::read_to_string("/sys/devices/system/cpu/online")
        .ok()
        .and_then(|list| cpu_list_len(&list))
        .or_else(|| std::thread::available_parallelism().ok().map(usize::from))
        .unwrap_or(1)
        .max(1)
}

/// The number of CPUs in a kernel CPU list ("0-3,8,10-11"); `None` if it is not one.
fn cpu_list_len(list: &str) -> Option<usize> {
    list.trim().split(',').try_fold(0, |n, range| {
        let (first, last) = range.split_once('-').unwrap_or((range, range));
        let (first, last) = (first.parse::<usize>().ok()?, last.parse::<usize>().ok()?);
        Some(n + last.checked_sub(first)? + 1)
    })
}

/// What the calling thread holds now.
pub fn current() -> RealtimeReport {
    let (policy, priority) = scheduling();
    RealtimeReport {
        core: pinned_core(),
        policy,
        priority,
        memory_locked: memory_locked(),
        timer_slack_ns: rustix::thread::current_timer_slack().unwrap_or(0),
    }
}

/// The calling thread's scheduling policy and real-time priority.
fn scheduling() -> (i32, i32) {
    let mut param = libc::sched_param { sched_priority: 0 };
    // SAFETY: plain syscalls on the calling thread (pid 0) with a valid out-pointer.
    // Unsafe because neither rustix nor nix wraps sched_getscheduler/sched_getparam.
    #[allow(unsafe_code)]
    let policy = unsafe {
        libc::sched_getparam(0, &mut param);
        libc::sched_getscheduler(0)
    };
    (policy, param.sched_priority)
}

fn pinned_core() -> i32 {
    let Ok(set) = rustix::thread::sched_getaffinity(None) else {
        return -1;
    };
    let mut cores = (0..rustix::thread::CpuSet::MAX_CPU).filter(|&c| set.is_set(c));
    match (cores.next(), cores.next()) {
        (Some(one), None) => i32::try_from(one).unwrap_or(-1),
        _ => -1,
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
    // 0 would reset the slack to the thread's default: the caller asks for at least 1 ns.
    std::num::NonZeroU64::new(ns)
        .is_some_and(|ns| rustix::thread::set_current_timer_slack(Some(ns)).is_ok())
}

fn lock_memory() -> std::io::Result<()> {
    use rustix::mm::MlockAllFlags;
    rustix::mm::mlockall(MlockAllFlags::CURRENT | MlockAllFlags::FUTURE).map_err(Into::into)
}

fn set_fifo(priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param for the calling thread (pid 0).
    // Unsafe because neither rustix nor nix wraps sched_setscheduler.
    #[allow(unsafe_code)]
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
    fn a_kernel_cpu_list_counts_its_cpus() {
        assert_eq!(cpu_list_len("0\n"), Some(1));
        assert_eq!(cpu_list_len("0-1\n"), Some(2));
        assert_eq!(cpu_list_len("0-3,8,10-11"), Some(7));
        assert_eq!(cpu_list_len(""), None);
        assert_eq!(cpu_list_len("3-1"), None);
        assert_eq!(cpu_list_len("0-x"), None);
        // The online cores include every core this thread may use.
        let usable = std::thread::available_parallelism().map_or(1, usize::from);
        assert!(online_cores() >= usable, "{} < {usable}", online_cores());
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
