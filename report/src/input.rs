//! What `scara report` plots: a run directory (`simulate --out`, `launch --out`) or an MCAP
//! recording (the monitor's), told apart by the MCAP magic at the start of a file.

use std::path::{Path, PathBuf};

use recording::run_dir::{self, RunDirError, RunOnDisk};
use recording::{self, RecordingError};

/// Why an input of `scara report` cannot be read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// A run directory that cannot be read.
    #[error(transparent)]
    RunDir(#[from] RunDirError),
    /// A recording that cannot be read.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// Nothing at that path.
    #[error("{path}: no such run directory or recording")]
    NotFound {
        /// The path.
        path: PathBuf,
    },
    /// A file that is not a recording.
    #[error(
        "{path}: not a run directory nor an MCAP recording (a recording starts with the MCAP magic bytes)"
    )]
    NotARun {
        /// The path.
        path: PathBuf,
    },
}

/// Reads `path`: a recording if it is an MCAP file (see [`recording::is_recording`]), else a run
/// directory. A file named `*.mcap` that is not one is reported as a bad recording.
pub fn read_run(path: &Path) -> Result<RunOnDisk, InputError> {
    if recording::is_recording(path) {
        return Ok(recording::read_recording(path)?);
    }
    if path.is_dir() {
        return Ok(run_dir::read(path)?);
    }
    if !path.exists() {
        return Err(InputError::NotFound {
            path: path.to_owned(),
        });
    }
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    {
        return Ok(recording::read_recording(path)?);
    }
    Err(InputError::NotARun {
        path: path.to_owned(),
    })
}
