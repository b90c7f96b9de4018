//! `docs/messages.md` states, for every message, its size and a table of its fields (offset,
//! type, name). This test reads that page and checks every one of those statements against the
//! types of `bus/src/messages.rs` (`size_of`, `align_of`, `offset_of!` and the field's type), so
//! an edit of either without the other fails here.
//!
//! The field lists below are complete by construction: each is checked by an exhaustive
//! destructuring pattern (no `..`), so a field added to a struct and not listed here does not
//! compile.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::mem::{align_of, offset_of, size_of};
use std::path::Path;

use bus::messages::{Command, Control, Health, JointState, LinkStatus, Reference};
use bus::operator::{OperatorAnswer, OperatorLogEntry, OperatorRequest};
use bus::operator_files::FileHeader;

/// One field as the type has it: name, offset, size and type (`u32`, `[f64; 2]`, ...).
#[derive(Debug, PartialEq)]
struct Field {
    name: &'static str,
    offset: usize,
    size: usize,
    type_name: String,
}

/// The size of the type a field accessor returns, and its name.
fn field_type<T, F>(_field: fn(&T) -> &F) -> (usize, String) {
    (size_of::<F>(), std::any::type_name::<F>().to_owned())
}

/// One message as the type has it.
#[derive(Debug)]
struct Layout {
    type_name: &'static str,
    size: usize,
    align: usize,
    fields: Vec<Field>,
}

/// The layout of `$ty` with its fields `$field`, which must be all of its fields.
macro_rules! layout {
    ($ty:ident { $($field:ident),* $(,)? }) => {{
        // Exhaustive: a field of the struct missing from the list does not compile.
        let $ty { $($field: _),* } = $ty::default();
        Layout {
            type_name: concat!("scara::", stringify!($ty)),
            size: size_of::<$ty>(),
            align: align_of::<$ty>(),
            fields: vec![$({
                let (size, type_name) = field_type(|m: &$ty| &m.$field);
                Field {
                    name: stringify!($field),
                    offset: offset_of!($ty, $field),
                    size,
                    type_name,
                }
            }),*],
        }
    }};
}

/// Every message of the page.
fn layouts() -> Vec<Layout> {
    let mut all = tick_layouts();
    all.extend(status_layouts());
    all
}

/// The messages of every tick: joint state, reference, command.
fn tick_layouts() -> Vec<Layout> {
    vec![
        layout!(JointState {
            layout_version,
            status,
            tick,
            t_sample_ns,
            t_deadline_ns,
            q_rad,
            qd_rad_s,
            applied_u_v,
        }),
        layout!(Reference {
            layout_version,
            flags,
            tick,
            t_sent_ns,
            q_rad,
            qd_rad_s,
            qdd_rad_s2,
            xy_m,
        }),
        layout!(Command {
            layout_version,
            flags,
            tick,
            t_sample_ns,
            t_woke_ns,
            t_sent_ns,
            u_v,
            e_rad,
            s,
            d,
            q_ref_rad,
            qd_ref_rad_s,
            qdd_ref_rad_s2,
            xy_ref_m,
            region,
            law,
            reserved,
        }),
    ]
}

/// The status messages: health, link status, control, the operator's request, answer and log.
fn status_layouts() -> Vec<Layout> {
    vec![
        layout!(Health {
            layout_version,
            role,
            pid,
            state,
            seq,
            t_ns,
            tick,
            run_ticks,
            core,
            policy,
            priority,
            memory_locked,
            loop_allocations,
            loop_pooled_blocks,
            cpu_time_ns,
            counters,
        }),
        layout!(LinkStatus {
            layout_version,
            drive_state,
            tick,
            t_ns,
            received,
            lost,
            duplicates,
            reordered,
            corrupt,
            foreign,
            consecutive_losses,
            max_consecutive_losses,
            clamped_ticks,
            state_to_publish_p99_ns,
            state_to_command_p99_ns,
            fault_causes,
            reserved,
        }),
        layout!(Control {
            layout_version,
            request,
            seq,
            t_ns,
        }),
        layout!(OperatorRequest {
            layout_version,
            kind,
            seq,
            t_sent_ns,
            args,
        }),
        layout!(OperatorAnswer {
            layout_version,
            role,
            seq,
            tick,
            t_arrived_ns,
            t_answered_ns,
            verdict,
            kind,
            reason,
        }),
        layout!(OperatorLogEntry {
            layout_version,
            kind,
            seq,
            t_sent_ns,
            args,
            role,
            verdict,
            tick,
            t_arrived_ns,
            t_answered_ns,
            reason,
        }),
        layout!(FileHeader {
            layout_version,
            kind,
            id,
        }),
    ]
}

/// One row of a field table of the page: offset, type as written (`f64[2]`), field name.
#[derive(Debug)]
struct DocRow {
    line: usize,
    offset: usize,
    doc_type: String,
    name: String,
}

