//! CLOCK_MONOTONIC in nanoseconds: the time base of every message stamp, shared by all processes
//! of a machine.

use rustix::time::{ClockId, Timespec};

/// Now, in nanoseconds of CLOCK_MONOTONIC.
pub fn monotonic_ns() -> u64 {
    ns(rustix::time::clock_gettime(ClockId::Monotonic))
}

/// CPU time the whole process has used so far (ns): user + system, all threads.
pub fn process_cpu_ns() -> u64 {
    ns(rustix::time::clock_gettime(ClockId::ProcessCPUTime))
}

fn ns(ts: Timespec) -> u64 {
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until the absolute CLOCK_MONOTONIC time `t_ns`. Returns early (with `false`) only when a
/// signal interrupted the sleep, so a stop request is seen within the tick.
pub fn sleep_until_ns(t_ns: u64) -> bool {
    let ts = Timespec {
        tv_sec: (t_ns / 1_000_000_000) as i64,
        tv_nsec: (t_ns % 1_000_000_000) as i64,
    };
    rustix::thread::clock_nanosleep_absolute(ClockId::Monotonic, &ts).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_never_goes_back_and_sleep_reaches_its_deadline() {
        let a = monotonic_ns();
        let target = a + 2_000_000;
        assert!(sleep_until_ns(target));
        let b = monotonic_ns();
        assert!(b >= target, "woke {} ns early", target - b);
        // A deadline in the past returns at once.
        assert!(sleep_until_ns(a));
    }
}
