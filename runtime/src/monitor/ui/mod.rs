//! The monitor's terminal UI (ratatui): draws one [`Screen`].
//!
//! ```text
//! ┌ header: system · law · mode · status ─ tick / run ticks ━━━━──── · recording · drops ────┐
//! ┌ axis 1 · fuzzy ───────── ▲ RISING  ALARM ┐┌ axis 2 · proportional ───────────────────────┐
//! │ time in fuzzy 2.9 s 96 % · outside ...   ││ ...                                          │
//! │ last 1 s: HP RMS u 0.0186 mV (alarm > 5) ││                                              │
//! │ TV u · s flips · RMS e                   ││                                              │
//! │ e ⣀⡠⠤⠒  │ phase plane ─s=0 ─ε            ││                                              │
//! │ s ⠉⠑⠢⣀  │  (e, ė) with the switching     ││                                              │
//! │ D ⢀⡀⠤⠤  │  line and the dead-zone lines  ││                                              │
//! │ u ⠤⠤⠒⠒  │                                ││                                              │
//! └──────────────────────────────────────────┘└──────────────────────────────────────────────┘
//! ┌ timing ─────────────────────┐┌ processes ───────────────────────────────────────────────┐
//! │ p50 p99 p99.9 max, window   │└──────────────────────────────────────────────────────────┘
//! │ and run; misses; lost;      │┌ alarms ──────────────────────────────────────────────────┐
//! │ latency histogram           ││ kinds ×count, latest log lines                           │
//! └─────────────────────────────┘└──────────────────────────────────────────────────────────┘
//!  q quit monitor · Ctrl-C stop the set · e e-stop · r reset · space pause/resume · m move-to · l law
//! ```
//!
//! Below 100×32 the layout is compact: fewer series per axis, the process table drops columns,
//! the alarms take one line above the footer. Every number comes from the screen and the live
//! core; nothing received yet draws "waiting for the set".

mod alarms;
mod axis;
mod format;
mod plot;
mod processes;
mod timing;

use monitor::{TickRecord, TickTiming};
use ratatui::Frame;
use ratatui::layout::{Alignment, Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::view::Screen;
use format::{percent, short};

/// The history the plots draw, oldest first.
type History<'a> = [&'a (TickRecord, TickTiming)];

/// The smallest terminal that gets the full layout.
const FULL: (u16, u16) = (100, 32);

/// Draws `screen` into the whole frame.
pub fn draw(frame: &mut Frame, screen: &Screen) {
    let area = frame.area();
    if area.width == 0 || area.height == 0 {
        return;
    }
    let history: Vec<&(TickRecord, TickTiming)> = screen.live.history().collect();
    let full = area.width >= FULL.0 && area.height >= FULL.1;
    let header_rows = if area.height >= 8 { 2 } else { 1 };
    let strip_rows = u16::from(!full && area.height >= 10);
    let [header, body, strip, footer] = Layout::vertical([
        Constraint::Length(header_rows),
        Constraint::Fill(1),
        Constraint::Length(strip_rows),
        Constraint::Length(1),
    ])
    .areas(area);
    draw_header(frame, header, screen);
    draw_footer(frame, footer, screen);
    if strip_rows > 0 {
        alarms::draw_strip(frame, strip, screen);
    }

    // Axes above, timing, processes and alarms below.
    let bottom_rows = if full {
        (body.height * 13 / 37).clamp(10, 16)
    } else {
        body.height * 9 / 20
    };
    let [axes, bottom] =
        Layout::vertical([Constraint::Fill(1), Constraint::Length(bottom_rows)]).areas(body);
    if screen.live.totals().ticks == 0 || history.is_empty() {
        draw_waiting(frame, axes, screen);
    } else {
        let [axis1, axis2] = if axes.width >= 70 || axes.height < 16 {
            Layout::horizontal([Constraint::Fill(1); 2]).areas(axes)
        } else {
            Layout::vertical([Constraint::Fill(1); 2]).areas(axes)
        };
        axis::draw(frame, axis1, screen, &history, 0);
        axis::draw(frame, axis2, screen, &history, 1);
    }

    let timing_width = if full {
        53
    } else if bottom.width >= 80 {
        (bottom.width * 11 / 20).max(44)
    } else {
        bottom.width * 3 / 5
    };
    let [timing_area, right] =
        Layout::horizontal([Constraint::Length(timing_width), Constraint::Fill(1)]).areas(bottom);
    timing::draw(frame, timing_area, screen);
    if full {
        let process_rows = (screen.processes.len() as u16 + 3).min(right.height.saturating_sub(3));
        let [process_area, alarm_area] =
            Layout::vertical([Constraint::Length(process_rows), Constraint::Fill(1)]).areas(right);
        processes::draw(frame, process_area, screen);
        alarms::draw(frame, alarm_area, screen);
    } else {
        processes::draw(frame, right, screen);
    }
}

