//! The planner process: builds the whole run's schedule when it starts (the plan once, or back
//! and forth), then streams tick-stamped references ahead of the plant, paced by the plant's own
//! ticks so that it is never the clock.

use std::path::Path;

use bus::clock::monotonic_ns;
use bus::messages::{
    HEALTH_COUNTERS, JointState, LAYOUT_VERSION, LifeState, PlantStatus, Reference, Role,
    planner_counters as pc,
};
use trajectory_planner::RunSchedule;

use super::runner::{Ctx, Process, Runner, Step};

pub use super::run_plan::{RunLength, schedule};

/// Runs the planner process until the plant's final sample or a stop request.
pub fn run(config: Option<&Path>, length: RunLength) -> anyhow::Result<()> {
    let mut runner = Runner::join(Role::Planner, config)?;
    let cfg = runner.joined.loaded.config.clone();
    let states = runner.joined.bus.subscriber::<JointState>(64)?;
    let mut process = PlannerProcess {
        schedule: schedule(&cfg, length)?,
        lead: u64::from(cfg.runtime.reference_lead_ticks),
        references: runner.joined.bus.publisher::<Reference>()?,
        counters: [0; HEALTH_COUNTERS],
        next: 0,
        plant_tick: 0,
    };
    runner.joined.health.set_run_ticks(process.schedule.ticks());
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

/// The planner's step: the plant's ticks in, the references up to `lead` ahead of them out.
struct PlannerProcess {
    schedule: RunSchedule,
    lead: u64,
    references: bus::Publisher<Reference>,
    counters: [u64; HEALTH_COUNTERS],
    /// The next tick to send a reference for.
    next: u64,
    /// The newest tick the plant sampled.
    plant_tick: u64,
}

impl PlannerProcess {
    /// Sends the references up to tick `last` (at most the schedule's last), one notify for all.
    fn publish_up_to(&mut self, last: u64) -> Result<(), bus::PortError> {
        let last = last.min(self.schedule.ticks().saturating_sub(1));
        let mut sent = false;
        while self.next <= last {
            let r = self.schedule.sample(self.next);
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
            if s.status_flags().contains(PlantStatus::FINAL) {
                // A planner that lagged more than the lead (descheduled, in lockstep) sees the
                // final sample in the same batch as the ones it missed: the controller still
                // waits for the references up to it, so they go out before the planner ends.
                final_sample = true;
                break;
            }
        }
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
