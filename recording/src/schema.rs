//! The JSON Schema of each message, derived from the type by `schemars` (`bus` feature `schema`):
//! its fields, their JSON types and their doc comments as descriptions. The descriptions are made
//! plain text here, with the flag bits, counter indices and codes they link to spelled out from
//! the named constants and enums of `bus::messages`, so a reader of the recording in Foxglove or
//! PlotJuggler sees what each field is and in which unit, without this repository.

use bus::messages::{self, LifeState, Role};
use schemars::JsonSchema;
use serde_json::Value;

use super::codec::JsonMessage;

/// One named constant of a set of bits or indices: its identifier and its value.
struct Named {
    name: &'static str,
    value: u64,
}

/// The constants `$constant` of `bus::messages::$module`, each named by its own identifier.
macro_rules! named {
    ($module:ident: $($constant:ident),* $(,)?) => {
        &[$(Named {
            name: stringify!($constant),
            value: messages::$module::$constant as u64,
        }),*]
    };
}

/// The status bits of [`messages::plant_status`]; the cause bits are its `FAULT_CAUSES`.
const PLANT_STATUS: &[Named] =
    named!(plant_status: HOLDING, FAULT, FINAL, NOT_ENABLED, STOPPED, ESTOPPED);
/// The bits of [`messages::command_flags`].
const COMMAND_FLAGS: &[Named] = named!(command_flags: REFERENCE_HELD, STATE_INVALID, LAW_TRANSFER);
/// The indices of [`messages::plant_counters`].
const PLANT_COUNTERS: &[Named] = named!(plant_counters:
    DEADLINE_MISSES,
    ON_TIME,
    REJECTED_NOT_FINITE,
    REJECTED_OUT_OF_RANGE,
    REJECTED_BAD_TICK,
    HELD,
    FAULTED,
    TICK_OVERRUNS,
    REJECTED_LATE,
    FLOODED_TICKS,
);
/// The indices of [`messages::controller_counters`].
const CONTROLLER_COUNTERS: &[Named] = named!(controller_counters:
    STATES,
    STATES_MISSED,
    REFERENCE_HELD,
    REFERENCES,
    INVALID_STATES,
    COMMANDS,
    REFERENCES_NOT_FINITE,
    REFERENCES_BAD_TICK,
    LAW_SWITCHES,
);
/// The indices of [`messages::planner_counters`].
const PLANNER_COUNTERS: &[Named] = named!(planner_counters: REFERENCES);

/// "bit 0 HOLDING; bit 1 FAULT; ...".
fn bits(set: &[Named]) -> String {
    let parts: Vec<String> = set
        .iter()
        .map(|b| format!("bit {} {}", b.value.trailing_zeros(), b.name))
        .collect();
    parts.join("; ")
}

/// "[0] DEADLINE_MISSES; [1] ON_TIME; ...".
fn indices(set: &[Named]) -> String {
    let parts: Vec<String> = set
        .iter()
        .map(|i| format!("[{}] {}", i.value, i.name))
        .collect();
    parts.join("; ")
}

/// "1 Planner (trajectory-planner); 2 Controller (controller); ...": each code with its variant
/// and the variant's doc comment, from the enum's derived schema.
fn codes<E: JsonSchema>(variants: impl Iterator<Item = (u32, String)>) -> String {
    let schema = Value::from(schemars::schema_for!(E));
    let doc_of = |variant: &str| -> String {
        schema["oneOf"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|v| v["const"] == variant)
            .and_then(|v| v["description"].as_str())
            .map(|d| format!(" ({})", plain(d).trim_end_matches('.')))
            .unwrap_or_default()
    };
    let parts: Vec<String> = variants
        .map(|(code, variant)| format!("{code} {variant}{}", doc_of(&variant)))
        .collect();
    parts.join("; ")
}

