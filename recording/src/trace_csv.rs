//! The per-tick trace as CSV: one row per tick, columns documented in the README.
//!
//! Written and read with the `csv` crate (quoting, line ends, a header record). Each float field
//! is Rust's shortest round-trip form (`Display`, not the `csv` crate's serde float form, which
//! writes `1.0` and `1e-7` where a trace has `1` and `0.0000001`), so reading a trace back gives
//! the same bits, traces written before read back unchanged, and two traces are bit-identical
//! exactly when their files are.

use std::fmt::Write as _;
use std::io::{Read, Write};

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
    /// The text is not CSV (say, not UTF-8).
    #[error("{0}")]
    Csv(String),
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
pub fn write(out: impl Write, records: &[TickRecord]) -> std::io::Result<()> {
    let mut trace = TraceWriter::new(out)?;
    for r in records {
        trace.row(r)?;
    }
    trace.flush()
}

/// A trace written as the run goes: the header when made, then one [`TraceWriter::row`] per
/// tick. Its buffers are reused from row to row: a row allocates nothing once they have grown.
pub struct TraceWriter<W: Write> {
    csv: csv::Writer<W>,
    /// The row being built, reused.
    record: csv::ByteRecord,
    /// One field's text, reused.
    field: String,
}

impl<W: Write> TraceWriter<W> {
    /// Writes the header line to `out`.
    pub fn new(out: W) -> std::io::Result<Self> {
        let mut csv = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(out);
        csv.write_record(COLUMNS)?;
        Ok(Self {
            csv,
            record: csv::ByteRecord::with_capacity(512, COLUMNS.len()),
            field: String::with_capacity(32),
        })
    }

    /// Writes one record as one line, as [`write`] does.
    pub fn row(&mut self, r: &TickRecord) -> std::io::Result<()> {
        self.record.clear();
        self.push(r.tick);
        self.push(r.t_s);
        for pair in [
            r.q_rad,
            r.qd_rad_s,
            r.q_ref_rad,
            r.qd_ref_rad_s,
            r.qdd_ref_rad_s2,
            r.e_rad,
            r.s,
            r.d,
            r.u_v,
        ] {
            self.push(pair[0]);
            self.push(pair[1]);
        }
        self.record.push_field(region_name(r.region[0]).as_bytes());
        self.record.push_field(region_name(r.region[1]).as_bytes());
        for pair in [r.xy_m, r.xy_ref_m] {
            self.push(pair[0]);
            self.push(pair[1]);
        }
        self.csv.write_byte_record(&self.record)?;
        Ok(())
    }

    /// Appends one number to the row, in its `Display` form.
    fn push(&mut self, value: impl std::fmt::Display) {
        self.field.clear();
        // Writing into a String cannot fail.
        let _ = write!(self.field, "{value}");
        self.record.push_field(self.field.as_bytes());
    }

    /// Writes out what is buffered.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.csv.flush()
    }
}

fn region_name(code: u8) -> &'static str {
    Region::from_code(code).map_or("unknown", Region::name)
}

/// Reads a trace written by [`write`].
pub fn read(input: impl Read) -> Result<Vec<TickRecord>, TraceCsvError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(input);
    let header = reader.headers().map_err(csv_error)?;
    if !header.iter().eq(COLUMNS) {
        return Err(TraceCsvError::Header {
            expected: COLUMNS.join(","),
        });
    }
    let mut records = Vec::new();
    let mut row = csv::StringRecord::new();
    while reader.read_record(&mut row).map_err(csv_error)? {
        // A line of blanks is one empty field: skipped, as an empty line is.
        if row.iter().all(str::is_empty) {
            continue;
        }
        let line_no = row.position().map_or(0, |p| p.line() as usize);
        records.push(parse_row(&row, line_no)?);
    }
    Ok(records)
}

fn csv_error(e: csv::Error) -> TraceCsvError {
    let text = e.to_string();
    match e.into_kind() {
        csv::ErrorKind::Io(io) => TraceCsvError::Io(io),
        _ => TraceCsvError::Csv(text),
    }
}

