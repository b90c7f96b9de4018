//! `docs/device-protocol.md` states, for each datagram, its size and a table of its fields
//! (offset, size, type, name). This test reads that page and checks every row against the wire
//! types of the codec, [`StateFrame`] and [`CommandFrame`] (`size_of`, `offset_of!` and each
//! field's zerocopy type), so an edit of either without the other fails here. The field lists
//! below are complete by construction: each is an exhaustive destructuring pattern (no `..`), so
//! a field added to a frame and not listed here does not compile.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::mem::{offset_of, size_of};
use std::path::Path;

use device_link::{COMMAND_LEN, CommandFrame, STATE_LEN, StateFrame};
use zerocopy::FromZeros;
use zerocopy::little_endian::{F32, I32, U16, U32, U64};

/// The page's name of a wire type: `u16`, `i32`, `u8[4]`, ...
trait DocType {
    /// The type as the page writes it.
    fn doc_type() -> String;
}

macro_rules! doc_type {
    ($($ty:ty => $name:literal),* $(,)?) => {
        $(impl DocType for $ty {
            fn doc_type() -> String {
                $name.to_owned()
            }
        })*
    };
}

doc_type!(U16 => "u16", U32 => "u32", U64 => "u64", I32 => "i32", F32 => "f32", u8 => "u8");

/// An array is the page's "element[n]" when written whole ("u8[4]"), else one row per element.
trait Field {
    /// The rows this field is on the page: (name, offset in the field, size, type).
    fn rows(name: &str) -> Vec<(String, usize, usize, String)>;
}

impl<T: DocType> Field for T {
    fn rows(name: &str) -> Vec<(String, usize, usize, String)> {
        vec![(name.to_owned(), 0, size_of::<T>(), T::doc_type())]
    }
}

impl<T: DocType, const N: usize> Field for [T; N] {
    fn rows(name: &str) -> Vec<(String, usize, usize, String)> {
        if size_of::<T>() == 1 {
            return vec![(name.to_owned(), 0, N, format!("{}[{N}]", T::doc_type()))];
        }
        (0..N)
            .map(|i| {
                let at = i * size_of::<T>();
                (format!("{name}[{i}]"), at, size_of::<T>(), T::doc_type())
            })
            .collect()
    }
}

fn rows_of<S, F: Field>(_field: fn(&S) -> &F, name: &str, offset: usize) -> Vec<Row> {
    F::rows(name)
        .into_iter()
        .map(|(name, at, size, doc_type)| Row {
            offset: offset + at,
            size,
            doc_type,
            name,
        })
        .collect()
}

/// One row of a field table, as the type has it or as the page states it.
#[derive(Debug, PartialEq)]
struct Row {
    offset: usize,
    size: usize,
    doc_type: String,
    name: String,
}

/// The rows of `$ty` with its fields `$field`, which must be all of its fields, in order.
macro_rules! rows {
    ($ty:ident { $($field:ident),* $(,)? }) => {{
        // Exhaustive: a field of the struct missing from the list does not compile.
        let $ty { $($field: _),* } = $ty::new_zeroed();
        let mut rows = Vec::new();
        $(rows.extend(rows_of(|f: &$ty| &f.$field, stringify!($field), offset_of!($ty, $field)));)*
        rows
    }};
}

/// The field table under the heading that starts with `heading`, and the size the heading
/// states ("## State datagram (device → bridge) — 52 bytes").
fn doc_table(page: &str, heading: &str) -> (usize, Vec<Row>) {
    let mut lines = page.lines().skip_while(|l| !l.starts_with(heading));
    let title = lines
        .next()
        .unwrap_or_else(|| panic!("no heading {heading}"));
    let size = title
        .rsplit('—')
        .next()
        .and_then(|s| s.trim().strip_suffix(" bytes"))
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no \"— N bytes\" in {title}"));
    let table: Vec<&str> = lines
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .collect();
    assert_eq!(
        table
            .first()
            .map(|h| h.split('|').map(str::trim).collect::<Vec<_>>()),
        Some(vec![
            "", "offset", "size", "type", "field", "meaning", "units", ""
        ]),
        "{heading}: the table's header"
    );
    let rows = table
        .iter()
        .skip(2)
        .map(|line| {
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            let number = |i: usize| -> usize {
                cells[i]
                    .parse()
                    .unwrap_or_else(|_| panic!("{heading}: not a number: {line}"))
            };
            Row {
                offset: number(1),
                size: number(2),
                doc_type: cells[3].to_owned(),
                name: cells[4].trim_matches('`').to_owned(),
            }
        })
        .collect();
    (size, rows)
}

fn page() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/device-protocol.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_state_datagram_table_is_the_state_frame() {
    let (size, rows) = doc_table(&page(), "## State datagram");
    assert_eq!(size, size_of::<StateFrame>());
    assert_eq!(size, STATE_LEN);
    let frame = rows!(StateFrame {
        magic,
        version,
        kind,
        seq,
        tick,
        device_time_us,
        encoder_counts,
        velocity_counts_per_s,
        status,
        fault,
        crc,
    });
    assert_eq!(rows, frame);
}

#[test]
fn the_command_datagram_table_is_the_command_frame() {
    let (size, rows) = doc_table(&page(), "## Command datagram");
    assert_eq!(size, size_of::<CommandFrame>());
    assert_eq!(size, COMMAND_LEN);
    let frame = rows!(CommandFrame {
        magic,
        version,
        kind,
        seq,
        tick,
        volts,
        control,
        reserved,
        crc,
    });
    assert_eq!(rows, frame);
}

#[test]
fn a_wrong_offset_on_the_page_is_caught() {
    let page = page().replacen("| 36 | 4 | i32 |", "| 37 | 4 | i32 |", 1);
    let (_, rows) = doc_table(&page, "## State datagram");
    let frame = rows!(StateFrame {
        magic,
        version,
        kind,
        seq,
        tick,
        device_time_us,
        encoder_counts,
        velocity_counts_per_s,
        status,
        fault,
        crc,
    });
    assert_ne!(rows, frame);
}
