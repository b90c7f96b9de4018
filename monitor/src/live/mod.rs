//! The live monitor's core: per-tick records in, sliding-window figures out. The same metric
//! functions as the offline run (`crate::metrics`), applied to the last `window_s` seconds, so a
//! live figure and an offline one agree by construction; plus the loop's timing over the window,
//! the time spent in each law region, the history the plots draw, and the alarms.
//!
//! Pure: the shell feeds it what arrived on the bus (as plain records) and calls [`LiveMonitor::refresh`]
//! a few times a second; no clock, no I/O.

mod alarms;
mod config;

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

pub use alarms::{AlarmEvent, AlarmKind, Alarms};
pub use config::MonitorConfig;

use crate::metrics::accumulate::RunAccumulator;
use crate::metrics::{
    AxisColumns, AxisMetrics, RunMetrics, axis_metrics, config::MetricsConfig, highpass::HighPass,
};
use crate::timing::{Durations, Percentiles};
use crate::trace::TickRecord;

/// Region codes the monitor keeps time for (controller region codes are below this).
pub const REGION_SLOTS: usize = 8;

/// The timestamps and plant status that travel with one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TickTiming {
    /// When the tick was due (ns).
    pub t_deadline_ns: u64,
    /// When the plant sampled (ns).
    pub t_sample_ns: u64,
    /// When the controller took the sample (ns).
    pub t_woke_ns: u64,
    /// When the controller sent the command (ns).
    pub t_sent_ns: u64,
    /// The plant's status bits of this tick's joint state.
    pub plant_status: u32,
    /// Whether the plant held the previous command at this tick (a deadline miss).
    pub deadline_missed: bool,
}

/// The chattering of one axis over the window.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WindowAxis {
    /// The metrics of the window (same definitions as the run's).
    pub metrics: Option<AxisMetrics>,
    /// Whether the high-pass RMS of u rose by half or more since the previous window.
    pub chattering_rising: bool,
    /// The region of the latest tick (controller code).
    pub region: u8,
}

/// The figures of the latest window.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WindowFigures {
    /// Ticks in the window.
    pub ticks: usize,
    /// Axis 1, axis 2.
    pub axes: [WindowAxis; 2],
    /// Sample→command sent over the window.
    pub latency_us: Percentiles,
    /// Plant wake-up lateness over the window.
    pub jitter_us: Percentiles,
    /// Deadline misses per second over the window.
    pub deadline_misses_per_s: f64,
}

/// What the monitor has counted since it started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Totals {
    /// Ticks seen.
    pub ticks: u64,
    /// The newest tick seen.
    pub last_tick: Option<u64>,
    /// Ticks never seen between the first and the newest (dropped by the monitor's buffers, or
    /// never answered).
    pub missing_ticks: u64,
    /// Ticks the plant held the previous command.
    pub deadline_misses: u64,
}

/// The live monitor. See the module doc.
#[derive(Debug, Clone)]
pub struct LiveMonitor {
    cfg: MonitorConfig,
    metrics_cfg: MetricsConfig,
    period_s: f64,
    move_end_tick: u64,
    highpass: Option<HighPass>,
    history: VecDeque<(TickRecord, TickTiming)>,
    history_len: usize,
    window_len: usize,
    /// One refresh period (`1 / refresh_hz`) in ticks: the alarms are judged at least this often
    /// in the run's own time, however fast the ticks come (a lockstep run outruns the clock).
    refresh_ticks: usize,
    ticks_since_refresh: usize,
    run: RunAccumulator,
    region_ticks: [[u64; REGION_SLOTS]; 2],
    totals: Totals,
    latency_total: Durations,
    jitter_total: Durations,
    /// The window's distributions, cleared and refilled at each refresh (allocated once).
    latency_window: Durations,
    jitter_window: Durations,
    window: WindowFigures,
    previous_hp_rms_u_mv: [Option<f64>; 2],
    alarms: Alarms,
}

