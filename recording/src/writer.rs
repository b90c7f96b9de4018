//! Writing a recording: [`McapRecorder`].

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use bus::messages::{Command, Health, JointState, LinkStatus, Reference};
use bus::operator::OperatorLogEntry;
use mcap::records::{MessageHeader, Metadata};

use super::codec::JsonMessage;
use super::{
    CONFIG_KEY, CONFIG_METADATA, Channel, ChannelStats, MESSAGE_ENCODING, RECORDING_METADATA,
    RUN_METADATA, RecordingError, RecordingStats, SCHEMA_ENCODING, schema,
};
use crate::run_dir::RunInfo;

/// Writes one recording. Each message is one JSON object appended to the current chunk (the buffer
/// is reused: no allocation per message once it has grown); a full chunk (1 MiB of JSON, about
/// 0.8 s of the four 1 kHz channels at 1 kHz) is compressed with zstd (level 1) in the calling thread,
/// without helper threads.
///
/// Dropping a recorder without [`finish`](McapRecorder::finish) still writes the
/// [`RECORDING_METADATA`] record and closes the file as a valid MCAP file (errors are then lost).
pub struct McapRecorder {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    channel_ids: [u16; 6],
    stats: RecordingStats,
    buffer: Vec<u8>,
}

impl McapRecorder {
    /// Creates `path`; writes the schemas, the six channels and two metadata records:
    /// [`RUN_METADATA`] (the RunInfo, one entry per field, each value the field's JSON) and
    /// [`CONFIG_METADATA`] (the effective TOML under [`CONFIG_KEY`]).
    ///
    /// The target is checked first ([`check_target`]), and the header and metadata are flushed
    /// to the file before this returns, so a file that cannot be written fails here, not later.
    pub fn create(path: &Path, info: &RunInfo, config_toml: &str) -> Result<Self, RecordingError> {
        check_target(path)?;
        let run = run_metadata(info).map_err(|problem| RecordingError::Format {
            path: path.to_owned(),
            problem,
        })?;
        let file = File::create(path).map_err(|source| RecordingError::Io {
            path: path.to_owned(),
            source,
        })?;
        let mut writer = write_options()
            .create(BufWriter::new(file))
            .map_err(mcap_error(path, "writing the header"))?;
        writer
            .write_metadata(&Metadata {
                name: RUN_METADATA.to_owned(),
                metadata: run,
            })
            .map_err(mcap_error(path, "writing the run metadata"))?;
        writer
            .write_metadata(&Metadata {
                name: CONFIG_METADATA.to_owned(),
                metadata: BTreeMap::from([(CONFIG_KEY.to_owned(), config_toml.to_owned())]),
            })
            .map_err(mcap_error(path, "writing the configuration metadata"))?;
        let channel_ids = add_channels(&mut writer, path)?;
        writer
            .flush()
            .map_err(mcap_error(path, "writing the header to the file"))?;
        Ok(Self {
            path: path.to_owned(),
            writer: Some(writer),
            channel_ids,
            stats: RecordingStats::default(),
            buffer: Vec::with_capacity(1024),
        })
    }

    /// Records a joint state: log time `t_sample_ns`, sequence `tick`.
    pub fn joint_state(&mut self, m: &JointState) -> Result<(), RecordingError> {
        self.write(Channel::JointState, m, m.t_sample_ns, m.tick)
    }

    /// Records a reference: log time `t_sent_ns`, sequence `tick`.
    pub fn reference(&mut self, m: &Reference) -> Result<(), RecordingError> {
        self.write(Channel::Reference, m, m.t_sent_ns, m.tick)
    }

    /// Records a command: log time `t_sent_ns`, sequence `tick`.
    pub fn command(&mut self, m: &Command) -> Result<(), RecordingError> {
        self.write(Channel::Command, m, m.t_sent_ns, m.tick)
    }

    /// Records a heartbeat: log time `t_ns`, sequence `seq`.
    pub fn health(&mut self, m: &Health) -> Result<(), RecordingError> {
        self.write(Channel::Health, m, m.t_ns, m.seq)
    }

