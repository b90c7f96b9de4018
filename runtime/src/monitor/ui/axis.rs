//! One axis' panel: the law region now and the time spent in each, the chattering over the
//! window with its rising/alarm tags, e, s, D and u over the history, and the phase plane with
//! the switching line and the dead-zone lines (Figs. 2-3).

use monitor::TickRecord;
use monitor::live::AlarmKind;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph};

use super::History;
use super::format::{percent, short, sig};
use super::plot::{
    dead_zone_lines, envelope, labels, phase_spans, stride, switching_line, y_bounds,
};
use crate::monitor::view::Screen;
use recording::run_dir::PhasePlaneLines;

/// The smallest area a chart is drawn in (below it the chart's axes leave no graph).
const MIN_CHART: (u16, u16) = (12, 3);

/// The name of a controller region code.
pub(super) fn region_name(code: u8) -> String {
    controller::Region::from_code(code)
        .map_or_else(|| format!("region {code}"), |r| r.name().to_owned())
}

/// The colour a region is drawn in.
fn region_colour(code: u8) -> Color {
    match code {
        0 => Color::LightRed,
        1 => Color::Yellow,
        2 => Color::LightYellow,
        3 => Color::LightGreen,
        4 => Color::Magenta,
        5 => Color::Cyan,
        _ => Color::Gray,
    }
}

/// The series the panel can plot over the history.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Series {
    /// Tracking error e (mrad).
    E,
    /// Switching function s (mrad/s, i.e. s × 10³).
    S,
    /// Distance to the switching line D (Eq. 10, × 10³).
    D,
    /// Command u (V).
    U,
}

impl Series {
    fn title(self) -> &'static str {
        match self {
            Series::E => "e mrad",
            Series::S => "s ×1e3",
            Series::D => "D ×1e3",
            Series::U => "u V",
        }
    }

    fn colour(self) -> Color {
        match self {
            Series::E => Color::LightCyan,
            Series::S => Color::LightBlue,
            Series::D => Color::LightMagenta,
            Series::U => Color::LightGreen,
        }
    }

    fn value(self, r: &TickRecord, axis: usize) -> f64 {
        match self {
            Series::E => r.e_rad[axis] * 1e3,
            Series::S => r.s[axis] * 1e3,
            Series::D => r.d[axis] * 1e3,
            Series::U => r.u_v[axis],
        }
    }

    /// Which series fit in `count` charts, most important first kept: u (chattering), e (on the
    /// path), s, D.
    fn fitting(count: usize) -> &'static [Series] {
        match count {
            0 => &[],
            1 => &[Series::U],
            2 => &[Series::E, Series::U],
            3 => &[Series::E, Series::S, Series::U],
            _ => &[Series::E, Series::S, Series::D, Series::U],
        }
    }
}

/// Draws axis `axis` (0 or 1) into `area`.
pub(super) fn draw(
    frame: &mut Frame,
    area: Rect,
    screen: &Screen,
    history: &History<'_>,
    axis: usize,
) {
    let live = screen.live;
    let window = live.window();
    let figures = &window.axes[axis];
    let kind = [AlarmKind::ChatteringAxis1, AlarmKind::ChatteringAxis2][axis];
    let alarm = live.alarms().is_active(kind);
    let rising = figures.chattering_rising;
    let region_now = if window.ticks > 0 {
        Some(figures.region)
    } else {
        history.last().map(|(r, _)| r.region[axis])
    };

    let mut title = vec![Span::styled(
        format!(" axis {} ", axis + 1),
        Style::new().bold(),
    )];
    if let Some(code) = region_now {
        title.push(Span::raw("· "));
        title.push(Span::styled(
            format!("{} ", region_name(code)),
            Style::new().fg(region_colour(code)).bold(),
        ));
    }
    let mut tags = Vec::new();
    if rising {
        tags.push(Span::styled(
            " ▲ RISING ",
            Style::new().fg(Color::LightRed).bold(),
        ));
    }
    if alarm {
        tags.push(Span::styled(
            " ALARM ",
            Style::new().fg(Color::White).bg(Color::Red).bold(),
        ));
    }
    let border = if alarm {
        Style::new().fg(Color::Red)
    } else if rising {
        Style::new().fg(Color::LightRed)
    } else {
        Style::new().fg(Color::DarkGray)
    };
    let block = Block::bordered()
        .border_style(border)
        .title_top(Line::from(title))
        .title_top(Line::from(tags).right_aligned());
    let inner = block.inner(area);
    frame.render_widget(block, area);

    let info = info_lines(screen, axis, region_now, usize::from(inner.width));
    let info_rows = (info.len() as u16).min(inner.height);
    let [info_area, plots] =
        Layout::vertical([Constraint::Length(info_rows), Constraint::Fill(1)]).areas(inner);
    frame.render_widget(Paragraph::new(info), info_area);
    draw_plots(frame, plots, screen, history, axis);
}