/// System, law, mode and status; tick and progress, recording, monitor drops.
fn draw_header(frame: &mut Frame, area: Rect, screen: &Screen) {
    let first = run_line(screen);
    let lines = if area.height >= 2 {
        vec![first, progress_line(screen, area.width)]
    } else {
        vec![first]
    };
    frame.render_widget(Paragraph::new(lines), area);
}

/// The header's first line: system, law, mode, status and the plant side (red on a fault).
fn run_line(screen: &Screen) -> Line<'static> {
    let dim = Style::new().fg(Color::Gray);
    Line::from(vec![
        Span::styled(
            " SCARA monitor ",
            Style::new().fg(Color::Black).bg(Color::Cyan).bold(),
        ),
        Span::styled(" system ", dim),
        Span::styled(screen.system.to_owned(), Style::new().bold()),
        Span::styled(" · law ", dim),
        Span::styled(
            screen.law.to_owned(),
            Style::new().fg(Color::LightCyan).bold(),
        ),
        Span::styled(" · ", dim),
        Span::raw(screen.mode.to_owned()),
        Span::styled(" · ", dim),
        Span::styled(
            screen.status.to_owned(),
            Style::new().fg(Color::Yellow).bold(),
        ),
        Span::styled(" · ", dim),
        Span::styled(
            screen.plant.to_owned(),
            if screen.plant_fault {
                Style::new().fg(Color::White).bg(Color::Red).bold()
            } else {
                Style::new()
            },
        ),
    ])
}

/// The header's second line: the tick (with a progress bar as wide as `width` allows when the
/// run's length is known), the recording, the monitor's drops.
fn progress_line(screen: &Screen, width: u16) -> Line<'static> {
    let dim = Style::new().fg(Color::Gray);
    let totals = screen.live.totals();
    let mut second = vec![Span::styled(" tick ", dim)];
    let last = totals
        .last_tick
        .map_or_else(|| "–".to_owned(), |t| t.to_string());
    if screen.run_ticks == u64::MAX {
        // An idle set (`scara launch --idle`): no end to show progress towards.
        second.push(Span::styled(format!("{last} (idle)"), Style::new().bold()));
    } else if screen.run_ticks > 0 {
        second.push(Span::styled(
            format!("{last} / {}", screen.run_ticks),
            Style::new().bold(),
        ));
        let done = totals
            .last_tick
            .map_or(0.0, |t| (t + 1) as f64 / screen.run_ticks as f64)
            .clamp(0.0, 1.0);
        let cells: usize = if width >= FULL.0 { 24 } else { 10 };
        let filled = ((done * cells as f64).round() as usize).min(cells);
        second.push(Span::raw(" "));
        second.push(Span::styled(
            "━".repeat(filled),
            Style::new().fg(Color::LightGreen),
        ));
        second.push(Span::styled(
            "─".repeat(cells - filled),
            Style::new().fg(Color::DarkGray),
        ));
        second.push(Span::raw(format!(" {}", percent(done))));
    } else {
        second.push(Span::styled(last, Style::new().bold()));
    }
    second.push(Span::styled(" · ", dim));
    match screen.recording {
        Some(file) => {
            second.push(Span::styled(
                "● rec ",
                Style::new().fg(Color::LightRed).bold(),
            ));
            second.push(Span::raw(file.to_owned()));
        }
        None => second.push(Span::styled("not recording", dim)),
    }
    second.push(Span::styled(" · monitor drops ", dim));
    let drops_style = if screen.dropped > 0 {
        Style::new().fg(Color::LightRed).bold()
    } else {
        Style::new()
    };
    second.push(Span::styled(screen.dropped.to_string(), drops_style));
    Line::from(second)
}

