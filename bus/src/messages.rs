//! The messages of the process set. Every one is `#[repr(C)]`, fixed-size, plain old data with
//! explicit padding, sent zero-copy through iceoryx2, with a stable type name (`scara::...`) so
//! a client in another language (C, C++, Python) can subscribe with the same name, size and
//! alignment. The first field of each is [`LAYOUT_VERSION`]: a reader checks it before trusting
//! the rest. Byte layouts, rates and services: `docs/messages.md`.
//!
//! Timestamps are CLOCK_MONOTONIC nanoseconds ([`crate::clock::monotonic_ns`]).

use iceoryx2::prelude::ZeroCopySend;

/// The layout version of every message below; bump it whenever a field changes.
pub const LAYOUT_VERSION: u32 = 1;

/// The plant's sample of the joints, published every tick (the plant is the clock master).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scara::JointState")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[repr(C)]
pub struct JointState {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`plant_status`] bits.
    pub status: u32,
    /// Tick number of the sample, from 0.
    pub tick: u64,
    /// When the sample was taken (the plant's wake-up for this tick).
    pub t_sample_ns: u64,
    /// When the tick was due: `t_sample_ns − t_deadline_ns` is the plant's wake-up jitter.
    pub t_deadline_ns: u64,
    /// Joint angles (rad).
    pub q_rad: [f64; 2],
    /// Joint velocities (rad/s).
    pub qd_rad_s: [f64; 2],
    /// The voltage the plant applies from this tick to the next (V).
    pub applied_u_v: [f64; 2],
}

/// Bits of [`JointState::status`].
pub mod plant_status {
    /// The command for the previous tick did not arrive in time: the last one is held.
    pub const HOLDING: u32 = 1 << 0;
    /// A fault is latched: the output is zero volts.
    pub const FAULT: u32 = 1 << 1;
    /// The last sample of the run: the plant has gone to its safe state.
    pub const FINAL: u32 = 1 << 2;
    /// The hardware bridge's drive is not (yet) enabled: the output is zero volts.
    pub const NOT_ENABLED: u32 = 1 << 3;
    /// The run was stopped (an operator's Ctrl-C or SIGTERM, or the launcher stopping the set):
    /// the last sample, at zero volts. Not a fault: `FAULT` is set beside it only if one is
    /// latched.
    pub const STOPPED: u32 = 1 << 4;
    /// An operator's e-stop is latched (`scara ctl estop`): the output is zero volts until
    /// `scara ctl reset`. Not a fault of the arm: `FAULT` is set beside it only if one is latched.
    pub const ESTOPPED: u32 = 1 << 5;
    /// Why the fault is latched, one bit per cause from bit 8 on (`FAULT_CAUSES`).
    pub const CAUSE_SHIFT: u32 = 8;
    /// The cause bits, in order: their names.
    pub const FAULT_CAUSES: [&str; 8] = [
        "position limit",
        "velocity limit",
        "encoder mismatch",
        "link loss",
        "device fault",
        "enable timeout",
        "command timeout",
        // Bit 15 is no longer set: a stop is `STOPPED`, not a fault (kept for the layout).
        "stopped",
    ];

    /// The names of the causes set in `status`.
    pub fn causes(status: u32) -> impl Iterator<Item = &'static str> {
        FAULT_CAUSES
            .iter()
            .enumerate()
            .filter(move |(i, _)| status & (1 << (CAUSE_SHIFT + *i as u32)) != 0)
            .map(|(_, name)| *name)
    }

    /// The status bit of cause `index` (an index into `FAULT_CAUSES`).
    pub const fn cause(index: u32) -> u32 {
        1 << (CAUSE_SHIFT + index)
    }

    /// Cause bit: a joint outside its position limits (the bridge's safety layer).
    pub const CAUSE_POSITION_LIMIT: u32 = cause(0);
    /// Cause bit: a joint faster than its velocity limit.
    pub const CAUSE_VELOCITY_LIMIT: u32 = cause(1);
    /// Cause bit: an encoder that does not follow its velocity or does not move under voltage.
    pub const CAUSE_ENCODER_MISMATCH: u32 = cause(2);
    /// Cause bit: too many state datagrams missing in a row.
    pub const CAUSE_LINK_LOSS: u32 = cause(3);
    /// Cause bit: the drive reported a fault.
    pub const CAUSE_DEVICE_FAULT: u32 = cause(4);
    /// Cause bit: the drive did not report enabled in time.
    pub const CAUSE_ENABLE_TIMEOUT: u32 = cause(5);
    /// Cause bit: no usable command for more than the hold (the command gate).
    pub const CAUSE_COMMAND_TIMEOUT: u32 = cause(6);
}