fn parse_row(fields: &csv::StringRecord, line_no: usize) -> Result<TickRecord, TraceCsvError> {
    if fields.len() != COLUMNS.len() {
        return Err(TraceCsvError::Row {
            line: line_no,
            column: COLUMNS[fields.len().min(COLUMNS.len() - 1)],
            problem: format!("expected {} columns, found {}", COLUMNS.len(), fields.len()),
        });
    }
    let field = |i: usize| fields.get(i).unwrap_or_default();
    let f = |i: usize| -> Result<f64, TraceCsvError> {
        field(i).parse::<f64>().map_err(|e| TraceCsvError::Row {
            line: line_no,
            column: COLUMNS[i],
            problem: format!("not a number ({e})"),
        })
    };
    let region = |i: usize| -> Result<Region, TraceCsvError> {
        Region::from_name(field(i)).ok_or_else(|| TraceCsvError::Row {
            line: line_no,
            column: COLUMNS[i],
            problem: format!("unknown region `{}`", field(i)),
        })
    };
    let tick = field(0).parse::<u64>().map_err(|e| TraceCsvError::Row {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A record whose floats are the awkward ones: integral, tiny, huge, subnormal, negative
    /// zero, non-finite, and a sum with no short decimal form.
    fn awkward() -> TickRecord {
        TickRecord {
            tick: 7,
            t_s: 0.007,
            q_rad: [1.0, 1e-7],
            qd_rad_s: [f64::MAX, 5e-324],
            q_ref_rad: [-0.0, 0.1 + 0.2],
            qd_ref_rad_s: [f64::NAN, f64::INFINITY],
            qdd_ref_rad_s2: [f64::NEG_INFINITY, -1.5e300],
            e_rad: [123_456_789.0, -2.5e-12],
            s: [0.5, -0.5],
            d: [0.0, 3.0],
            u_v: [-24.0, 24.0],
            region: [Region::ALL[0].code(), Region::ALL[3].code()],
            in_dead_zone: [Region::ALL[0].is_dead_zone(), Region::ALL[3].is_dead_zone()],
            xy_m: [0.25, -0.125],
            xy_ref_m: [1e21, 1e-21],
        }
    }

    fn bits(r: &TickRecord) -> Vec<u64> {
        let pairs = [
            r.q_rad,
            r.qd_rad_s,
            r.q_ref_rad,
            r.qd_ref_rad_s,
            r.qdd_ref_rad_s2,
            r.e_rad,
            r.s,
            r.d,
            r.u_v,
            r.xy_m,
            r.xy_ref_m,
        ];
        std::iter::once(r.t_s)
            .chain(pairs.iter().flatten().copied())
            .map(f64::to_bits)
            .collect()
    }

    #[test]
    fn a_row_is_each_number_in_its_display_form_and_reads_back_bit_for_bit() {
        let record = awkward();
        let mut out = Vec::new();
        write(&mut out, &[record, record]).expect("writes to memory");
        let text = String::from_utf8(out.clone()).expect("UTF-8");
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(COLUMNS.join(",").as_str()));
        let [r1, r2] = [Region::ALL[0].name(), Region::ALL[3].name()];
        // The line the trace has always had (the form of traces written before the csv crate).
        let expected = format!(
            "7,0.007,1,0.0000001,{},{},-0,0.30000000000000004,NaN,inf,-inf,{},123456789,\
             -0.0000000000025,0.5,-0.5,0,3,-24,24,{r1},{r2},0.25,-0.125,{},{}",
            f64::MAX,
            5e-324,
            -1.5e300,
            1e21,
            1e-21
        );
        assert_eq!(lines.next(), Some(expected.as_str()));
        assert_eq!(lines.next(), Some(expected.as_str()));
        assert_eq!(lines.next(), None);
        assert!(text.ends_with('\n') && !text.contains('\r'), "{text:?}");
        let back = read(out.as_slice()).expect("reads back");
        assert_eq!(back.len(), 2);
        assert_eq!(bits(&back[0]), bits(&record));
        assert_eq!(back[0].tick, 7);
        assert_eq!(back[0].region, record.region);
        assert_eq!(back[0].in_dead_zone, record.in_dead_zone);
    }

    #[test]
    fn a_trace_with_crlf_line_ends_quoted_fields_and_blank_lines_reads() {
        let mut out = Vec::new();
        write(&mut out, &[awkward()]).expect("writes to memory");
        let text = String::from_utf8(out).expect("UTF-8");
        let row = text
            .lines()
            .nth(1)
            .expect("one row")
            .replacen("7,", "\"7\",", 1);
        let edited = format!("{}\r\n\r\n{row}\r\n   \r\n", COLUMNS.join(","));
        let back = read(edited.as_bytes()).expect("reads");
        assert_eq!(back.len(), 1);
        assert_eq!(bits(&back[0]), bits(&awkward()));
    }

    #[test]
    fn bad_rows_name_the_line_and_the_column() {
        let header = COLUMNS.join(",");
        let e = read(format!("{header}\n1,2\n").as_bytes()).expect_err("short row");
        assert_eq!(
            e.to_string(),
            "line 2: column `q1_rad`: expected 26 columns, found 2"
        );
        let mut out = Vec::new();
        write(&mut out, &[awkward()]).expect("writes to memory");
        let text = String::from_utf8(out)
            .expect("UTF-8")
            .replace(",0.007,", ",x,");
        let e = read(text.as_bytes()).expect_err("not a number");
        assert!(
            e.to_string()
                .starts_with("line 2: column `t_s`: not a number"),
            "{e}"
        );
        let e = read("tick,t_s\n".as_bytes()).expect_err("another header");
        assert!(matches!(e, TraceCsvError::Header { .. }), "{e}");
        let e = read(&b""[..]).expect_err("empty");
        assert!(matches!(e, TraceCsvError::Header { .. }), "{e}");
    }
}
