//! The launcher's recorder: every joint state and every command of the run, paired by tick
//! ([`TickStreams`]) into the same per-tick trace `scara simulate` writes, plus what each tick's
//! timestamps say about the loop.

use std::time::Duration;

use bus::messages::{Command, JointState};
use bus::{Bus, PortError};

use crate::process::pairing::{FaultLog, Paired, StreamCounts, TickStreams};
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

/// Joins states and commands into trace rows and loop rows.
pub struct Recorder {
    streams: TickStreams,
    kinematics: ScaraKinematics,
    period_s: f64,
    scratch: Vec<Paired>,
    /// Trace rows, one per tick with both a state and a command.
    pub records: Vec<TickRecord>,
    /// One loop row per joint state seen (answered or not), in order.
    pub loop_rows: Vec<LoopRow>,
    /// Rows not stored because the run outgrew [`MAX_RECORDED_TICKS`].
    pub not_stored: u64,
}

impl Recorder {
    /// Subscribes to the states and commands of `bus`'s system.
    pub fn new(
        bus: &Bus,
        kinematics: ScaraKinematics,
        period_s: f64,
    ) -> Result<Self, bus::BusError> {
        Ok(Self {
            streams: TickStreams::new(bus, bus::services::MAX_BUFFER)?,
            kinematics,
            period_s,
            scratch: Vec::new(),
            records: Vec::new(),
            loop_rows: Vec::new(),
            not_stored: 0,
        })
    }

    /// Sleeps until a command arrives (or `timeout`), then takes in everything queued.
    pub fn wait_and_drain(&mut self, timeout: Duration) -> Result<(), PortError> {
        self.streams.wait(timeout)?;
        self.drain()
    }

    /// Takes in every queued state and command.
    pub fn drain(&mut self) -> Result<(), PortError> {
        let mut paired = std::mem::take(&mut self.scratch);
        self.streams.drain(|_| {}, &mut paired)?;
        self.store(&mut paired);
        self.scratch = paired;
        Ok(())
    }

    /// The run has ended: what is still unpaired is stored as unanswered.
    pub fn close(&mut self) {
        let mut paired = Vec::new();
        self.streams.close(&mut paired);
        self.store(&mut paired);
    }

    /// The newest joint state seen.
    pub fn last_state(&self) -> Option<JointState> {
        self.streams.last_state()
    }

    /// What the streams counted.
    pub fn counts(&self) -> StreamCounts {
        self.streams.counts
    }

    /// The plant side's faults as its joint states showed them.
    pub fn faults(&self) -> FaultLog {
        self.streams.faults
    }

    fn store(&mut self, paired: &mut Vec<Paired>) {
        for p in paired.drain(..) {
            if self.loop_rows.len() >= MAX_RECORDED_TICKS {
                self.not_stored += 1;
                continue;
            }
            let s = &p.state;
            self.loop_rows.push(LoopRow {
                tick: s.tick,
                status: s.status,
                applied_u_v: s.applied_u_v,
                t_deadline_ns: s.t_deadline_ns,
                t_sample_ns: s.t_sample_ns,
                t_woke_ns: p.command.map_or(0, |c| c.t_woke_ns),
                t_sent_ns: p.command.map_or(0, |c| c.t_sent_ns),
                command_flags: p.command.map_or(0, |c| c.flags),
                answered: p.command.is_some(),
            });
            if let Some(c) = &p.command {
                self.records
                    .push(record(s, c, self.period_s, &self.kinematics));
            }
        }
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
