//! The JSON form of the bus messages: one object per message, one member per field, in the order of
//! the struct. Floats are written in their shortest exact form (serde_json's, which reads back
//! bit for bit with its `float_roundtrip` parser); NaN and ±∞ as the strings `"NaN"`, `"Infinity"`,
//! `"-Infinity"`. The field lists here build the messages without `..`, so a field added to a
//! message in `bus` does not compile until it is added here too.

use std::io::Write;

use bus::messages::{Command, Health, JointState, LinkStatus, Reference};
use bus::operator::{OperatorLogEntry, REASON_BYTES};
use serde_json::{Map, Value};

/// The JSON type of a scalar field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scalar {
    /// `u8`
    U8,
    /// `u32`
    U32,
    /// `i32`
    I32,
    /// `u64`
    U64,
    /// `f64`
    F64,
}

/// The JSON type of a field: a scalar or a fixed-length array of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// One value.
    Scalar(Scalar),
    /// `[T; n]`.
    Array(Scalar, usize),
    /// UTF-8 text of at most `n` bytes, zero-padded on the bus (`[u8; n]`): a JSON string.
    Text(usize),
}

impl Kind {
    /// What a value of this kind is, for error messages.
    fn describe(self) -> String {
        let scalar = |s: Scalar| match s {
            Scalar::U8 => "integer 0..=255",
            Scalar::U32 => "integer 0..=4294967295",
            Scalar::I32 => "32-bit integer",
            Scalar::U64 => "integer ≥ 0",
            Scalar::F64 => "number",
        };
        match self {
            Kind::Scalar(Scalar::F64) => "a number".to_owned(),
            Kind::Scalar(s) => format!("an {}", scalar(s)),
            Kind::Array(s, n) => format!("an array of {n} × {}", scalar(s)),
            Kind::Text(n) => format!("a string of at most {n} bytes"),
        }
    }
}

/// A field type of a bus message.
trait Field: Sized {
    const KIND: Kind;
    fn write(&self, out: &mut Vec<u8>);
    fn read(v: &Value) -> Option<Self>;
}

const NO_FAIL: &str = "writing JSON into a Vec<u8> cannot fail";

fn write_f64(x: f64, out: &mut Vec<u8>) {
    if x.is_finite() {
        serde_json::to_writer(&mut *out, &x).expect(NO_FAIL);
    } else if x.is_nan() {
        out.extend_from_slice(b"\"NaN\"");
    } else if x > 0.0 {
        out.extend_from_slice(b"\"Infinity\"");
    } else {
        out.extend_from_slice(b"\"-Infinity\"");
    }
}

fn read_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => match s.as_str() {
            "NaN" => Some(f64::NAN),
            "Infinity" => Some(f64::INFINITY),
            "-Infinity" => Some(f64::NEG_INFINITY),
            _ => None,
        },
        _ => None,
    }
}

macro_rules! integer_field {
    ($($t:ty => $scalar:ident),*) => {$(
        impl Field for $t {
            const KIND: Kind = Kind::Scalar(Scalar::$scalar);
            fn write(&self, out: &mut Vec<u8>) {
                write!(out, "{self}").expect(NO_FAIL);
            }
            fn read(v: &Value) -> Option<Self> {
                v.as_i64()
                    .and_then(|x| <$t>::try_from(x).ok())
                    .or_else(|| v.as_u64().and_then(|x| <$t>::try_from(x).ok()))
            }
        }
    )*};
}

integer_field!(u8 => U8, u32 => U32, i32 => I32, u64 => U64);

impl Field for f64 {
    const KIND: Kind = Kind::Scalar(Scalar::F64);
    fn write(&self, out: &mut Vec<u8>) {
        write_f64(*self, out);
    }
    fn read(v: &Value) -> Option<Self> {
        read_f64(v)
    }
}

