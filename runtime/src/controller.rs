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
// issue 11: being rewritten by the runner work
#[allow(clippy::too_many_lines)]
pub fn run(config: Option<&Path>) -> anyhow::Result<()> {
    let mut p = startup::join(Role::Controller, config)?;
    let cfg = p.loaded.config.clone();
    let mode = cfg.runtime.mode;
    let mut law = Controller::new(&cfg.controller, cfg.system.tick_period_s)
        .map_err(|e| e.within("controller"))?;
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
        if !woke {
            // Alive while no state comes: before the plant starts, and while its link is silent
            // (a silence is the link's to report, not a hung controller).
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
        drain_references(&references, &mut feed, state.tick, &mut counters)?;
        if mode == Mode::Lockstep {
            // Deterministic: the reference for this tick always comes; wait for it.
            let deadline = std::time::Instant::now() + lockstep_timeout;
            while !feed.has(state.tick)
                && std::time::Instant::now() < deadline
                && !p.stop.is_raised()
            {
                // Alive while the planner catches up: waiting is not hanging.
                p.health.send()?;
                references.wait(Duration::from_millis(10))?;
                drain_references(&references, &mut feed, state.tick, &mut counters)?;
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
        "controller: {} states, {} missed, {} ticks on a held reference; {} references taken, rejected {} not finite, {} bad tick or layout version",
        counters[cc::STATES],
        counters[cc::STATES_MISSED],
        counters[cc::REFERENCE_HELD],
        counters[cc::REFERENCES],
        counters[cc::REFERENCES_NOT_FINITE],
        counters[cc::REFERENCES_BAD_TICK]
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

/// Why the controller did not take a reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ReferenceRejection {
    /// A position, velocity or acceleration that is NaN or infinite.
    NotFinite,
    /// Another layout version (none of its fields can be read, its tick neither), or a tick
    /// outside the feed's window `[k, k + capacity)`: one in the past is of no use any more, one
    /// further ahead would take the ring slot of a reference still due.
    BadTick,
}

/// Screens reference `r` arriving while the state of tick `k` is handled, for a feed of
/// `capacity` ticks.
fn screen_reference(r: &Reference, k: u64, capacity: u64) -> Result<(), ReferenceRejection> {
    if r.layout_version != LAYOUT_VERSION || r.tick < k || r.tick - k >= capacity {
        return Err(ReferenceRejection::BadTick);
    }
    let finite = r
        .q_rad
        .iter()
        .chain(&r.qd_rad_s)
        .chain(&r.qdd_rad_s2)
        .all(|x| x.is_finite());
    if !finite {
        return Err(ReferenceRejection::NotFinite);
    }
    Ok(())
}

/// Takes every reference that arrived into `feed`, while the state of tick `k` is handled; each
/// one rejected is counted by its kind.
fn drain_references(
    references: &bus::Subscriber<Reference>,
    feed: &mut ReferenceFeed<Planned>,
    k: u64,
    counters: &mut [u64; HEALTH_COUNTERS],
) -> Result<(), PortError> {
    while let Some(r) = references.receive()? {
        match screen_reference(&r, k, feed.capacity() as u64) {
            Ok(()) => {
                feed.push(r.tick, Planned(r));
                counters[cc::REFERENCES] += 1;
            }
            Err(ReferenceRejection::NotFinite) => counters[cc::REFERENCES_NOT_FINITE] += 1,
            Err(ReferenceRejection::BadTick) => counters[cc::REFERENCES_BAD_TICK] += 1,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(tick: u64) -> Reference {
        Reference {
            layout_version: LAYOUT_VERSION,
            tick,
            q_rad: [0.5, 1.0],
            ..Reference::default()
        }
    }

    #[test]
    fn references_for_the_window_are_taken() {
        for tick in [100, 101, 100 + 63] {
            assert_eq!(
                screen_reference(&reference(tick), 100, 64),
                Ok(()),
                "{tick}"
            );
        }
    }

    #[test]
    fn nan_wrong_version_and_far_tick_references_are_rejected_by_kind() {
        let k = 100;
        for (what, r) in [
            (
                "NaN position",
                Reference {
                    q_rad: [f64::NAN, 1.0],
                    ..reference(k)
                },
            ),
            (
                "infinite velocity",
                Reference {
                    qd_rad_s: [0.0, f64::INFINITY],
                    ..reference(k)
                },
            ),
            (
                "NaN acceleration",
                Reference {
                    qdd_rad_s2: [f64::NAN, 0.0],
                    ..reference(k + 1)
                },
            ),
        ] {
            assert_eq!(
                screen_reference(&r, k, 64),
                Err(ReferenceRejection::NotFinite),
                "{what}"
            );
        }
        for (what, r) in [
            (
                "another layout version",
                Reference {
                    layout_version: LAYOUT_VERSION + 1,
                    ..reference(k)
                },
            ),
            ("the capacity ahead: the slot of tick k", reference(k + 64)),
            ("a million ahead", reference(k + 1_000_000)),
            ("u64::MAX", reference(u64::MAX)),
            ("in the past", reference(k - 1)),
        ] {
            assert_eq!(
                screen_reference(&r, k, 64),
                Err(ReferenceRejection::BadTick),
                "{what}"
            );
        }
    }
}
