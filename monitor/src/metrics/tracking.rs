//! Tracking metrics (docs/model.md, "Metrics"): joint errors and the Cartesian end-point error.
//!
//! The joint-error statistics are [`rms`](super::stats::rms) and
//! [`max_abs`](super::stats::max_abs) of `e_rad`, scaled to mrad by the caller
//! ([`axis_metrics`](super::axis_metrics)).

use crate::trace::TickRecord;

/// Cartesian end-point error |xy − xy_ref| of one tick, mm.
pub fn end_point_error_mm(record: &TickRecord) -> f64 {
    let dx = record.xy_m[0] - record.xy_ref_m[0];
    let dy = record.xy_m[1] - record.xy_ref_m[1];
    dx.hypot(dy) * 1000.0
}

/// The record of `tick` in `records` (in tick order). If the run has no such tick, the last record
/// before it (a run that stopped before reaching `tick`); if every record is later, the first one.
/// `None` only for an empty `records`.
pub fn record_at_or_before(records: &[TickRecord], tick: u64) -> Option<&TickRecord> {
    let after = records.partition_point(|r| r.tick <= tick);
    records.get(after.saturating_sub(1))
}

/// End-point error at the end of the move (`move_end_tick`, see [`record_at_or_before`]), mm; NaN
/// for an empty run.
pub fn end_error_mm_at_move_end(records: &[TickRecord], move_end_tick: u64) -> f64 {
    record_at_or_before(records, move_end_tick).map_or(f64::NAN, end_point_error_mm)
}

/// End-point error at the end of the run (its last tick), mm; NaN for an empty run.
pub fn end_error_mm_final(records: &[TickRecord]) -> f64 {
    records.last().map_or(f64::NAN, end_point_error_mm)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ticks `first..first + n`; the end point is off by (3 k, 4 k) µm at tick k: 5 k µm.
    fn records(first: u64, n: u64) -> Vec<TickRecord> {
        (first..first + n)
            .map(|tick| TickRecord {
                tick,
                xy_m: [0.4 + 3e-6 * tick as f64, -0.1 + 4e-6 * tick as f64],
                xy_ref_m: [0.4, -0.1],
                ..TickRecord::default()
            })
            .collect()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn end_point_error_is_the_euclidean_distance_in_mm() {
        let r = TickRecord {
            xy_m: [0.403, 0.146],
            xy_ref_m: [0.400, 0.150],
            ..TickRecord::default()
        };
        assert!(close(end_point_error_mm(&r), 5.0));
    }

    #[test]
    fn end_errors_pick_the_move_end_and_the_last_tick() {
        let run = records(0, 3001);
        // Tick 2000 is off by 5 * 2000 µm = 10 mm, tick 3000 by 15 mm.
        assert!(close(end_error_mm_at_move_end(&run, 2000), 10.0));
        assert!(close(end_error_mm_final(&run), 15.0));
        // By tick number, not by index: a window starting at tick 1000.
        let window = records(1000, 1500);
        assert!(close(end_error_mm_at_move_end(&window, 2000), 10.0));
        assert!(close(end_error_mm_final(&window), 5.0 * 2499.0 / 1000.0));
    }

    #[test]
    fn end_of_move_outside_the_run() {
        // The run stopped before the move ended: its last tick.
        let short = records(0, 1500);
        assert!(close(end_error_mm_at_move_end(&short, 2000), 5.0 * 1.499));
        // The run starts after the move ended: its first tick.
        let late = records(2500, 10);
        assert!(close(end_error_mm_at_move_end(&late, 2000), 12.5));
        // Nothing recorded: undefined.
        assert!(end_error_mm_at_move_end(&[], 2000).is_nan());
        assert!(end_error_mm_final(&[]).is_nan());
    }
}
