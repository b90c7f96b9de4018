//! The controller process: wakes on each joint state, takes the reference for that tick (or holds
//! the last position when the planner's references have stopped), runs the control law, and sends
//! the command. In lockstep it waits for the reference instead of holding, so the run stays
//! deterministic.

use std::path::Path;
use std::time::Duration;

use bus::clock::monotonic_ns;
use bus::messages::{
    Command, HEALTH_COUNTERS, JointState, LAYOUT_VERSION, LifeState, Reference, Role,
    command_flags, controller_counters as cc, plant_status,
};
use bus::{Mode, PortError};
use controller::{
    Controller, JointReference, JointState as CoreState, ReferenceFeed, ReferenceSource,
};
use nalgebra::Vector2;

use super::startup;

/// How long one wait for a joint state lasts before the loop looks at its stop flag.
const WAIT: Duration = Duration::from_millis(50);

/// The reference as it travels, with its tip position.
#[derive(Debug, Clone, Copy, Default)]
struct Planned(Reference);

impl controller::Planned for Planned {
    fn joint(&self) -> JointReference {
        JointReference {
            q_rad: v(self.0.q_rad),
            qd_rad_s: v(self.0.qd_rad_s),
            qdd_rad_s2: v(self.0.qdd_rad_s2),
        }
    }

    // The tip position of a stopping reference stays the last planned one.
    fn with_joint(self, j: JointReference) -> Self {
        Self(Reference {
            q_rad: arr(j.q_rad),
            qd_rad_s: arr(j.qd_rad_s),
            qdd_rad_s2: arr(j.qdd_rad_s2),
            ..self.0
        })
    }
}

fn v(a: [f64; 2]) -> Vector2<f64> {
    Vector2::new(a[0], a[1])
}

fn arr(v: Vector2<f64>) -> [f64; 2] {
    [v.x, v.y]
}

/// Runs the controller process until the plant's final sample or a stop request.
pub fn run(config: Option<&Path>) -> anyhow::Result<()> {
    let mut p = startup::join(Role::Controller, config)?;
    let cfg = p.loaded.config.clone();
    let mode = cfg.runtime.mode;
    let mut law = Controller::new(&cfg.controller).map_err(|e| e.within("controller"))?;
    let states = p.bus.subscriber::<JointState>(16)?;
    // Room for every reference the planner keeps ahead, twice over.
    let lead = cfg.runtime.reference_lead_ticks as usize;
    let references = p.bus.subscriber::<Reference>(2 * lead + 16)?;
    let commands = p.bus.publisher::<Command>()?;
    let mut feed = ReferenceFeed::new(
        4 * lead + 64,
        cfg.controller.hold_deceleration_rad_s2,
        cfg.system.tick_period_s,
    );
    let lockstep_timeout = Duration::from_secs_f64(cfg.runtime.lockstep_timeout_s);

    p.go_realtime(Role::Controller, &cfg.runtime.controller);
    p.health.set_state(LifeState::Ready)?;

    let mut counters = [0u64; HEALTH_COUNTERS];
    let mut last_tick: Option<u64> = None;
    let mut running = false;
    let mut handled: u64 = 0;
    while !p.stop.is_raised() {
        let woke = states.wait(WAIT)?;
        if !woke && !running {
            // Keep saying we are ready until the plant starts.
            p.health.send()?;
            continue;
        }
        // Every state that arrived: the newest is answered, the others are counted as missed.
        let Some(state) = newest_state(&states, &mut counters)? else {
            continue;
        };
        let t_woke_ns = monotonic_ns();
        if !running {
            running = true;
            p.health.set_state(LifeState::Running)?;
        }
        if let Some(prev) = last_tick {
            if state.tick > prev + 1 {
                counters[cc::STATES_MISSED] += state.tick - prev - 1;
            } else if state.tick <= prev {
                counters[cc::STATES_MISSED] += 1;
            }
        }
        last_tick = Some(state.tick);
        drain_references(&references, &mut feed, &mut counters)?;
        if mode == Mode::Lockstep {
            // Deterministic: the reference for this tick always comes; wait for it.
            let deadline = std::time::Instant::now() + lockstep_timeout;
            while !feed.has(state.tick)
                && std::time::Instant::now() < deadline
                && !p.stop.is_raised()
            {
                references.wait(Duration::from_millis(10))?;
                drain_references(&references, &mut feed, &mut counters)?;
            }
        }
        let command = answer(&mut law, &mut feed, &state, t_woke_ns, &mut counters);
        commands.send(command)?;
        counters[cc::COMMANDS] += 1;
        handled += 1;
        if handled == 100 {
            p.health.steady();
        }
        p.health.tick(state.tick, counters)?;
        if state.status & plant_status::FINAL != 0 {
            break;
        }
    }
    p.health.loop_ended();
    p.health.set_state(LifeState::Finished)?;
    tracing::info!(
        "controller: {} states, {} missed, {} ticks on a held reference",
        counters[cc::STATES],
        counters[cc::STATES_MISSED],
        counters[cc::REFERENCE_HELD]
    );
    Ok(())
}