/// The lines above the plots: region now and time in each; the chattering figures.
fn info_lines(
    screen: &Screen,
    axis: usize,
    region_now: Option<u8>,
    width: usize,
) -> Vec<Line<'static>> {
    let live = screen.live;
    let window = live.window();
    let figures = &window.axes[axis];
    let dim = Style::new().fg(Color::Gray);

    let times = live.region_time_s(axis);
    let regions = region_line(&times, region_now, width);

    let threshold = live.config().alarm_hp_rms_u_mv;
    let alarm = live
        .alarms()
        .is_active([AlarmKind::ChatteringAxis1, AlarmKind::ChatteringAxis2][axis]);
    let value_style = if alarm {
        Style::new().fg(Color::LightRed).bold()
    } else if figures.chattering_rising {
        Style::new().fg(Color::Yellow).bold()
    } else {
        Style::new().fg(Color::LightGreen).bold()
    };
    let window_label = format!("{} s", short(live.config().window_s));
    let fit = |variants: Vec<Line<'static>>| -> Line<'static> {
        let last = variants.len().saturating_sub(1);
        variants
            .into_iter()
            .enumerate()
            .find(|(k, l)| *k == last || l.width() <= width)
            .map(|(_, l)| l)
            .unwrap_or_default()
    };
    let (chattering, figures_line) = match figures.metrics {
        Some(m) => {
            let hp = Span::styled(format!("{} mV", sig(m.hp_rms_u_mv, 3)), value_style);
            let limit = Span::styled(format!(" (alarm > {} mV)", short(threshold)), dim);
            let chattering = fit(vec![
                Line::from(vec![
                    Span::styled(format!("last {window_label}: "), dim),
                    Span::raw("HP RMS u "),
                    hp.clone(),
                    limit.clone(),
                ]),
                Line::from(vec![Span::raw("HP RMS u "), hp.clone(), limit]),
                Line::from(vec![Span::raw("HP RMS u "), hp]),
            ]);
            let (tv, flips, e) = (
                sig(m.tv_u_v_per_s, 3),
                sig(m.s_sign_changes_per_s, 3),
                sig(m.rms_e_mrad, 3),
            );
            let figures_line = fit(vec![
                Line::from(vec![
                    Span::raw(format!("TV u {tv} V/s")),
                    Span::styled(" · ", dim),
                    Span::raw(format!("s flips {flips}/s")),
                    Span::styled(" · ", dim),
                    Span::raw(format!("RMS e {e} mrad")),
                ]),
                Line::from(format!("TV u {tv} V/s · flips {flips}/s · e {e} mrad")),
                Line::from(format!("TV {tv} V/s flips {flips}/s e {e}")),
            ]);
            (chattering, figures_line)
        }
        None => (
            Line::from(vec![
                Span::styled(format!("last {window_label}: "), dim),
                Span::raw("HP RMS u – (no window yet)"),
            ]),
            Line::default(),
        ),
    };
    vec![regions, chattering, figures_line]
}

