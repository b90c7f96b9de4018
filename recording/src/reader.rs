//! Reading a recording back: the run it recorded, as `scara report` reads a run directory.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::Read;
use std::path::Path;

use bus::messages::{Command, JointState, LAYOUT_VERSION};
use bus::operator::OperatorLogEntry;
use mcap::read::{ChunkFlattener, Options};
use mcap::records::Record;
use monitor::{TickRecord, Trace};
use trajectory_planner::{ArmConfig, ScaraKinematics};

use super::codec::{self, JsonMessage};
use super::{
    CONFIG_KEY, CONFIG_METADATA, Channel, ChannelStats, MESSAGE_ENCODING, RECORDING_METADATA,
    RUN_METADATA, RecordingError, RecordingStats,
};
use crate::run_dir::{RunInfo, RunOnDisk};
use crate::tick::record;

/// Whether `path` is an MCAP file: a file that starts with the MCAP magic bytes, whatever its
/// name.
pub fn is_recording(path: &Path) -> bool {
    let Ok(mut file) = File::open(path) else {
        return false;
    };
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return false;
    }
    let mut magic = [0u8; 8];
    file.read_exact(&mut magic).is_ok() && magic[..] == *mcap::MAGIC
}

/// Reads a recording: the trace rebuilt from its joint states and commands joined by tick (with
/// [`record`], as the launcher builds its trace), the [`RunInfo`] from its [`RUN_METADATA`]
/// record, the kinematics for the tip position from the configuration in [`CONFIG_METADATA`].
/// A tick with a joint state but no command (or the other way round) has no row, as in the
/// launcher's trace.
pub fn read_recording(path: &Path) -> Result<RunOnDisk, RecordingError> {
    let contents = Contents::read(path)?;
    let format = |problem: String| RecordingError::Format {
        path: path.to_owned(),
        problem,
    };
    let info = run_info(contents.metadata(RUN_METADATA).map_err(&format)?).map_err(&format)?;
    let config = contents
        .metadata(CONFIG_METADATA)
        .map_err(&format)?
        .get(CONFIG_KEY)
        .ok_or_else(|| format(format!("metadata {CONFIG_METADATA} has no {CONFIG_KEY}")))?;
    let kinematics = kinematics(config).map_err(&format)?;
    let records = join(
        contents.states,
        contents.commands,
        info.period_s,
        &kinematics,
    );
    Ok(RunOnDisk {
        dir: path.to_owned(),
        trace: Trace {
            period_s: info.period_s,
            move_end_tick: info.move_end_tick,
            records,
        },
        info,
    })
}

/// The operator channel of a recording (`/scara/operator`): every request the recorder saw
/// (`verdict` 0) and every answer with its request, in the order they were recorded. A recording
/// made before the channel existed has none: an empty list.
pub fn read_operator_log(path: &Path) -> Result<Vec<OperatorLogEntry>, RecordingError> {
    Ok(Contents::read(path)?.operator)
}

/// The counts of the recording's [`RECORDING_METADATA`] record (found through the summary's
/// index, without reading the messages); `None` if it has none.
pub fn read_stats(path: &Path) -> Result<Option<RecordingStats>, RecordingError> {
    let bytes = file_bytes(path)?;
    let mcap_error = |source| RecordingError::Mcap {
        path: path.to_owned(),
        doing: "reading the summary".to_owned(),
        source,
    };
    let Some(summary) = mcap::Summary::read(&bytes).map_err(mcap_error)? else {
        return Ok(None);
    };
    let Some(index) = summary
        .metadata_indexes
        .iter()
        .rev()
        .find(|i| i.name == RECORDING_METADATA)
    else {
        return Ok(None);
    };
    let m = mcap::read::metadata(&bytes, index)
        .map_err(mcap_error)?
        .metadata;
    let count = |key: String| -> Result<u64, RecordingError> {
        let text = m.get(&key).map_or("0", String::as_str);
        text.parse().map_err(|_| RecordingError::Format {
            path: path.to_owned(),
            problem: format!("metadata {RECORDING_METADATA}: {key} = {text:?} is not a count"),
        })
    };
    let mut stats = RecordingStats::default();
    for channel in Channel::ALL {
        stats.channels[channel as usize] = ChannelStats {
            messages: count(format!("{}.messages", channel.name()))?,
            missed: count(format!("{}.missed", channel.name()))?,
        };
    }
    Ok(Some(stats))
}

/// The whole file, once it is known to start and end with the MCAP magic.
fn file_bytes(path: &Path) -> Result<Vec<u8>, RecordingError> {
    let bytes = std::fs::read(path).map_err(|source| RecordingError::Io {
        path: path.to_owned(),
        source,
    })?;
    let magic = mcap::MAGIC;
    if !bytes.starts_with(magic) {
        return Err(RecordingError::NotMcap {
            path: path.to_owned(),
        });
    }
    if bytes.len() < 2 * magic.len() || !bytes.ends_with(magic) {
        return Err(RecordingError::Truncated {
            path: path.to_owned(),
            bytes: bytes.len() as u64,
        });
    }
    Ok(bytes)
}

/// What the trace is built from.
struct Contents {
    states: Vec<JointState>,
    commands: Vec<Command>,
    operator: Vec<OperatorLogEntry>,
    metadata: HashMap<String, BTreeMap<String, String>>,
}