/// One message section of the page: "## `scara::X` — N bytes" and its field table.
#[derive(Debug)]
struct DocMessage {
    line: usize,
    type_name: String,
    size: usize,
    rows: Vec<DocRow>,
}

/// The cells of a Markdown table row ("| a | b |" → ["a", "b"]), or `None` for another line.
fn cells(line: &str) -> Option<Vec<&str>> {
    let inner = line.trim().strip_prefix('|')?.strip_suffix('|')?;
    Some(inner.split('|').map(str::trim).collect())
}

/// "## `scara::JointState` — 80 bytes" → ("scara::JointState", 80).
fn message_heading(line: &str) -> Option<Result<(String, usize), String>> {
    let title = line.strip_prefix("## `scara::")?;
    let parse = || -> Option<(String, usize)> {
        let (name, rest) = title.split_once('`')?;
        let bytes = rest.trim().trim_start_matches(['—', '-']).trim();
        let size = bytes.strip_suffix(" bytes")?.trim().parse().ok()?;
        Some((format!("scara::{name}"), size))
    };
    Some(parse().ok_or_else(|| format!("a message heading without \"— N bytes\": {line}")))
}

/// Every message section of the page with its field table. A table that does not start with
/// the header "offset | type | field | ..." under a message heading is an error.
fn parse_page(page: &str) -> Result<Vec<DocMessage>, String> {
    let mut messages: Vec<DocMessage> = Vec::new();
    let mut in_table = false;
    for (n, line) in page.lines().enumerate() {
        let line_no = n + 1;
        if line.starts_with("## ") {
            in_table = false;
            if let Some(heading) = message_heading(line) {
                let (type_name, size) = heading.map_err(|e| format!("line {line_no}: {e}"))?;
                messages.push(DocMessage {
                    line: line_no,
                    type_name,
                    size,
                    rows: Vec::new(),
                });
            } else {
                // Another section (services, protocol): its tables are not field tables.
                messages.push(DocMessage {
                    line: line_no,
                    type_name: String::new(),
                    size: 0,
                    rows: Vec::new(),
                });
            }
            continue;
        }
        let Some(message) = messages.last_mut().filter(|m| !m.type_name.is_empty()) else {
            continue;
        };
        let Some(row) = cells(line) else {
            in_table = false;
            continue;
        };
        if !in_table {
            if row.get(..3) != Some(&["offset", "type", "field"][..]) {
                return Err(format!(
                    "line {line_no}: a table under {} that is not \"offset | type | field | ...\"",
                    message.type_name
                ));
            }
            in_table = true;
            continue;
        }
        if row
            .iter()
            .all(|c| c.chars().all(|ch| ch == '-' || ch == ':'))
        {
            continue; // the header's rule
        }
        let [offset, doc_type, name, ..] = row[..] else {
            return Err(format!("line {line_no}: a row with fewer than 3 cells"));
        };
        let offset = offset
            .parse()
            .map_err(|_| format!("line {line_no}: offset `{offset}` is not a number"))?;
        message.rows.push(DocRow {
            line: line_no,
            offset,
            doc_type: doc_type.to_owned(),
            name: name.trim_matches('`').to_owned(),
        });
    }
    Ok(messages
        .into_iter()
        .filter(|m| !m.type_name.is_empty())
        .collect())
}

/// The page's way of writing a type ("u32", "f64[2]") in Rust's ("u32", "[f64; 2]").
fn rust_type(doc_type: &str) -> String {
    match doc_type.split_once('[') {
        Some((elem, n)) => format!("[{elem}; {}]", n.trim_end_matches(']')),
        None => doc_type.to_owned(),
    }
}

/// Every disagreement between the page and the types, one line each.
fn disagreements(page: &str, layouts: &[Layout]) -> Vec<String> {
    let messages = match parse_page(page) {
        Ok(m) => m,
        Err(e) => return vec![format!("docs/messages.md: {e}")],
    };
    let mut out = Vec::new();
    for layout in layouts {
        let name = layout.type_name;
        let Some(doc) = messages.iter().find(|m| m.type_name == name) else {
            out.push(format!("no section \"## `{name}` — N bytes\""));
            continue;
        };
        let at = |line: usize| format!("docs/messages.md:{line}: {name}");
        if doc.size != layout.size {
            out.push(format!(
                "{}: says {} bytes, the type has {}",
                at(doc.line),
                doc.size,
                layout.size
            ));
        }
        if layout.align != 8 {
            out.push(format!(
                "{name}: the page says 8-byte alignment, the type has {}",
                layout.align
            ));
        }
        let doc_names: Vec<&str> = doc.rows.iter().map(|r| r.name.as_str()).collect();
        let type_names: Vec<&str> = layout.fields.iter().map(|f| f.name).collect();
        if doc_names != type_names {
            out.push(format!(
                "{}: lists the fields {doc_names:?}, the type has {type_names:?}",
                at(doc.line)
            ));
        }
        row_disagreements(doc, layout, &mut out);
        // The rows tile the message: each field ends where the next begins, the last at the end.
        for pair in layout.fields.windows(2) {
            if pair[0].offset + pair[0].size != pair[1].offset {
                out.push(format!(
                    "{name}: hidden padding between {} and {}",
                    pair[0].name, pair[1].name
                ));
            }
        }
        if layout.fields.last().map(|f| f.offset + f.size) != Some(layout.size) {
            out.push(format!("{name}: hidden padding at the end"));
        }
    }
    for doc in &messages {
        if !layouts.iter().any(|l| l.type_name == doc.type_name) {
            out.push(format!(
                "docs/messages.md:{}: {} is not a type this test knows",
                doc.line, doc.type_name
            ));
        }
    }
    out
}

