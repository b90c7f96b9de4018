//! The launcher's recorder: every joint state and every command of the run, joined by tick into
//! the same per-tick trace `scara simulate` writes, plus what each tick's timestamps say about the
//! loop. It subscribes with large buffers and never back-pressures the loop: what it fails to
//! drain in time is overwritten and counted.

use std::collections::VecDeque;
use std::time::Duration;

use bus::messages::{Command, JointState, LAYOUT_VERSION};
use bus::{Bus, PortError, Subscriber};
use monitor::TickRecord;
use nalgebra::Vector2;
use trajectory_planner::ScaraKinematics;

/// The per-tick timing and status of the loop, beside the trace row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopRow {
    /// Tick.
    pub tick: u64,
    /// Plant status bits of the joint state.
    pub status: u32,
    /// Voltage the plant applied from this tick (V).
    pub applied_u_v: [f64; 2],
    /// When the tick was due.
    pub t_deadline_ns: u64,
    /// When the plant sampled.
    pub t_sample_ns: u64,
    /// When the controller took the sample.
    pub t_woke_ns: u64,
    /// When the controller sent its command.
    pub t_sent_ns: u64,
    /// Command flag bits.
    pub command_flags: u32,
    /// Whether a command answered this state (else the command fields are 0).
    pub answered: bool,
}

/// Most ticks kept (10 minutes at 1 kHz); later ticks are counted but not stored.
pub const MAX_RECORDED_TICKS: usize = 600_000;

/// Joins states and commands into trace rows.
pub struct Recorder {
    states: Subscriber<JointState>,
    commands: Subscriber<Command>,
    kinematics: ScaraKinematics,
    period_s: f64,
    /// States waiting for their command: (state, index of its loop row).
    pending: VecDeque<(JointState, Option<usize>)>,
    /// Commands waiting for their state (drained before it, in a race with the plant).
    pending_commands: VecDeque<Command>,
    /// Trace rows, one per tick with both a state and a command.
    pub records: Vec<TickRecord>,
    /// One loop row per joint state seen (answered or not), in order.
    pub loop_rows: Vec<LoopRow>,
    /// The newest joint state seen.
    pub last_state: Option<JointState>,
    /// States seen.
    pub states_seen: u64,
    /// Commands seen.
    pub commands_seen: u64,
    /// States with no command (the controller missed them, or the recorder lost the command).
    pub unanswered_states: u64,
    /// Ticks missing from the state stream as the recorder saw it (lost to its buffer).
    pub states_lost: u64,
    /// Commands whose state the recorder never saw.
    pub orphan_commands: u64,
    /// Commands that came with a tick older than one already seen.
    pub out_of_order_commands: u64,
    /// Messages with a different layout version.
    pub foreign_layout: u64,
    /// Rows not stored because the run outgrew [`MAX_RECORDED_TICKS`].
    pub not_stored: u64,
    last_command_tick: Option<u64>,
}

impl Recorder {
    /// Subscribes to the states and commands of `bus`'s system.
    pub fn new(
        bus: &Bus,
        kinematics: ScaraKinematics,
        period_s: f64,
    ) -> Result<Self, bus::BusError> {
        Ok(Self {
            states: bus.subscriber::<JointState>(bus::services::MAX_BUFFER)?,
            commands: bus.subscriber::<Command>(bus::services::MAX_BUFFER)?,
            kinematics,
            period_s,
            pending: VecDeque::new(),
            pending_commands: VecDeque::new(),
            records: Vec::new(),
            loop_rows: Vec::new(),
            last_state: None,
            states_seen: 0,
            commands_seen: 0,
            unanswered_states: 0,
            states_lost: 0,
            orphan_commands: 0,
            out_of_order_commands: 0,
            foreign_layout: 0,
            not_stored: 0,
            last_command_tick: None,
        })
    }

    /// Sleeps until a command arrives (or `timeout`), then takes in everything queued.
    pub fn wait_and_drain(&mut self, timeout: Duration) -> Result<(), PortError> {
        self.commands.wait(timeout)?;
        self.drain()
    }

