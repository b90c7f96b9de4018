//! The per-tick streams as a reader outside the loop sees them: every joint state and every
//! command, paired by tick. Used by the launcher's recorder and by the monitor. It subscribes with
//! large buffers and never back-pressures the loop: what it fails to drain in time is overwritten
//! in its buffer, and shows — and is counted — as a gap in the ticks.

use std::collections::VecDeque;
use std::time::Duration;

use bus::messages::{Command, JointState, LAYOUT_VERSION, PlantStatus};
use bus::{Bus, PortError, Subscriber};
use serde::Serialize;

/// A state waiting this many newer states for its command is unanswered (the controller answers
/// within a tick or two).
const UNANSWERED_AFTER: usize = 64;

/// A joint state and, if one came, the command that answered it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paired {
    /// The plant's sample.
    pub state: JointState,
    /// The controller's answer.
    pub command: Option<Command>,
}

/// A message as it was drained, before pairing (for a recording).
#[derive(Debug, Clone, Copy)]
pub enum Drained<'a> {
    /// A joint state.
    State(&'a JointState),
    /// A command.
    Command(&'a Command),
}

/// What the reader counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct StreamCounts {
    /// Joint states seen.
    pub states_seen: u64,
    /// Commands seen.
    pub commands_seen: u64,
    /// Ticks missing from the state stream (lost to this reader's buffer).
    pub states_lost: u64,
    /// States with no command.
    pub unanswered_states: u64,
    /// Commands whose state this reader never saw.
    pub orphan_commands: u64,
    /// Commands older than one already seen.
    pub out_of_order_commands: u64,
    /// Commands stamped for a tick no joint state has had yet (ahead of the plant: garbage);
    /// dropped so that they cannot displace the real answers.
    pub impossible_tick_commands: u64,
    /// Messages with another layout version.
    pub foreign_layout: u64,
}

/// States and commands of one system, paired by tick.
pub struct TickStreams {
    states: Subscriber<JointState>,
    commands: Subscriber<Command>,
    pending_states: VecDeque<JointState>,
    pending_commands: VecDeque<Command>,
    last_state: Option<JointState>,
    last_command_tick: Option<u64>,
    /// What was counted.
    pub counts: StreamCounts,
    /// The plant's faults as the joint states showed them.
    pub faults: FaultLog,
}

/// The plant side's latched faults, from the `FAULT` bit of the joint states: how often one was
/// latched, why, and whether one still was at the newest state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FaultLog {
    /// Faults latched (the `FAULT` bit rising).
    pub latched: u64,
    /// Faults cleared by an operator's reset (the bit falling).
    pub cleared: u64,
    /// The tick of the first state with a fault.
    pub first_tick: Option<u64>,
    /// Every cause seen (`plant_status` cause bits).
    pub cause_bits: u32,
    /// Whether the newest state has the `FAULT` bit.
    pub active: bool,
}

impl FaultLog {
    /// Takes in a joint state's status bits.
    pub fn observe(&mut self, tick: u64, status: u32) {
        let typed = PlantStatus::from_bits_retain(status);
        let fault = typed.contains(PlantStatus::FAULT);
        if fault && !self.active {
            self.latched += 1;
            self.first_tick.get_or_insert(tick);
        }
        if !fault && self.active {
            self.cleared += 1;
        }
        if fault {
            self.cause_bits |= (typed & PlantStatus::CAUSES).bits();
        }
        self.active = fault;
    }

    /// The names of every cause seen.
    pub fn causes(&self) -> Vec<&'static str> {
        PlantStatus::from_bits_retain(self.cause_bits)
            .cause_names()
            .collect()
    }
}

impl TickStreams {
    /// Subscribes to `bus`'s states and commands, each with a buffer of `buffer` samples.
    pub fn new(bus: &Bus, buffer: usize) -> Result<Self, bus::BusError> {
        Ok(Self {
            states: bus.subscriber::<JointState>(buffer)?,
            commands: bus.subscriber::<Command>(buffer)?,
            pending_states: VecDeque::new(),
            pending_commands: VecDeque::new(),
            last_state: None,
            last_command_tick: None,
            counts: StreamCounts::default(),
            faults: FaultLog::default(),
        })
    }

    /// Sleeps until a command arrives or `timeout` passes.
    pub fn wait(&self, timeout: Duration) -> Result<(), PortError> {
        self.commands.wait(timeout).map(|_| ())
    }

