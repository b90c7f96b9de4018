//! The controller process: wakes on each joint state, takes the reference for that tick (or holds
//! the last position when the planner's references have stopped), runs the control law, and sends
//! the command. In lockstep it waits for the reference instead of holding, so the run stays
//! deterministic. After the command is sent it serves the operator's `law` requests
//! ([`super::law_desk`]): the switch shapes the next command on, bumpless.

use std::path::Path;
use std::time::Duration;

use bus::clock::monotonic_ns;
use bus::messages::{
    Command, CommandFlags, HEALTH_COUNTERS, JointState, LAYOUT_VERSION, PlantStatus, Reference,
    Role, controller_counters as cc,
};
use bus::{Mode, PortError};
use controller::{
    Controller, JointReference, JointState as CoreState, ReferenceFeed, ReferenceSource,
};
use nalgebra::Vector2;

use super::gains_desk;
use super::law_desk::{self, LawDesk};
use super::loop_log::LoopLog;
use super::runner::{Ctx, Process, Runner, Step};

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
    let mut runner = Runner::join(Role::Controller, config)?;
    let cfg = runner.joined.loaded.config.clone();
    let law = Controller::new(&cfg.controller, cfg.system.tick_period_s)
        .map_err(|e| e.within("controller"))?;
    let bus = &runner.joined.bus;
    let states = bus.subscriber::<JointState>(16)?;
    // Room for every reference the planner keeps ahead, twice over.
    let lead = cfg.runtime.reference_lead_ticks as usize;
    let mut process = ControllerProcess {
        law,
        references: bus.subscriber::<Reference>(2 * lead + 16)?,
        commands: bus.publisher::<Command>()?,
        feed: ReferenceFeed::new(
            4 * lead + 64,
            cfg.controller.hold_deceleration_rad_s2,
            cfg.system.tick_period_s,
        ),
        lockstep: (cfg.runtime.mode == Mode::Lockstep)
            .then(|| Duration::from_secs_f64(cfg.runtime.lockstep_timeout_s)),
        counters: [0; HEALTH_COUNTERS],
        last_tick: None,
        operator: bus::operator::OperatorServer::new(bus)?,
        gains: gains_desk::start(bus.system(), &runner.joined.loaded)?,
        estopped: false,
        transfer_since: None,
    };
    runner.ready(&cfg.runtime.controller)?;
    runner.run(&states, &mut process)?;
    runner.finish()?;
    let counters = process.counters;
    tracing::info!(
        "controller: {} states, {} missed, {} ticks on a held reference; {} references taken, rejected {} not finite, {} bad tick or layout version",
        counters[cc::STATES],
        counters[cc::STATES_MISSED],
        counters[cc::REFERENCE_HELD],
        counters[cc::REFERENCES],
        counters[cc::REFERENCES_NOT_FINITE],
        counters[cc::REFERENCES_BAD_TICK]
    );
    tracing::info!(
        "controller: {} law switches; {} runs at the end",
        counters[cc::LAW_SWITCHES],
        process.law.law()
    );
    Ok(())
}

/// The controller's step: the newest joint state in, its command out.
struct ControllerProcess {
    law: Controller,
    references: bus::Subscriber<Reference>,
    commands: bus::Publisher<Command>,
    feed: ReferenceFeed<Planned>,
    /// In lockstep, how long to wait for the reference of the tick (realtime holds instead).
    lockstep: Option<Duration>,
    counters: [u64; HEALTH_COUNTERS],
    last_tick: Option<u64>,
    /// The operator service's server: the controller owns `law` (and `gains`, on its desk).
    operator: bus::operator::OperatorServer,
    /// The desk of `gains FILE`.
    gains: gains_desk::GainsDesk,
    /// Whether the newest joint state said `ESTOPPED`.
    estopped: bool,
    /// The tick the bumpless transfer under way began at.
    transfer_since: Option<u64>,
}

impl Process for ControllerProcess {
    type Clock = JointState;