impl LiveMonitor {
    /// A monitor for a loop of `period_s`, whose move ends at `move_end_tick`.
    pub fn new(
        cfg: &MonitorConfig,
        metrics: &MetricsConfig,
        period_s: f64,
        move_end_tick: u64,
    ) -> Self {
        let ticks = |s: f64| ((s / period_s).round() as usize).max(1);
        Self {
            cfg: cfg.clone(),
            metrics_cfg: *metrics,
            period_s,
            move_end_tick,
            highpass: HighPass::new(metrics, period_s).ok(),
            history: VecDeque::with_capacity(ticks(cfg.history_s) + 1),
            history_len: ticks(cfg.history_s),
            window_len: ticks(cfg.window_s),
            refresh_ticks: ticks(1.0 / cfg.refresh_hz),
            ticks_since_refresh: 0,
            run: RunAccumulator::new(metrics, period_s, move_end_tick),
            region_ticks: [[0; REGION_SLOTS]; 2],
            totals: Totals::default(),
            latency_total: Durations::new(),
            jitter_total: Durations::new(),
            latency_window: Durations::new(),
            jitter_window: Durations::new(),
            window: WindowFigures::default(),
            previous_hp_rms_u_mv: [None; 2],
            alarms: Alarms::default(),
        }
    }

    /// Takes in one tick (a joint state and the command that answered it).
    pub fn push(&mut self, record: TickRecord, timing: TickTiming) {
        if let Some(last) = self.totals.last_tick {
            if record.tick > last + 1 {
                self.totals.missing_ticks += record.tick - last - 1;
            } else if record.tick <= last {
                // A new run under the same system name (or a restart): start over.
                self.reset();
            }
        }
        self.totals.ticks += 1;
        self.ticks_since_refresh += 1;
        self.totals.last_tick = Some(record.tick);
        if timing.deadline_missed {
            self.totals.deadline_misses += 1;
        }
        for axis in 0..2 {
            let slot = usize::from(record.region[axis]).min(REGION_SLOTS - 1);
            self.region_ticks[axis][slot] += 1;
        }
        if timing.t_sent_ns > 0 {
            self.latency_total
                .record_ns(timing.t_sent_ns.saturating_sub(timing.t_sample_ns));
        }
        if timing.t_deadline_ns > 0 && timing.t_sample_ns != timing.t_deadline_ns {
            self.jitter_total
                .record_ns(timing.t_sample_ns.saturating_sub(timing.t_deadline_ns));
        }
        self.run.push(record);
        if self.history.len() == self.history_len {
            self.history.pop_front();
        }
        self.history.push_back((record, timing));
    }

    fn reset(&mut self) {
        let (cfg, metrics, period_s, move_end) = (
            self.cfg.clone(),
            self.metrics_cfg,
            self.period_s,
            self.move_end_tick,
        );
        *self = Self::new(&cfg, &metrics, period_s, move_end);
    }

    /// Whether a refresh period of the run's own ticks has passed since the last
    /// [`Self::refresh`]: the shell refreshes then too, between its clock's refreshes, so that
    /// no window goes unjudged when ticks arrive faster than real time or in a burst.
    pub fn refresh_due(&self) -> bool {
        self.ticks_since_refresh >= self.refresh_ticks
    }

