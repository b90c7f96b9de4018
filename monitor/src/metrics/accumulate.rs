//! The metrics of a run of any length in bounded memory: [`RunAccumulator`].
//!
//! Records go in one at a time; the accumulator keeps at most one chunk of them
//! ([`CHUNK_TICKS`] plus two overlaps of [`OVERLAP_TICKS`], 62 s at 1 kHz), allocated once when it
//! is made. Its memory does not grow with the run.
//!
//! - A run that fits one chunk (up to `CHUNK_TICKS + OVERLAP_TICKS - 1` ticks, 61 s at 1 kHz) is
//!   kept whole and measured by [`run_metrics`] itself: the same function, the same figures, bit
//!   for bit, as `scara simulate`.
//! - A longer run is combined exactly where the metric allows it. The RMS of e (sum of squares),
//!   the max of |e|, the total variation of u (sum of |Δu|, the steps across chunk edges
//!   included), the sign changes of s (a count carried across edges), the dead-zone mean and share,
//!   the region shares (counts) and the two end-point errors (the record at or before the move's
//!   end tick, the last record) are summed tick by tick over the whole run, in the order the
//!   slice functions sum them: they equal `run_metrics` over the whole trace bit for bit.
//! - The two high-pass RMS figures need the zero-phase (forward and backward) filter of the whole
//!   signal, which no bounded memory holds. Each chunk is filtered together with
//!   [`OVERLAP_TICKS`] of its neighbours on each side, and only its own ticks' squares are summed;
//!   the run's first and last chunks end at the run's own edges, padded as the whole run is. The
//!   filter's response to the cut decays within the overlap (1 s against the 20 ms period of the
//!   50 Hz cutoff: below 1e-12 of the signal), so the combined RMS equals the whole-run figure to
//!   rounding (the tests check 1e-9 relative).

use crate::trace::{TickRecord, Trace};

use super::chattering::RegionShare;
use super::config::MetricsConfig;
use super::highpass::HighPass;
use super::tracking::end_point_error_mm;
use super::{AxisColumns, AxisMetrics, RunMetrics, run_metrics};

/// Ticks of one chunk (60 s at 1 kHz).
pub const CHUNK_TICKS: usize = 60_000;

/// Ticks of each side's overlap that a chunk is high-passed with (1 s at 1 kHz).
pub const OVERLAP_TICKS: usize = 1_000;

/// The most records an accumulator holds: one chunk and an overlap on each side.
pub const CAPACITY_TICKS: usize = CHUNK_TICKS + 2 * OVERLAP_TICKS;

/// Per-axis sums over every tick of the run.
#[derive(Debug, Clone)]
struct AxisSums {
    sum_sq_e: f64,
    max_abs_e: f64,
    tv_u: f64,
    last_u: Option<f64>,
    sign_changes: u64,
    last_positive: Option<bool>,
    dead_zone_ticks: u64,
    dead_zone_d_sum: f64,
    region_ticks: [u64; 256],
    /// Sums of squares of the high-passed u and qd, over the folded chunks' own ticks.
    hp_sq_u: f64,
    hp_sq_qd: f64,
}

impl Default for AxisSums {
    fn default() -> Self {
        Self {
            sum_sq_e: 0.0,
            max_abs_e: 0.0,
            tv_u: 0.0,
            last_u: None,
            sign_changes: 0,
            last_positive: None,
            dead_zone_ticks: 0,
            dead_zone_d_sum: 0.0,
            region_ticks: [0; 256],
            hp_sq_u: 0.0,
            hp_sq_qd: 0.0,
        }
    }
}