impl Contents {
    /// Reads every record of the file, checking chunk CRCs, and decodes the joint states,
    /// commands and operator entries.
    fn read(path: &Path) -> Result<Self, RecordingError> {
        let bytes = file_bytes(path)?;
        let format = |problem: String| RecordingError::Format {
            path: path.to_owned(),
            problem,
        };
        let mcap_error = |source| RecordingError::Mcap {
            path: path.to_owned(),
            doing: "reading the records".to_owned(),
            source,
        };
        let mut channels: HashMap<u16, Channel> = HashMap::new();
        let mut contents = Contents {
            states: Vec::new(),
            commands: Vec::new(),
            operator: Vec::new(),
            metadata: HashMap::new(),
        };
        let records = ChunkFlattener::new_with_options(&bytes, Options::ValidateChunkCrcs.into())
            .map_err(mcap_error)?;
        for record in records {
            match record.map_err(mcap_error)? {
                Record::Channel(c) => {
                    // Other topics a recording may hold are not part of the trace.
                    let Some(channel) = Channel::from_topic(&c.topic) else {
                        continue;
                    };
                    if c.message_encoding != MESSAGE_ENCODING {
                        return Err(format(format!(
                            "channel {}: message encoding {:?}, expected {MESSAGE_ENCODING:?}",
                            c.topic, c.message_encoding
                        )));
                    }
                    channels.insert(c.id, channel);
                }
                Record::Message { header, data } => match channels.get(&header.channel_id) {
                    Some(Channel::JointState) => contents
                        .states
                        .push(message::<JointState>(&data, header.sequence).map_err(&format)?),
                    Some(Channel::Command) => contents
                        .commands
                        .push(message::<Command>(&data, header.sequence).map_err(&format)?),
                    Some(Channel::Operator) => contents.operator.push(
                        message::<OperatorLogEntry>(&data, header.sequence).map_err(&format)?,
                    ),
                    _ => {}
                },
                Record::Metadata(m) => {
                    contents.metadata.insert(m.name, m.metadata);
                }
                _ => {}
            }
        }
        for needed in [Channel::JointState, Channel::Command] {
            if !channels.values().any(|c| *c == needed) {
                return Err(format(format!("no channel {}", needed.topic())));
            }
        }
        Ok(contents)
    }

    fn metadata(&self, name: &str) -> Result<&BTreeMap<String, String>, String> {
        self.metadata
            .get(name)
            .ok_or_else(|| format!("no metadata record {name}"))
    }
}

/// One message, checked for the layout version this reader knows.
fn message<M: JsonMessage + LayoutVersion>(data: &[u8], sequence: u32) -> Result<M, String> {
    let m = codec::decode::<M>(data)
        .map_err(|e| format!("{} message {sequence}: {e}", M::SCHEMA_NAME))?;
    if m.layout_version() != LAYOUT_VERSION {
        return Err(format!(
            "{} message {sequence}: layout version {}, this reader knows {LAYOUT_VERSION}",
            M::SCHEMA_NAME,
            m.layout_version()
        ));
    }
    Ok(m)
}

trait LayoutVersion {
    fn layout_version(&self) -> u32;
}

impl LayoutVersion for JointState {
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
}

impl LayoutVersion for Command {
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
}

impl LayoutVersion for OperatorLogEntry {
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
}

/// The RunInfo of the [`RUN_METADATA`] entries (each value a field's JSON).
fn run_info(entries: &BTreeMap<String, String>) -> Result<RunInfo, String> {
    let mut fields = serde_json::Map::new();
    for (key, text) in entries {
        let value = serde_json::from_str(text)
            .map_err(|e| format!("metadata {RUN_METADATA}: {key} = {text:?} is not JSON: {e}"))?;
        fields.insert(key.clone(), value);
    }
    serde_json::from_value(serde_json::Value::Object(fields))
        .map_err(|e| format!("metadata {RUN_METADATA}: {e}"))
}

/// The arm's kinematics from the `[arm]` section of the effective configuration.
fn kinematics(config_toml: &str) -> Result<ScaraKinematics, String> {
    let context = format!("metadata {CONFIG_METADATA}");
    let table: toml::Table =
        toml::from_str(config_toml).map_err(|e| format!("{context}: not TOML: {e}"))?;
    let arm = table
        .get("arm")
        .ok_or_else(|| format!("{context}: no [arm] section"))?;
    let arm: ArmConfig = arm
        .clone()
        .try_into()
        .map_err(|e| format!("{context}: [arm]: {e}"))?;
    ScaraKinematics::new(&arm).map_err(|e| format!("{context}: {}", e.within("arm")))
}

/// Joint states and commands paired by tick, in tick order, each pair made a trace row by
/// [`record`]. A tick seen twice on a channel keeps its first message.
fn join(
    mut states: Vec<JointState>,
    mut commands: Vec<Command>,
    period_s: f64,
    kinematics: &ScaraKinematics,
) -> Vec<TickRecord> {
    states.sort_by_key(|s| s.tick);
    states.dedup_by_key(|s| s.tick);
    commands.sort_by_key(|c| c.tick);
    commands.dedup_by_key(|c| c.tick);
    let mut records = Vec::with_capacity(states.len().min(commands.len()));
    let mut commands = commands.iter().peekable();
    for s in &states {
        while commands.next_if(|c| c.tick < s.tick).is_some() {}
        if let Some(c) = commands.next_if(|c| c.tick == s.tick) {
            records.push(record(s, c, period_s, kinematics));
        }
    }
    records
}