    /// Records the bridge's link status: log time `t_ns`, sequence `tick`.
    pub fn link(&mut self, m: &LinkStatus) -> Result<(), RecordingError> {
        self.write(Channel::Link, m, m.t_ns, m.tick)
    }

    /// Records an operator's request and its answer, or a request nobody answered (`verdict` 0):
    /// log time
    /// `t_answered_ns` (a request alone: `t_sent_ns`), sequence the request's `seq`.
    pub fn operator(&mut self, m: &OperatorLogEntry) -> Result<(), RecordingError> {
        let time = if m.is_answer() {
            m.t_answered_ns
        } else {
            m.t_sent_ns
        };
        self.write(Channel::Operator, m, time, m.seq)
    }

    /// Counts, per channel, messages the recorder knows it missed (the monitor tells it; gaps in
    /// tick sequences).
    pub fn note_missed(&mut self, channel: Channel, count: u64) {
        let c = &mut self.stats.channels[channel.index()];
        c.missed = c.missed.saturating_add(count);
    }

    /// What has been written so far.
    pub fn stats(&self) -> RecordingStats {
        self.stats
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes a last metadata record [`RECORDING_METADATA`] (messages and missed per channel) and
    /// finishes the file.
    pub fn finish(mut self) -> Result<RecordingStats, RecordingError> {
        self.close()
    }

    fn write<M: JsonMessage>(
        &mut self,
        channel: Channel,
        m: &M,
        time_ns: u64,
        sequence: u64,
    ) -> Result<(), RecordingError> {
        let writer = self
            .writer
            .as_mut()
            .expect("only finish and drop take the writer");
        self.buffer.clear();
        m.encode(&mut self.buffer);
        let header = MessageHeader {
            channel_id: self.channel_ids[channel.index()],
            // MCAP sequences are 32 bits: the tick's low 32 bits (49 days at 1 kHz).
            sequence: sequence as u32,
            log_time: time_ns,
            publish_time: time_ns,
        };
        writer
            .write_to_known_channel(&header, &self.buffer)
            .map_err(|source| RecordingError::Mcap {
                path: self.path.clone(),
                doing: format!("writing a message on {}", channel.topic()),
                source,
            })?;
        self.stats.channels[channel.index()].messages += 1;
        Ok(())
    }

    fn close(&mut self) -> Result<RecordingStats, RecordingError> {
        let Some(mut writer) = self.writer.take() else {
            return Ok(self.stats);
        };
        writer
            .write_metadata(&Metadata {
                name: RECORDING_METADATA.to_owned(),
                metadata: stats_metadata(&self.stats),
            })
            .map_err(mcap_error(&self.path, "writing the recording metadata"))?;
        writer
            .finish()
            .map_err(mcap_error(&self.path, "writing the summary"))?;
        let mut out = writer.into_inner();
        out.flush().map_err(|source| RecordingError::Io {
            path: self.path.clone(),
            source,
        })?;
        Ok(self.stats)
    }
}

/// The writer's options: zstd chunks at level 1, the library named.
fn write_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        // Level 1: on a minute of the four 1 kHz channels, 7 % smaller and 20 % faster than zstd's
        // default (3); levels 6 to 15 take 2 to 20 times as long and are not smaller.
        .compression_level(1)
        .library(format!(
            "scara {} (mcap-rust {})",
            env!("CARGO_PKG_VERSION"),
            mcap::VERSION
        ))
}