    /// Recomputes the window's figures and checks the alarms; returns the alarms that changed.
    pub fn refresh(&mut self) -> Vec<AlarmEvent> {
        self.ticks_since_refresh = 0;
        let n = self.history.len().min(self.window_len);
        let start = self.history.len() - n;
        let window: Vec<TickRecord> = self.history.iter().skip(start).map(|(r, _)| *r).collect();
        let (latency, jitter) = (&mut self.latency_window, &mut self.jitter_window);
        latency.clear();
        jitter.clear();
        let mut misses = 0u64;
        for (_, t) in self.history.iter().skip(start) {
            if t.t_sent_ns > 0 {
                latency.record_ns(t.t_sent_ns.saturating_sub(t.t_sample_ns));
            }
            if t.t_deadline_ns > 0 && t.t_sample_ns != t.t_deadline_ns {
                jitter.record_ns(t.t_sample_ns.saturating_sub(t.t_deadline_ns));
            }
            misses += u64::from(t.deadline_missed);
        }
        let columns = AxisColumns::from_records(&window);
        let mut axes = [WindowAxis::default(); 2];
        for axis in 0..2 {
            let metrics = self
                .highpass
                .as_ref()
                .filter(|_| n > 0)
                .map(|hp| axis_metrics(&columns[axis].series(), self.period_s, hp));
            let rising = match (metrics, self.previous_hp_rms_u_mv[axis]) {
                (Some(m), Some(prev)) => m.hp_rms_u_mv > 1.5 * prev && m.hp_rms_u_mv > 1e-3,
                _ => false,
            };
            if let Some(m) = metrics
                && n >= self.window_len
            {
                self.previous_hp_rms_u_mv[axis] = Some(m.hp_rms_u_mv);
            }
            axes[axis] = WindowAxis {
                metrics,
                chattering_rising: rising,
                region: window.last().map_or(0, |r| r.region[axis]),
            };
        }
        let seconds = n as f64 * self.period_s;
        self.window = WindowFigures {
            ticks: n,
            axes,
            latency_us: latency.percentiles(),
            jitter_us: jitter.percentiles(),
            deadline_misses_per_s: if seconds > 0.0 {
                misses as f64 / seconds
            } else {
                0.0
            },
        };
        let mut events = Vec::new();
        if n == 0 {
            return events;
        }
        for (axis, kind) in [
            (0, AlarmKind::ChatteringAxis1),
            (1, AlarmKind::ChatteringAxis2),
        ] {
            if let Some(m) = axes[axis].metrics {
                events.extend(
                    self.alarms
                        .check(kind, m.hp_rms_u_mv, self.cfg.alarm_hp_rms_u_mv),
                );
            }
        }
        if self.warmed_up(start) {
            events.extend(self.alarms.check(
                AlarmKind::Latency,
                self.window.latency_us.p99_us,
                self.cfg.alarm_latency_p99_us,
            ));
        }
        events.extend(self.alarms.check(
            AlarmKind::DeadlineMisses,
            self.window.deadline_misses_per_s,
            self.cfg.alarm_deadline_misses_per_s,
        ));
        events
    }

    /// Whether the window starting at `history[start]` is past the run's warm-up: its oldest tick
    /// is at least one window (`window_s`) into the run, counted in the run's own ticks. The first
    /// window of a fresh set holds its cold start (page faults, cold caches: ~1 ms latencies for
    /// the first commands); the latency alarm does not judge it. Its figures are still shown, and a
    /// monitor that attaches mid-run judges from its first window.
    fn warmed_up(&self, start: usize) -> bool {
        self.history
            .get(start)
            .is_some_and(|(r, _)| r.tick >= self.window_len as u64)
    }

    /// The latest window's figures (as of the last [`Self::refresh`]).
    pub fn window(&self) -> &WindowFigures {
        &self.window
    }

    /// The ticks the plots show, oldest first.
    pub fn history(&self) -> impl Iterator<Item = &(TickRecord, TickTiming)> {
        self.history.iter()
    }

    /// Time spent in each region code so far, per axis (s), for the codes visited.
    pub fn region_time_s(&self, axis: usize) -> Vec<(u8, f64)> {
        self.region_ticks[axis.min(1)]
            .iter()
            .enumerate()
            .filter(|(_, n)| **n > 0)
            .map(|(code, n)| (code as u8, *n as f64 * self.period_s))
            .collect()
    }

    /// The metrics of the whole run so far, in bounded memory: for a run that fits one chunk
    /// (61 s at 1 kHz) the same function as `scara simulate`'s, bit for bit; for a longer run
    /// combined per chunk ([`RunAccumulator`]).
    pub fn run_metrics(&self) -> Option<RunMetrics> {
        self.run.metrics()
    }

    /// Sample→command latency since the monitor started.
    pub fn latency_total(&self) -> &Durations {
        &self.latency_total
    }

    /// Plant wake-up lateness since the monitor started.
    pub fn jitter_total(&self) -> &Durations {
        &self.jitter_total
    }

    /// What has been counted.
    pub fn totals(&self) -> Totals {
        self.totals
    }

    /// The alarms.
    pub fn alarms(&self) -> &Alarms {
        &self.alarms
    }

    /// The configuration.
    pub fn config(&self) -> &MonitorConfig {
        &self.cfg
    }

    /// The tick period (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::Trace;

