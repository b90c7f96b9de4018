//! What the monitor's screen shows, gathered by the shell from the bus and the live core: the
//! terminal UI draws it, the tests build it by hand.

use monitor::LiveMonitor;

use recording::run_dir::PhasePlaneLines;

/// One process of the set as the monitor sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessRow {
    /// `planner`, `controller`, `plant`, `monitor`.
    pub name: &'static str,
    /// Heartbeat seen within the heartbeat timeout.
    pub alive: bool,
    /// OS process id (0 if never seen).
    pub pid: u32,
    /// Its lifecycle state (`running`, `finished`, ...; `unseen`).
    pub state: &'static str,
    /// Core it is pinned to (−1: not pinned to one).
    pub core: i32,
    /// Scheduling it holds ("SCHED_FIFO 80").
    pub policy: String,
    /// CPU use over the last seconds, percent of one core.
    pub cpu_percent: f64,
    /// Heap allocations of its loop since steady state.
    pub loop_allocations: u64,
    /// Age of its last heartbeat (ms).
    pub heartbeat_age_ms: f64,
}

/// Everything one frame of the monitor draws.
pub struct Screen<'a> {
    /// The system name.
    pub system: &'a str,
    /// The control law.
    pub law: &'a str,
    /// `realtime` or `lockstep`.
    pub mode: &'a str,
    /// The live figures, history and alarms.
    pub live: &'a LiveMonitor,
    /// The processes.
    pub processes: &'a [ProcessRow],
    /// Per axis: the switching line's slope and the dead-zone widths (Figs. 2-3).
    pub phase_plane: &'a [PhasePlaneLines; 2],
    /// Ticks in the run (0: unknown).
    pub run_ticks: u64,
    /// Samples the monitor could not drain in time (overwritten in its buffers), by stream.
    pub dropped: u64,
    /// The recording file, if recording.
    pub recording: Option<&'a str>,
    /// The latest alarm lines, newest last.
    pub alarm_log: &'a [String],
    /// One line of status (e.g. "waiting for the set", "run finished").
    pub status: &'a str,
    /// The plant side in a few words: the simulated arm, or the bridge's drive and link counts;
    /// the fault and its causes when one is latched.
    pub plant: &'a str,
    /// Whether the plant side has a fault latched (drawn in red).
    pub plant_fault: bool,
    /// The `move-to` line being typed, while its prompt is open.
    pub prompt: Option<&'a str>,
}
