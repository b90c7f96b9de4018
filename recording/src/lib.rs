//! Recordings: every channel of a running process set in one MCAP file, the format Foxglove and
//! PlotJuggler open, and the way back from such a file to the per-tick trace `scara report` plots.
//!
//! A recording holds six channels, one per bus service, with message encoding `json` and a
//! `jsonschema` schema each (every field, its type, and its documentation with units, taken from
//! the doc comments of `bus/src/messages.rs`):
//!
//! | topic | schema | log/publish time | sequence |
//! |---|---|---|---|
//! | `/scara/joint_state` | `scara.JointState` | `t_sample_ns` | `tick` |
//! | `/scara/reference` | `scara.Reference` | `t_sent_ns` | `tick` |
//! | `/scara/command` | `scara.Command` | `t_sent_ns` | `tick` |
//! | `/scara/health` | `scara.Health` | `t_ns` | `seq` |
//! | `/scara/link` | `scara.LinkStatus` | `t_ns` | `tick` |
//! | `/scara/operator` | `scara.OperatorLogEntry` | `t_answered_ns` (a request alone: `t_sent_ns`) | `seq` |
//!
//! The link channel carries the hardware bridge's link status (10 Hz); with the simulated arm
//! it is empty. The operator channel carries every answer of the operator service with its
//! request (from `scara/<system>/operator_log`), in the order the recorder took them, and every
//! request nobody answered within 2 s of the recorder's watcher seeing it (alone: `verdict` 0).
//! [`read_operator_log`] reads them back.
//!
//! Times are the messages' own CLOCK_MONOTONIC stamps (ns); sequences are the low 32 bits of the
//! tick (of the request's number on the operator channel). Floats are written in their shortest exact form, so they read back bit for bit; JSON has no
//! literal for a non-finite number, so NaN and ±∞ are written as the strings `"NaN"`,
//! `"Infinity"` and `"-Infinity"`. Chunks are zstd-compressed.
//!
//! Three metadata records describe the run: [`RUN_METADATA`] (the [`RunInfo`], one entry per field,
//! each value the field's JSON), [`CONFIG_METADATA`] (the effective configuration as TOML), and,
//! written last, [`RECORDING_METADATA`] (messages written and known missed, per channel).
//!
//! [`read_recording`] rebuilds the trace from the joint states and commands, joined by tick, with
//! [`record`], the row the launcher's trace is built with: a recording of a run gives the
//! trace the run gave, bit for bit.
//!
//! This module does file I/O; it is meant for a non-real-time process (the monitor) and for the
//! `scara` command, never for a loop thread.
//!
//! The crate also holds the per-tick trace (`trace.csv`, [`trace_csv`]) and the run directory
//! ([`run_dir`]) that `scara simulate --out` and `scara launch --out` write.
//!
//! Dependency rule (enforced by `scripts/check-deps.sh`): it reads the bus's message types, never
//! the bus's ports — no `iceoryx2` port, runtime, report or terminal UI among its direct
//! dependencies; it is data in, files out.

#![warn(clippy::too_many_lines)]

pub mod run_dir;
mod tick;
pub use tick::record;
mod codec;
mod reader;
mod schema;
pub mod trace_csv;
mod writer;

use std::path::PathBuf;

pub use reader::{is_recording, read_operator_log, read_recording, read_stats};
pub use writer::{McapRecorder, check_target};

#[cfg(doc)]
use crate::run_dir::RunInfo;

/// Name of the metadata record that holds the [`RunInfo`]: one entry per field, each value the
/// field's JSON text (a string field's value is a JSON string, quotes included).
pub const RUN_METADATA: &str = "scara.run";
/// Name of the metadata record that holds the effective configuration.
pub const CONFIG_METADATA: &str = "scara.config";
/// The key of the effective configuration (TOML text) in [`CONFIG_METADATA`].
pub const CONFIG_KEY: &str = "config.toml";
/// Name of the last metadata record: for each channel, `<channel>.messages` and
/// `<channel>.missed` (decimal), `<channel>` being [`Channel::name`].
pub const RECORDING_METADATA: &str = "scara.recording";
/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of every channel.
pub const SCHEMA_ENCODING: &str = "jsonschema";

/// One channel of a recording: one bus service.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    /// The plant's samples (`scara::JointState`).
    JointState = 0,
    /// The planner's references (`scara::Reference`).
    Reference = 1,
    /// The controller's commands (`scara::Command`).
    Command = 2,
    /// Every process's heartbeats (`scara::Health`).
    Health = 3,
    /// The hardware bridge's link status (`scara::LinkStatus`).
    Link = 4,
    /// The operator's requests and their answers (`scara::OperatorLogEntry`).
    Operator = 5,
}

impl Channel {
    /// Every channel, in this order.
    pub const ALL: [Channel; 6] = [
        Channel::JointState,
        Channel::Reference,
        Channel::Command,
        Channel::Health,
        Channel::Link,
        Channel::Operator,
    ];

    /// The MCAP topic.
    pub fn topic(self) -> &'static str {
        match self {
            Channel::JointState => "/scara/joint_state",
            Channel::Reference => "/scara/reference",
            Channel::Command => "/scara/command",
            Channel::Health => "/scara/health",
            Channel::Link => "/scara/link",
            Channel::Operator => "/scara/operator",
        }
    }

    /// The short name (`joint_state`, ...), as in the bus service and the metadata keys.
    pub fn name(self) -> &'static str {
        match self {
            Channel::JointState => "joint_state",
            Channel::Reference => "reference",
            Channel::Command => "command",
            Channel::Health => "health",
            Channel::Link => "link",
            Channel::Operator => "operator",
        }
    }

    /// The channel of an MCAP topic.
    pub fn from_topic(topic: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.topic() == topic)
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// What was written on one channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChannelStats {
    /// Messages written.
    pub messages: u64,
    /// Messages the recorder was told it missed ([`McapRecorder::note_missed`]).
    pub missed: u64,
}

/// What a recording holds, per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RecordingStats {
    /// Per channel, indexed as [`Channel::ALL`]; see [`RecordingStats::of`].
    pub channels: [ChannelStats; 6],
}

impl RecordingStats {
    /// The counts of `channel`.
    pub fn of(&self, channel: Channel) -> ChannelStats {
        self.channels[channel.index()]
    }
}

/// Why a recording cannot be written or read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// File-system failure.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The MCAP library failed to write or to read the file.
    #[error("{path}: {doing}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What was being done.
        doing: String,
        /// Why.
        source: mcap::McapError,
    },
    /// The file does not start with the MCAP magic.
    #[error("{path}: not an MCAP recording (it does not start with the MCAP magic bytes)")]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// The file starts like an MCAP file but does not end like one.
    #[error(
        "{path}: truncated MCAP recording ({bytes} bytes, no MCAP footer at the end): the recording was cut off or never finished"
    )]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Its size.
        bytes: u64,
    },
    /// The file is valid MCAP but not a valid recording (a channel, a message or a metadata
    /// record is missing or malformed).
    #[error("{path}: {problem}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
}