/// Time spent in each region, `name 2.50 s 83 %` each, the current one underlined; the prefix
/// and then the seconds go when `width` is short.
fn region_line(times: &[(u8, f64)], region_now: Option<u8>, width: usize) -> Line<'static> {
    let dim = Style::new().fg(Color::Gray);
    let total: f64 = times.iter().map(|(_, s)| s).sum();
    let build = |prefix: bool, seconds: bool| {
        let mut spans = Vec::new();
        if prefix {
            spans.push(Span::styled("time in ", dim));
        }
        for (k, (code, s)) in times.iter().enumerate() {
            if k > 0 {
                spans.push(Span::styled(" · ", dim));
            }
            let mut style = Style::new().fg(region_colour(*code));
            if Some(*code) == region_now {
                style = style.add_modifier(Modifier::BOLD | Modifier::UNDERLINED);
            }
            spans.push(Span::styled(region_name(*code), style));
            let share = percent(if total > 0.0 { s / total } else { 0.0 });
            if seconds {
                spans.push(Span::raw(format!(" {} s {share}", sig(*s, 3))));
            } else {
                spans.push(Span::raw(format!(" {share}")));
            }
        }
        if times.is_empty() {
            spans.push(Span::styled("–", dim));
        }
        Line::from(spans)
    };
    [(true, true), (false, true)]
        .into_iter()
        .map(|(p, s)| build(p, s))
        .find(|l| l.width() <= width)
        .unwrap_or_else(|| build(false, false))
}

/// The series charts and, beside them if there is room, the phase plane.
fn draw_plots(frame: &mut Frame, area: Rect, screen: &Screen, history: &History<'_>, axis: usize) {
    if area.height < MIN_CHART.1 || history.is_empty() {
        return;
    }
    let (series_area, phase_area) = if area.width >= 36 {
        let [a, b] = Layout::horizontal([Constraint::Percentage(52), Constraint::Percentage(48)])
            .spacing(1)
            .areas(area);
        (a, Some(b))
    } else {
        (area, None)
    };
    draw_series(frame, series_area, screen, history, axis);
    if let Some(phase_area) = phase_area {
        draw_phase_plane(frame, phase_area, &screen.phase_plane[axis], history, axis);
    }
}

/// e, s, D and u (as many as fit) stacked over the history, t_s along x; the last one carries the
/// time labels.
fn draw_series(frame: &mut Frame, area: Rect, screen: &Screen, history: &History<'_>, axis: usize) {
    let series = Series::fitting(usize::from(area.height / 4).max(1));
    let count = series.len() as u16;
    // The time labels need two rows (axis line and labels) under the last chart.
    let x_labels = area.height >= 4 * count + 2 || (count == 1 && area.height >= 5);
    let each = if x_labels {
        (area.height - 2) / count
    } else {
        area.height / count
    };
    let mut constraints = vec![Constraint::Length(each); series.len()];
    if let Some(last) = constraints.last_mut() {
        *last = Constraint::Fill(1);
    }
    let areas = Layout::vertical(constraints).split(area);
    let span = TimeSpan::of(screen, history);
    let eps_lines: Vec<f64> = screen.phase_plane[axis]
        .dead_zone_d
        .iter()
        .map(|e| e * 1e3)
        .collect();
    // First every chart's points, bounds and labels; then one label width for all, so that
    // the stacked charts share their time axis column for column.
    let plots: Vec<Plot> = series
        .iter()
        .zip(areas.iter())
        .enumerate()
        .filter(|(_, (_, rect))| rect.width >= MIN_CHART.0 && rect.height >= MIN_CHART.1)
        .map(|(k, (&kind, &rect))| {
            let last = x_labels && k + 1 == series.len();
            Plot::of(kind, rect, history, axis, &span, &eps_lines, last)
        })
        .collect();
    let label_width = plots
        .iter()
        .flat_map(|p| p.labels.iter().map(|l| l.chars().count()))
        .chain(x_labels.then(|| span.labels[0].chars().count().saturating_sub(1)))
        .max()
        .unwrap_or(0);
    for plot in &plots {
        plot.draw(frame, &span, label_width);
    }
}

/// The time the history spans (s), and its labels.
struct TimeSpan {
    t0: f64,
    t1: f64,
    labels: [String; 2],
}