    fn record(tick: u64, u: f64, region: u8) -> TickRecord {
        TickRecord {
            tick,
            t_s: tick as f64 * 1e-3,
            e_rad: [1e-3, -1e-3],
            s: [if tick.is_multiple_of(2) { 1e-3 } else { -1e-3 }, 1e-3],
            u_v: [u, 0.0],
            region: [region, 0],
            ..TickRecord::default()
        }
    }

    fn timing(tick: u64, latency_ns: u64, missed: bool) -> TickTiming {
        let t = 1_000_000_000 + tick * 1_000_000;
        TickTiming {
            t_deadline_ns: t,
            t_sample_ns: t + 20_000,
            t_woke_ns: t + 30_000,
            t_sent_ns: t + 20_000 + latency_ns,
            plant_status: 0,
            deadline_missed: missed,
        }
    }

    fn monitor() -> LiveMonitor {
        LiveMonitor::new(
            &MonitorConfig::default(),
            &MetricsConfig::default(),
            1e-3,
            2000,
        )
    }

    #[test]
    fn window_figures_are_the_offline_metrics_of_the_last_second() {
        let mut m = monitor();
        let records: Vec<TickRecord> = (0..3000)
            .map(|k| record(k, if k % 2 == 0 { 0.1 } else { -0.1 }, 3))
            .collect();
        for r in &records {
            m.push(*r, timing(r.tick, 40_000, false));
        }
        m.refresh();
        let w = m.window();
        assert_eq!(w.ticks, 1000);
        let last_second = AxisColumns::from_records(&records[2000..]);
        let hp = HighPass::new(&MetricsConfig::default(), 1e-3).unwrap();
        let expected = axis_metrics(&last_second[0].series(), 1e-3, &hp);
        assert_eq!(
            w.axes[0].metrics,
            Some(expected),
            "the same function on the same slice"
        );
        assert!((w.axes[0].metrics.unwrap().tv_u_v_per_s - 0.2 * 999.0).abs() < 1e-9);
        assert!((w.latency_us.p50_us - 40.0).abs() < 0.1);
        assert!((w.jitter_us.p50_us - 20.0).abs() < 0.1);
        // The whole run: exactly the offline metrics of the same trace.
        let trace = Trace {
            period_s: 1e-3,
            move_end_tick: 2000,
            records,
        };
        assert_eq!(
            m.run_metrics(),
            Some(crate::metrics::run_metrics(
                &trace,
                &MetricsConfig::default()
            ))
        );
        assert_eq!(m.region_time_s(0), vec![(3, 3.0)]);
    }

    #[test]
    fn gaps_misses_and_alarms_are_counted() {
        let mut m = monitor();
        // Past the run's first second: the latency alarm judges warmed-up windows only.
        for k in (1000..2000).filter(|k| k % 100 != 99) {
            m.push(record(k, 0.0, 0), timing(k, 600_000, k % 10 == 0));
        }
        let events = m.refresh();
        assert_eq!(m.totals().missing_ticks, 9);
        assert_eq!(m.totals().deadline_misses, 100);
        assert!(
            events
                .iter()
                .any(|e| e.kind == AlarmKind::Latency && e.raised),
            "{events:?}"
        );
        assert!(
            events
                .iter()
                .any(|e| e.kind == AlarmKind::DeadlineMisses && e.raised)
        );
        assert!(m.alarms().is_active(AlarmKind::Latency));
        assert!(m.refresh().is_empty(), "still raised: no new event");
    }

    #[test]
    fn the_cold_first_window_shows_its_latency_but_does_not_raise_the_alarm() {
        let mut m = monitor();
        // A fresh set: the first commands take ~1 ms, then the loop settles at 40 µs.
        let latency_ns = |k: u64| if k < 200 { 1_100_000 } else { 40_000 };
        let mut events = Vec::new();
        for k in 0..1000 {
            m.push(record(k, 0.0, 0), timing(k, latency_ns(k), false));
            if k % 100 == 99 {
                events.extend(m.refresh());
            }
        }
        assert!(
            m.window().latency_us.p99_us > 1000.0,
            "the first window's figures are shown: {:?}",
            m.window().latency_us
        );
        for k in 1000..1100 {
            m.push(record(k, 0.0, 0), timing(k, latency_ns(k), false));
        }
        events.extend(m.refresh());
        assert!(
            m.window().latency_us.p99_us > 1000.0,
            "cold ticks still in the window"
        );
        assert!(
            !events.iter().any(|e| e.kind == AlarmKind::Latency),
            "{events:?}"
        );
        assert_eq!(m.alarms().raised(AlarmKind::Latency), 0);
        // A real latency problem later in the run still raises it.
        for k in 1100..3000 {
            let ns = if k >= 2000 { 800_000 } else { 40_000 };
            m.push(record(k, 0.0, 0), timing(k, ns, false));
            if k % 100 == 99 {
                events.extend(m.refresh());
            }
        }
        assert!(
            events
                .iter()
                .any(|e| e.kind == AlarmKind::Latency && e.raised),
            "{events:?}"
        );
        assert_eq!(m.alarms().raised(AlarmKind::Latency), 1);
    }