/// One schema and one channel per [`Channel`], in [`Channel::ALL`]'s order; their ids by
/// [`Channel::index`].
fn add_channels(
    writer: &mut mcap::Writer<BufWriter<File>>,
    path: &Path,
) -> Result<[u16; 6], RecordingError> {
    let mut channel_ids = [0; 6];
    for channel in Channel::ALL {
        let (name, struct_name, schema) = match channel {
            Channel::JointState => described::<JointState>(),
            Channel::Reference => described::<Reference>(),
            Channel::Command => described::<Command>(),
            Channel::Health => described::<Health>(),
            Channel::Link => described::<LinkStatus>(),
            Channel::Operator => described::<OperatorLogEntry>(),
        };
        let doing = format!("adding channel {}", channel.topic());
        let schema_id = writer
            .add_schema(name, SCHEMA_ENCODING, schema.as_bytes())
            .map_err(mcap_error(path, &doing))?;
        let channel_metadata = BTreeMap::from([
            ("bus_type".to_owned(), format!("scara::{struct_name}")),
            (
                "layout_version".to_owned(),
                bus::messages::LAYOUT_VERSION.to_string(),
            ),
        ]);
        channel_ids[channel.index()] = writer
            .add_channel(
                schema_id,
                channel.topic(),
                MESSAGE_ENCODING,
                &channel_metadata,
            )
            .map_err(mcap_error(path, &doing))?;
    }
    Ok(channel_ids)
}

/// The error of the MCAP library's `source` while doing `doing` on `path`.
fn mcap_error(path: &Path, doing: &str) -> impl FnOnce(mcap::McapError) -> RecordingError {
    let (path, doing) = (path.to_owned(), doing.to_owned());
    move |source| RecordingError::Mcap {
        path,
        doing,
        source,
    }
}

impl Drop for McapRecorder {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// Whether a recording can be written at `path`, checked before anything starts: its directory
/// exists, and it is a regular file or does not exist yet (a directory, a device such as
/// `/dev/full`, a FIFO or a socket is refused), and it can be opened for writing. Creates
/// nothing that stays: a file made for the check is removed.
pub fn check_target(path: &Path) -> Result<(), RecordingError> {
    use std::io::{Error, ErrorKind};
    let refuse = |kind: ErrorKind, why: String| RecordingError::Io {
        path: path.to_owned(),
        source: Error::new(kind, why),
    };
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            return Err(refuse(
                ErrorKind::IsADirectory,
                "is a directory: give a file name for the recording".to_owned(),
            ));
        }
        Ok(m) if !m.is_file() => {
            return Err(refuse(
                ErrorKind::InvalidInput,
                "is not a regular file (a device, FIFO or socket): a recording is written to a file"
                    .to_owned(),
            ));
        }
        Ok(_) => {}
        Err(e) if e.kind() == ErrorKind::NotFound => {
            let dir = match path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            if !dir.is_dir() {
                return Err(refuse(
                    ErrorKind::NotFound,
                    format!("its directory {} does not exist", dir.display()),
                ));
            }
        }
        Err(source) => {
            return Err(RecordingError::Io {
                path: path.to_owned(),
                source,
            });
        }
    }
    let existed = path.exists();
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(|source| RecordingError::Io {
            path: path.to_owned(),
            source,
        })?;
    if !existed {
        let _ = std::fs::remove_file(path);
    }
    Ok(())
}

fn described<M: JsonMessage>() -> (&'static str, &'static str, String) {
    (M::SCHEMA_NAME, M::STRUCT, schema::json_schema::<M>())
}

/// The RunInfo as one entry per field, each value the field's JSON text.
fn run_metadata(info: &RunInfo) -> Result<BTreeMap<String, String>, String> {
    match serde_json::to_value(info) {
        Ok(serde_json::Value::Object(fields)) => Ok(fields
            .into_iter()
            .map(|(k, v)| (k, v.to_string()))
            .collect()),
        Ok(other) => Err(format!("the run information is not a JSON object: {other}")),
        Err(e) => Err(format!(
            "the run information cannot be written as JSON: {e}"
        )),
    }
}

/// `<channel>.messages` and `<channel>.missed` for each channel.
pub(crate) fn stats_metadata(stats: &RecordingStats) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    for channel in Channel::ALL {
        let ChannelStats { messages, missed } = stats.of(channel);
        m.insert(format!("{}.messages", channel.name()), messages.to_string());
        m.insert(format!("{}.missed", channel.name()), missed.to_string());
    }
    m
}
