//! The headless monitor: one line per second — text, or a JSON object with `--json` — and a final
//! line with the whole run's metrics when the run ends.

use bus::messages::LinkCounters;
use monitor::live::AlarmKind;
use monitor::{LiveMonitor, Percentiles, RunMetrics};
use serde::Serialize;

use super::view::ProcessRow;

fn region_name(code: u8) -> &'static str {
    controller::Region::from_code(code).map_or("?", controller::Region::name)
}

/// One window as a line of text.
pub fn text_line(live: &LiveMonitor, t_s: f64) -> String {
    let w = live.window();
    let totals = live.totals();
    let mut line = format!("{t_s:7.1} s  tick {:>7}", totals.last_tick.unwrap_or(0));
    for (i, a) in w.axes.iter().enumerate() {
        match a.metrics {
            Some(m) => line.push_str(&format!(
                " | axis {} e {:.3} mrad  hp-u {:.4} mV  tv {:.3} V/s  s± {:.0}/s  {}{}",
                i + 1,
                m.rms_e_mrad,
                m.hp_rms_u_mv,
                m.tv_u_v_per_s,
                m.s_sign_changes_per_s,
                region_name(a.region),
                if a.chattering_rising { " RISING" } else { "" }
            )),
            None => line.push_str(&format!(" | axis {} -", i + 1)),
        }
    }
    line.push_str(&format!(
        " | latency p50 {:.0} p99 {:.0} µs  jitter p99 {:.0} µs  misses {} ({:.1}/s)  missing {}",
        w.latency_us.p50_us,
        w.latency_us.p99_us,
        w.jitter_us.p99_us,
        totals.deadline_misses,
        w.deadline_misses_per_s,
        totals.missing_ticks
    ));
    let active: Vec<&str> = AlarmKind::ALL
        .iter()
        .filter(|k| live.alarms().is_active(**k))
        .map(|k| k.label())
        .collect();
    if !active.is_empty() {
        line.push_str(&format!("  ALARM: {}", active.join(", ")));
    }
    line
}

#[derive(Serialize)]
struct AxisLine {
    #[serde(flatten)]
    metrics: Option<monitor::AxisMetrics>,
    region: &'static str,
    chattering_rising: bool,
}

#[derive(Serialize)]
struct ProcessLine<'a> {
    name: &'a str,
    alive: bool,
    pid: u32,
    state: &'a str,
    core: i32,
    policy: &'a str,
    cpu_percent: f64,
    loop_allocations: u64,
}

#[derive(Serialize)]
struct WindowLine<'a> {
    r#type: &'static str,
    t_s: f64,
    tick: Option<u64>,
    /// The law the newest command names.
    law: &'a str,
    window_ticks: usize,
    axes: [AxisLine; 2],
    latency_us: Percentiles,
    jitter_us: Percentiles,
    deadline_misses_per_s: f64,
    totals: monitor::live::Totals,
    dropped: u64,
    alarms_active: Vec<AlarmKind>,
    processes: Vec<ProcessLine<'a>>,
    plant: PlantLine<'a>,
}

#[derive(Serialize)]
struct PlantLine<'a> {
    fault: bool,
    causes: &'a [&'static str],
    summary: &'a str,
    link: Option<LinkLine>,
}

#[derive(Serialize)]
struct LinkLine {
    drive_state: u32,
    #[serde(flatten)]
    counters: LinkCounters,
    state_to_publish_p99_us: f64,
    state_to_command_p99_us: f64,
}

fn plant_line(p: &super::PlantView) -> PlantLine<'_> {
    PlantLine {
        fault: p.fault,
        causes: &p.causes,
        summary: &p.line,
        link: p.link.map(|l| LinkLine {
            drive_state: l.drive_state,
            counters: LinkCounters::from(&l),
            state_to_publish_p99_us: l.state_to_publish_p99_ns as f64 / 1e3,
            state_to_command_p99_us: l.state_to_command_p99_ns as f64 / 1e3,
        }),
    }
}

