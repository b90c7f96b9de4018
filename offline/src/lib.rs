//! The offline composition: planner, controller and simulated plant in one process, no IPC.
//!
//! The loop models the multi-process runtime's one-tick transport delay exactly: at tick k the plant
//! samples, the controller answers that sample, and the plant applies the answer over the *next*
//! tick (the plant advances over tick k with the command computed at tick k−1). Lockstep runs of
//! the process set must reproduce this trace bit for bit.
//!
//! Dependency rule (enforced by `scripts/check-deps.sh`): its only dependencies are the cores, the
//! system configuration, `nalgebra` and `thiserror` — never the bus, a clock, threads, the runtime,
//! recordings or reports: the same composition runs in tests, plots and tuning.

#![warn(clippy::too_many_lines)]

pub mod excite;
pub mod open_loop;

use nalgebra::Vector2;

use controller::{
    ControlOutput, Controller, JointReference as ControllerReference, JointState, Law,
    SwitchRefused,
};
use monitor::{RunMetrics, TickRecord, Trace};
use plant_sim::{JointMeasurement, ScaraPlant};
use system_config::SystemConfig;
use trajectory_planner::{JointReference, RunPath, ScaraKinematics};

/// Why an offline run could not start.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// A configuration value is unusable (the loader normally catches this first).
    #[error("{0}")]
    Invalid(#[from] config_rules::InvalidKey),
    /// A law switch that cannot be made.
    #[error("law switch at tick {tick}: {problem}")]
    LawSwitch {
        /// The switch's tick.
        tick: u64,
        /// Why not.
        problem: String,
    },
}

/// A law switch of an offline run: from the step of `tick` on, `to` runs, bumpless
/// ([`Controller::switch_law`]), as `scara ctl law` switches it on the running set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LawSwitchAt {
    /// The tick of the first command the new law shapes.
    pub tick: u64,
    /// The law.
    pub to: Law,
}

/// The cores of one run, built from a configuration.
pub struct OfflineSet {
    /// Forward kinematics for the Cartesian columns of the trace.
    pub kinematics: ScaraKinematics,
    /// The run's path, precomputed: `[planner]`'s line, or `[job]` ([`SystemConfig::run_path`]).
    pub path: RunPath,
    /// The controller.
    pub controller: Controller,
    /// The simulated arm, at the plan's initial configuration, at rest.
    pub plant: ScaraPlant,
}

impl OfflineSet {
    /// Builds every core from the configuration.
    pub fn new(cfg: &SystemConfig) -> Result<Self, SimulateError> {
        let period_s = cfg.system.tick_period_s;
        let kinematics = ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
        let path = cfg.run_path()?;
        let controller =
            Controller::new(&cfg.controller, period_s).map_err(|e| e.within("controller"))?;
        let sim = cfg.plant.sim().map_err(|e| e.within("plant"))?;
        let plant = ScaraPlant::new(
            sim,
            kinematics.link_lengths_m(),
            path.initial_q_rad(),
            period_s,
        )
        .map_err(|e| e.within("plant.sim"))?;
        Ok(Self {
            kinematics,
            path,
            controller,
            plant,
        })
    }

    /// Runs the whole path and returns the per-tick trace.
    pub fn run(self) -> Trace {
        self.run_switching(&[])
            .expect("a run without law switches has none to refuse")
    }

