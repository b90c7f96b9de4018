//! The launcher's recorder: every joint state and every command of the run, paired by tick
//! ([`TickStreams`]) into the same per-tick trace `scara simulate` writes, plus what each tick's
//! timestamps say about the loop. Its memory is bounded for a run of any length: see [`Recorder`].

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;

use bus::messages::JointState;
use bus::{Bus, PortError};

use monitor::{Durations, RunAccumulator, TickRecord};
use recording::record;
use runtime::pairing::{FaultLog, Paired, StreamCounts, TickStreams};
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

/// What the recorder is asked to keep.
#[derive(Debug, Clone)]
pub struct RecorderSetup {
    /// The trace's tick period (s).
    pub period_s: f64,
    /// The tick the whole-run metrics take "the end of the move" at.
    pub move_end_tick: u64,
    /// The whole-run metrics' configuration.
    pub metrics: monitor::MetricsConfig,
    /// Whether the plant ticks on the wall clock (the tick jitter is then measured).
    pub realtime: bool,
    /// `--out DIR`: `trace.csv` and `loop.csv` are written there as the run goes.
    pub out: Option<PathBuf>,
}

/// Joins states and commands into trace rows and loop rows, and keeps of them only what is
/// bounded by design: the whole-run metrics ([`RunAccumulator`]: one 60 s chunk), the timing
/// histograms (hdrhistogram, fixed size) and counts. With `--out`, the rows themselves go to
/// `trace.csv` and `loop.csv` as they come (spilled to disk, never held).
pub struct Recorder {
    streams: TickStreams,
    kinematics: ScaraKinematics,
    period_s: f64,
    scratch: Vec<Paired>,
    metrics: RunAccumulator,
    latency: Durations,
    wake: Durations,
    jitter: Durations,
    realtime: bool,
    ticks: u64,
    spill: Option<Spill>,
}

/// The run's rows on disk.
struct Spill {
    dir: PathBuf,
    trace: recording::trace_csv::TraceWriter<BufWriter<File>>,
    loop_rows: BufWriter<File>,
    /// The first write that failed: the files are incomplete from there.
    error: Option<String>,
}

/// The header of `loop.csv`.
const LOOP_CSV_HEADER: &str = "tick,status,applied_u1_v,applied_u2_v,t_deadline_ns,t_sample_ns,answered,t_woke_ns,t_sent_ns,command_flags";

impl Spill {
    fn create(dir: &Path) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let open = |name: &str| -> anyhow::Result<BufWriter<File>> {
            let path = dir.join(name);
            let file =
                File::create(&path).with_context(|| format!("creating {}", path.display()))?;
            Ok(BufWriter::with_capacity(1 << 16, file))
        };
        let trace = recording::trace_csv::TraceWriter::new(open("trace.csv")?)
            .with_context(|| format!("writing {}", dir.join("trace.csv").display()))?;
        let mut spill = Self {
            dir: dir.to_owned(),
            trace,
            loop_rows: open("loop.csv")?,
            error: None,
        };
        let written = writeln!(spill.loop_rows, "{LOOP_CSV_HEADER}");
        spill.note(written, "loop.csv");
        Ok(spill)
    }

    fn note(&mut self, written: std::io::Result<()>, file: &str) {
        if let Err(e) = written
            && self.error.is_none()
        {
            self.error = Some(format!("writing {}: {e}", self.dir.join(file).display()));
        }
    }

    fn row(&mut self, r: &LoopRow, record: Option<&TickRecord>) {
        if self.error.is_some() {
            return;
        }
        let written = writeln!(
            self.loop_rows,
            "{},{},{},{},{},{},{},{},{},{}",
            r.tick,
            r.status,
            r.applied_u_v[0],
            r.applied_u_v[1],
            r.t_deadline_ns,
            r.t_sample_ns,
            u8::from(r.answered),
            r.t_woke_ns,
            r.t_sent_ns,
            r.command_flags
        );
        self.note(written, "loop.csv");
        if let Some(record) = record {
            let written = self.trace.row(record);
            self.note(written, "trace.csv");
        }
    }

    fn finish(&mut self) -> Result<(), String> {
        let flushed = self.trace.flush();
        self.note(flushed, "trace.csv");
        let flushed = self.loop_rows.flush();
        self.note(flushed, "loop.csv");
        self.error.clone().map_or(Ok(()), Err)
    }
}

impl Recorder {
    /// Subscribes to the states and commands of `bus`'s system; with `setup.out`, creates the
    /// directory and its `trace.csv` and `loop.csv`.
    pub fn new(
        bus: &Bus,
        kinematics: ScaraKinematics,
        setup: &RecorderSetup,
    ) -> anyhow::Result<Self> {
        Ok(Self {
            streams: TickStreams::new(bus, bus::services::MAX_BUFFER)?,
            kinematics,
            period_s: setup.period_s,
            scratch: Vec::with_capacity(bus::services::MAX_BUFFER),
            metrics: RunAccumulator::new(&setup.metrics, setup.period_s, setup.move_end_tick),
            latency: Durations::new(),
            wake: Durations::new(),
            jitter: Durations::new(),
            realtime: setup.realtime,
            ticks: 0,
            spill: setup.out.as_deref().map(Spill::create).transpose()?,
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

    /// Trace rows: ticks with both a state and its command.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The whole-run metrics (see [`RunAccumulator`]); `None` when no tick was answered.
    pub fn metrics(&self) -> Option<monitor::RunMetrics> {
        self.metrics.metrics()
    }

    /// Sample → command sent, over the answered ticks.
    pub fn latency(&self) -> &Durations {
        &self.latency
    }

    /// Sample → controller awake, over the answered ticks.
    pub fn wake(&self) -> &Durations {
        &self.wake
    }

    /// The plant's wake-up lateness over the answered ticks (realtime only; empty in lockstep).
    pub fn jitter(&self) -> &Durations {
        &self.jitter
    }

    /// Flushes `trace.csv` and `loop.csv`; the directory they are in, or why they are incomplete.
    /// `None` without `--out`.
    pub fn finish_files(&mut self) -> Option<Result<PathBuf, String>> {
        let spill = self.spill.as_mut()?;
        Some(spill.finish().map(|()| spill.dir.clone()))
    }

    fn store(&mut self, paired: &mut Vec<Paired>) {
        for p in paired.drain(..) {
            let s = &p.state;
            let row = LoopRow {
                tick: s.tick,
                status: s.status,
                applied_u_v: s.applied_u_v,
                t_deadline_ns: s.t_deadline_ns,
                t_sample_ns: s.t_sample_ns,
                t_woke_ns: p.command.map_or(0, |c| c.t_woke_ns),
                t_sent_ns: p.command.map_or(0, |c| c.t_sent_ns),
                command_flags: p.command.map_or(0, |c| c.flags),
                answered: p.command.is_some(),
            };
            let record = p
                .command
                .map(|c| record(s, &c, self.period_s, &self.kinematics));
            if row.answered {
                self.latency
                    .record_ns(row.t_sent_ns.saturating_sub(row.t_sample_ns));
                self.wake
                    .record_ns(row.t_woke_ns.saturating_sub(row.t_sample_ns));
                if self.realtime {
                    self.jitter
                        .record_ns(row.t_sample_ns.saturating_sub(row.t_deadline_ns));
                }
            }
            if let Some(r) = record {
                self.ticks += 1;
                self.metrics.push(r);
            }
            if let Some(spill) = self.spill.as_mut() {
                spill.row(&row, record.as_ref());
            }
        }
    }
}