/// The keys (handled by the caller) and the monitor's own settings.
fn draw_footer(frame: &mut Frame, area: Rect, screen: &Screen) {
    let cfg = screen.live.config();
    let key = |k: &'static str| Span::styled(k, Style::new().fg(Color::Cyan).bold());
    if let Some(line) = screen.prompt {
        let prompt = Line::from(vec![
            Span::styled(" move-to x y (m): ", Style::new().bold()),
            Span::raw(format!("{line}▏")),
            Span::raw("  "),
            key("Enter"),
            Span::raw(" send · "),
            key("Esc"),
            Span::raw(" cancel"),
        ]);
        frame.render_widget(Paragraph::new(prompt), area);
        return;
    }
    let keys = Line::from(vec![
        key(" q"),
        Span::raw(" quit monitor · "),
        key("Ctrl-C"),
        Span::raw(" stop the set · "),
        key("e"),
        Span::raw(" e-stop · "),
        key("r"),
        Span::raw(" reset · "),
        key("space"),
        Span::raw(" pause/resume · "),
        key("m"),
        Span::raw(" move-to · "),
        key("l"),
        Span::raw(" law"),
    ]);
    let settings = Span::styled(
        format!(
            "window {} s · history {} s · {} Hz ",
            short(cfg.window_s),
            short(cfg.history_s),
            short(cfg.refresh_hz)
        ),
        Style::new().fg(Color::DarkGray),
    );
    let room = keys.width() + settings.width() + 1;
    frame.render_widget(Paragraph::new(keys), area);
    if usize::from(area.width) >= room {
        frame.render_widget(Paragraph::new(settings).alignment(Alignment::Right), area);
    }
}

/// Nothing received yet.
fn draw_waiting(frame: &mut Frame, area: Rect, screen: &Screen) {
    let pad = area.height.saturating_sub(2) / 2;
    let mut lines = vec![Line::default(); usize::from(pad)];
    lines.push(Line::from(Span::styled(
        "waiting for the set — no tick received yet",
        Style::new().fg(Color::Yellow).bold(),
    )));
    lines.push(Line::from(Span::styled(
        screen.status.to_owned(),
        Style::new().fg(Color::Gray),
    )));
    frame.render_widget(Paragraph::new(lines).alignment(Alignment::Center), area);
}

#[cfg(test)]
mod tests {
    use std::f64::consts::TAU;
    use std::time::Instant;

    use monitor::live::AlarmKind;
    use monitor::{LiveMonitor, MetricsConfig, MonitorConfig, TickRecord, TickTiming};
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use ratatui::buffer::Buffer;
    use ratatui::layout::Rect;

    use super::draw;
    use super::format::{duration_us, sig};
    use crate::monitor::view::{ProcessRow, Screen};
    use recording::run_dir::PhasePlaneLines;

    const C_PER_S: f64 = 4.0;

    /// The buffer's text in `area`, one line per row.
    fn text_in(buffer: &Buffer, area: Rect) -> String {
        let mut out = String::new();
        for y in area.top()..area.bottom() {
            for x in area.left()..area.right() {
                out.push_str(buffer[(x, y)].symbol());
            }
            out.push('\n');
        }
        out
    }

    /// The whole buffer's text.
    fn text(buffer: &Buffer) -> String {
        text_in(buffer, buffer.area)
    }

