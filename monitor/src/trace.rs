//! The per-tick record of a run, and a whole run as a sequence of them.

use serde::{Deserialize, Serialize};

/// One tick of a run, as recorded offline, in the multi-process runtime, and by the monitor.
///
/// Plain data: angles and their derivatives in rad, rad/s, rad/s²; `e = q − q_ref` (Eq. 2,
/// docs/model.md); `s = c e + ė` and `d = |s| / √(c² + 1)` (Eq. 10) as the controller computed
/// them; `u_v` the command in volts; positions of the end point in metres. Index 0 is axis 1,
/// index 1 axis 2.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TickRecord {
    /// Tick number since the start of the run (tick 0 is at `t_s = 0`).
    pub tick: u64,
    /// Time of the sample, s.
    pub t_s: f64,
    /// Measured joint angles, rad.
    pub q_rad: [f64; 2],
    /// Measured joint velocities, rad/s.
    pub qd_rad_s: [f64; 2],
    /// Reference joint angles, rad.
    pub q_ref_rad: [f64; 2],
    /// Reference joint velocities, rad/s.
    pub qd_ref_rad_s: [f64; 2],
    /// Reference joint accelerations, rad/s².
    pub qdd_ref_rad_s2: [f64; 2],
    /// Tracking error `q − q_ref`, rad.
    pub e_rad: [f64; 2],
    /// Switching line `s = c e + ė`, rad/s.
    pub s: [f64; 2],
    /// Distance to the switching line `D = |s| / √(c² + 1)` (Eq. 10).
    pub d: [f64; 2],
    /// Control command, V.
    pub u_v: [f64; 2],
    /// Controller region code per axis. The controller crate defines the codes; metrics only
    /// count ticks per code and use [`in_dead_zone`](Self::in_dead_zone).
    pub region: [u8; 2],
    /// Whether the axis was inside a dead zone (any of them) at this tick.
    pub in_dead_zone: [bool; 2],
    /// Measured end-point position (forward kinematics of `q_rad`), m.
    pub xy_m: [f64; 2],
    /// Reference end-point position, m.
    pub xy_ref_m: [f64; 2],
}

/// A whole run (or any contiguous part of one): records in tick order, one per tick.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Tick period, s (`system.tick_period_s`).
    pub period_s: f64,
    /// Tick at which the move ends and the hold begins (`planner.move_s / period_s`): the end-point
    /// error "at the end of the move" is taken there.
    pub move_end_tick: u64,
    /// The ticks, in order.
    pub records: Vec<TickRecord>,
}
