//! The excitation of `scara identify` on the simulated arm, in one process: the exciter
//! (`identification`) in the controller's place, with the loop's one-tick transport delay exactly
//! as [`crate::OfflineSet::run`] models it. The process set runs the same exciter in its
//! controller process (`scara identify` on any `[plant]`); this composition is the same run
//! without IPC, for tests and for identifying a configuration's simulated arm offline.

use identification::{Exciter, Schedule};
use nalgebra::Vector2;
use plant_sim::ScaraPlant;
use system_config::SystemConfig;

use crate::SimulateError;

/// What an excitation run recorded: per tick, the measured angles and the command sent.
#[derive(Debug, Clone)]
pub struct ExcitationRecord {
    /// Tick period (s).
    pub period_s: f64,
    /// The run's segments.
    pub schedule: Schedule,
    /// Measured angles (rad), one per tick from tick 0.
    pub q_rad: Vec<[f64; 2]>,
    /// The exciter's command (V) answering each tick's sample.
    pub u_v: Vec<[f64; 2]>,
    /// Whether each axis's sweep was cut for leaving its travel.
    pub cut: [bool; 2],
}

/// Runs `cfg`'s `[identify]` excitation on its simulated arm, from the path's start at rest.
pub fn excite(cfg: &SystemConfig) -> Result<ExcitationRecord, SimulateError> {
    let period_s = cfg.system.tick_period_s;
    let path = cfg.run_path()?;
    let kinematics =
        trajectory_planner::ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
    let sim = cfg.plant.sim().map_err(|e| e.within("plant"))?;
    let mut plant = ScaraPlant::new(
        sim,
        kinematics.link_lengths_m(),
        path.initial_q_rad(),
        period_s,
    )
    .map_err(|e| e.within("plant.sim"))?;
    let mut exciter = Exciter::new(&cfg.identify, period_s, cfg.controller.u_limit_v);
    let schedule = exciter.schedule();
    let ticks = schedule.total_ticks() as usize;
    let (mut q_rad, mut u_v) = (Vec::with_capacity(ticks), Vec::with_capacity(ticks));
    let mut in_flight_u_v = Vector2::zeros();
    for k in 0..ticks as u64 {
        let m = plant.measurement();
        let q = [m.q_rad.x, m.q_rad.y];
        let out = exciter.step(k, q, [m.qd_rad_s.x, m.qd_rad_s.y]);
        q_rad.push(q);
        u_v.push(out.u_v);
        plant.advance(in_flight_u_v);
        in_flight_u_v = Vector2::from(out.u_v);
    }
    Ok(ExcitationRecord {
        period_s,
        schedule,
        q_rad,
        u_v,
        cut: exciter.cut(),
    })
}

/// Why a recorded trace is not a usable excitation record.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the recording lacks {missing} of the excitation's {needed} ticks (more than 1 %): a run with that many states or commands lost cannot be fitted"
)]
pub struct MissingTicks {
    /// Ticks without a row.
    pub missing: u64,
    /// Ticks the excitation has.
    pub needed: u64,
}

impl ExcitationRecord {
    /// The excitation as a run of the set recorded it (`scara identify`, or `--from` a
    /// recording): the rows of `trace` placed by tick. A tick without a row (a state or command
    /// lost on the way) takes the previous tick's angles and command; more than 1 % of them
    /// missing is refused. Rows past the schedule are left out.
    pub fn from_trace(trace: &monitor::Trace, schedule: Schedule) -> Result<Self, MissingTicks> {
        let needed = schedule.total_ticks();
        let mut q_rad = vec![None; needed as usize];
        let mut u_v = vec![[0.0; 2]; needed as usize];
        for r in trace.records.iter().filter(|r| r.tick < needed) {
            q_rad[r.tick as usize] = Some(r.q_rad);
            u_v[r.tick as usize] = r.u_v;
        }
        let missing = q_rad.iter().filter(|q| q.is_none()).count() as u64;
        if missing * 100 > needed {
            return Err(MissingTicks { missing, needed });
        }
        let mut last = q_rad.iter().flatten().next().copied().unwrap_or_default();
        let mut last_u = [0.0; 2];
        let q_rad = q_rad
            .iter()
            .zip(u_v.iter_mut())
            .map(|(q, u)| {
                match q {
                    Some(q) => (last, last_u) = (*q, *u),
                    None => *u = last_u,
                }
                last
            })
            .collect();
        Ok(Self {
            period_s: trace.period_s,
            schedule,
            q_rad,
            u_v,
            cut: [false; 2],
        })
    }
}