bitflags::bitflags! {
    /// The typed view of [`JointState::status`] (the wire keeps the `u32`: bit for bit the
    /// constants of [`plant_status`], which it is built from): read it with
    /// [`JointState::status_flags`], never with a raw mask.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct PlantStatus: u32 {
        /// [`plant_status::HOLDING`].
        const HOLDING = plant_status::HOLDING;
        /// [`plant_status::FAULT`].
        const FAULT = plant_status::FAULT;
        /// [`plant_status::FINAL`].
        const FINAL = plant_status::FINAL;
        /// [`plant_status::NOT_ENABLED`].
        const NOT_ENABLED = plant_status::NOT_ENABLED;
        /// [`plant_status::STOPPED`].
        const STOPPED = plant_status::STOPPED;
        /// [`plant_status::ESTOPPED`].
        const ESTOPPED = plant_status::ESTOPPED;
        /// Every cause bit ([`FaultCauses`] shifted up by [`plant_status::CAUSE_SHIFT`]).
        const CAUSES = 0xFF << plant_status::CAUSE_SHIFT;
    }
}

bitflags::bitflags! {
    /// Why a fault is latched, one bit per cause, in the order of
    /// [`plant_status::FAULT_CAUSES`] (and of `hardware-bridge`'s fault bits: `tests/fault_causes.rs`).
    /// In [`JointState::status`] they sit from bit [`plant_status::CAUSE_SHIFT`] on; in
    /// [`LinkStatus::fault_causes`] unshifted.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct FaultCauses: u32 {
        /// A joint outside its position limits.
        const POSITION_LIMIT = 1 << 0;
        /// A joint faster than its velocity limit.
        const VELOCITY_LIMIT = 1 << 1;
        /// An encoder that does not follow its velocity or does not move under voltage.
        const ENCODER_MISMATCH = 1 << 2;
        /// Too many state datagrams missing in a row.
        const LINK_LOSS = 1 << 3;
        /// The drive reported a fault.
        const DEVICE_FAULT = 1 << 4;
        /// The drive did not report enabled in time.
        const ENABLE_TIMEOUT = 1 << 5;
        /// No usable command for more than the hold (the command gate).
        const COMMAND_TIMEOUT = 1 << 6;
    }
}

impl PlantStatus {
    /// `FAULT` with `causes`.
    pub const fn fault(causes: FaultCauses) -> Self {
        Self::from_bits_retain(plant_status::FAULT | (causes.bits() << plant_status::CAUSE_SHIFT))
    }

    /// The cause bits, unshifted.
    pub const fn causes(self) -> FaultCauses {
        FaultCauses::from_bits_retain(
            (self.bits() & Self::CAUSES.bits()) >> plant_status::CAUSE_SHIFT,
        )
    }

    /// The names of the causes set.
    pub fn cause_names(self) -> impl Iterator<Item = &'static str> {
        plant_status::causes(self.bits())
    }

    /// The fault bits only (`FAULT` and its causes): what a stopped run's last sample keeps.
    pub const fn fault_part(self) -> Self {
        Self::from_bits_retain(self.bits() & (Self::FAULT.bits() | Self::CAUSES.bits()))
    }
}

impl JointState {
    /// [`JointState::status`], typed.
    pub const fn status_flags(&self) -> PlantStatus {
        PlantStatus::from_bits_retain(self.status)
    }
}

/// One tick of the planner's reference, published ahead of time.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scara::Reference")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[repr(C)]
pub struct Reference {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Reserved, 0.
    pub flags: u32,
    /// The tick this reference is for.
    pub tick: u64,
    /// When it was published.
    pub t_sent_ns: u64,
    /// θd (rad).
    pub q_rad: [f64; 2],
    /// θ̇d (rad/s).
    pub qd_rad_s: [f64; 2],
    /// θ̈d (rad/s²).
    pub qdd_rad_s2: [f64; 2],
    /// The planned tip position (m).
    pub xy_m: [f64; 2],
}