    /// Takes in every queued state, then every queued command (a command always follows its state).
    pub fn drain(&mut self) -> Result<(), PortError> {
        while let Some(s) = self.states.receive()? {
            if s.layout_version != LAYOUT_VERSION {
                self.foreign_layout += 1;
                continue;
            }
            if let Some(last) = self.last_state
                && s.tick > last.tick + 1
            {
                self.states_lost += s.tick - last.tick - 1;
            }
            self.states_seen += 1;
            self.last_state = Some(s);
            let row = (self.loop_rows.len() < MAX_RECORDED_TICKS).then(|| {
                self.loop_rows.push(LoopRow {
                    tick: s.tick,
                    status: s.status,
                    applied_u_v: s.applied_u_v,
                    t_deadline_ns: s.t_deadline_ns,
                    t_sample_ns: s.t_sample_ns,
                    t_woke_ns: 0,
                    t_sent_ns: 0,
                    command_flags: 0,
                    answered: false,
                });
                self.loop_rows.len() - 1
            });
            self.pending.push_back((s, row));
        }
        while let Some(c) = self.commands.receive()? {
            if c.layout_version != LAYOUT_VERSION {
                self.foreign_layout += 1;
                continue;
            }
            self.commands_seen += 1;
            if self.last_command_tick.is_some_and(|t| c.tick <= t) {
                self.out_of_order_commands += 1;
                continue;
            }
            self.last_command_tick = Some(c.tick);
            self.pending_commands.push_back(c);
        }
        self.join();
        Ok(())
    }

    /// Pairs the queued states and commands by tick, both queues being in tick order.
    fn join(&mut self) {
        while let (Some(&(s, row)), Some(&c)) =
            (self.pending.front(), self.pending_commands.front())
        {
            if s.tick < c.tick {
                self.pending.pop_front();
                self.unanswered_states += 1;
                continue;
            }
            if c.tick < s.tick {
                self.pending_commands.pop_front();
                self.orphan_commands += 1;
                continue;
            }
            self.pending.pop_front();
            self.pending_commands.pop_front();
            if let Some(r) = row.and_then(|i| self.loop_rows.get_mut(i)) {
                r.t_woke_ns = c.t_woke_ns;
                r.t_sent_ns = c.t_sent_ns;
                r.command_flags = c.flags;
                r.answered = true;
            }
            if self.records.len() < MAX_RECORDED_TICKS {
                self.records
                    .push(record(&s, &c, self.period_s, &self.kinematics));
            } else {
                self.not_stored += 1;
            }
        }
    }

    /// What is still unpaired when the run has ended: states without a command are unanswered,
    /// commands without a state are orphans.
    pub fn close(&mut self) {
        self.unanswered_states += self.pending.len() as u64;
        self.orphan_commands += self.pending_commands.len() as u64;
        self.pending.clear();
        self.pending_commands.clear();
    }
}

/// The trace row of one tick, from the plant's sample and the controller's answer: the same
/// fields, computed the same way, as the offline composition's row.
pub fn record(s: &JointState, c: &Command, period_s: f64, kin: &ScaraKinematics) -> TickRecord {
    let region = |i: usize| controller::Region::from_code(c.region[i]);
    TickRecord {
        tick: s.tick,
        t_s: s.tick as f64 * period_s,
        q_rad: s.q_rad,
        qd_rad_s: s.qd_rad_s,
        q_ref_rad: c.q_ref_rad,
        qd_ref_rad_s: c.qd_ref_rad_s,
        qdd_ref_rad_s2: c.qdd_ref_rad_s2,
        e_rad: c.e_rad,
        s: c.s,
        d: c.d,
        u_v: c.u_v,
        region: c.region,
        in_dead_zone: [0, 1].map(|i| region(i).is_some_and(controller::Region::is_dead_zone)),
        xy_m: {
            let xy = kin.forward(Vector2::new(s.q_rad[0], s.q_rad[1]));
            [xy.x, xy.y]
        },
        xy_ref_m: c.xy_ref_m,
    }
}