impl TimeSpan {
    /// From the first to the last record (one period if no longer; 0 for a time not finite).
    fn of(screen: &Screen, history: &History<'_>) -> Self {
        let finite = |t: f64| if t.is_finite() { t } else { 0.0 };
        let t0 = history.first().map_or(0.0, |(r, _)| finite(r.t_s));
        let t1 = history.last().map_or(0.0, |(r, _)| finite(r.t_s));
        let t1 = if t1 > t0 {
            t1
        } else {
            t0 + screen.live.period_s().max(1e-6)
        };
        Self {
            t0,
            t1,
            labels: [format!("{t0:.2} s"), format!("{t1:.2} s")],
        }
    }
}

/// One chart of the stack, ready to draw.
struct Plot {
    series: Series,
    rect: Rect,
    points: Vec<(f64, f64)>,
    /// The dead zones' edges D = ε (the D chart only).
    eps: Vec<[(f64, f64); 2]>,
    bounds: [f64; 2],
    labels: Vec<String>,
    /// Whether it carries the time labels (the last one, if they fit).
    x_labels: bool,
}

impl Plot {
    /// `kind` of `axis` over the history in `rect`; `eps_lines` the dead zones' ε (mrad).
    fn of(
        kind: Series,
        rect: Rect,
        history: &History<'_>,
        axis: usize,
        span: &TimeSpan,
        eps_lines: &[f64],
        x_labels: bool,
    ) -> Self {
        let (t0, t1) = (span.t0, span.t1);
        // About two points per column: the extremes of each.
        let points = envelope(
            history.iter().map(|(r, _)| (r.t_s, kind.value(r, axis))),
            history.len(),
            usize::from(rect.width),
        );
        let (eps, bounds) = if kind == Series::D {
            // The dead zones' edges D = ε, the innermost kept in view: is the axis inside?
            let innermost = eps_lines.iter().copied().fold(f64::INFINITY, f64::min);
            let mut held = points.clone();
            held.push((t0, 0.0));
            if innermost.is_finite() {
                held.push((t0, innermost));
            }
            let eps = eps_lines.iter().map(|e| [(t0, *e), (t1, *e)]).collect();
            (eps, y_bounds(&held))
        } else {
            (Vec::new(), y_bounds(&points))
        };
        let labels = labels(bounds, if rect.height >= 7 { 3 } else { 2 });
        Self {
            series: kind,
            rect,
            points,
            eps,
            bounds,
            labels,
            x_labels,
        }
    }

    /// Draws it, its y labels right-aligned to `label_width`.
    fn draw(&self, frame: &mut Frame, span: &TimeSpan, label_width: usize) {
        let mut datasets: Vec<Dataset> = self
            .eps
            .iter()
            .enumerate()
            .map(|(j, line)| {
                Dataset::default()
                    .marker(Marker::Braille)
                    .graph_type(GraphType::Line)
                    .style(Style::new().fg(dead_zone_colour(j)))
                    .data(line)
            })
            .collect();
        datasets.push(
            Dataset::default()
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(Style::new().fg(self.series.colour()))
                .data(&self.points),
        );
        let mut x = Axis::default()
            .bounds([span.t0, span.t1])
            .style(Style::new().fg(Color::DarkGray));
        if self.x_labels {
            x = x.labels(span.labels.clone());
        }
        let y = Axis::default()
            .bounds(self.bounds)
            .labels(self.labels.iter().map(|l| format!("{l:>label_width$}")))
            .style(Style::new().fg(Color::DarkGray))
            .title(Span::styled(
                self.series.title(),
                Style::new().fg(self.series.colour()).bold(),
            ));
        frame.render_widget(Chart::new(datasets).x_axis(x).y_axis(y), self.rect);
    }
}

/// The colour of the `k`-th dead zone's lines (outermost first).
fn dead_zone_colour(k: usize) -> Color {
    [Color::Yellow, Color::Magenta, Color::LightBlue][k.min(2)]
}