    #[test]
    fn a_monitor_attached_mid_run_judges_its_first_window() {
        let mut m = monitor();
        for k in 50_000..51_000 {
            m.push(record(k, 0.0, 0), timing(k, 800_000, false));
        }
        m.refresh();
        assert!(m.alarms().is_active(AlarmKind::Latency));
    }

    #[test]
    fn chattering_that_rises_is_flagged_and_trips_its_alarm() {
        let mut m = monitor();
        for k in 0..1000 {
            m.push(
                record(k, 0.0001 * (k % 2) as f64, 3),
                timing(k, 30_000, false),
            );
        }
        m.refresh();
        assert!(!m.window().axes[0].chattering_rising);
        assert!(!m.alarms().is_active(AlarmKind::ChatteringAxis1));
        for k in 1000..2000 {
            m.push(record(k, 0.1 * (k % 2) as f64, 1), timing(k, 30_000, false));
        }
        let events = m.refresh();
        assert!(m.window().axes[0].chattering_rising);
        assert!(
            events
                .iter()
                .any(|e| e.kind == AlarmKind::ChatteringAxis1 && e.raised)
        );
        assert_eq!(m.window().axes[0].region, 1);
    }

    #[test]
    fn a_tick_going_back_starts_a_new_run() {
        let mut m = monitor();
        for k in 0..500 {
            m.push(record(k, 0.0, 0), timing(k, 30_000, false));
        }
        m.push(record(0, 0.0, 0), timing(0, 30_000, false));
        assert_eq!(m.totals().ticks, 1);
        assert_eq!(m.run.ticks(), 1);
    }

    /// A lockstep run outruns the shell's clock: a chattering burst that begins and ends between
    /// two of its wall-clock refreshes is still judged, because the shell also refreshes when a
    /// refresh period of ticks has passed (`refresh_due`).
    #[test]
    fn a_burst_between_two_clock_refreshes_is_judged_on_the_runs_own_ticks() {
        let u_v = |k: u64| match (800..1900).contains(&k) {
            true if k.is_multiple_of(2) => 0.2,
            true => -0.2,
            false => 0.0,
        };
        let mut m = monitor();
        assert!(!m.refresh_due(), "nothing pushed yet");
        let mut events = Vec::new();
        let mut refreshes = 0;
        // 3 s of ticks: quiet, a 1.1 s chattering burst, quiet again; all between two clock
        // refreshes, so only `refresh_due` refreshes.
        for k in 0..3000 {
            m.push(record(k, u_v(k), 0), timing(k, 40_000, false));
            if m.refresh_due() {
                events.extend(m.refresh());
                refreshes += 1;
            }
        }
        assert_eq!(refreshes, 30, "one refresh per 100 ticks (10 Hz at 1 kHz)");
        assert!(!m.refresh_due(), "a refresh starts the count again");
        assert_eq!(
            m.alarms().raised(AlarmKind::ChatteringAxis1),
            1,
            "{events:?}"
        );
        assert!(
            !m.alarms().is_active(AlarmKind::ChatteringAxis1),
            "cleared once the burst left the window"
        );
        // The same ticks refreshed only at the end (what the clock alone did): never judged.
        let mut late = monitor();
        for k in 0..3000 {
            late.push(record(k, u_v(k), 0), timing(k, 40_000, false));
        }
        assert!(late.refresh_due());
        late.refresh();
        assert_eq!(late.alarms().raised(AlarmKind::ChatteringAxis1), 0);
    }
}