macro_rules! array_field {
    ($($t:ident; $n:expr),*) => {$(
        impl Field for [$t; $n] {
            const KIND: Kind = match <$t as Field>::KIND {
                Kind::Scalar(s) => Kind::Array(s, $n),
                Kind::Array(..) | Kind::Text(_) => panic!("arrays of arrays are not message fields"),
            };
            fn write(&self, out: &mut Vec<u8>) {
                out.push(b'[');
                for (i, x) in self.iter().enumerate() {
                    if i > 0 {
                        out.push(b',');
                    }
                    x.write(out);
                }
                out.push(b']');
            }
            fn read(v: &Value) -> Option<Self> {
                let items = v.as_array().filter(|a| a.len() == $n)?;
                let mut out = [<$t>::default(); $n];
                for (o, item) in out.iter_mut().zip(items) {
                    *o = <$t as Field>::read(item)?;
                }
                Some(out)
            }
        }
    )*};
}

array_field!(f64; 2, f64; 4, u8; 2, u8; 5, u8; 6, u64; bus::messages::HEALTH_COUNTERS);

/// A reason text: the JSON string of its bytes up to the first zero (bytes that are not UTF-8
/// are replaced, as the bus's readers show them); read back zero-padded.
impl Field for [u8; REASON_BYTES] {
    const KIND: Kind = Kind::Text(REASON_BYTES);
    fn write(&self, out: &mut Vec<u8>) {
        let end = self.iter().position(|b| *b == 0).unwrap_or(REASON_BYTES);
        let text = String::from_utf8_lossy(&self[..end]);
        serde_json::to_writer(&mut *out, &text).expect(NO_FAIL);
    }
    fn read(v: &Value) -> Option<Self> {
        let text = v.as_str()?.as_bytes();
        let mut out = [0; REASON_BYTES];
        out.get_mut(..text.len())?.copy_from_slice(text);
        Some(out)
    }
}

/// A bus message in its JSON form; its JSON Schema is derived from the type (`schemars`).
pub(crate) trait JsonMessage: Sized + schemars::JsonSchema {
    /// The schema's name (`scara.JointState`).
    const SCHEMA_NAME: &'static str;
    /// The struct's name in `bus::messages`.
    const STRUCT: &'static str;
    /// Every field, in order, with its JSON type (held to the type's derived schema by the
    /// schema's tests).
    #[cfg(test)]
    const FIELDS: &'static [(&'static str, Kind)];
    /// Appends the message's JSON object to `out`.
    fn encode(&self, out: &mut Vec<u8>);
    /// The message of a JSON object; the error names the field.
    fn decode(object: &Map<String, Value>) -> Result<Self, String>;
}

macro_rules! json_message {
    ($ty:ident { $($field:ident: $kind:ty),* $(,)? }) => {
        impl JsonMessage for $ty {
            const SCHEMA_NAME: &'static str = concat!("scara.", stringify!($ty));
            const STRUCT: &'static str = stringify!($ty);
            #[cfg(test)]
            const FIELDS: &'static [(&'static str, Kind)] =
                &[$((stringify!($field), <$kind as Field>::KIND)),*];
            fn encode(&self, out: &mut Vec<u8>) {
                out.push(b'{');
                $(
                    out.extend_from_slice(concat!("\"", stringify!($field), "\":").as_bytes());
                    <$kind as Field>::write(&self.$field, out);
                    out.push(b',');
                )*
                if let Some(last) = out.last_mut() {
                    *last = b'}';
                }
            }
            fn decode(object: &Map<String, Value>) -> Result<Self, String> {
                Ok($ty {$(
                    $field: {
                        let name = stringify!($field);
                        let v = object.get(name).ok_or_else(|| format!("no field `{name}`"))?;
                        <$kind as Field>::read(v).ok_or_else(|| {
                            format!("field `{name}`: {v} is not {}", <$kind as Field>::KIND.describe())
                        })?
                    },
                )*})
            }
        }
    };
}

json_message!(JointState {
    layout_version: u32,
    status: u32,
    tick: u64,
    t_sample_ns: u64,
    t_deadline_ns: u64,
    q_rad: [f64; 2],
    qd_rad_s: [f64; 2],
    applied_u_v: [f64; 2],
});

json_message!(Reference {
    layout_version: u32,
    flags: u32,
    tick: u64,
    t_sent_ns: u64,
    q_rad: [f64; 2],
    qd_rad_s: [f64; 2],
    qdd_rad_s2: [f64; 2],
    xy_m: [f64; 2],
});