    /// The line of `text` that holds `needle`.
    fn line_with<'a>(text: &'a str, needle: &str) -> &'a str {
        text.lines()
            .find(|l| l.contains(needle))
            .unwrap_or_else(|| panic!("no line with {needle:?} in\n{text}"))
    }

    /// At 120×40: the axis panels take rows 2..26 (header 2 rows, bottom 13, footer 1), axis 1
    /// the left half, axis 2 the right.
    fn axis_panel(buffer: &Buffer, axis: usize) -> String {
        text_in(buffer, Rect::new(60 * axis as u16, 2, 60, 24))
    }

    fn monitor() -> LiveMonitor {
        LiveMonitor::new(
            &MonitorConfig::default(),
            &MetricsConfig::default(),
            1e-3,
            2000,
        )
    }

    /// Tick `k`: smooth e and u with a ±`chatter_v` alternation on u, s alternating about the
    /// switching line, the given regions.
    fn record(k: u64, chatter_v: [f64; 2], region: [u8; 2]) -> TickRecord {
        let t = k as f64 * 1e-3;
        let alt = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        let e = [1e-3 * (TAU * 0.5 * t).sin(), -0.5e-3 * (TAU * t).cos()];
        let s = [C_PER_S * e[0] + 2e-3 * alt, C_PER_S * e[1] - 1e-3 * alt];
        let d = s.map(|s| s.abs() / (C_PER_S * C_PER_S + 1.0).sqrt());
        TickRecord {
            tick: k,
            t_s: t,
            e_rad: e,
            s,
            d,
            u_v: [
                0.8 * (TAU * 0.5 * t).sin() + chatter_v[0] * alt,
                -0.3 * (TAU * t).cos() + chatter_v[1] * alt,
            ],
            region,
            in_dead_zone: region.map(|r| (1..=3).contains(&r)),
            ..TickRecord::default()
        }
    }

    /// Sample→command 30..50 µs, jitter 15 µs; a deadline miss when `missed`.
    fn timing(k: u64, missed: bool) -> TickTiming {
        let deadline = 1_000_000_000 + k * 1_000_000;
        let sample = deadline + 15_000;
        TickTiming {
            t_deadline_ns: deadline,
            t_sample_ns: sample,
            t_woke_ns: sample + 10_000,
            t_sent_ns: sample + 30_000 + (k % 21) * 1_000,
            plant_status: 0,
            deadline_missed: missed,
        }
    }

    fn processes() -> Vec<ProcessRow> {
        let row = |name, alive, pid, core, policy: &str, cpu_percent| ProcessRow {
            name,
            alive,
            pid,
            state: if alive { "running" } else { "faulted" },
            core,
            policy: policy.to_owned(),
            cpu_percent,
            loop_allocations: 0,
            heartbeat_age_ms: 12.0,
        };
        vec![
            row("planner", true, 12438, 0, "SCHED_OTHER", 2.6),
            row("controller", true, 12436, 1, "SCHED_FIFO 81", 3.4),
            row("plant", false, 12440, 1, "SCHED_FIFO 80", 6.6),
        ]
    }

    fn phase_plane() -> [PhasePlaneLines; 2] {
        [
            PhasePlaneLines {
                c_per_s: C_PER_S,
                dead_zone_d: vec![0.006, 0.002],
            },
            PhasePlaneLines {
                c_per_s: C_PER_S,
                dead_zone_d: vec![0.00606],
            },
        ]
    }

    /// Draws `live` with the test's processes and lines into a `width`×`height` terminal.
    fn render(live: &LiveMonitor, width: u16, height: u16) -> Terminal<TestBackend> {
        let processes = processes();
        let lines = phase_plane();
        let log = vec!["00:00:02 raised deadline misses 2/s > 1/s".to_owned()];
        let screen = Screen {
            system: "bench-12435",
            law: "fsmc",
            mode: "realtime",
            live,
            processes: &processes,
            phase_plane: &lines,
            run_ticks: 6000,
            dropped: 7,
            recording: Some("out/run.mcap"),
            alarm_log: &log,
            prompt: None,
            status: "running",
            plant: "plant: bridge, drive enabled · link lost 3",
            plant_fault: false,
        };
        let mut terminal = Terminal::new(TestBackend::new(width, height)).unwrap();
        terminal.draw(|frame| draw(frame, &screen)).unwrap();
        terminal
    }

    /// 3000 ticks (tick 1234 lost): axis 1 outside for 0.5 s then fuzzy, axis 2 proportional for
    /// 2 s then in dead zone 2; a deadline miss every 500 ticks; 2 mV of chattering on axis 1.
    fn running() -> LiveMonitor {
        let mut live = monitor();
        for k in (0..3000).filter(|k| *k != 1234) {
            let region = [if k < 500 { 0 } else { 3 }, if k < 2000 { 4 } else { 2 }];
            live.push(
                record(k, [0.002, 0.0], region),
                timing(k, k.is_multiple_of(500)),
            );
        }
        live.refresh();
        live
    }

    #[test]
    fn the_live_figures_are_drawn() {
        let live = running();
        let terminal = render(&live, 120, 40);
        let buffer = terminal.backend().buffer();
        let all = text(buffer);
        let (axis1, axis2) = (axis_panel(buffer, 0), axis_panel(buffer, 1));
        header_is_drawn(&all);
        axes_are_drawn(&live, &axis1, &axis2, &all);
        timing_is_drawn(&live, &all);
        processes_and_alarms_are_drawn(&live, &all);
    }

    /// Header: what runs, where it is, what is lost.
    fn header_is_drawn(all: &str) {
        let header = line_with(all, "SCARA monitor");
        for s in ["bench-12435", "fsmc", "realtime", "running", "link lost 3"] {
            assert!(header.contains(s), "{header}");
        }
        let progress = line_with(all, "tick 2999 / 6000");
        assert!(
            progress.contains("50 %") && progress.contains("out/run.mcap"),
            "{progress}"
        );
        assert!(progress.contains("monitor drops 7"), "{progress}");
    }

    /// Per axis: the region now, the time in each, the chattering of the window.
    fn axes_are_drawn(live: &LiveMonitor, axis1: &str, axis2: &str, all: &str) {
        let window = live.window();
        assert!(line_with(axis1, "axis 1").contains("fuzzy"), "{axis1}");
        assert!(
            line_with(axis2, "axis 2").contains("dead-zone-2"),
            "{axis2}"
        );
        let regions1 = line_with(axis1, "outside");
        assert!(
            regions1.contains("outside 0.500 s 17 %") && regions1.contains("fuzzy 2.50 s 83 %"),
            "{regions1}"
        );
        let regions2 = line_with(axis2, "proportional");
        assert!(
            regions2.contains("proportional 2.00 s 67 %")
                && regions2.contains("dead-zone-2 1.00 s 33 %"),
            "{regions2}"
        );
        for (panel, axis) in [(axis1, 0), (axis2, 1)] {
            let m = window.axes[axis].metrics.unwrap();
            let hp = format!("HP RMS u {} mV", sig(m.hp_rms_u_mv, 3));
            assert!(panel.contains(&hp), "{hp} not in\n{panel}");
            let tv = format!("TV u {} V/s", sig(m.tv_u_v_per_s, 3));
            assert!(panel.contains(&tv), "{tv} not in\n{panel}");
            let flips = format!("s flips {}/s", sig(m.s_sign_changes_per_s, 3));
            assert!(panel.contains(&flips), "{flips} not in\n{panel}");
            let rms_e = format!("RMS e {} mrad", sig(m.rms_e_mrad, 3));
            assert!(panel.contains(&rms_e), "{rms_e} not in\n{panel}");
            assert!(panel.contains("(alarm > 5 mV)"), "{panel}");
            for series in [
                "e mrad",
                "s ×1e3",
                "D ×1e3",
                "u V",
                "phase",
                "─s=0",
                "ė mrad/s",
            ] {
                assert!(panel.contains(series), "{series} not in\n{panel}");
            }
            assert!(
                panel
                    .chars()
                    .any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)),
                "braille plots:\n{panel}"
            );
        }
        // Axis 1 chatters ±2 mV, axis 2 not at all: the figures differ.
        assert!(window.axes[0].metrics.unwrap().hp_rms_u_mv > 1.0);
        assert!(window.axes[1].metrics.unwrap().hp_rms_u_mv < 0.1);
        assert!(
            line_with(axis1, "phase ").contains("ε 0.006 ─0.002"),
            "{axis1}"
        );
        assert!(line_with(axis2, "phase ").contains("ε 0.00606"), "{axis2}");
        assert!(
            !all.contains("ALARM") && !all.contains("RISING"),
            "2 mV is below the 5 mV alarm"
        );
    }

    /// Timing: window and since-start percentiles, misses, lost ticks.
    fn timing_is_drawn(live: &LiveMonitor, all: &str) {
        let window = live.window();
        let latency = line_with(all, "sample→cmd 1 s");
        for p in [
            window.latency_us.p50_us,
            window.latency_us.p99_us,
            window.latency_us.max_us,
        ] {
            assert!(
                latency.contains(&duration_us(p)),
                "{} not in {latency}",
                duration_us(p)
            );
        }
        assert!(
            (window.latency_us.p50_us - 40.0).abs() < 1.0,
            "{:?}",
            window.latency_us
        );
        let run = line_with(all, "sample→cmd run");
        assert!(
            run.contains(&duration_us(live.latency_total().percentiles().p50_us)),
            "{run}"
        );
        assert!(
            line_with(all, "tick jitter 1 s").contains("15.0 µs"),
            "{all}"
        );
        assert!(all.contains("deadline misses 6 (2/s over 1 s)"), "{all}");
        assert!(all.contains("missing ticks 1 · monitor drops 7"), "{all}");
        // 30..50 µs: 60 µs over the panel's 51 columns, in 2 µs bins.
        assert!(
            all.contains("latency since start · 2 µs bins · log · n=2999"),
            "{all}"
        );
    }

    /// Processes and alarms.
    fn processes_and_alarms_are_drawn(live: &LiveMonitor, all: &str) {
        // Processes.
        let controller = line_with(all, "controller ");
        // At 120 columns the policy loses its "SCHED_" (wider terminals show it whole).
        for s in ["● up", "12436", "running", " 1 ", "FIFO 81", "3.4", "12 ms"] {
            assert!(controller.contains(s), "{s} not in {controller}");
        }
        let plant = line_with(all, "plant ");
        assert!(
            plant.contains("✗ down") && plant.contains("12440") && plant.contains("faulted"),
            "{plant}"
        );
        assert!(all.contains("processes 2/3 alive"), "{all}");

        // Alarms: the deadline alarm is active (2/s > 1/s), counted, and the log shows.
        assert!(live.alarms().is_active(AlarmKind::DeadlineMisses));
        assert!(
            line_with(all, "chattering axis 1 ×0").contains("chattering axis 2 ×0"),
            "{all}"
        );
        let alarms = line_with(all, "latency ×0");
        assert!(alarms.contains("● deadline misses ×1"), "{alarms}");
        assert!(all.contains("alarms · 1 active"), "{all}");
        assert!(
            all.contains("00:00:02 raised deadline misses 2/s > 1/s"),
            "{all}"
        );
        assert!(
            all.contains("q quit monitor · Ctrl-C stop the set"),
            "{all}"
        );
        assert!(
            all.contains("e e-stop · r reset · space pause/resume · m move-to · l law"),
            "{all}"
        );
    }

    #[test]
    fn rising_chattering_and_its_alarm_are_flagged_on_its_axis_only() {
        let mut live = monitor();
        for k in 0..1000 {
            live.push(record(k, [0.001, 0.0], [3, 3]), timing(k, false));
        }
        live.refresh();
        let terminal = render(&live, 120, 40);
        let buffer = terminal.backend().buffer();
        let quiet = axis_panel(buffer, 0);
        assert!(live.window().axes[0].metrics.unwrap().hp_rms_u_mv < 5.0);
        assert!(
            !quiet.contains("ALARM") && !quiet.contains("RISING"),
            "{quiet}"
        );

        // 100 mV of chattering on axis 1: far above the 5 mV threshold, and rising.
        for k in 1000..2000 {
            live.push(record(k, [0.1, 0.0], [1, 3]), timing(k, false));
        }
        live.refresh();
        assert!(live.alarms().is_active(AlarmKind::ChatteringAxis1));
        assert!(live.window().axes[0].chattering_rising);
        let terminal = render(&live, 120, 40);
        let buffer = terminal.backend().buffer();
        let (axis1, axis2) = (axis_panel(buffer, 0), axis_panel(buffer, 1));
        let title = line_with(&axis1, "axis 1");
        assert!(
            title.contains("▲ RISING") && title.contains("ALARM"),
            "{title}"
        );
        assert!(title.contains("dead-zone-1"), "{title}");
        let hp = sig(live.window().axes[0].metrics.unwrap().hp_rms_u_mv, 3);
        assert!(axis1.contains(&format!("HP RMS u {hp} mV")), "{axis1}");
        assert!(
            !axis2.contains("ALARM") && !axis2.contains("RISING"),
            "{axis2}"
        );
        assert!(
            text(buffer).contains("● chattering axis 1 ×1"),
            "{}",
            text(buffer)
        );
    }

    #[test]
    fn nothing_received_yet_draws_waiting() {
        let live = monitor();
        for (w, h) in [(120, 40), (80, 24)] {
            let terminal = render(&live, w, h);
            let all = text(terminal.backend().buffer());
            assert!(all.contains("waiting for the set"), "{all}");
            assert!(all.contains("tick – / 6000"), "{all}");
            assert!(all.contains("q quit monitor"), "{all}");
        }
    }

    #[test]
    fn small_terminals_draw_the_essentials_without_panicking() {
        let live = running();
        let terminal = render(&live, 80, 24);
        let all = text(terminal.backend().buffer());
        for s in [
            "SCARA monitor",
            "axis 1",
            "axis 2",
            "HP RMS u",
            "sample→cmd 1 s",
            "controller",
            "● misses ×1",
            "q quit monitor · Ctrl-C stop the set",
        ] {
            assert!(all.contains(s), "{s} not in\n{all}");
        }
        for (w, h) in [
            (1, 1),
            (10, 3),
            (20, 5),
            (40, 12),
            (60, 20),
            (99, 31),
            (100, 32),
            (200, 60),
        ] {
            let terminal = render(&live, w, h);
            assert_eq!(terminal.backend().buffer().area, Rect::new(0, 0, w, h));
        }
        let wide = text(render(&live, 200, 60).backend().buffer());
        assert!(
            line_with(&wide, "controller ").contains("SCHED_FIFO 81"),
            "{wide}"
        );
    }

    #[test]
    fn values_that_are_not_finite_draw_without_panicking() {
        let mut live = monitor();
        for k in 0..1500 {
            let mut r = record(k, [0.01, 0.0], [3, 9]);
            if k % 7 == 3 {
                r.e_rad = [f64::NAN, f64::INFINITY];
                r.s = [f64::NEG_INFINITY, f64::NAN];
                r.d = [f64::NAN, f64::NAN];
                r.u_v = [f64::INFINITY, f64::NAN];
            }
            if k == 1499 {
                r.t_s = f64::NAN;
            }
            live.push(r, timing(k, false));
        }
        live.refresh();
        let all = text(render(&live, 120, 40).backend().buffer());
        // A region code no region has is named by its code.
        assert!(line_with(&all, "axis 2").contains("region 9"), "{all}");
        render(&live, 80, 24);
    }

    #[test]
    fn a_frame_of_a_full_history_is_cheap() {
        // 5 s of history at 1 kHz (the default history_s), all of it plotted.
        let mut live = monitor();
        for k in 0..6000 {
            live.push(record(k, [0.01, 0.002], [3, 4]), timing(k, false));
        }
        live.refresh();
        assert_eq!(live.history().count(), 5000);
        let processes = processes();
        let lines = phase_plane();
        let screen = Screen {
            system: "bench",
            law: "fsmc",
            mode: "realtime",
            live: &live,
            processes: &processes,
            phase_plane: &lines,
            run_ticks: 60_001,
            dropped: 0,
            recording: None,
            alarm_log: &[],
            prompt: None,
            status: "running",
            plant: "plant: bridge, drive enabled · link lost 3",
            plant_fault: false,
        };
        let mut terminal = Terminal::new(TestBackend::new(120, 40)).unwrap();
        let mut frames: Vec<f64> = (0..40)
            .map(|_| {
                let start = Instant::now();
                terminal.draw(|frame| draw(frame, &screen)).unwrap();
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        frames.sort_by(f64::total_cmp);
        let median_ms = frames[frames.len() / 2];
        eprintln!(
            "120x40 frame, 5000-tick history: median {median_ms:.3} ms, max {:.3} ms",
            frames[frames.len() - 1]
        );
        // The budget of the brief (well under 5 ms), on the median so that a scheduling hiccup
        // of the test machine does not fail it.
        assert!(median_ms < 5.0, "median {median_ms} ms");
    }
}
