//! A run on disk: the directory `scara simulate --out DIR` (and later `scara launch --out DIR`)
//! writes and `scara report` reads.
//!
//! - `trace.csv`: the per-tick trace (columns in [`crate::trace_csv::COLUMNS`]);
//! - `metrics.json`: the run's metrics, the same object `--json` prints;
//! - `run.json`: what produced the run and what the plots need (law, switching-line slopes, dead zones);
//! - `config.toml`: the effective configuration (all layers and overrides merged).

use std::fs;
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use monitor::{RunMetrics, Trace};
use system_config::LoadedConfig;

/// What `scara report` needs to know about a run beyond its trace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// A short label for legends: the config file's stem (`fsmc`), plus the payload when not zero.
    pub label: String,
    /// The configuration file the run came from (`(embedded) <path>` for the copy compiled
    /// into the binary, see [`LoadedConfig::origin`]).
    pub config: String,
    /// The control law (`fsmc`, `smc-two-dead-zones`, `pd`).
    pub law: String,
    /// What produced the run (`simulate`, `launch`, ...).
    pub source: String,
    /// Payload at the tip (kg).
    pub payload_kg: f64,
    /// Tick period (s).
    pub period_s: f64,
    /// The tick at which the move ends.
    pub move_end_tick: u64,
    /// Per axis: what the phase-plane plot draws.
    pub phase_plane: [PhasePlaneLines; 2],
}

/// The lines of the paper's phase plane (Figs. 2-3) for one axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhasePlaneLines {
    /// Slope of the switching line s = c e + ė = 0 (1/s).
    pub c_per_s: f64,
    /// Half-widths, in D (Eq. 10), of the dead zones the law uses (outermost first); empty for PD.
    pub dead_zone_d: Vec<f64>,
}

impl RunInfo {
    /// The information of a run of `loaded` that produced `trace`, made by `source`.
    pub fn new(loaded: &LoadedConfig, source: &str, trace: &Trace) -> Self {
        Self::for_config(loaded, source, trace.period_s, trace.move_end_tick)
    }

    /// The information of a run of `loaded` before it has a trace (a recording's header).
    pub fn for_config(
        loaded: &LoadedConfig,
        source: &str,
        period_s: f64,
        move_end_tick: u64,
    ) -> Self {
        let cfg = &loaded.config;
        let payload_kg = cfg.plant.sim.as_ref().map_or(0.0, |s| s.payload_kg);
        let stem = loaded
            .path()
            .file_stem()
            .map_or_else(|| "run".to_owned(), |s| s.to_string_lossy().into_owned());
        let label = if payload_kg == 0.0 {
            stem
        } else {
            format!("{stem} +{payload_kg} kg")
        };
        Self {
            label,
            config: loaded.origin(),
            law: cfg.controller.law.name().to_owned(),
            source: source.to_owned(),
            payload_kg,
            period_s,
            move_end_tick,
            phase_plane: phase_plane_lines(&cfg.controller),
        }
    }
}

/// Per axis, the phase-plane lines of the law `cfg` configures: the switching line's slope and
/// the dead zones it uses.
pub fn phase_plane_lines(cfg: &controller::ControllerConfig) -> [PhasePlaneLines; 2] {
    [0, 1].map(|i| {
        let axis = cfg.axis(i);
        PhasePlaneLines {
            c_per_s: axis.sliding.c_per_s,
            dead_zone_d: match cfg.law {
                controller::Law::SmcTwoDeadZones => {
                    vec![axis.dead_zones.eps1, axis.dead_zones.eps2]
                }
                controller::Law::Fsmc => vec![axis.fuzzy.zone_d(axis.sliding.c_per_s)],
                controller::Law::Pd => Vec::new(),
            },
        }
    })
}

/// A run read back from disk.
#[derive(Debug, Clone)]
pub struct RunOnDisk {
    /// Where it was read from.
    pub dir: PathBuf,
    /// Its description.
    pub info: RunInfo,
    /// Its trace.
    pub trace: Trace,
}

/// Why a run directory cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// File-system failure.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file is malformed.
    #[error("{path}: {problem}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RunDirError + '_ {
    move |source| RunDirError::Io {
        path: path.to_owned(),
        source,
    }
}

/// Writes a run into `dir` (created if needed).
pub fn write(
    dir: &Path,
    loaded: &LoadedConfig,
    info: &RunInfo,
    trace: &Trace,
    metrics: &RunMetrics,
) -> Result<(), RunDirError> {
    fs::create_dir_all(dir).map_err(io(dir))?;
    let trace_path = dir.join("trace.csv");
    let file = fs::File::create(&trace_path).map_err(io(&trace_path))?;
    let mut out = BufWriter::new(file);
    crate::trace_csv::write(&mut out, &trace.records).map_err(io(&trace_path))?;
    out.flush().map_err(io(&trace_path))?;
    write_beside_trace(dir, loaded, info, metrics)
}

/// Writes everything of a run but `trace.csv` into `dir`, which exists: for a run whose trace was
/// written to `dir/trace.csv` as it went (`scara launch --out`).
pub fn write_beside_trace(
    dir: &Path,
    loaded: &LoadedConfig,
    info: &RunInfo,
    metrics: &RunMetrics,
) -> Result<(), RunDirError> {
    write_json(&dir.join("metrics.json"), metrics)?;
    write_json(&dir.join("run.json"), info)?;
    let cfg_path = dir.join("config.toml");
    fs::write(&cfg_path, loaded.effective_toml()).map_err(io(&cfg_path))?;
    Ok(())
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<(), RunDirError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| RunDirError::Format {
        path: path.to_owned(),
        problem: e.to_string(),
    })?;
    fs::write(path, text + "\n").map_err(io(path))
}

/// Reads a run written by [`write`].
pub fn read(dir: &Path) -> Result<RunOnDisk, RunDirError> {
    let info_path = dir.join("run.json");
    let text = fs::read_to_string(&info_path).map_err(io(&info_path))?;
    let info: RunInfo = serde_json::from_str(&text).map_err(|e| RunDirError::Format {
        path: info_path.clone(),
        problem: e.to_string(),
    })?;
    let trace_path = dir.join("trace.csv");
    let file = fs::File::open(&trace_path).map_err(io(&trace_path))?;
    let records =
        crate::trace_csv::read(BufReader::new(file)).map_err(|e| RunDirError::Format {
            path: trace_path.clone(),
            problem: e.to_string(),
        })?;
    Ok(RunOnDisk {
        dir: dir.to_owned(),
        trace: Trace {
            period_s: info.period_s,
            move_end_tick: info.move_end_tick,
            records,
        },
        info,
    })
}
