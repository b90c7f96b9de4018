//! The controller process in its commissioning role (`scara controller --excite`, started by
//! `scara identify`): the excitation of `[identify]` (the `identification` crate's [`Exciter`])
//! in the control law's place, on the same services: each joint state is answered with the
//! exciter's voltages. The references are not followed (the exciter holds the pose it starts at);
//! the plant side, simulated arm or bridge, runs unchanged, with its late-command gate, safety
//! layer and e-stop.

use std::path::Path;

use bus::PortError;
use bus::clock::monotonic_ns;
use bus::messages::{
    Command, HEALTH_COUNTERS, JointState, LAYOUT_VERSION, PlantStatus, Role,
    controller_counters as cc,
};
use identification::Exciter;

use super::runner::{Ctx, Process, Runner, Step};

/// Runs the exciter in the controller's place until the plant's final sample or a stop request.
pub fn run(config: Option<&Path>) -> anyhow::Result<()> {
    let mut runner = Runner::join(Role::Controller, config)?;
    let cfg = runner.joined.loaded.config.clone();
    let bus = &runner.joined.bus;
    let states = bus.subscriber::<JointState>(16)?;
    let mut process = ExciterProcess {
        exciter: Exciter::new(
            &cfg.identify,
            cfg.system.tick_period_s,
            cfg.controller.u_limit_v,
        ),
        commands: bus.publisher::<Command>()?,
        counters: [0; HEALTH_COUNTERS],
        last_tick: None,
    };
    tracing::info!(
        "controller: exciting (scara identify): {} ticks, sweeps of axis 1 at ticks {:?} and axis 2 at {:?}",
        process.exciter.schedule().total_ticks(),
        process.exciter.schedule().sweep(0),
        process.exciter.schedule().sweep(1)
    );
    runner.ready(&cfg.runtime.controller)?;
    runner.run(&states, &mut process)?;
    runner.finish()?;
    let cut = process.exciter.cut();
    tracing::info!(
        "controller: excitation done: {} states, {} missed; sweep cut for leaving its travel: axis 1 {}, axis 2 {}",
        process.counters[cc::STATES],
        process.counters[cc::STATES_MISSED],
        cut[0],
        cut[1]
    );
    Ok(())
}

/// The exciter's step: the newest joint state in, its voltages out.
struct ExciterProcess {
    exciter: Exciter,
    commands: bus::Publisher<Command>,
    counters: [u64; HEALTH_COUNTERS],
    last_tick: Option<u64>,
}

impl Process for ExciterProcess {
    type Clock = JointState;

    fn process(
        &mut self,
        states: &bus::Subscriber<JointState>,
        _ctx: &mut Ctx<'_>,
    ) -> Result<Step, PortError> {
        let Some(state) = super::controller::newest_state(states, &mut self.counters)? else {
            return Ok(Step::Idle);
        };
        let t_woke_ns = monotonic_ns();
        super::controller::count_missed(&mut self.last_tick, state.tick, &mut self.counters);
        let finite = state
            .q_rad
            .iter()
            .chain(&state.qd_rad_s)
            .all(|x| x.is_finite());
        let out = if finite {
            self.exciter
                .step(state.tick, state.q_rad, state.qd_rad_s)
                .u_v
        } else {
            self.counters[cc::INVALID_STATES] += 1;
            [0.0; 2]
        };
        self.commands.send(Command {
            layout_version: LAYOUT_VERSION,
            tick: state.tick,
            t_sample_ns: state.t_sample_ns,
            t_woke_ns,
            q_ref_rad: self.exciter.pose_q_rad().unwrap_or(state.q_rad),
            u_v: out,
            t_sent_ns: monotonic_ns(),
            ..Command::default()
        })?;
        self.counters[cc::COMMANDS] += 1;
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