/// The controller's answer to one joint-state sample.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scara::Command")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[repr(C)]
pub struct Command {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`command_flags`] bits.
    pub flags: u32,
    /// The tick of the joint state this command answers (the plant applies it at `tick + 1`).
    pub tick: u64,
    /// The sample's stamp, copied from the joint state.
    pub t_sample_ns: u64,
    /// When the controller took the sample off the bus.
    pub t_woke_ns: u64,
    /// Just before the command was sent.
    pub t_sent_ns: u64,
    /// The command (V).
    pub u_v: [f64; 2],
    /// Tracking error e = θ − θd (rad).
    pub e_rad: [f64; 2],
    /// Switching function s = c e + ė (Eq. 3).
    pub s: [f64; 2],
    /// Distance to the switching line D (Eq. 10).
    pub d: [f64; 2],
    /// The reference followed at this tick (planned, or the hold): θd (rad).
    pub q_ref_rad: [f64; 2],
    /// θ̇d (rad/s).
    pub qd_ref_rad_s: [f64; 2],
    /// θ̈d (rad/s²).
    pub qdd_ref_rad_s2: [f64; 2],
    /// The planned tip position (m).
    pub xy_ref_m: [f64; 2],
    /// Law region per axis (`controller::Region` codes).
    pub region: [u8; 2],
    /// The control law that ran: 1 fsmc, 2 smc-two-dead-zones, 3 pd (`controller::Law` codes,
    /// as a `law` request's argument); 0 none (a zero-volt answer to an invalid state).
    pub law: u8,
    /// Padding, 0.
    pub reserved: [u8; 5],
}

/// Bits of [`Command::flags`].
pub mod command_flags {
    /// No reference for this tick: the controller holds the last planned position.
    pub const REFERENCE_HELD: u32 = 1 << 0;
    /// The joint state was not finite: the command is zero volts.
    pub const STATE_INVALID: u32 = 1 << 1;
    /// A law switch's bumpless transfer shaped `u_v`: the old law's last output walking to the
    /// new law's (`law`) own.
    pub const LAW_TRANSFER: u32 = 1 << 2;
}

bitflags::bitflags! {
    /// The typed view of [`Command::flags`] (bit for bit [`command_flags`]).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct CommandFlags: u32 {
        /// [`command_flags::REFERENCE_HELD`].
        const REFERENCE_HELD = command_flags::REFERENCE_HELD;
        /// [`command_flags::STATE_INVALID`].
        const STATE_INVALID = command_flags::STATE_INVALID;
        /// [`command_flags::LAW_TRANSFER`].
        const LAW_TRANSFER = command_flags::LAW_TRANSFER;
    }
}

impl Command {
    /// [`Command::flags`], typed.
    pub const fn command_flags(&self) -> CommandFlags {
        CommandFlags::from_bits_retain(self.flags)
    }
}

/// The hardware bridge's view of its link to the device and of the drive, about 10 Hz and on
/// every change. Published on `scara/<system>/link` (the simulated plant publishes none).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scara::LinkStatus")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[repr(C)]
pub struct LinkStatus {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Drive state: 0 disabled, 1 ready, 2 enabled, 3 fault.
    pub drive_state: u32,
    /// The bus tick of the latest joint state.
    pub tick: u64,
    /// When it was sent.
    pub t_ns: u64,
    /// State datagrams received.
    pub received: u64,
    /// State datagrams lost (gaps in their sequence numbers).
    pub lost: u64,
    /// Duplicates received.
    pub duplicates: u64,
    /// Received out of order (older than one already received).
    pub reordered: u64,
    /// Rejected: CRC, magic or length.
    pub corrupt: u64,
    /// Rejected: another protocol version.
    pub foreign: u64,
    /// Ticks in a row without a state datagram, now.
    pub consecutive_losses: u64,
    /// The longest such run so far.
    pub max_consecutive_losses: u64,
    /// Ticks a command was clamped to the voltage limit.
    pub clamped_ticks: u64,
    /// State datagram in → joint state published, p99 over the last second (ns).
    pub state_to_publish_p99_ns: u64,
    /// State datagram in → command datagram out, p99 over the last second (ns).
    pub state_to_command_p99_ns: u64,
    /// Fault cause bits, as in `plant_status` shifted down by `CAUSE_SHIFT`.
    pub fault_causes: u32,
    /// Padding, 0.
    pub reserved: u32,
}

