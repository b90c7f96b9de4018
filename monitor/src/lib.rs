//! Monitor of the SCARA control stack: the one place where every tracking and chattering metric of
//! a run is defined (docs/model.md, "Metrics"), the loop's timing figures, and the live monitor's
//! core (sliding windows, region times, alarms: [`live`]). The monitor process (`scara monitor`)
//! is a shell around [`LiveMonitor`].
//!
//! The offline simulation, the live monitor (over sliding windows of the same slices) and the
//! reports all compute their figures with this crate, so that they agree by construction:
//! [`run_metrics`] for a whole [`Trace`], [`axis_metrics`] and the slice functions ([`rms`],
//! [`max_abs`], [`HighPass`], [`total_variation_per_s`], [`sign_changes_per_s`], ...) for windows.
//!
//! A pure core: plain data in, plain data out, deterministic. It must never depend on IPC, the
//! clock (`std::time`), threads, file or network I/O, global state or printing; the process shells
//! feed it records and publish its results. Its only non-std dependencies are `config-rules`,
//! `serde`, the `sci-rs` signal-processing routines (Butterworth design and `sosfiltfilt`) and
//! `hdrhistogram` (latency percentiles); `scripts/check-deps.sh` enforces it.

pub mod live;
pub mod metrics;
pub mod timing;
pub mod trace;

pub use live::{LiveMonitor, MonitorConfig, TickTiming};
pub use metrics::accumulate::RunAccumulator;
pub use metrics::chattering::{
    RegionShare, dead_zone_share, mean_in_dead_zone, region_shares, sign_changes,
    sign_changes_per_s, total_variation_per_s,
};
pub use metrics::config::MetricsConfig;
pub use metrics::highpass::HighPass;
pub use metrics::stats::{max_abs, mean, rms};
pub use metrics::tracking::{
    end_error_mm_at_move_end, end_error_mm_final, end_point_error_mm, record_at_or_before,
};
pub use metrics::{
    AxisColumns, AxisMetrics, AxisSeries, RunMetrics, axis_metrics, run_metrics, try_run_metrics,
};
pub use timing::{Durations, Percentiles};
pub use trace::{TickRecord, Trace};
