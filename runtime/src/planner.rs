//! The planner process: builds the whole run's schedule when it starts (the plan once, or back
//! and forth), then streams tick-stamped references ahead of the plant, paced by the plant's own
//! ticks so that it is never the clock.

use std::path::Path;
use std::time::Duration;

use bus::clock::monotonic_ns;
use bus::messages::{
    HEALTH_COUNTERS, JointState, LAYOUT_VERSION, LifeState, Reference, Role,
    planner_counters as pc, plant_status,
};
use trajectory_planner::{ContinuousPathPlan, RunSchedule, ScaraKinematics};

use super::startup;

/// What the launcher (or the user) asks the planner to run.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunLength {
    /// Back and forth this many times (realtime); the plan once if `None`.
    pub cycles: Option<u32>,
    /// Exactly this many ticks (cut, or held at the end).
    pub ticks: Option<u64>,
}

/// The run's schedule for `cfg` and `length`.
pub fn schedule(
    cfg: &system_config::SystemConfig,
    length: RunLength,
) -> anyhow::Result<RunSchedule> {
    let kin = ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
    let plan = ContinuousPathPlan::new(&cfg.planner, &kin, cfg.system.tick_period_s)
        .map_err(|e| config_rules::InvalidKey::from(e).within("planner"))?;
    let mut s = match length.cycles {
        Some(n) => RunSchedule::back_and_forth(plan, n),
        None => RunSchedule::once(plan),
    };
    if let Some(t) = length.ticks {
        s = s.with_ticks(t);
    }
    Ok(s)
}

/// Runs the planner process until the plant's final sample or a stop request.
// issue 11: being rewritten by the runner work
#[allow(clippy::too_many_lines)]
pub fn run(config: Option<&Path>, length: RunLength) -> anyhow::Result<()> {
    let mut p = startup::join(Role::Planner, config)?;
    let cfg = p.loaded.config.clone();
    let schedule = schedule(&cfg, length)?;
    let lead = u64::from(cfg.runtime.reference_lead_ticks);
    let states = p.bus.subscriber::<JointState>(64)?;
    let references = p.bus.publisher::<Reference>()?;
    p.go_realtime(Role::Planner, &cfg.runtime.planner);
    p.health.set_run_ticks(schedule.ticks());
    p.health.set_state(LifeState::Ready)?;

    // The controller's reference subscriber must exist before the first reference is sent.
    while !p.stop.is_raised() {
        p.peers.update()?;
        if p.peers.reached(Role::Controller, LifeState::Ready) {
            break;
        }
        p.health.send()?;
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut counters = [0u64; HEALTH_COUNTERS];
    let mut next: u64 = 0;
    let publish_up_to = |next: &mut u64,
                         last: u64,
                         counters: &mut [u64; HEALTH_COUNTERS]|
     -> Result<(), bus::PortError> {
        let last = last.min(schedule.ticks().saturating_sub(1));
        let mut sent = false;
        while *next <= last {
            let r = schedule.sample(*next);
            references.send_quietly(Reference {
                layout_version: LAYOUT_VERSION,
                flags: 0,
                tick: *next,
                t_sent_ns: monotonic_ns(),
                q_rad: [r.q_rad.x, r.q_rad.y],
                qd_rad_s: [r.qd_rad_s.x, r.qd_rad_s.y],
                qdd_rad_s2: [r.qdd_rad_s2.x, r.qdd_rad_s2.y],
                xy_m: [r.xy_m.x, r.xy_m.y],
            })?;
            counters[pc::REFERENCES] += 1;
            *next += 1;
            sent = true;
        }
        if sent {
            references.notify()?;
        }
        Ok(())
    };
    publish_up_to(&mut next, lead.saturating_sub(1), &mut counters)?;
    p.health.set_state(LifeState::Primed)?;

    let mut plant_tick = 0;
    let mut running = false;
    let mut handled = 0u64;
    'run: while !p.stop.is_raised() {
        if !states.wait(Duration::from_millis(50))? {
            // Alive while no state comes (before the start, or while the plant's link is silent).
            p.health.send()?;
            continue;
        }
        while let Some(s) = states.receive()? {
            plant_tick = plant_tick.max(s.tick);
            if s.status & plant_status::FINAL != 0 {
                // A planner that lagged more than the lead (descheduled, in lockstep) sees the
                // final sample in the same batch as the ones it missed: the controller still
                // waits for the references up to it, so they go out before the planner ends.
                publish_up_to(&mut next, plant_tick + lead, &mut counters)?;
                break 'run;
            }
        }
        if !running {
            running = true;
            p.health.set_state(LifeState::Running)?;
        }
        publish_up_to(&mut next, plant_tick + lead, &mut counters)?;
        handled += 1;
        if handled == 100 {
            p.health.steady();
        }
        p.health.tick(plant_tick, counters)?;
    }
    p.health.loop_ended();
    p.health.set_state(LifeState::Finished)?;
    tracing::info!("planner: {} references sent", counters[pc::REFERENCES]);
    Ok(())
}