    /// The newest joint state seen.
    pub fn last_state(&self) -> Option<JointState> {
        self.last_state
    }

    /// Takes in every queued state, then every queued command (a command always follows its
    /// state), shows each to `raw`, and appends the ticks now paired (in tick order) to `out`.
    pub fn drain(
        &mut self,
        mut raw: impl FnMut(Drained<'_>),
        out: &mut Vec<Paired>,
    ) -> Result<(), PortError> {
        self.drain_states(&mut raw, out)?;
        while let Some(c) = self.commands.receive()? {
            if c.layout_version != LAYOUT_VERSION {
                self.counts.foreign_layout += 1;
                continue;
            }
            raw(Drained::Command(&c));
            self.counts.commands_seen += 1;
            if self.last_state.is_none_or(|s| c.tick > s.tick) {
                // Its state, published before it, may have come since the states were drained.
                self.drain_states(&mut raw, out)?;
            }
            match self.last_state {
                // Nothing to pair it with (a reader that attached mid-run).
                None => {
                    self.counts.orphan_commands += 1;
                    continue;
                }
                // No state of this tick exists yet: no controller sent this.
                Some(s) if c.tick > s.tick => {
                    self.counts.impossible_tick_commands += 1;
                    continue;
                }
                Some(_) => {}
            }
            if self.last_command_tick.is_some_and(|t| c.tick <= t) {
                self.counts.out_of_order_commands += 1;
                continue;
            }
            self.last_command_tick = Some(c.tick);
            self.pending_commands.push_back(c);
        }
        self.pair(out);
        Ok(())
    }

    fn drain_states(
        &mut self,
        raw: &mut impl FnMut(Drained<'_>),
        out: &mut Vec<Paired>,
    ) -> Result<(), PortError> {
        while let Some(s) = self.states.receive()? {
            if s.layout_version != LAYOUT_VERSION {
                self.counts.foreign_layout += 1;
                continue;
            }
            raw(Drained::State(&s));
            if let Some(last) = self.last_state {
                if s.tick > last.tick.saturating_add(1) {
                    self.counts.states_lost += s.tick - last.tick - 1;
                } else if s.tick <= last.tick && s.t_sample_ns > last.t_sample_ns {
                    self.next_run(out);
                }
            }
            self.counts.states_seen += 1;
            self.faults.observe(s.tick, s.status);
            self.last_state = Some(s);
            self.pending_states.push_back(s);
        }
        Ok(())
    }

    /// The tick went back while the clock went on: the plant has started a new run under the same
    /// system name (a reader that outlives one launch, `scara monitor --follow`). What the last run
    /// left unpaired is closed as at its end, and the new run's commands are paired afresh (not
    /// taken for out-of-order ones of the last run).
    fn next_run(&mut self, out: &mut Vec<Paired>) {
        self.close(out);
        self.last_command_tick = None;
    }

    /// Pairs the queued states and commands by tick, both queues being in tick order.
    fn pair(&mut self, out: &mut Vec<Paired>) {
        loop {
            match (self.pending_states.front(), self.pending_commands.front()) {
                (Some(&s), Some(&c)) if s.tick == c.tick => {
                    self.pending_states.pop_front();
                    self.pending_commands.pop_front();
                    out.push(Paired {
                        state: s,
                        command: Some(c),
                    });
                }
                (Some(&s), Some(&c)) if s.tick < c.tick => {
                    self.pending_states.pop_front();
                    self.counts.unanswered_states += 1;
                    out.push(Paired {
                        state: s,
                        command: None,
                    });
                }
                (Some(_), Some(_)) => {
                    self.pending_commands.pop_front();
                    self.counts.orphan_commands += 1;
                }
                (Some(&s), None) if self.pending_states.len() > UNANSWERED_AFTER => {
                    self.pending_states.pop_front();
                    self.counts.unanswered_states += 1;
                    out.push(Paired {
                        state: s,
                        command: None,
                    });
                }
                _ => break,
            }
        }
    }

    /// The run has ended: states still without a command are unanswered, commands without a
    /// state are orphans.
    pub fn close(&mut self, out: &mut Vec<Paired>) {
        while let Some(s) = self.pending_states.pop_front() {
            self.counts.unanswered_states += 1;
            out.push(Paired {
                state: s,
                command: None,
            });
        }
        self.counts.orphan_commands += self.pending_commands.len() as u64;
        self.pending_commands.clear();
    }
}