impl LinkStatus {
    /// The drive state's name: `disabled`, `ready`, `enabled` or `fault` (`?` for an unknown code).
    pub fn drive_state_name(&self) -> &'static str {
        ["disabled", "ready", "enabled", "fault"]
            .get(self.drive_state as usize)
            .copied()
            .unwrap_or("?")
    }
}

/// The link counters of a [`LinkStatus`], for readers that report them (the launcher's summary,
/// the monitor's JSON lines). Not a message: never sent, so neither `#[repr(C)]` nor versioned.
/// Serialised flat (`#[serde(flatten)]` in the holder) under the field names of [`LinkStatus`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct LinkCounters {
    /// [`LinkStatus::received`].
    pub received: u64,
    /// [`LinkStatus::lost`].
    pub lost: u64,
    /// [`LinkStatus::duplicates`].
    pub duplicates: u64,
    /// [`LinkStatus::reordered`].
    pub reordered: u64,
    /// [`LinkStatus::corrupt`].
    pub corrupt: u64,
    /// [`LinkStatus::foreign`].
    pub foreign: u64,
    /// [`LinkStatus::max_consecutive_losses`].
    pub max_consecutive_losses: u64,
    /// [`LinkStatus::clamped_ticks`].
    pub clamped_ticks: u64,
}

impl From<&LinkStatus> for LinkCounters {
    fn from(l: &LinkStatus) -> Self {
        Self {
            received: l.received,
            lost: l.lost,
            duplicates: l.duplicates,
            reordered: l.reordered,
            corrupt: l.corrupt,
            foreign: l.foreign,
            max_consecutive_losses: l.max_consecutive_losses,
            clamped_ticks: l.clamped_ticks,
        }
    }
}

/// An operator's request to the set (`scara reset`): published on `scara/<system>/control`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scara::Control")]
#[repr(C)]
pub struct Control {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`control_request`] code.
    pub request: u32,
    /// Request number, so a repeated request is seen once.
    pub seq: u64,
    /// When it was sent.
    pub t_ns: u64,
}

/// Codes of [`Control::request`].
pub mod control_request {
    /// Clear the plant's (or the bridge's) latched fault and, for the bridge, enable again.
    pub const RESET_FAULT: u32 = 1;
}

/// Which process a health message comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum Role {
    /// trajectory-planner
    Planner = 1,
    /// controller
    Controller = 2,
    /// plant-sim
    Plant = 3,
    /// monitor
    Monitor = 4,
    /// hardware bridge
    Bridge = 5,
}

impl Role {
    /// Every role, in code order.
    pub const ALL: [Role; 5] = [
        Self::Planner,
        Self::Controller,
        Self::Plant,
        Self::Monitor,
        Self::Bridge,
    ];

    /// From the wire value.
    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|r| *r as u32 == code)
    }

    /// This role's place in [`Role::ALL`]: the index of per-role tables, so that none is indexed
    /// by the wire code.
    pub fn index(self) -> usize {
        self as usize - 1
    }

    /// The process's name (its `scara` subcommand).
    pub fn name(self) -> &'static str {
        match self {
            Self::Planner => "planner",
            Self::Controller => "controller",
            Self::Plant => "plant",
            Self::Monitor => "monitor",
            Self::Bridge => "bridge",
        }
    }
}

/// A process's lifecycle state, as published in its health.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u32)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum LifeState {
    /// Setting up.
    Starting = 0,
    /// Services open, subscribers in place, waiting for the loop to start.
    Ready = 1,
    /// Planner: the first references are out, the plant may start.
    Primed = 2,
    /// In the loop.
    Running = 3,
    /// The run is over; the process is going (the plant is safe).
    Finished = 4,
    /// A fault is latched.
    Faulted = 5,
}

impl LifeState {
    /// From the wire value.
    pub fn from_code(code: u32) -> Option<Self> {
        [
            Self::Starting,
            Self::Ready,
            Self::Primed,
            Self::Running,
            Self::Finished,
            Self::Faulted,
        ]
        .into_iter()
        .find(|s| *s as u32 == code)
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Starting => "starting",
            Self::Ready => "ready",
            Self::Primed => "primed",
            Self::Running => "running",
            Self::Finished => "finished",
            Self::Faulted => "faulted",
        }
    }
}

