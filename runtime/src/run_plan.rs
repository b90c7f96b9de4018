//! The run's plan, as every process of the set builds it from the same configuration: the planner
//! streams it, the plant and the device emulator start the arm where it starts, the monitor and
//! the launcher's recorder take its move-end tick. One function, so no shell imports another.

use trajectory_planner::RunSchedule;

/// What the launcher (or the user) asks the planner to run.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunLength {
    /// Back and forth this many times (realtime); the plan once if `None`.
    pub cycles: Option<u32>,
    /// Exactly this many ticks (cut, or held at the end).
    pub ticks: Option<u64>,
    /// Hold the start and wait for the operator's requests until stopped (`scara launch
    /// --idle`): no run length.
    pub idle: bool,
}

/// The run's schedule for `cfg` and `length`.
pub fn schedule(
    cfg: &system_config::SystemConfig,
    length: RunLength,
) -> anyhow::Result<RunSchedule> {
    let plan = cfg.run_path()?;
    let mut s = match length.cycles {
        Some(n) => RunSchedule::back_and_forth(plan, n),
        None => RunSchedule::once(plan),
    };
    if let Some(t) = length.ticks {
        s = s.with_ticks(t);
    }
    Ok(s)
}
