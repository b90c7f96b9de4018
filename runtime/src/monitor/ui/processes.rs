//! The processes of the set: one row each, as many columns as the width holds.

use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Row, Table};

use super::format::age_ms;
use crate::monitor::view::{ProcessRow, Screen};

/// The columns, in display order.
const HEADERS: [&str; 9] = [
    "process", "alive", "pid", "state", "core", "policy", "CPU %", "allocs", "hb age",
];

/// Columns dropped first when the width does not hold them all (indices into [`HEADERS`]); the
/// name and whether it is alive stay.
const DROP_ORDER: [usize; 7] = [4, 3, 5, 7, 2, 6, 8];

/// Columns right-aligned (numbers).
const NUMERIC: [usize; 5] = [2, 4, 6, 7, 8];

/// Whether a process is up, as a word and its colour: up; done (finished its run); unseen (no
/// heartbeat yet); down (heartbeat lost or a fault latched).
fn liveness(p: &ProcessRow) -> (&'static str, Style) {
    if p.alive {
        ("● up", Style::new().fg(Color::LightGreen).bold())
    } else if p.state == "finished" {
        ("○ done", Style::new().fg(Color::Gray))
    } else if p.state == "unseen" {
        ("○ unseen", Style::new().fg(Color::Yellow))
    } else {
        (
            "✗ down",
            Style::new().fg(Color::White).bg(Color::Red).bold(),
        )
    }
}

/// The cells of one process, one per column of [`HEADERS`].
fn cells(p: &ProcessRow, short_policy: bool) -> [String; 9] {
    let policy = if short_policy {
        p.policy.trim_start_matches("SCHED_").to_owned()
    } else {
        p.policy.clone()
    };
    let seen = p.pid != 0;
    [
        p.name.to_owned(),
        liveness(p).0.to_owned(),
        if seen {
            p.pid.to_string()
        } else {
            "–".to_owned()
        },
        p.state.to_owned(),
        if p.core >= 0 {
            p.core.to_string()
        } else {
            "–".to_owned()
        },
        if policy.is_empty() {
            "–".to_owned()
        } else {
            policy
        },
        if seen {
            format!("{:.1}", p.cpu_percent)
        } else {
            "–".to_owned()
        },
        if seen {
            p.loop_allocations.to_string()
        } else {
            "–".to_owned()
        },
        if seen {
            age_ms(p.heartbeat_age_ms)
        } else {
            "–".to_owned()
        },
    ]
}

/// Which columns fit in `width` and whether the policy is shortened ("FIFO 80").
fn fit(processes: &[ProcessRow], width: u16) -> (Vec<usize>, bool, [u16; 9]) {
    let widths_for = |short: bool| {
        let mut w = HEADERS.map(|h| h.chars().count() as u16);
        for p in processes {
            for (k, c) in cells(p, short).iter().enumerate() {
                w[k] = w[k].max(c.chars().count() as u16);
            }
        }
        w
    };
    let total = |cols: &[usize], w: &[u16; 9]| cols.iter().map(|&k| w[k] + 1).sum::<u16>();
    let mut cols: Vec<usize> = (0..HEADERS.len()).collect();
    let long = widths_for(false);
    if total(&cols, &long) <= width.saturating_add(1) {
        return (cols, false, long);
    }
    let short = widths_for(true);
    for drop in DROP_ORDER {
        if total(&cols, &short) <= width.saturating_add(1) {
            break;
        }
        cols.retain(|&k| k != drop);
    }
    (cols, true, short)
}

/// Draws the process table into `area`.
pub(super) fn draw(frame: &mut Frame, area: Rect, screen: &Screen) {
    let alive = screen.processes.iter().filter(|p| p.alive).count();
    let title_style = if alive < screen.processes.len() {
        Style::new().fg(Color::LightRed).bold()
    } else {
        Style::new().bold()
    };
    let block = Block::bordered()
        .border_style(Style::new().fg(Color::DarkGray))
        .title(Span::styled(
            format!(" processes {alive}/{} alive ", screen.processes.len()),
            title_style,
        ));
    let inner = block.inner(area);
    frame.render_widget(block, area);

    let (cols, short, widths) = fit(screen.processes, inner.width);
    let align = |k: usize, line: Line<'static>| {
        if NUMERIC.contains(&k) {
            line.right_aligned()
        } else {
            line
        }
    };
    let header = Row::new(cols.iter().map(|&k| align(k, Line::from(HEADERS[k]))))
        .style(Style::new().fg(Color::Gray));
    let rows: Vec<Row> = screen
        .processes
        .iter()
        .map(|p| {
            let all = cells(p, short);
            Row::new(cols.iter().map(|&k| {
                let style = match k {
                    0 if liveness(p).0 == "✗ down" => Style::new().fg(Color::LightRed).bold(),
                    0 => Style::new().bold(),
                    1 => liveness(p).1,
                    3 if p.state == "faulted" => Style::new().fg(Color::LightRed).bold(),
                    7 if p.loop_allocations > 0 => Style::new().fg(Color::Yellow),
                    _ => Style::new(),
                };
                align(k, Line::from(Span::styled(all[k].clone(), style)))
            }))
        })
        .collect();
    let constraints: Vec<Constraint> = cols
        .iter()
        .map(|&k| Constraint::Length(widths[k]))
        .collect();
    frame.render_widget(
        Table::new(rows, constraints)
            .header(header)
            .column_spacing(1),
        inner,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(name: &'static str) -> ProcessRow {
        ProcessRow {
            name,
            alive: true,
            pid: 12436,
            state: "running",
            core: 1,
            policy: "SCHED_FIFO 81".to_owned(),
            cpu_percent: 2.6,
            loop_allocations: 0,
            heartbeat_age_ms: 12.0,
        }
    }

    #[test]
    fn a_finished_or_unseen_process_is_not_shown_as_down() {
        let mut done = row("planner");
        (done.alive, done.state) = (false, "finished");
        let mut unseen = row("plant");
        (unseen.alive, unseen.state, unseen.pid) = (false, "unseen", 0);
        let mut dead = row("controller");
        (dead.alive, dead.state) = (false, "running");
        assert_eq!(liveness(&row("monitor")).0, "● up");
        assert_eq!(liveness(&done).0, "○ done");
        assert_eq!(liveness(&unseen).0, "○ unseen");
        assert_eq!(liveness(&dead).0, "✗ down");
        // Never seen: no pid, CPU or heartbeat age to show.
        let cells = cells(&unseen, false);
        assert_eq!([&cells[2], &cells[6], &cells[8]], ["–", "–", "–"]);
    }

    #[test]
    fn narrow_tables_shorten_the_policy_then_drop_the_least_needed_columns() {
        let rows = [row("controller"), row("planner")];
        let (cols, short, _) = fit(&rows, 200);
        assert_eq!((cols.len(), short), (9, false));
        let (cols, short, _) = fit(&rows, 64);
        assert!(short, "{cols:?}");
        let (cols, _, widths) = fit(&rows, 36);
        assert!(
            cols.contains(&0) && cols.contains(&1) && cols.contains(&6) && cols.contains(&8),
            "{cols:?}"
        );
        assert!(
            cols.iter().map(|&k| widths[k] + 1).sum::<u16>() <= 37,
            "{cols:?}"
        );
    }
}