/// The phase plane's title: its legend (switching line, each dead zone's ε), as long as `width`
/// holds.
fn phase_title(lines: &PhasePlaneLines, width: usize) -> Line<'static> {
    let build = |long: bool, values: bool| {
        let mut spans = vec![
            Span::styled(
                if long { "phase plane " } else { "phase " },
                Style::new().bold(),
            ),
            Span::styled("─s=0", Style::new().fg(Color::White)),
        ];
        for (k, eps) in lines.dead_zone_d.iter().enumerate() {
            let text = match (values, long || k == 0) {
                (true, true) => format!(" ─ε {}", short(*eps)),
                (true, false) => format!(" ─{}", short(*eps)),
                (false, _) => " ─ε".to_owned(),
            };
            spans.push(Span::styled(text, Style::new().fg(dead_zone_colour(k))));
        }
        Line::from(spans)
    };
    [(true, true), (false, true)]
        .into_iter()
        .map(|(l, v)| build(l, v))
        .find(|l| l.width() <= width)
        .unwrap_or_else(|| build(false, false))
}

/// The phase plane (e, ė), ė = s − c e, in mrad and mrad/s, with the switching line s = 0 and the
/// lines D = ε of each dead zone; the latest state marked.
fn draw_phase_plane(
    frame: &mut Frame,
    area: Rect,
    lines: &PhasePlaneLines,
    history: &History<'_>,
    axis: usize,
) {
    let c = lines.c_per_s;
    let title = phase_title(lines, usize::from(area.width));
    let block = Block::new().title(title);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if inner.width < MIN_CHART.0 || inner.height < MIN_CHART.1 {
        return;
    }
    let n = history.len();
    // The trajectory as points: a few per cell, the latest always among them.
    let most = 8 * usize::from(inner.width);
    let points = stride(
        history.iter().map(|(r, _)| {
            let e = r.e_rad[axis];
            (e * 1e3, (r.s[axis] - c * e) * 1e3)
        }),
        n,
        most,
    );
    let widest = lines.dead_zone_d.iter().copied().fold(0.0, f64::max);
    let (e_span, ed_span) = phase_spans(&points, c, widest);
    let switching = switching_line(c, e_span);
    let zones: Vec<[[(f64, f64); 2]; 2]> = lines
        .dead_zone_d
        .iter()
        .map(|eps| dead_zone_lines(c, *eps, e_span))
        .collect();
    let now: Vec<(f64, f64)> = points.last().copied().into_iter().collect();
    let datasets = phase_datasets(&zones, &switching, &points, &now);
    let count = if inner.height >= 7 { 3 } else { 2 };
    let x = Axis::default()
        .bounds([-e_span, e_span])
        .labels(labels([-e_span, e_span], count))
        .style(Style::new().fg(Color::DarkGray))
        .title(Span::styled("e mrad", Style::new().fg(Color::Gray)));
    let y = Axis::default()
        .bounds([-ed_span, ed_span])
        .labels(labels([-ed_span, ed_span], count))
        .style(Style::new().fg(Color::DarkGray))
        .title(Span::styled("ė mrad/s", Style::new().fg(Color::Gray)));
    frame.render_widget(Chart::new(datasets).x_axis(x).y_axis(y), inner);
}

/// The phase plane's layers, back to front: the dead zones' lines, the switching line, the
/// trajectory, the latest state.
fn phase_datasets<'a>(
    zones: &'a [[[(f64, f64); 2]; 2]],
    switching: &'a [(f64, f64)],
    points: &'a [(f64, f64)],
    now: &'a [(f64, f64)],
) -> Vec<Dataset<'a>> {
    let mut datasets = Vec::new();
    for (k, pair) in zones.iter().enumerate() {
        for segment in pair {
            datasets.push(
                Dataset::default()
                    .marker(Marker::Braille)
                    .graph_type(GraphType::Line)
                    .style(Style::new().fg(dead_zone_colour(k)))
                    .data(segment),
            );
        }
    }
    datasets.push(
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::White))
            .data(switching),
    );
    datasets.push(
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Scatter)
            .style(Style::new().fg(Color::LightCyan))
            .data(points),
    );
    datasets.push(
        Dataset::default()
            .marker(Marker::Block)
            .graph_type(GraphType::Scatter)
            .style(Style::new().fg(Color::LightRed))
            .data(now),
    );
    datasets
}