impl AxisSums {
    /// One tick, as `rms`, `max_abs`, `total_variation_per_s`, `sign_changes`,
    /// `mean_in_dead_zone`, `dead_zone_share` and `region_shares` each see it.
    fn push(&mut self, r: &TickRecord, axis: usize) {
        let e = r.e_rad[axis];
        self.sum_sq_e += e * e;
        let a = e.abs();
        if a > self.max_abs_e || a.is_nan() {
            self.max_abs_e = a;
        }
        let u = r.u_v[axis];
        if let Some(last) = self.last_u {
            self.tv_u += (u - last).abs();
        }
        self.last_u = Some(u);
        let s = r.s[axis];
        let positive = if s > 0.0 {
            Some(true)
        } else if s < 0.0 {
            Some(false)
        } else {
            None
        };
        if let Some(p) = positive {
            if self.last_positive.is_some_and(|last| last != p) {
                self.sign_changes += 1;
            }
            self.last_positive = Some(p);
        }
        if r.in_dead_zone[axis] {
            self.dead_zone_ticks += 1;
            self.dead_zone_d_sum += r.d[axis];
        }
        self.region_ticks[usize::from(r.region[axis])] += 1;
    }

    /// The axis's metrics over `n` ticks; `hp` says whether a high-pass was designed.
    fn metrics(&self, n: u64, period_s: f64, hp: bool) -> AxisMetrics {
        let nf = n as f64;
        let seconds = nf * period_s;
        let hp_rms = |sq: f64| if hp { (sq / nf).sqrt() } else { f64::NAN };
        AxisMetrics {
            rms_e_mrad: (self.sum_sq_e / nf).sqrt() * 1000.0,
            max_e_mrad: self.max_abs_e * 1000.0,
            hp_rms_u_mv: hp_rms(self.hp_sq_u) * 1000.0,
            tv_u_v_per_s: if n < 2 { 0.0 } else { self.tv_u / seconds },
            hp_rms_qd_mrad_s: hp_rms(self.hp_sq_qd) * 1000.0,
            s_sign_changes_per_s: self.sign_changes as f64 / seconds,
            mean_d_in_dead_zone: (self.dead_zone_ticks > 0)
                .then(|| self.dead_zone_d_sum / self.dead_zone_ticks as f64),
            dead_zone_share: self.dead_zone_ticks as f64 / nf,
        }
    }

    fn region_shares(&self, n: u64) -> Vec<RegionShare> {
        (0..=u8::MAX)
            .zip(self.region_ticks)
            .filter(|(_, count)| *count > 0)
            .map(|(region, count)| RegionShare {
                region,
                share: count as f64 / n as f64,
            })
            .collect()
    }
}

/// The whole-run metrics of a run fed one record at a time, in bounded memory. See the module doc
/// for what is exact and how the high-pass RMS of a long run is combined.
#[derive(Debug, Clone)]
pub struct RunAccumulator {
    period_s: f64,
    move_end_tick: u64,
    cfg: MetricsConfig,
    highpass: Option<HighPass>,
    /// The current chunk: `lead` records of the previous chunk's overlap, then this chunk's own.
    buf: Vec<TickRecord>,
    lead: usize,
    /// Whether the run has outgrown one chunk (its metrics are then combined).
    folded: bool,
    ticks: u64,
    axes: [AxisSums; 2],
    first: Option<TickRecord>,
    at_move_end: Option<TickRecord>,
    last: Option<TickRecord>,
}

impl RunAccumulator {
    /// An empty run sampled every `period_s`, whose move ends at `move_end_tick`, measured with
    /// `cfg` (validated by the caller, as for [`run_metrics`]).
    pub fn new(cfg: &MetricsConfig, period_s: f64, move_end_tick: u64) -> Self {
        Self {
            period_s,
            move_end_tick,
            cfg: *cfg,
            highpass: HighPass::new(cfg, period_s).ok(),
            buf: Vec::with_capacity(CAPACITY_TICKS),
            lead: 0,
            folded: false,
            ticks: 0,
            axes: [AxisSums::default(), AxisSums::default()],
            first: None,
            at_move_end: None,
            last: None,
        }
    }

    /// Takes in the next record (records in tick order, one per tick).
    pub fn push(&mut self, record: TickRecord) {
        self.ticks += 1;
        for (axis, sums) in self.axes.iter_mut().enumerate() {
            sums.push(&record, axis);
        }
        self.first.get_or_insert(record);
        if record.tick <= self.move_end_tick {
            self.at_move_end = Some(record);
        }
        self.last = Some(record);
        self.buf.push(record);
        if self.buf.len() == self.lead + CHUNK_TICKS + OVERLAP_TICKS {
            self.fold();
        }
    }