/// Rustdoc markup to plain text: "[`X`]" and "[`x`](y)" become "X" and "x", backticks go.
fn plain(doc: &str) -> String {
    let mut out = String::with_capacity(doc.len());
    let mut rest = doc;
    while let Some(open) = rest.find("[`") {
        out.push_str(&rest[..open]);
        let after = &rest[open + 2..];
        let Some(close) = after.find("`]") else {
            out.push_str(&rest[open..]);
            rest = "";
            break;
        };
        out.push_str(&after[..close]);
        rest = &after[close + 2..];
        if let Some(link) = rest.strip_prefix('(')
            && let Some(end) = link.find(')')
        {
            rest = &link[end + 1..];
        }
    }
    out.push_str(rest);
    out.replace('`', "").replace('\n', " ")
}

/// Names inside "[`...`]" links of a doc comment.
fn links(doc: &str) -> Vec<&str> {
    doc.match_indices("[`")
        .filter_map(|(i, _)| {
            let after = &doc[i + 2..];
            after.find("`]").map(|end| &after[..end])
        })
        .collect()
}

/// What a link to `name` expands to, when `name` is a set of flag bits, counter indices or codes:
/// "bit 0 HOLDING; bit 1 FAULT; ...".
fn expansion(name: &str) -> Option<String> {
    Some(match name {
        "LAYOUT_VERSION" => format!(
            "the layout version of every message, now {}",
            messages::LAYOUT_VERSION
        ),
        "plant_status" => format!("{}; {}", bits(PLANT_STATUS), fault_causes()),
        "command_flags" => bits(COMMAND_FLAGS),
        "plant_counters" => indices(PLANT_COUNTERS),
        "controller_counters" => indices(CONTROLLER_COUNTERS),
        "planner_counters" => indices(PLANNER_COUNTERS),
        "Role" => codes::<Role>(Role::ALL.into_iter().map(|r| (r as u32, format!("{r:?}")))),
        "request_kind" => {
            let kinds: Vec<String> = (1..)
                .map_while(|k| {
                    let name = bus::operator::request_kind::name(k);
                    (name != "unknown").then(|| format!("{k} {name}"))
                })
                .collect();
            kinds.join("; ")
        }
        "verdict" => {
            use bus::operator::verdict::{ACCEPTED, NONE, REFUSED};
            format!(
                "{NONE} no answer (a request alone, as a recorder saw it); {ACCEPTED} accepted; {REFUSED} refused"
            )
        }
        "LifeState" => codes::<LifeState>(
            (0..)
                .map_while(LifeState::from_code)
                .map(|s| (s as u32, format!("{s:?}"))),
        ),
        _ => return None,
    })
}

/// The fault's cause bits of `JointState.status`, from the names the monitor shows
/// (`plant_status::FAULT_CAUSES`, compiled in): "bits 8-15 the fault's causes: bit 8 position
/// limit, ...".
fn fault_causes() -> String {
    use messages::plant_status::{CAUSE_SHIFT, FAULT_CAUSES};
    let names: Vec<String> = FAULT_CAUSES
        .iter()
        .enumerate()
        .map(|(i, name)| format!("bit {} {name}", CAUSE_SHIFT as usize + i))
        .collect();
    format!(
        "bits {}-{} the fault's causes (with FAULT): {}",
        CAUSE_SHIFT,
        CAUSE_SHIFT as usize + FAULT_CAUSES.len() - 1,
        names.join(", ")
    )
}

/// The description of one field: its doc comment in plain text, the lists it refers to spelled
/// out (each under its name when there are several), and the unit of a timestamp.
fn field_description(field: &str, doc: &str) -> String {
    let mut text = plain(doc);
    let expanded: Vec<(&str, String)> = links(doc)
        .into_iter()
        .filter_map(|name| expansion(name).map(|e| (name, e)))
        .collect();
    let spelled = match expanded.as_slice() {
        [] => None,
        [(_, one)] => Some(one.clone()),
        several => Some(
            several
                .iter()
                .map(|(name, e)| format!("{name}: {e}"))
                .collect::<Vec<_>>()
                .join(". "),
        ),
    };
    if let Some(spelled) = spelled {
        text = format!("{} — {spelled}", text.trim_end_matches('.'));
    }
    if doc.contains("controller::Region") {
        let codes: Vec<String> = controller::Region::ALL
            .iter()
            .map(|r| format!("{} {}", r.code(), r.name()))
            .collect();
        text = format!("{} — {}", text.trim_end_matches('.'), codes.join(", "));
    }
    if field.ends_with("_ns") && !doc.contains("(ns)") {
        text = format!("{} (CLOCK_MONOTONIC, ns)", text.trim_end_matches('.'));
    }
    text
}