/// The rows of `doc` whose offset or type is not the field's of `layout`.
fn row_disagreements(doc: &DocMessage, layout: &Layout, out: &mut Vec<String>) {
    let name = layout.type_name;
    let at = |line: usize| format!("docs/messages.md:{line}: {name}");
    for row in &doc.rows {
        let Some(field) = layout.fields.iter().find(|f| f.name == row.name) else {
            continue;
        };
        if row.offset != field.offset {
            out.push(format!(
                "{}::{}: says offset {}, the type has {}",
                at(row.line),
                row.name,
                row.offset,
                field.offset
            ));
        }
        if rust_type(&row.doc_type) != field.type_name {
            out.push(format!(
                "{}::{}: says type {}, the type has {} ({} bytes)",
                at(row.line),
                row.name,
                row.doc_type,
                field.type_name,
                field.size
            ));
        }
    }
}

fn page() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/messages.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn every_size_offset_and_type_in_docs_messages_md_is_the_types() {
    let page = page();
    let messages = parse_page(&page).unwrap();
    assert_eq!(messages.len(), 10, "message sections found: {messages:?}");
    let rows: usize = messages.iter().map(|m| m.rows.len()).sum();
    assert_eq!(
        rows,
        8 + 8 + 17 + 16 + 17 + 4 + 5 + 9 + 11 + 3,
        "field rows found"
    );
    let version = format!(
        "`layout_version` (now **{}**)",
        bus::messages::LAYOUT_VERSION
    );
    assert!(page.contains(&version), "the page does not say {version}");
    let wrong = disagreements(&page, &layouts());
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
}

/// The check sees an edit of the page: a size, an offset, a type, a field renamed or left out.
#[test]
fn an_edit_of_the_page_alone_is_caught() {
    let page = page();
    let layouts = layouts();
    let edits = [
        (
            "## `scara::Command` — 176 bytes",
            "## `scara::Command` — 184 bytes",
        ),
        (
            "| 64 | u64 | `loop_allocations` |",
            "| 68 | u64 | `loop_allocations` |",
        ),
        (
            "| 112 | u32 | `fault_causes` |",
            "| 112 | u64 | `fault_causes` |",
        ),
        ("| 16 | u64 | `t_sent_ns` |", "| 16 | u64 | `t_sent` |"),
        ("| 56 | u32 | `role` |", "| 56 | u64 | `role` |"),
        (
            "## `scara::OperatorLogEntry` — 184 bytes",
            "## `scara::OperatorLogEntry` — 176 bytes",
        ),
        ("| 8 | u64 | `seq` | request number |\n", ""),
        (
            "| offset | type | field | meaning |",
            "| type | offset | field | meaning |",
        ),
    ];
    for (from, to) in edits {
        assert!(page.contains(from), "`{from}` is not on the page");
        let edited = page.replacen(from, to, 1);
        assert!(
            !disagreements(&edited, &layouts).is_empty(),
            "not caught: `{from}` → `{to}`"
        );
    }
}

/// The page's list of fault causes ("bits 8-15 the fault's causes: 8 position limit, ...") is
/// `plant_status::FAULT_CAUSES`, bit for bit.
#[test]
fn the_fault_causes_of_docs_messages_md_are_the_names_of_the_types() {
    use bus::messages::plant_status::{CAUSE_SHIFT, FAULT_CAUSES};
    let page = page();
    let marker = "the fault's causes: ";
    let list = page
        .split_once(marker)
        .and_then(|(_, rest)| rest.split_once(" |"))
        .map(|(list, _)| list)
        .unwrap_or_else(|| panic!("the page has no \"{marker}...\" in a table"));
    let items: Vec<&str> = list.split(", ").collect();
    assert_eq!(items.len(), FAULT_CAUSES.len(), "{items:?}");
    for (i, (item, name)) in items.iter().zip(FAULT_CAUSES).enumerate() {
        let bit = CAUSE_SHIFT as usize + i;
        let text = item
            .strip_prefix(&format!("{bit} "))
            .unwrap_or_else(|| panic!("cause {i}: `{item}` does not start with its bit {bit}"));
        assert!(
            text.contains(name),
            "bit {bit}: the page says `{text}`, the type `{name}`"
        );
    }
}