    /// The chunk's own ticks are complete and `OVERLAP_TICKS` of the next have arrived: adds the
    /// squares of the chunk's high-passed own ticks, keeps the last two overlaps.
    fn fold(&mut self) {
        let own_end = self.buf.len() - OVERLAP_TICKS;
        self.add_highpassed(self.lead..own_end);
        let keep_from = self.buf.len() - 2 * OVERLAP_TICKS;
        self.buf.drain(..keep_from);
        self.lead = OVERLAP_TICKS;
        self.folded = true;
    }

    /// High-passes the whole buffer; per axis, the sums of squares of u and qd over `own`.
    fn highpassed_squares(&self, own: std::ops::Range<usize>) -> [(f64, f64); 2] {
        let Some(hp) = &self.highpass else {
            return [(0.0, 0.0); 2];
        };
        let columns = AxisColumns::from_records(&self.buf);
        let sq = |x: &[f64]| {
            hp.filter_zero_phase(x)[own.clone()]
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
        };
        [0, 1].map(|axis| (sq(&columns[axis].u_v), sq(&columns[axis].qd_rad_s)))
    }

    /// Adds the squares of the high-passed `own` ticks to the sums.
    fn add_highpassed(&mut self, own: std::ops::Range<usize>) {
        let squares = self.highpassed_squares(own);
        for (sums, (u, qd)) in self.axes.iter_mut().zip(squares) {
            sums.hp_sq_u += u;
            sums.hp_sq_qd += qd;
        }
    }

    /// Ticks taken in.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Whether the run has outgrown one chunk (its metrics are combined, see the module doc).
    pub fn is_combined(&self) -> bool {
        self.folded
    }

    /// The records held now (never more than [`CAPACITY_TICKS`]).
    pub fn held(&self) -> usize {
        self.buf.len()
    }