json_message!(Command {
    layout_version: u32,
    flags: u32,
    tick: u64,
    t_sample_ns: u64,
    t_woke_ns: u64,
    t_sent_ns: u64,
    u_v: [f64; 2],
    e_rad: [f64; 2],
    s: [f64; 2],
    d: [f64; 2],
    q_ref_rad: [f64; 2],
    qd_ref_rad_s: [f64; 2],
    qdd_ref_rad_s2: [f64; 2],
    xy_ref_m: [f64; 2],
    region: [u8; 2],
    law: u8,
    reserved: [u8; 5],
});

json_message!(Health {
    layout_version: u32,
    role: u32,
    pid: u32,
    state: u32,
    seq: u64,
    t_ns: u64,
    tick: u64,
    run_ticks: u64,
    core: i32,
    policy: i32,
    priority: i32,
    memory_locked: u32,
    loop_allocations: u64,
    loop_pooled_blocks: u64,
    cpu_time_ns: u64,
    counters: [u64; bus::messages::HEALTH_COUNTERS],
});

json_message!(LinkStatus {
    layout_version: u32,
    drive_state: u32,
    tick: u64,
    t_ns: u64,
    received: u64,
    lost: u64,
    duplicates: u64,
    reordered: u64,
    corrupt: u64,
    foreign: u64,
    consecutive_losses: u64,
    max_consecutive_losses: u64,
    clamped_ticks: u64,
    state_to_publish_p99_ns: u64,
    state_to_command_p99_ns: u64,
    fault_causes: u32,
    reserved: u32,
});

json_message!(OperatorLogEntry {
    layout_version: u32,
    kind: u32,
    seq: u64,
    t_sent_ns: u64,
    args: [f64; 4],
    role: u32,
    verdict: u32,
    tick: u64,
    t_arrived_ns: u64,
    t_answered_ns: u64,
    reason: [u8; REASON_BYTES],
});

/// Decodes one message's JSON bytes.
pub(crate) fn decode<M: JsonMessage>(bytes: &[u8]) -> Result<M, String> {
    let mut object: Map<String, Value> =
        serde_json::from_slice(bytes).map_err(|e| format!("not a JSON object: {e}"))?;
    if M::STRUCT == "Command" {
        upgrade_command(&mut object);
    }
    M::decode(&object)
}