fn newest_state(
    states: &bus::Subscriber<JointState>,
    counters: &mut [u64; HEALTH_COUNTERS],
) -> Result<Option<JointState>, PortError> {
    let mut newest: Option<JointState> = None;
    while let Some(s) = states.receive()? {
        if s.layout_version != LAYOUT_VERSION {
            counters[cc::INVALID_STATES] += 1;
            continue;
        }
        counters[cc::STATES] += 1;
        if newest.is_some() {
            // A newer sample overtook this one before we got to it.
            counters[cc::STATES_MISSED] += 1;
        }
        newest = Some(s);
    }
    Ok(newest)
}

fn drain_references(
    references: &bus::Subscriber<Reference>,
    feed: &mut ReferenceFeed<Planned>,
    counters: &mut [u64; HEALTH_COUNTERS],
) -> Result<(), PortError> {
    while let Some(r) = references.receive()? {
        let finite = r
            .q_rad
            .iter()
            .chain(&r.qd_rad_s)
            .chain(&r.qdd_rad_s2)
            .all(|x| x.is_finite());
        if r.layout_version == LAYOUT_VERSION && finite {
            feed.push(r.tick, Planned(r));
            counters[cc::REFERENCES] += 1;
        }
    }
    Ok(())
}

/// The command for one state: the control law on the reference due, or zero volts if the state is
/// unusable (the plant then holds, then goes safe).
fn answer(
    law: &mut Controller,
    feed: &mut ReferenceFeed<Planned>,
    state: &JointState,
    t_woke_ns: u64,
    counters: &mut [u64; HEALTH_COUNTERS],
) -> Command {
    let mut command = Command {
        layout_version: LAYOUT_VERSION,
        tick: state.tick,
        t_sample_ns: state.t_sample_ns,
        t_woke_ns,
        ..Command::default()
    };
    let finite = state
        .q_rad
        .iter()
        .chain(&state.qd_rad_s)
        .all(|x| x.is_finite());
    // With no reference ever received there is nothing to follow: hold where the arm is.
    let (Planned(reference), source) = feed.take(state.tick).unwrap_or((
        Planned(Reference {
            q_rad: state.q_rad,
            ..Reference::default()
        }),
        ReferenceSource::Holding,
    ));
    if source == ReferenceSource::Holding {
        command.flags |= command_flags::REFERENCE_HELD;
        counters[cc::REFERENCE_HELD] += 1;
    }
    command.q_ref_rad = reference.q_rad;
    command.qd_ref_rad_s = reference.qd_rad_s;
    command.qdd_ref_rad_s2 = reference.qdd_rad_s2;
    command.xy_ref_m = reference.xy_m;
    if !finite {
        command.flags |= command_flags::STATE_INVALID;
        counters[cc::INVALID_STATES] += 1;
        command.t_sent_ns = monotonic_ns();
        return command;
    }
    let out = law.step(
        &JointReference {
            q_rad: v(reference.q_rad),
            qd_rad_s: v(reference.qd_rad_s),
            qdd_rad_s2: v(reference.qdd_rad_s2),
        },
        &CoreState {
            q_rad: v(state.q_rad),
            qd_rad_s: v(state.qd_rad_s),
        },
    );
    command.u_v = arr(out.u_v);
    command.e_rad = arr(out.e_rad);
    command.s = arr(out.s);
    command.d = arr(out.d);
    command.region = [out.region[0].code(), out.region[1].code()];
    command.t_sent_ns = monotonic_ns();
    command
}