/// The JSON Schema (draft 2020-12) of `M`, as text: `schemars`' schema of the type, titled with
/// the schema's name, its descriptions in plain text with what they link to spelled out.
pub(crate) fn json_schema<M: JsonMessage>() -> String {
    let mut schema = Value::from(schemars::schema_for!(M));
    let type_doc = schema["description"]
        .as_str()
        .unwrap_or_default()
        .to_owned();
    schema["title"] = Value::from(M::SCHEMA_NAME);
    schema["description"] = Value::String(format!(
        "{} Bus type scara::{}, layout version {}; little-endian #[repr(C)] on the bus, JSON here. \
         Times are CLOCK_MONOTONIC nanoseconds of the machine. JSON has no literal for a \
         non-finite number: NaN, +inf and -inf are written as the strings \"NaN\", \"Infinity\" \
         and \"-Infinity\".",
        plain(&type_doc),
        M::STRUCT,
        messages::LAYOUT_VERSION,
    ));
    if let Some(properties) = schema["properties"].as_object_mut() {
        for (field, property) in properties.iter_mut() {
            let doc = property["description"]
                .as_str()
                .unwrap_or_default()
                .to_owned();
            property["description"] = Value::String(field_description(field, &doc));
        }
    }
    serde_json::to_string_pretty(&schema).expect("a serde_json::Value always serializes")
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::messages::{Command, Health, JointState, LinkStatus, Reference};

    use crate::codec::{Kind, Scalar};

    /// The JSON type a codec kind is written as.
    fn json_type(kind: Kind) -> (&'static str, Option<(&'static str, usize)>) {
        let scalar = |s: Scalar| match s {
            Scalar::F64 => "number",
            Scalar::U8 | Scalar::U32 | Scalar::I32 | Scalar::U64 => "integer",
        };
        match kind {
            Kind::Scalar(s) => (scalar(s), None),
            Kind::Array(s, n) => ("array", Some((scalar(s), n))),
            Kind::Text(_) => ("string", None),
        }
    }

    /// The schema derived from the type has every field of the codec, and only those, each
    /// required, with the JSON type the codec writes, and a doc comment.
    fn schema_has_every_field_of_the_codec<M: JsonMessage>() {
        let raw = Value::from(schemars::schema_for!(M));
        assert!(
            raw["description"].as_str().is_some_and(|d| !d.is_empty()),
            "{} has no doc comment",
            M::STRUCT
        );
        let properties = raw["properties"].as_object().expect("properties");
        let mut schema: Vec<&str> = properties.keys().map(String::as_str).collect();
        let mut codec: Vec<&str> = M::FIELDS.iter().map(|(n, _)| *n).collect();
        schema.sort_unstable();
        codec.sort_unstable();
        assert_eq!(
            schema,
            codec,
            "{}: fields of the type vs the codec",
            M::STRUCT
        );
        let mut required: Vec<&str> = raw["required"]
            .as_array()
            .expect("required")
            .iter()
            .filter_map(Value::as_str)
            .collect();
        required.sort_unstable();
        assert_eq!(required, codec, "{}: required", M::STRUCT);
        for (name, kind) in M::FIELDS {
            let p = &properties[*name];
            let (ty, items) = json_type(*kind);
            assert_eq!(p["type"], ty, "{}::{name}: {p}", M::STRUCT);
            if let Some((item, n)) = items {
                assert_eq!(p["items"]["type"], item, "{}::{name}: {p}", M::STRUCT);
                assert_eq!(p["minItems"], n, "{}::{name}: {p}", M::STRUCT);
                assert_eq!(p["maxItems"], n, "{}::{name}: {p}", M::STRUCT);
            }
            let doc = p["description"].as_str().unwrap_or_default();
            assert!(!doc.is_empty(), "{}::{name} has no doc comment", M::STRUCT);
        }
        let text: Value = serde_json::from_str(&json_schema::<M>()).expect("schema is JSON");
        assert_eq!(
            text["$schema"],
            "https://json-schema.org/draft/2020-12/schema"
        );
        assert_eq!(text["title"], M::SCHEMA_NAME);
        assert_eq!(text["type"], "object");
        let mut written: Vec<&str> = text["properties"]
            .as_object()
            .expect("properties")
            .keys()
            .map(String::as_str)
            .collect();
        written.sort_unstable();
        assert_eq!(
            written,
            codec,
            "{}: fields of the recording's schema",
            M::STRUCT
        );
    }

    #[test]
    fn every_message_schema_has_every_field_with_its_type_and_doc() {
        schema_has_every_field_of_the_codec::<JointState>();
        schema_has_every_field_of_the_codec::<Reference>();
        schema_has_every_field_of_the_codec::<Command>();
        schema_has_every_field_of_the_codec::<Health>();
        schema_has_every_field_of_the_codec::<LinkStatus>();
        schema_has_every_field_of_the_codec::<bus::operator::OperatorLogEntry>();
    }

    #[test]
    fn the_operator_entrys_codes_are_spelled_out() {
        let op = json_schema::<bus::operator::OperatorLogEntry>();
        let kind = property(&op, "kind");
        assert!(kind.contains("1 estop; 2 reset; 3 pause"), "{kind}");
        assert!(kind.contains("5 move-to; 6 law"), "{kind}");
        let verdict = property(&op, "verdict");
        assert!(verdict.contains("0 no answer"), "{verdict}");
        assert!(verdict.contains("1 accepted; 2 refused"), "{verdict}");
        assert!(property(&op, "role").contains("3 Plant"));
        assert!(property(&op, "t_answered_ns").contains("CLOCK_MONOTONIC, ns"));
        assert!(!op.contains("[`"), "rustdoc markup left: {op}");
    }

    /// The `pub const` names of `pub mod $module` in `bus/src/messages.rs` (read by this test
    /// only, to hold the tables above to the source: the schema itself is built from the types).
    fn constants_of(module: &str) -> Vec<String> {
        let source = include_str!("../../bus/src/messages.rs");
        let opening = format!("pub mod {module} {{");
        source
            .lines()
            .skip_while(|l| l.trim() != opening)
            .skip(1)
            .take_while(|l| l.trim() != "}")
            .filter_map(|l| l.trim().strip_prefix("pub const "))
            .filter_map(|l| l.split(':').next())
            .map(str::to_owned)
            .collect()
    }

    fn names(set: &[Named]) -> Vec<String> {
        set.iter().map(|n| n.name.to_owned()).collect()
    }

    #[test]
    fn the_named_sets_are_every_constant_of_their_module() {
        assert_eq!(names(COMMAND_FLAGS), constants_of("command_flags"));
        assert_eq!(names(PLANT_COUNTERS), constants_of("plant_counters"));
        assert_eq!(
            names(CONTROLLER_COUNTERS),
            constants_of("controller_counters")
        );
        assert_eq!(names(PLANNER_COUNTERS), constants_of("planner_counters"));
        // plant_status: the status bits here, the cause bits in FAULT_CAUSES, each CAUSE_X
        // constant the bit of the cause named "x" (in FAULT_CAUSES order).
        use bus::messages::plant_status::{FAULT_CAUSES, cause};
        let mut status = Vec::new();
        for constant in constants_of("plant_status") {
            match constant.strip_prefix("CAUSE_") {
                Some("SHIFT") => {}
                Some(cause_name) => {
                    let name = cause_name.to_lowercase().replace('_', " ");
                    assert!(FAULT_CAUSES.contains(&name.as_str()), "{constant}");
                }
                None if constant == "FAULT_CAUSES" => {}
                None => status.push(constant),
            }
        }
        assert_eq!(names(PLANT_STATUS), status);
        for set in [PLANT_STATUS, COMMAND_FLAGS] {
            for b in set {
                assert!(b.value.is_power_of_two(), "{}: one bit", b.name);
                assert!(b.value < u64::from(cause(0)), "{} among the causes", b.name);
                let same = set.iter().filter(|o| o.value == b.value).count();
                assert_eq!(same, 1, "{}: its bit alone", b.name);
            }
        }
        for set in [PLANT_COUNTERS, CONTROLLER_COUNTERS, PLANNER_COUNTERS] {
            let values: Vec<u64> = set.iter().map(|n| n.value).collect();
            let expected: Vec<u64> = (0..set.len() as u64).collect();
            assert_eq!(values, expected, "indices 0..n, in order");
        }
    }

    fn property(schema: &str, field: &str) -> String {
        let v: Value = serde_json::from_str(schema).expect("schema is JSON");
        v["properties"][field]["description"]
            .as_str()
            .unwrap_or_default()
            .to_owned()
    }

    #[test]
    fn descriptions_carry_units_and_spell_out_bits_counters_and_codes() {
        let js = json_schema::<JointState>();
        assert!(property(&js, "q_rad").contains("(rad)"));
        assert!(property(&js, "qd_rad_s").contains("(rad/s)"));
        assert!(property(&js, "applied_u_v").contains("(V)"));
        assert!(property(&js, "t_sample_ns").contains("CLOCK_MONOTONIC, ns"));
        let status = property(&js, "status");
        assert!(status.contains("bit 0 HOLDING"), "{status}");
        assert!(status.contains("bit 2 FINAL"), "{status}");
        assert!(property(&js, "layout_version").contains("now 1"));
        let cmd = json_schema::<Command>();
        assert!(property(&cmd, "flags").contains("bit 1 STATE_INVALID"));
        assert!(property(&cmd, "region").contains("3 fuzzy"));
        assert!(property(&cmd, "qdd_ref_rad_s2").contains("rad/s²"));
        let h = json_schema::<Health>();
        let counters = property(&h, "counters");
        assert!(counters.contains("[0] DEADLINE_MISSES"), "{counters}");
        assert!(counters.contains("[5] COMMANDS"), "{counters}");
        assert!(
            counters.contains("controller_counters: [0] STATES"),
            "{counters}"
        );
        assert!(
            status.starts_with("plant_status bits — bit 0 HOLDING"),
            "{status}"
        );
        assert!(property(&h, "role").contains("3 Plant"));
        assert!(property(&h, "state").contains("2 Primed"));
        assert!(property(&h, "cpu_time_ns").contains("(ns)"));
        assert!(!property(&h, "cpu_time_ns").contains("CLOCK_MONOTONIC"));
        assert!(
            status.ends_with(
                "bits 8-15 the fault's causes (with FAULT): bit 8 position limit, bit 9 velocity \
                 limit, bit 10 encoder mismatch, bit 11 link loss, bit 12 device fault, bit 13 \
                 enable timeout, bit 14 command timeout, bit 15 stopped"
            ),
            "{status}"
        );
        let r = json_schema::<Reference>();
        assert!(property(&r, "xy_m").contains("(m)"));
        for schema in [js, cmd, h, r] {
            assert!(!schema.contains("[`"), "rustdoc markup left: {schema}");
            // Rust source text read as a member (a function's signature, an array's opening).
            let v: Value = serde_json::from_str(&schema).expect("schema is JSON");
            let properties = v["properties"].as_object().expect("properties");
            for (field, p) in properties {
                let text = p["description"].as_str().unwrap_or_default();
                for source in ["fn ", "&'static", "&str", "[[]", "{", "}", "=>", "->"] {
                    assert!(!text.contains(source), "Rust `{source}` in {field}: {text}");
                }
            }
        }
    }
}