    /// Runs the whole plan with the law switched at each of `switches` (in tick order; each to
    /// a law other than the one running then, within the run), and returns the per-tick trace.
    pub fn run_switching(mut self, switches: &[LawSwitchAt]) -> Result<Trace, SimulateError> {
        let ticks = self.path.len();
        if let Some(late) = switches.iter().find(|s| s.tick >= ticks as u64) {
            return Err(SimulateError::LawSwitch {
                tick: late.tick,
                problem: format!("the run's last tick is {}", ticks.saturating_sub(1)),
            });
        }
        let mut pending = switches.iter().peekable();
        let mut records = Vec::with_capacity(ticks);
        // The command that reaches the plant at the next tick (one-tick transport delay).
        let mut in_flight_u_v = Vector2::zeros();
        for tick in 0..ticks as u64 {
            while let Some(s) = pending.next_if(|s| s.tick <= tick) {
                self.controller.switch_law(s.to).map_err(
                    |SwitchRefused::AlreadyRunning(law)| SimulateError::LawSwitch {
                        tick: s.tick,
                        problem: format!("{law} runs already"),
                    },
                )?;
            }
            let measurement = self.plant.measurement();
            let reference = self.path.sample(tick);
            let out = self.controller.step(
                &controller_reference(&reference),
                &joint_state(&measurement),
            );
            records.push(tick_record(
                tick,
                self.path.period_s(),
                &reference,
                &measurement,
                &out,
                &self.kinematics,
            ));
            self.plant.advance(in_flight_u_v);
            in_flight_u_v = out.u_v;
        }
        Ok(Trace {
            period_s: self.path.period_s(),
            move_end_tick: self.path.move_end_tick(),
            records,
        })
    }
}

/// The result of `simulate`: the trace and its metrics.
#[derive(Debug, Clone)]
pub struct OfflineRun {
    /// Per-tick trace.
    pub trace: Trace,
    /// Tracking and chattering metrics of the trace.
    pub metrics: RunMetrics,
}

/// Builds the cores, runs the plan, computes the metrics.
pub fn simulate(cfg: &SystemConfig) -> Result<OfflineRun, SimulateError> {
    simulate_switching(cfg, &[])
}

/// [`simulate`] with the law switched at each of `switches` ([`OfflineSet::run_switching`]).
pub fn simulate_switching(
    cfg: &SystemConfig,
    switches: &[LawSwitchAt],
) -> Result<OfflineRun, SimulateError> {
    let trace = OfflineSet::new(cfg)?.run_switching(switches)?;
    let metrics = monitor::run_metrics(&trace, &cfg.metrics);
    Ok(OfflineRun { trace, metrics })
}

/// The planner's sample as the controller sees it.
pub fn controller_reference(r: &JointReference) -> ControllerReference {
    ControllerReference {
        q_rad: r.q_rad,
        qd_rad_s: r.qd_rad_s,
        qdd_rad_s2: r.qdd_rad_s2,
    }
}

/// The plant's sample as the controller sees it.
pub fn joint_state(m: &JointMeasurement) -> JointState {
    JointState {
        q_rad: m.q_rad,
        qd_rad_s: m.qd_rad_s,
    }
}

/// One row of the trace, from what each core produced at this tick. The multi-process runtime
/// builds the same row from the bus messages instead (`process::launch::record`, from the plant's
/// `JointState` and the controller's `Command`); the lockstep tests compare the two traces byte
/// for byte, so the two cannot drift apart unseen.
pub fn tick_record(
    tick: u64,
    period_s: f64,
    reference: &JointReference,
    measurement: &JointMeasurement,
    out: &ControlOutput,
    kinematics: &ScaraKinematics,
) -> TickRecord {
    let arr = |v: Vector2<f64>| [v.x, v.y];
    TickRecord {
        tick,
        t_s: tick as f64 * period_s,
        q_rad: arr(measurement.q_rad),
        qd_rad_s: arr(measurement.qd_rad_s),
        q_ref_rad: arr(reference.q_rad),
        qd_ref_rad_s: arr(reference.qd_rad_s),
        qdd_ref_rad_s2: arr(reference.qdd_rad_s2),
        e_rad: arr(out.e_rad),
        s: arr(out.s),
        d: arr(out.d),
        u_v: arr(out.u_v),
        region: [out.region[0].code(), out.region[1].code()],
        in_dead_zone: [out.region[0].is_dead_zone(), out.region[1].is_dead_zone()],
        xy_m: arr(kinematics.forward(measurement.q_rad)),
        xy_ref_m: arr(reference.xy_m),
    }
}
