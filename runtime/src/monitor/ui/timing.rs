//! The loop's timing: sample→command latency and tick jitter as percentiles over the window and
//! since the start, deadline misses, lost ticks, and the latency histogram.

use monitor::Percentiles;
use ratatui::Frame;
use ratatui::layout::{Alignment, Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Row, Sparkline, Table};

use super::format::{duration_us, short};
use crate::monitor::view::Screen;

/// Width of one figure column ("999.9 µs", "69.53 ms").
const FIGURE: u16 = 8;

/// Draws the timing panel into `area`.
pub(super) fn draw(frame: &mut Frame, area: Rect, screen: &Screen) {
    let block = Block::bordered()
        .border_style(Style::new().fg(Color::DarkGray))
        .title(Span::styled(" timing ", Style::new().bold()));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let win = format!("{} s", short(screen.live.config().window_s));
    let (long, columns) = columns_that_fit(inner.width);
    let (misses, lost) = loss_lines(screen, &win);
    let [table_area, misses_area, lost_area, histogram_area] = Layout::vertical([
        Constraint::Length(5),
        Constraint::Length(1),
        Constraint::Length(1),
        Constraint::Fill(1),
    ])
    .areas(inner);
    frame.render_widget(percentile_table(screen, long, columns, &win), table_area);
    frame.render_widget(Paragraph::new(misses), misses_area);
    frame.render_widget(Paragraph::new(lost), lost_area);
    draw_histogram(frame, histogram_area, screen);
}

/// Long labels and all four figures if they fit in `width`; p99.9 goes first, then the long
/// labels. The columns are indices into p50, p99, p99.9, max.
fn columns_that_fit(width: u16) -> (bool, &'static [usize]) {
    let fits = |label: u16, figures: u16| width >= label + figures * (FIGURE + 1);
    if fits(15, 4) {
        (true, &[0, 1, 2, 3])
    } else if fits(15, 3) {
        (true, &[0, 1, 3])
    } else if fits(7, 4) {
        (false, &[0, 1, 2, 3])
    } else {
        (false, &[0, 1, 3])
    }
}

/// Latency and jitter over the window (`win`) and the run, in the `columns` that fit; the
/// window's latency p99 red above its alarm.
fn percentile_table(screen: &Screen, long: bool, columns: &[usize], win: &str) -> Table<'static> {
    let live = screen.live;
    let window = live.window();
    let (lat, jit) = if long {
        ("sample→cmd", "tick jitter")
    } else {
        ("lat", "jit")
    };
    let latency_alarm = live.config().alarm_latency_p99_us;
    let rows = [
        (
            format!("{lat} {win}"),
            window.latency_us,
            Some(latency_alarm),
        ),
        (
            format!("{lat} run"),
            live.latency_total().percentiles(),
            None,
        ),
        (format!("{jit} {win}"), window.jitter_us, None),
        (
            format!("{jit} run"),
            live.jitter_total().percentiles(),
            None,
        ),
    ];
    let table_rows: Vec<Row> = rows
        .iter()
        .map(|(label, p, alarm)| {
            let all = figures(p);
            let mut cells = vec![Line::from(label.clone())];
            cells.extend(columns.iter().map(|&k| {
                // The latency alarm looks at the window's p99.
                let hot = k == 1 && alarm.is_some_and(|a| p.p99_us > a);
                let style = if hot {
                    Style::new().fg(Color::LightRed).bold()
                } else {
                    Style::new()
                };
                Line::from(Span::styled(all[k].clone(), style)).right_aligned()
            }));
            Row::new(cells)
        })
        .collect();
    let names = ["p50", "p99", "p99.9", "max"];
    let header = Row::new(
        std::iter::once(Line::from("")).chain(
            columns
                .iter()
                .map(|&k| Line::from(names[k]).right_aligned()),
        ),
    )
    .style(Style::new().fg(Color::Gray));
    let widths: Vec<Constraint> = std::iter::once(Constraint::Fill(1))
        .chain(columns.iter().map(|_| Constraint::Length(FIGURE)))
        .collect();
    Table::new(table_rows, widths)
        .header(header)
        .column_spacing(1)
}

