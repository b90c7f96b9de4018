//! The per-tick trace as CSV: one row per tick, columns documented in the README.
//!
//! Floats are written in Rust's shortest round-trip form, so reading a trace back gives the same
//! bits, and two traces are bit-identical exactly when their files are.

use std::io::{BufRead, Write};

use controller::Region;
use monitor::TickRecord;

/// The header, in column order.
pub const COLUMNS: [&str; 26] = [
    "tick",
    "t_s",
    "q1_rad",
    "q2_rad",
    "qd1_rad_s",
    "qd2_rad_s",
    "q1_ref_rad",
    "q2_ref_rad",
    "qd1_ref_rad_s",
    "qd2_ref_rad_s",
    "qdd1_ref_rad_s2",
    "qdd2_ref_rad_s2",
    "e1_rad",
    "e2_rad",
    "s1",
    "s2",
    "d1",
    "d2",
    "u1_v",
    "u2_v",
    "region1",
    "region2",
    "x_m",
    "y_m",
    "x_ref_m",
    "y_ref_m",
];

/// Why a trace cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum TraceCsvError {
    /// Reading failed.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// The header is not this format's.
    #[error("line 1: the header is not a trace header (expected {expected})")]
    Header {
        /// The expected header.
        expected: String,
    },
    /// A row is malformed.
    #[error("line {line}: column `{column}`: {problem}")]
    Row {
        /// 1-based line.
        line: usize,
        /// Column name.
        column: &'static str,
        /// What is wrong.
        problem: String,
    },
}

/// Writes the header and every record.
pub fn write(out: &mut impl Write, records: &[TickRecord]) -> std::io::Result<()> {
    write_header(out)?;
    for r in records {
        write_row(out, r)?;
    }
    Ok(())
}

/// Writes the header line (for a trace written as the run goes: then one [`write_row`] per tick).
pub fn write_header(out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "{}", COLUMNS.join(","))
}

fn region_name(code: u8) -> &'static str {
    Region::from_code(code).map_or("unknown", Region::name)
}

/// Writes one record as one line, as [`write`] does.
pub fn write_row(out: &mut impl Write, r: &TickRecord) -> std::io::Result<()> {
    writeln!(
        out,
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        r.tick,
        r.t_s,
        r.q_rad[0],
        r.q_rad[1],
        r.qd_rad_s[0],
        r.qd_rad_s[1],
        r.q_ref_rad[0],
        r.q_ref_rad[1],
        r.qd_ref_rad_s[0],
        r.qd_ref_rad_s[1],
        r.qdd_ref_rad_s2[0],
        r.qdd_ref_rad_s2[1],
        r.e_rad[0],
        r.e_rad[1],
        r.s[0],
        r.s[1],
        r.d[0],
        r.d[1],
        r.u_v[0],
        r.u_v[1],
        region_name(r.region[0]),
        region_name(r.region[1]),
        r.xy_m[0],
        r.xy_m[1],
        r.xy_ref_m[0],
        r.xy_ref_m[1],
    )
}

/// Reads a trace written by [`write`].
pub fn read(input: impl BufRead) -> Result<Vec<TickRecord>, TraceCsvError> {
    let mut lines = input.lines();
    let header = lines.next().transpose()?.unwrap_or_default();
    let expected = COLUMNS.join(",");
    if header.trim_end() != expected {
        return Err(TraceCsvError::Header { expected });
    }
    let mut records = Vec::new();
    for (i, line) in lines.enumerate() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        records.push(parse_row(&line, i + 2)?);
    }
    Ok(records)
}

fn parse_row(line: &str, line_no: usize) -> Result<TickRecord, TraceCsvError> {
    let fields: Vec<&str> = line.split(',').collect();
    if fields.len() != COLUMNS.len() {
        return Err(TraceCsvError::Row {
            line: line_no,
            column: COLUMNS[fields.len().min(COLUMNS.len() - 1)],
            problem: format!("expected {} columns, found {}", COLUMNS.len(), fields.len()),
        });
    }
    let f = |i: usize| -> Result<f64, TraceCsvError> {
        fields[i]
            .trim()
            .parse::<f64>()
            .map_err(|e| TraceCsvError::Row {
                line: line_no,
                column: COLUMNS[i],
                problem: format!("not a number ({e})"),
            })
    };
    let region = |i: usize| -> Result<Region, TraceCsvError> {
        Region::from_name(fields[i].trim()).ok_or_else(|| TraceCsvError::Row {
            line: line_no,
            column: COLUMNS[i],
            problem: format!("unknown region `{}`", fields[i]),
        })
    };
    let tick = fields[0]
        .trim()
        .parse::<u64>()
        .map_err(|e| TraceCsvError::Row {
            line: line_no,
            column: COLUMNS[0],
            problem: format!("not a tick number ({e})"),
        })?;
    let (r1, r2) = (region(20)?, region(21)?);
    Ok(TickRecord {
        tick,
        t_s: f(1)?,
        q_rad: [f(2)?, f(3)?],
        qd_rad_s: [f(4)?, f(5)?],
        q_ref_rad: [f(6)?, f(7)?],
        qd_ref_rad_s: [f(8)?, f(9)?],
        qdd_ref_rad_s2: [f(10)?, f(11)?],
        e_rad: [f(12)?, f(13)?],
        s: [f(14)?, f(15)?],
        d: [f(16)?, f(17)?],
        u_v: [f(18)?, f(19)?],
        region: [r1.code(), r2.code()],
        in_dead_zone: [r1.is_dead_zone(), r2.is_dead_zone()],
        xy_m: [f(22)?, f(23)?],
        xy_ref_m: [f(24)?, f(25)?],
    })
}