/// A command recorded before it had its `law` byte: that byte was the first of its six
/// `reserved` ones (0, "no law named"), the same wire layout; read as such.
fn upgrade_command(object: &mut Map<String, Value>) {
    if object.contains_key("law") {
        return;
    }
    let Some(Value::Array(reserved)) = object.get_mut("reserved") else {
        return;
    };
    if reserved.len() == 6 {
        let law = reserved.remove(0);
        object.insert("law".to_owned(), law);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<M: JsonMessage + PartialEq + std::fmt::Debug>(m: &M) -> M {
        let mut buf = Vec::new();
        m.encode(&mut buf);
        let text = String::from_utf8(buf.clone()).expect("JSON is UTF-8");
        let parsed: Value = serde_json::from_str(&text).expect("valid JSON");
        assert_eq!(
            parsed.as_object().map(Map::len),
            Some(M::FIELDS.len()),
            "{text}"
        );
        decode::<M>(&buf).expect("decodes")
    }

    #[test]
    fn floats_round_trip_bit_for_bit_and_non_finite_ones_as_strings() {
        let awkward = [
            0.1 + 0.2,
            -0.0,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            1e-300,
            std::f64::consts::PI,
            -1.0 / 3.0,
            1e16,
            123_456_789.123_456_78,
        ];
        for pair in awkward.chunks(2) {
            let m = JointState {
                q_rad: [pair[0], pair[1]],
                tick: u64::MAX,
                t_sample_ns: u64::MAX - 1,
                ..JointState::default()
            };
            let back = round_trip(&m);
            assert_eq!(back.q_rad.map(f64::to_bits), m.q_rad.map(f64::to_bits));
            assert_eq!(back.tick, u64::MAX);
        }
        let m = Command {
            u_v: [f64::NAN, f64::INFINITY],
            e_rad: [f64::NEG_INFINITY, 1.0],
            region: [3, 255],
            law: 2,
            ..Command::default()
        };
        let mut buf = Vec::new();
        m.encode(&mut buf);
        let text = String::from_utf8(buf).expect("UTF-8");
        assert!(
            text.contains(r#""u_v":["NaN","Infinity"],"e_rad":["-Infinity",1.0]"#),
            "{text}"
        );
        let back = round_trip(&m);
        assert!(back.u_v[0].is_nan());
        assert_eq!(back.u_v[1], f64::INFINITY);
        assert_eq!(back.e_rad, [f64::NEG_INFINITY, 1.0]);
        assert_eq!(back.region, [3, 255]);
        assert_eq!(back.law, 2);
        let h = Health {
            core: -1,
            counters: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, u64::MAX],
            ..Health::default()
        };
        assert_eq!(round_trip(&h), h);
    }

    #[test]
    fn a_command_recorded_before_its_law_byte_reads_with_law_0() {
        let mut buf = Vec::new();
        Command {
            tick: 7,
            ..Command::default()
        }
        .encode(&mut buf);
        let old = String::from_utf8(buf).expect("UTF-8").replace(
            r#""law":0,"reserved":[0,0,0,0,0]"#,
            r#""reserved":[0,0,0,0,0,0]"#,
        );
        assert!(old.contains(r#""reserved":[0,0,0,0,0,0]"#), "{old}");
        let back = decode::<Command>(old.as_bytes()).expect("the old layout reads");
        assert_eq!((back.tick, back.law), (7, 0));
    }

    #[test]
    fn an_operator_entry_round_trips_with_its_reason_as_a_string() {
        let request = bus::operator::OperatorRequest {
            layout_version: 1,
            kind: bus::operator::request_kind::MOVE_TO,
            seq: 7,
            t_sent_ns: 123,
            args: [0.3, -0.1, f64::NAN, 0.5],
        };
        let answer = bus::operator::OperatorAnswer::new(
            bus::messages::Role::Planner,
            &request,
            false,
            "unreachable: \"x\" beyond the arm's reach — ½",
        );
        let m = OperatorLogEntry::answered(&request, &answer);
        let mut buf = Vec::new();
        m.encode(&mut buf);
        let text = String::from_utf8(buf).expect("UTF-8");
        assert!(
            text.contains(r#""reason":"unreachable: \"x\" beyond the arm's reach — ½""#),
            "{text}"
        );
        assert!(text.contains(r#""args":[0.3,-0.1,"NaN",0.5]"#), "{text}");
        let back = round_trip(&m);
        assert_eq!(back.reason, m.reason);
        assert_eq!(back.reason_text(), answer.reason_text());
        assert_eq!(
            (back.kind, back.seq, back.verdict),
            (m.kind, m.seq, m.verdict)
        );
        assert!(back.args[2].is_nan());
        let reason = format!(
            r#""reason":"{}""#,
            answer.reason_text().replace('"', "\\\"")
        );
        assert!(text.contains(&reason), "{text}");
        let long = text.replace(
            &reason,
            &format!(r#""reason":"{}""#, "x".repeat(REASON_BYTES + 1)),
        );
        let e = decode::<OperatorLogEntry>(long.as_bytes()).expect_err("too long");
        assert!(
            e.contains("`reason`") && e.contains("at most 96 bytes"),
            "{e}"
        );
    }

    #[test]
    fn a_missing_or_mistyped_field_is_named() {
        let e = decode::<JointState>(br#"{"layout_version":1}"#).expect_err("incomplete");
        assert!(e.contains("`status`"), "{e}");
        let mut buf = Vec::new();
        JointState::default().encode(&mut buf);
        let text = String::from_utf8(buf)
            .expect("UTF-8")
            .replace(r#""q_rad":[0.0,0.0]"#, r#""q_rad":[0.0]"#);
        let e = decode::<JointState>(text.as_bytes()).expect_err("short array");
        assert!(e.contains("`q_rad`"), "{e}");
        let e = decode::<Health>(br#"{"core": 1.5}"#).expect_err("not an object of fields");
        assert!(e.contains("no field"), "{e}");
    }
}
