//! PNG plots of one or several runs, like the paper's Figs. 2-3 and 7-11: joint angles, joint
//! velocities, control input, tracking error, and the phase plane with the switching line and
//! the dead-zone lines. The runs come from run directories or MCAP recordings ([`read_run`]).
//!
//! The font is compiled in (Hack, via `epaint_default_fonts`), so plotting needs no system font
//! libraries. The metrics tables ([`table`]) that `simulate`, `compare` and `launch` print live
//! here too.
//!
//! Dependency rule (enforced by `scripts/check-deps.sh`): files in, pictures and text out — never
//! the bus, the runtime, a clock or threads among its direct dependencies.

#![warn(clippy::too_many_lines)]

mod input;
mod phase_plane;
mod style;
pub mod table;
mod time_series;
mod velocity_fit;

use std::path::{Path, PathBuf};

pub use input::{InputError, read_run};
use recording::run_dir::RunOnDisk;
pub use velocity_fit::{VelocityPanel, draw_velocity_fit};

/// Why plotting failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The output directory cannot be created.
    #[error("{path}: {source}")]
    Io {
        /// The directory.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Drawing or encoding a plot failed.
    #[error("{path}: cannot draw: {problem}")]
    Draw {
        /// The plot file.
        path: PathBuf,
        /// What went wrong.
        problem: String,
    },
    /// Nothing to plot.
    #[error("no runs to plot")]
    NoRuns,
    /// A run without a single tick (a recording of a set that never ran, say).
    #[error("{path}: no ticks (no joint state with its command): nothing to plot")]
    EmptyRun {
        /// Where the run was read from.
        path: PathBuf,
    },
}

pub(crate) fn draw_error(path: &Path) -> impl Fn(String) -> ReportError + '_ {
    move |problem| ReportError::Draw {
        path: path.to_owned(),
        problem,
    }
}

/// Draws every plot for `runs` into `out_dir`; returns the files written.
pub fn write_plots(runs: &[RunOnDisk], out_dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
    if runs.is_empty() {
        return Err(ReportError::NoRuns);
    }
    if let Some(empty) = runs.iter().find(|r| r.trace.records.is_empty()) {
        return Err(ReportError::EmptyRun {
            path: empty.dir.clone(),
        });
    }
    std::fs::create_dir_all(out_dir).map_err(|source| ReportError::Io {
        path: out_dir.to_owned(),
        source,
    })?;
    style::register_font();
    let mut written = Vec::new();
    for plot in time_series::PLOTS {
        let path = out_dir.join(plot.file);
        time_series::draw(&path, &plot, runs)?;
        written.push(path);
    }
    let path = out_dir.join("phase-plane.png");
    phase_plane::draw(&path, runs)?;
    written.push(path);
    Ok(written)
}