/// The deadline misses (total and per second over `win`), and the missing ticks and monitor
/// drops: green at 0, red otherwise.
fn loss_lines(screen: &Screen, win: &str) -> (Line<'static>, Line<'static>) {
    let window = screen.live.window();
    let totals = screen.live.totals();
    let misses_style = if window.deadline_misses_per_s > 0.0 || totals.deadline_misses > 0 {
        Style::new().fg(Color::LightRed).bold()
    } else {
        Style::new().fg(Color::LightGreen)
    };
    let lost_style = |n: u64| {
        if n > 0 {
            Style::new().fg(Color::LightRed).bold()
        } else {
            Style::new().fg(Color::LightGreen)
        }
    };
    let misses = Line::from(vec![
        Span::raw("deadline misses "),
        Span::styled(totals.deadline_misses.to_string(), misses_style),
        Span::raw(format!(
            " ({}/s over {win})",
            short(window.deadline_misses_per_s)
        )),
    ]);
    let lost = Line::from(vec![
        Span::raw("missing ticks "),
        Span::styled(
            totals.missing_ticks.to_string(),
            lost_style(totals.missing_ticks),
        ),
        Span::raw(" · monitor drops "),
        Span::styled(screen.dropped.to_string(), lost_style(screen.dropped)),
    ]);
    (misses, lost)
}

/// p50, p99, p99.9 and max as durations; dashes when there are no samples.
fn figures(p: &Percentiles) -> [String; 4] {
    if p.count == 0 {
        return ["–", "–", "–", "–"].map(str::to_owned);
    }
    [p.p50_us, p.p99_us, p.p999_us, p.max_us].map(duration_us)
}

/// A bucket width from 1, 2, 5 × 10ⁿ µs (at least 1 µs) so that `buckets` of them span `span_us`.
pub(super) fn bucket_width_us(span_us: f64, buckets: usize) -> f64 {
    let raw = (span_us / buckets.max(1) as f64).max(1.0);
    let decade = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|w| *w >= raw)
        .unwrap_or(10.0 * decade)
}

/// The histogram of the latency since the start: one column per bucket, the last one holding
/// the tail; heights on a log scale so that the rare slow ticks show.
fn draw_histogram(frame: &mut Frame, area: Rect, screen: &Screen) {
    if area.height < 3 || area.width < 8 {
        return;
    }
    let live = screen.live;
    let total = live.latency_total();
    let [title_area, bars_area, labels_area] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Fill(1),
        Constraint::Length(1),
    ])
    .areas(area);
    if total.count() == 0 {
        frame.render_widget(
            Paragraph::new(Span::styled(
                "latency histogram: no samples yet",
                Style::new().fg(Color::Gray),
            )),
            title_area,
        );
        return;
    }
    let buckets = usize::from(area.width);
    let p = total.percentiles();
    let span = p.p999_us.max(live.window().latency_us.p999_us).max(10.0) * 1.2;
    let width = bucket_width_us(span, buckets);
    let counts = total.buckets(width, buckets);
    // ln(1 + n): a bucket of one sample still shows.
    let heights: Vec<u64> = counts
        .iter()
        .map(|&n| ((n as f64).ln_1p() * 1000.0) as u64)
        .collect();
    let dim = Style::new().fg(Color::Gray);
    let bins = format!(" · {} µs bins · log", short(width));
    let samples = format!(" · n={}", total.count());
    let title = [true, false]
        .into_iter()
        .map(|with_count| {
            let mut spans = vec![
                Span::styled("latency since start", Style::new().bold()),
                Span::styled(bins.clone(), dim),
            ];
            if with_count {
                spans.push(Span::styled(samples.clone(), dim));
            }
            Line::from(spans)
        })
        .find(|l| l.width() <= usize::from(area.width))
        .unwrap_or_else(|| Line::from(Span::styled("latency", Style::new().bold())));
    frame.render_widget(Paragraph::new(title), title_area);
    frame.render_widget(
        Sparkline::default()
            .data(&heights)
            .style(Style::new().fg(Color::LightBlue)),
        bars_area,
    );
    let tail = width * (buckets - 1) as f64;
    let [left, middle, right] = Layout::horizontal([Constraint::Fill(1); 3]).areas(labels_area);
    frame.render_widget(Paragraph::new(Span::styled("0", dim)), left);
    frame.render_widget(
        Paragraph::new(Span::styled(duration_us(tail / 2.0), dim)).alignment(Alignment::Center),
        middle,
    );
    frame.render_widget(
        Paragraph::new(Span::styled(format!("≥{}", duration_us(tail)), dim))
            .alignment(Alignment::Right),
        right,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bucket_widths_are_round_and_cover_the_span() {
        assert_eq!(bucket_width_us(240.0, 48), 5.0);
        assert_eq!(bucket_width_us(250.0, 48), 10.0);
        assert_eq!(bucket_width_us(3.0, 48), 1.0);
        assert_eq!(bucket_width_us(60_000.0, 40), 2000.0);
    }
}
