//! The machine's floor, measured beside the set: a bare absolute-deadline timer loop on the
//! plant's core, one priority below the control pair, doing nothing but waking. Whatever late
//! wake-ups it sees (a virtual machine's stalls, interrupts) the loop cannot do better than; the
//! summary prints both so a deadline miss can be judged against the floor.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use bus::clock::monotonic_ns;
use bus::realtime::{self, Policy, RealtimeReport, RealtimeRequest};
use bus::ticker::DeadlineTicker;
use monitor::Durations;

/// What the bare loop saw.
#[derive(Debug, Clone)]
pub struct FloorStats {
    /// Ticks it ran.
    pub ticks: u64,
    /// Ticks that woke a full period or more late.
    pub overruns: u64,
    /// Wake-up lateness.
    pub jitter: Durations,
    /// What the kernel granted it.
    pub realtime: RealtimeReport,
}

/// The running floor loop.
pub struct Floor {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<FloorStats>,
}

impl Floor {
    /// Starts the loop on `core` at SCHED_FIFO `priority` with period `period_ns`.
    pub fn start(core: usize, priority: i32, period_ns: u64, lock_memory: bool) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let handle = std::thread::spawn(move || {
            let (report, _) = realtime::apply(&RealtimeRequest {
                core: Some(core),
                policy: Policy::Fifo,
                priority,
                lock_memory,
                timer_slack_ns: 1,
            });
            let mut ticker = DeadlineTicker::new(monotonic_ns() + period_ns, period_ns);
            let mut jitter = Durations::new();
            let mut ticks = 0;
            while !flag.load(Ordering::Relaxed) {
                if let Some(t) = ticker.wait() {
                    jitter.record_ns(t.lateness_ns());
                    ticks += 1;
                }
            }
            FloorStats {
                ticks,
                overruns: ticker.overruns(),
                jitter,
                realtime: report,
            }
        });
        Self { stop, handle }
    }

    /// Stops the loop and returns what it saw.
    pub fn finish(self) -> Option<FloorStats> {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.join().ok()
    }
}
