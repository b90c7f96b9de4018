//! The `scara` package: the thin `scara` command over the project's crates, and the names its
//! tests and the binary reach them by.
//!
//! - [`config`] (`system-config`): the one TOML file of a process set, layered and validated;
//! - [`offline`] (`offline`): the cores composed in one process, no IPC (`scara simulate`);
//! - [`recording`] (`recording`): the trace CSV, the run directory, MCAP recordings;
//! - [`report`] (`report`): the metrics tables and the plots;
//! - [`process`] (`runtime`): the process shells and the loop runner;
//! - [`launch`] (`launcher`): `scara launch`, which starts, supervises, records and stops the set.
//!
//! This package holds no logic of its own beyond parsing the command line: it must never
//! implement a control, planning, plant, metric, recording or runtime step itself.

pub use launcher as launch;
pub use offline::{self, open_loop};
pub use recording::{self, run_dir, trace_csv};
pub use report::{self, table};
pub use runtime as process;
pub use system_config as config;