    /// The metrics of the run so far; `None` before the first record.
    pub fn metrics(&self) -> Option<RunMetrics> {
        if self.ticks == 0 {
            return None;
        }
        if !self.folded {
            return Some(run_metrics(
                &Trace {
                    period_s: self.period_s,
                    move_end_tick: self.move_end_tick,
                    records: self.buf.clone(),
                },
                &self.cfg,
            ));
        }
        // The last chunk, up to the run's end, as if folded now.
        let mut axes = self.axes.clone();
        for (sums, (u, qd)) in axes
            .iter_mut()
            .zip(self.highpassed_squares(self.lead..self.buf.len()))
        {
            sums.hp_sq_u += u;
            sums.hp_sq_qd += qd;
        }
        let end_mm = |r: Option<&TickRecord>| r.map_or(f64::NAN, end_point_error_mm);
        let hp = self.highpass.is_some();
        Some(RunMetrics {
            axes: [0, 1].map(|axis| axes[axis].metrics(self.ticks, self.period_s, hp)),
            end_error_mm_move: end_mm(self.at_move_end.as_ref().or(self.first.as_ref())),
            end_error_mm_final: end_mm(self.last.as_ref()),
            region_shares: [0, 1].map(|axis| self.axes[axis].region_shares(self.ticks)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const PERIOD_S: f64 = 0.001;

    /// A run with chattering, slow motion, sign changes, dead-zone visits and regions, `n` ticks.
    fn record(tick: u64) -> TickRecord {
        let t = tick as f64 * PERIOD_S;
        let chatter = 0.01 * (2.0 * PI * 180.0 * t).sin() * (1.0 + 0.5 * (0.3 * t).sin());
        let in_dz = (tick / 7).is_multiple_of(3);
        TickRecord {
            tick,
            t_s: t,
            e_rad: [1e-3 * (0.7 * t).sin(), -5e-4 * (1.3 * t).cos()],
            u_v: [
                1.5 * (0.2 * t).sin() + chatter,
                0.3 * (0.5 * t).cos() + 0.005 * (2.0 * PI * 230.0 * t).sin(),
            ],
            qd_rad_s: [
                0.3 * (0.2 * t).cos() + 0.002 * (2.0 * PI * 90.0 * t).sin(),
                0.004 * (2.0 * PI * 120.0 * t).sin(),
            ],
            s: [(2.0 * PI * 3.0 * t).sin().round(), 0.2],
            d: [1e-3 * (1.0 + (tick % 5) as f64), 0.5],
            region: [if in_dz { 2 } else { (tick % 4) as u8 }, 1],
            in_dead_zone: [in_dz, false],
            xy_m: [0.4, -0.15 + 1e-6 * (tick % 1000) as f64],
            xy_ref_m: [0.4, -0.15],
            ..TickRecord::default()
        }
    }

    fn whole(n: u64, move_end_tick: u64) -> (RunMetrics, RunAccumulator) {
        let cfg = MetricsConfig::default();
        let mut acc = RunAccumulator::new(&cfg, PERIOD_S, move_end_tick);
        let records: Vec<TickRecord> = (0..n).map(record).collect();
        for r in &records {
            acc.push(*r);
            assert!(acc.held() <= CAPACITY_TICKS);
        }
        let trace = Trace {
            period_s: PERIOD_S,
            move_end_tick,
            records,
        };
        (run_metrics(&trace, &cfg), acc)
    }

    #[test]
    fn a_run_within_one_chunk_is_run_metrics_itself() {
        for n in [1, 20, 3001, (CHUNK_TICKS + OVERLAP_TICKS - 1) as u64] {
            let (want, acc) = whole(n, 2000);
            assert!(!acc.is_combined(), "{n}");
            assert_eq!(acc.metrics(), Some(want), "{n} ticks");
        }
        let acc = RunAccumulator::new(&MetricsConfig::default(), PERIOD_S, 2000);
        assert_eq!(acc.metrics(), None);
    }

    #[test]
    fn a_long_run_is_combined_exactly_except_the_high_pass_to_rounding() {
        // Two full chunks and a part of a third; the move ends in the second.
        let n = (2 * CHUNK_TICKS + 12_345) as u64;
        let (want, acc) = whole(n, 70_000);
        assert!(acc.is_combined());
        assert_eq!(acc.ticks(), n);
        let got = acc.metrics().expect("a run");
        for (g, w) in got.axes.iter().zip(&want.axes) {
            let exact = |m: &AxisMetrics| {
                (
                    m.rms_e_mrad,
                    m.max_e_mrad,
                    m.tv_u_v_per_s,
                    m.s_sign_changes_per_s,
                    m.mean_d_in_dead_zone,
                    m.dead_zone_share,
                )
            };
            assert_eq!(exact(g), exact(w));
            for (a, b) in [
                (g.hp_rms_u_mv, w.hp_rms_u_mv),
                (g.hp_rms_qd_mrad_s, w.hp_rms_qd_mrad_s),
            ] {
                assert!(b > 1e-3, "the signal has chattering to measure: {b}");
                assert!((a - b).abs() <= 1e-9 * b, "{a} against {b}");
            }
        }
        assert_eq!(got.end_error_mm_move, want.end_error_mm_move);
        assert_eq!(got.end_error_mm_final, want.end_error_mm_final);
        assert_eq!(got.region_shares, want.region_shares);
        // Asking twice (the monitor's lines do) changes nothing.
        assert_eq!(acc.metrics(), Some(got));
    }

    #[test]
    fn memory_is_allocated_once() {
        let mut acc = RunAccumulator::new(&MetricsConfig::default(), PERIOD_S, 2000);
        let capacity = acc.buf.capacity();
        for tick in 0..(3 * CHUNK_TICKS) as u64 {
            acc.push(record(tick));
        }
        assert_eq!(acc.buf.capacity(), capacity, "the chunk never reallocates");
        assert!(acc.held() <= CAPACITY_TICKS);
    }
}