    fn process(
        &mut self,
        states: &bus::Subscriber<JointState>,
        ctx: &mut Ctx<'_>,
    ) -> Result<Step, PortError> {
        // Every state that arrived: the newest is answered, the others are counted as missed.
        let Some(state) = newest_state(states, &mut self.counters)? else {
            return Ok(Step::Idle);
        };
        let t_woke_ns = monotonic_ns();
        count_missed(&mut self.last_tick, state.tick, &mut self.counters);
        let counters = &mut self.counters;
        drain_references(&self.references, &mut self.feed, state.tick, counters)?;
        if let Some(timeout) = self.lockstep {
            self.wait_for_reference(state.tick, timeout, ctx)?;
        }
        let command = answer(
            &mut self.law,
            &mut self.feed,
            &state,
            t_woke_ns,
            &mut self.counters,
        );
        self.commands.send(command)?;
        self.counters[cc::COMMANDS] += 1;
        if command.command_flags().contains(CommandFlags::LAW_TRANSFER)
            != self.transfer_since.is_some()
        {
            self.note_transfer(&command, ctx.log());
        }
        self.estopped = state.status_flags().contains(PlantStatus::ESTOPPED);
        self.serve_operator(state.tick, ctx.log())?;
        Ok(if state.status_flags().contains(PlantStatus::FINAL) {
            Step::Last { tick: state.tick }
        } else {
            Step::Handled { tick: state.tick }
        })
    }

    fn counters(&self) -> [u64; HEALTH_COUNTERS] {
        self.counters
    }
}

impl ControllerProcess {
    /// The operator's `law` and `gains` requests, after tick `k`'s command is out.
    fn serve_operator(&mut self, k: u64, log: &mut LoopLog) -> Result<(), PortError> {
        let mut switches = self.counters[cc::LAW_SWITCHES];
        law_desk::serve(
            &self.operator,
            LawDesk {
                law: &mut self.law,
                estopped: self.estopped,
                tick: k,
                log,
                switches: &mut switches,
            },
        )?;
        if switches != self.counters[cc::LAW_SWITCHES] {
            // A new transfer (if any) is logged from its own start.
            self.transfer_since = None;
        }
        self.counters[cc::LAW_SWITCHES] = switches;
        gains_desk::serve(&mut self.gains, &mut self.law, self.estopped, k);
        Ok(())
    }

    /// A transfer began or ended with `command`: the loop log says so.
    fn note_transfer(&mut self, command: &Command, log: &mut LoopLog) {
        law_desk::note_transfer(
            command.command_flags().contains(CommandFlags::LAW_TRANSFER),
            command.law,
            &self.law,
            command.tick,
            &mut self.transfer_since,
            log,
        );
    }

    /// Lockstep is deterministic: the reference for tick `k` always comes; wait for it (up to
    /// `timeout`), alive meanwhile: waiting is not hanging.
    fn wait_for_reference(
        &mut self,
        k: u64,
        timeout: Duration,
        ctx: &mut Ctx<'_>,
    ) -> Result<(), PortError> {
        let deadline = std::time::Instant::now() + timeout;
        while !self.feed.has(k) && std::time::Instant::now() < deadline && !ctx.stop_requested() {
            ctx.keep_alive()?;
            self.references.wait(Duration::from_millis(10))?;
            drain_references(&self.references, &mut self.feed, k, &mut self.counters)?;
        }
        Ok(())
    }
}

/// Counts the states missed between the previous tick handled (`last`) and `tick`: a gap counts
/// its ticks, a tick not after the last one counts one; `last` becomes `tick`.
pub(crate) fn count_missed(
    last: &mut Option<u64>,
    tick: u64,
    counters: &mut [u64; HEALTH_COUNTERS],
) {
    if let Some(prev) = *last {
        if tick > prev + 1 {
            counters[cc::STATES_MISSED] += tick - prev - 1;
        } else if tick <= prev {
            counters[cc::STATES_MISSED] += 1;
        }
    }
    *last = Some(tick);
}

/// The newest joint state that arrived (the others counted as missed), if any.
pub(crate) fn newest_state(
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
        command.flags |= CommandFlags::REFERENCE_HELD.bits();
        counters[cc::REFERENCE_HELD] += 1;
    }
    command.q_ref_rad = reference.q_rad;
    command.qd_ref_rad_s = reference.qd_rad_s;
    command.qdd_ref_rad_s2 = reference.qdd_rad_s2;
    command.xy_ref_m = reference.xy_m;
    if !finite {
        command.flags |= CommandFlags::STATE_INVALID.bits();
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
    command.law = out.law.code();
    if out.transfer {
        command.flags |= CommandFlags::LAW_TRANSFER.bits();
    }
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
