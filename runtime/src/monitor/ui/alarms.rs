//! The alarms: each kind with its count of raises, the active ones highlighted, and the latest
//! lines of the alarm log; a one-line strip for small terminals.

use monitor::live::AlarmKind;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph};

use crate::monitor::view::Screen;

/// A shorter label of `kind`, for the one-line strip.
fn short_label(kind: AlarmKind) -> &'static str {
    match kind {
        AlarmKind::ChatteringAxis1 => "chatter 1",
        AlarmKind::ChatteringAxis2 => "chatter 2",
        AlarmKind::Latency => "latency",
        AlarmKind::DeadlineMisses => "misses",
    }
}

/// The spans of every alarm kind: label (short ones if `short`) and count, active ones in white
/// on red.
fn kinds(screen: &Screen, short: bool) -> Vec<Span<'static>> {
    let alarms = screen.live.alarms();
    let mut spans = Vec::new();
    for (k, kind) in AlarmKind::ALL.into_iter().enumerate() {
        if k > 0 {
            spans.push(Span::styled(" │ ", Style::new().fg(Color::DarkGray)));
        }
        let active = alarms.is_active(kind);
        let style = if active {
            Style::new().fg(Color::White).bg(Color::Red).bold()
        } else if alarms.raised(kind) > 0 {
            Style::new().fg(Color::Yellow)
        } else {
            Style::new().fg(Color::Gray)
        };
        let mark = if active { "● " } else { "" };
        let label = if short {
            short_label(kind)
        } else {
            kind.label()
        };
        spans.push(Span::styled(
            format!("{mark}{label} ×{}", alarms.raised(kind)),
            style,
        ));
    }
    spans
}

/// The number of alarms active now.
fn active(screen: &Screen) -> usize {
    AlarmKind::ALL
        .into_iter()
        .filter(|k| screen.live.alarms().is_active(*k))
        .count()
}

/// Draws the alarm panel into `area`.
pub(super) fn draw(frame: &mut Frame, area: Rect, screen: &Screen) {
    let n = active(screen);
    let title_style = if n > 0 {
        Style::new().fg(Color::White).bg(Color::Red).bold()
    } else {
        Style::new().bold()
    };
    let block = Block::bordered()
        .border_style(Style::new().fg(if n > 0 { Color::Red } else { Color::DarkGray }))
        .title(Span::styled(format!(" alarms · {n} active "), title_style));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    // The kinds on one line, else on two, else with short labels.
    let width = usize::from(inner.width);
    let long = kinds(screen, false);
    let mut lines = if Line::from(long.clone()).width() <= width {
        vec![Line::from(long)]
    } else {
        // Spans: label, separator, label, separator, ...: two kinds a line.
        let (first, second) = long.split_at(3.min(long.len()));
        let second: Vec<Span<'static>> = second.iter().skip(1).cloned().collect();
        let two = [Line::from(first.to_vec()), Line::from(second)];
        if two.iter().all(|l| l.width() <= width) && inner.height >= 3 {
            two.to_vec()
        } else {
            vec![Line::from(kinds(screen, true))]
        }
    };
    let room = usize::from(inner.height).saturating_sub(lines.len());
    if screen.alarm_log.is_empty() {
        lines.push(Line::from(Span::styled(
            "no alarm raised",
            Style::new().fg(Color::Gray),
        )));
    } else {
        let start = screen.alarm_log.len().saturating_sub(room);
        lines.extend(
            screen.alarm_log[start..]
                .iter()
                .map(|l| Line::from(l.clone())),
        );
    }
    frame.render_widget(Paragraph::new(lines), inner);
}

/// Draws the alarms as one line: the kinds, then the latest log line.
pub(super) fn draw_strip(frame: &mut Frame, area: Rect, screen: &Screen) {
    let strip = |short: bool| {
        let mut spans = vec![Span::styled("alarms ", Style::new().bold())];
        spans.extend(kinds(screen, short));
        spans
    };
    let long = strip(false);
    let mut spans = if Line::from(long.clone()).width() <= usize::from(area.width) {
        long
    } else {
        strip(true)
    };
    if let Some(last) = screen.alarm_log.last() {
        spans.push(Span::styled(" │ ", Style::new().fg(Color::DarkGray)));
        spans.push(Span::raw(last.clone()));
    }
    frame.render_widget(Paragraph::new(Line::from(spans)), area);
}