fn processes(rows: &[ProcessRow]) -> Vec<ProcessLine<'_>> {
    rows.iter()
        .map(|p| ProcessLine {
            name: p.name,
            alive: p.alive,
            pid: p.pid,
            state: p.state,
            core: p.core,
            policy: &p.policy,
            cpu_percent: p.cpu_percent,
            loop_allocations: p.loop_allocations,
        })
        .collect()
}

/// One window as a JSON object on one line.
pub fn json_line(
    live: &LiveMonitor,
    t_s: f64,
    law: &str,
    rows: &[ProcessRow],
    dropped: u64,
    plant: &super::PlantView,
) -> String {
    let w = live.window();
    let line = WindowLine {
        r#type: "window",
        t_s,
        tick: live.totals().last_tick,
        law,
        window_ticks: w.ticks,
        axes: [0, 1].map(|i| AxisLine {
            metrics: w.axes[i].metrics,
            region: region_name(w.axes[i].region),
            chattering_rising: w.axes[i].chattering_rising,
        }),
        latency_us: w.latency_us,
        jitter_us: w.jitter_us,
        deadline_misses_per_s: w.deadline_misses_per_s,
        totals: live.totals(),
        dropped,
        alarms_active: AlarmKind::ALL
            .iter()
            .copied()
            .filter(|k| live.alarms().is_active(*k))
            .collect(),
        processes: processes(rows),
        plant: plant_line(plant),
    };
    serde_json::to_string(&line).unwrap_or_default()
}

#[derive(Serialize)]
struct FinalLine<'a> {
    r#type: &'static str,
    /// The whole run's metrics: the keys of `scara simulate --json`.
    #[serde(flatten)]
    run: Option<RunMetrics>,
    totals: monitor::live::Totals,
    dropped: u64,
    latency_us: Percentiles,
    jitter_us: Percentiles,
    alarms_raised: Vec<(AlarmKind, u64)>,
    processes: Vec<ProcessLine<'a>>,
    plant: PlantLine<'a>,
}

/// The whole run's figures as one JSON line.
pub fn final_json(
    live: &LiveMonitor,
    rows: &[ProcessRow],
    dropped: u64,
    plant: &super::PlantView,
) -> String {
    let line = FinalLine {
        r#type: "final",
        run: live.run_metrics(),
        totals: live.totals(),
        dropped,
        latency_us: live.latency_total().percentiles(),
        jitter_us: live.jitter_total().percentiles(),
        alarms_raised: AlarmKind::ALL
            .iter()
            .map(|k| (*k, live.alarms().raised(*k)))
            .collect(),
        processes: processes(rows),
        plant: plant_line(plant),
    };
    serde_json::to_string(&line).unwrap_or_default()
}

/// The whole run's figures as text: a line and the metrics table.
pub fn final_text(live: &LiveMonitor, law: &str) -> String {
    let totals = live.totals();
    let mut out = format!(
        "final: {} ticks seen, {} missing, {} deadline misses; alarms raised: {}\n",
        totals.ticks,
        totals.missing_ticks,
        totals.deadline_misses,
        AlarmKind::ALL
            .iter()
            .map(|k| format!("{} {}", k.label(), live.alarms().raised(*k)))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(m) = live.run_metrics() {
        out.push_str(&report::table::metrics_table(&[(law, &m)]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::messages::LinkStatus;

    #[test]
    fn a_link_line_keeps_the_counters_flat_in_the_order_of_the_wire_message() {
        let view = super::super::PlantView {
            link: Some(LinkStatus {
                drive_state: 2,
                received: 3000,
                consecutive_losses: 9,
                clamped_ticks: 5,
                state_to_publish_p99_ns: 31_500,
                state_to_command_p99_ns: 72_000,
                ..LinkStatus::default()
            }),
            ..Default::default()
        };
        let json = serde_json::to_string(&plant_line(&view).link).unwrap_or_default();
        assert_eq!(
            json,
            "{\"drive_state\":2,\"received\":3000,\"lost\":0,\"duplicates\":0,\"reordered\":0,\
             \"corrupt\":0,\"foreign\":0,\"max_consecutive_losses\":0,\"clamped_ticks\":5,\
             \"state_to_publish_p99_us\":31.5,\"state_to_command_p99_us\":72.0}"
        );
    }
}