/// Number of role-specific counters in a health message.
pub const HEALTH_COUNTERS: usize = 12;

/// A process's heartbeat: who it is, what it got from the kernel, what it counted. Published at
/// about 10 Hz from inside the loop, and on every change of state.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scara::Health")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[repr(C)]
pub struct Health {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`Role`] code.
    pub role: u32,
    /// OS process id.
    pub pid: u32,
    /// [`LifeState`] code.
    pub state: u32,
    /// Heartbeat number, from 0.
    pub seq: u64,
    /// When it was sent.
    pub t_ns: u64,
    /// The last tick the process handled.
    pub tick: u64,
    /// Ticks in the run (planner: the schedule's length; 0 if unknown or endless).
    pub run_ticks: u64,
    /// Core the loop thread is pinned to (−1: not pinned to one core).
    pub core: i32,
    /// Scheduling policy held (`SCHED_OTHER` 0, `SCHED_FIFO` 1).
    pub policy: i32,
    /// Real-time priority held.
    pub priority: i32,
    /// 1 if memory is locked.
    pub memory_locked: u32,
    /// Heap allocations made by the loop thread since it reached steady state.
    pub loop_allocations: u64,
    /// Small blocks the loop thread had served by its pre-allocated pool since steady state (see
    /// `bus::alloc_counter`): not heap allocations, counted to be seen.
    pub loop_pooled_blocks: u64,
    /// CPU time used by the process so far (ns).
    pub cpu_time_ns: u64,
    /// Role-specific counters: [`plant_counters`], [`controller_counters`], [`planner_counters`].
    pub counters: [u64; HEALTH_COUNTERS],
}

/// Indices into [`Health::counters`] for the plant (and bridge).
pub mod plant_counters {
    /// Ticks whose command was not at the plant by the tick.
    pub const DEADLINE_MISSES: usize = 0;
    /// Commands applied on time.
    pub const ON_TIME: usize = 1;
    /// Commands rejected: not finite.
    pub const REJECTED_NOT_FINITE: usize = 2;
    /// Commands rejected: beyond the limit.
    pub const REJECTED_OUT_OF_RANGE: usize = 3;
    /// Commands rejected: impossible tick.
    pub const REJECTED_BAD_TICK: usize = 4;
    /// Ticks the last command was held.
    pub const HELD: usize = 5;
    /// Ticks at zero volts under a latched fault.
    pub const FAULTED: usize = 6;
    /// Ticks that woke a full period or more late.
    pub const TICK_OVERRUNS: usize = 7;
    /// Commands rejected: late (stamped for a tick already past).
    pub const REJECTED_LATE: usize = 8;
    /// Ticks at which the per-tick drain of commands was cut off at its bound (a flood).
    pub const FLOODED_TICKS: usize = 9;
}

/// Indices into [`Health::counters`] for the controller.
pub mod controller_counters {
    /// Joint states received.
    pub const STATES: usize = 0;
    /// Joint states never seen (gaps in the tick sequence) or out of order.
    pub const STATES_MISSED: usize = 1;
    /// Ticks controlled on a held reference.
    pub const REFERENCE_HELD: usize = 2;
    /// References received.
    pub const REFERENCES: usize = 3;
    /// Joint states that were not finite.
    pub const INVALID_STATES: usize = 4;
    /// Commands sent.
    pub const COMMANDS: usize = 5;
    /// References rejected: a value not finite (NaN, ±∞).
    pub const REFERENCES_NOT_FINITE: usize = 6;
    /// References rejected: another layout version (its tick unreadable too), or a tick outside
    /// the controller's window — in the past, or so far ahead it would take a due one's place.
    pub const REFERENCES_BAD_TICK: usize = 7;
    /// Law switches taken (`scara ctl law`).
    pub const LAW_SWITCHES: usize = 8;
}

/// Indices into [`Health::counters`] for the planner.
pub mod planner_counters {
    /// References published.
    pub const REFERENCES: usize = 0;
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{align_of, size_of};

