//! The planner process: builds the whole run's schedule when it starts (the plan once, or back
//! and forth), then streams tick-stamped references ahead of the plant, paced by the plant's own
//! ticks so that it is never the clock. The references come from the live planner
//! ([`trajectory_planner::LivePlanner`]): the schedule, bit for bit, until an operator's
//! `pause`, `resume` or `move-to` ([`super::planner_desk`]) changes it; an idle run
//! ([`RunLength::idle`]) holds the start until one does.

use std::path::Path;

use bus::clock::monotonic_ns;
use bus::messages::{
    HEALTH_COUNTERS, JointState, LAYOUT_VERSION, LifeState, PlantStatus, Reference, Role,
    planner_counters as pc,
};
use bus::operator::OperatorServer;
use trajectory_planner::{LiveLimits, LivePlanner, ScaraKinematics};

use super::planner_desk;
use super::runner::{Ctx, Process, Runner, Step};

pub use super::run_plan::{RunLength, schedule};

/// Runs the planner process until the plant's final sample or a stop request.
pub fn run(config: Option<&Path>, length: RunLength) -> anyhow::Result<()> {
    let mut runner = Runner::join(Role::Planner, config)?;
    let cfg = runner.joined.loaded.config.clone();
    let states = runner.joined.bus.subscriber::<JointState>(64)?;
    let mut process = PlannerProcess {
        live: live_planner(&cfg, length)?,
        lead: u64::from(cfg.runtime.reference_lead_ticks),
        references: runner.joined.bus.publisher::<Reference>()?,
        operator: OperatorServer::new(&runner.joined.bus)?,
        jobs: planner_desk::start_job_desk(runner.joined.bus.system(), &cfg.arm)?,
        counters: [0; HEALTH_COUNTERS],
        next: 0,
        plant_tick: 0,
    };
    runner.joined.health.set_run_ticks(process.live.run_ticks());
    runner.ready(&cfg.runtime.planner)?;
    // The controller's reference subscriber must exist before the first reference is sent.
    if runner.wait_for_peer(Role::Controller, LifeState::Ready)? {
        process.publish_up_to(process.lead.saturating_sub(1))?;
        runner.joined.health.set_state(LifeState::Primed)?;
        runner.run(&states, &mut process)?;
    }
    runner.finish()?;
    tracing::info!(
        "planner: {} references sent",
        process.counters[pc::REFERENCES]
    );
    Ok(())
}

/// The live planner of `cfg`'s run: its schedule, or (idle: no run length) holding its start.
fn live_planner(
    cfg: &system_config::SystemConfig,
    length: RunLength,
) -> anyhow::Result<LivePlanner> {
    let s = schedule(cfg, length)?;
    let run_ticks = if length.idle { u64::MAX } else { s.ticks() };
    let kin = ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
    let limits = LiveLimits {
        max_tip_speed_m_s: cfg.arm.max_tip_speed_m_s,
        max_tip_accel_m_s2: cfg.arm.max_tip_accel_m_s2,
        joint_limits_rad: cfg.arm.joint_limits_rad,
        deceleration_rad_s2: cfg.controller.hold_deceleration_rad_s2,
    };
    let start = s.sample(0);
    let live = LivePlanner::new(s, kin, cfg.run_elbow(), limits, run_ticks);
    Ok(if length.idle {
        live.holding(start)
    } else {
        live
    })
}

/// The planner's step: the plant's ticks in, the references up to `lead` ahead of them out.
struct PlannerProcess {
    live: LivePlanner,
    lead: u64,
    references: bus::Publisher<Reference>,
    operator: OperatorServer,
    jobs: planner_desk::JobDesk,
    counters: [u64; HEALTH_COUNTERS],
    /// The next tick to send a reference for.
    next: u64,
    /// The newest tick the plant sampled.
    plant_tick: u64,
}

impl PlannerProcess {
    /// Sends the references up to tick `last` (at most the schedule's last), one notify for all.
    fn publish_up_to(&mut self, last: u64) -> Result<(), bus::PortError> {
        let last = last.min(self.live.run_ticks().saturating_sub(1));
        let mut sent = false;
        while self.next <= last {
            debug_assert_eq!(self.live.tick(), self.next);
            let r = self.live.next_reference();
            self.references.send_quietly(Reference {
                layout_version: LAYOUT_VERSION,
                flags: 0,
                tick: self.next,
                t_sent_ns: monotonic_ns(),
                q_rad: [r.q_rad.x, r.q_rad.y],
                qd_rad_s: [r.qd_rad_s.x, r.qd_rad_s.y],
                qdd_rad_s2: [r.qdd_rad_s2.x, r.qdd_rad_s2.y],
                xy_m: [r.xy_m.x, r.xy_m.y],
            })?;
            self.counters[pc::REFERENCES] += 1;
            self.next += 1;
            sent = true;
        }
        if sent {
            self.references.notify()?;
        }
        Ok(())
    }
}

impl Process for PlannerProcess {
    type Clock = JointState;

    fn process(
        &mut self,
        states: &bus::Subscriber<JointState>,
        _: &mut Ctx<'_>,
    ) -> Result<Step, bus::PortError> {
        let mut final_sample = false;
        let mut any = false;
        while let Some(s) = states.receive()? {
            any = true;
            self.plant_tick = self.plant_tick.max(s.tick);
            let estopped = s.status_flags().contains(PlantStatus::ESTOPPED);
            planner_desk::estop_seen(&mut self.live, estopped, s.q_rad);
            if s.status_flags().contains(PlantStatus::FINAL) {
                // A planner that lagged more than the lead (descheduled, in lockstep) sees the
                // final sample in the same batch as the ones it missed: the controller still
                // waits for the references up to it, so they go out before the planner ends.
                final_sample = true;
                break;
            }
        }
        planner_desk::serve(&self.operator, &mut self.live)?;
        planner_desk::serve_jobs(&mut self.jobs, &mut self.live);
        self.publish_up_to(self.plant_tick + self.lead)?;
        let tick = self.plant_tick;
        Ok(match (final_sample, any) {
            (true, _) => Step::Last { tick },
            (false, true) => Step::Handled { tick },
            (false, false) => Step::Idle,
        })
    }

    fn counters(&self) -> [u64; HEALTH_COUNTERS] {
        self.counters
    }
}