    // The wire layout of LAYOUT_VERSION 1, pinned in numbers: a change of a size or an offset
    // fails here even when `docs/messages.md` is edited with it (then bump `LAYOUT_VERSION` and
    // these numbers). The page itself is checked against the types by
    // `bus/tests/docs_messages_md.rs`.
    #[test]
    fn sizes_and_alignments_are_pinned_for_layout_version_1() {
        assert_eq!(LAYOUT_VERSION, 1);
        assert_eq!((size_of::<JointState>(), align_of::<JointState>()), (80, 8));
        assert_eq!((size_of::<Reference>(), align_of::<Reference>()), (88, 8));
        assert_eq!((size_of::<Command>(), align_of::<Command>()), (176, 8));
        assert_eq!((size_of::<Health>(), align_of::<Health>()), (184, 8));
        assert_eq!((size_of::<Control>(), align_of::<Control>()), (24, 8));
        assert_eq!(
            (size_of::<LinkStatus>(), align_of::<LinkStatus>()),
            (120, 8)
        );
    }

    #[test]
    fn offsets_are_pinned_for_layout_version_1() {
        use std::mem::offset_of;
        assert_eq!(offset_of!(JointState, tick), 8);
        assert_eq!(offset_of!(JointState, t_deadline_ns), 24);
        assert_eq!(offset_of!(JointState, q_rad), 32);
        assert_eq!(offset_of!(JointState, applied_u_v), 64);
        assert_eq!(offset_of!(Reference, q_rad), 24);
        assert_eq!(offset_of!(Reference, xy_m), 72);
        assert_eq!(offset_of!(Command, t_sent_ns), 32);
        assert_eq!(offset_of!(Command, u_v), 40);
        assert_eq!(offset_of!(Command, xy_ref_m), 152);
        assert_eq!(offset_of!(Command, region), 168);
        assert_eq!(offset_of!(Health, core), 48);
        assert_eq!(offset_of!(Health, loop_allocations), 64);
        assert_eq!(offset_of!(Health, loop_pooled_blocks), 72);
        assert_eq!(offset_of!(Health, counters), 88);
    }

    #[test]
    fn named_cause_bits_read_back_as_their_names() {
        use plant_status::*;
        for (bit, name) in [
            (CAUSE_POSITION_LIMIT, "position limit"),
            (CAUSE_VELOCITY_LIMIT, "velocity limit"),
            (CAUSE_ENCODER_MISMATCH, "encoder mismatch"),
            (CAUSE_LINK_LOSS, "link loss"),
            (CAUSE_DEVICE_FAULT, "device fault"),
            (CAUSE_ENABLE_TIMEOUT, "enable timeout"),
            (CAUSE_COMMAND_TIMEOUT, "command timeout"),
        ] {
            assert_eq!(causes(bit).collect::<Vec<_>>(), [name]);
        }
    }

    #[test]
    fn the_typed_status_is_the_wire_bits_and_its_causes_their_names() {
        use plant_status::*;
        assert_eq!(PlantStatus::HOLDING.bits(), HOLDING);
        assert_eq!(PlantStatus::STOPPED.bits(), STOPPED);
        assert_eq!(
            CommandFlags::STATE_INVALID.bits(),
            command_flags::STATE_INVALID
        );
        for (i, name) in FAULT_CAUSES.iter().enumerate().take(7) {
            let c = FaultCauses::from_bits_retain(1 << i);
            let s = PlantStatus::fault(c);
            assert_eq!(s.bits(), FAULT | cause(i as u32), "{name}");
            assert_eq!(s.causes(), c);
            assert_eq!(causes(s.bits()).collect::<Vec<_>>(), [*name]);
        }
        assert_eq!(FaultCauses::all().bits().count_ones(), 7);
        assert_eq!(PlantStatus::CAUSES.bits(), 0xFF00);
        let stopped =
            PlantStatus::FINAL | PlantStatus::HOLDING | PlantStatus::fault(FaultCauses::LINK_LOSS);
        assert_eq!(
            stopped.fault_part(),
            PlantStatus::fault(FaultCauses::LINK_LOSS)
        );
    }

    #[test]
    fn codes_round_trip() {
        for r in [
            Role::Planner,
            Role::Controller,
            Role::Plant,
            Role::Monitor,
            Role::Bridge,
        ] {
            assert_eq!(Role::from_code(r as u32), Some(r));
            assert_eq!(Role::ALL[r.index()], r);
        }
        assert_eq!(Role::from_code(0), None);
        for s in 0..6 {
            assert_eq!(LifeState::from_code(s).map(|x| x as u32), Some(s));
        }
        assert_eq!(LifeState::from_code(6), None);
    }
}
