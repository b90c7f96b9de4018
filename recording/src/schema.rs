//! The JSON Schema of each message, built from the messages' own documentation: the doc comments
//! of `bus/src/messages.rs` (compiled in), with the flag bits, counter indices and codes they refer
//! to spelled out, so a reader of the recording in Foxglove or PlotJuggler sees what each field is
//! and in which unit, without this repository.

use std::collections::BTreeMap;

use serde_json::{Value, json};

use super::codec::{JsonMessage, Kind, Scalar};

/// The source the descriptions come from.
const MESSAGES_RS: &str = include_str!("../../bus/src/messages.rs");

/// Doc comments of one item (struct, enum, module) and of its members, from the source.
#[derive(Debug, Default)]
pub(crate) struct ItemDocs {
    /// The item's doc comment.
    pub doc: String,
    /// Members in order: name, the text after the name (type or value), doc comment.
    pub members: Vec<(String, String, String)>,
}

/// The doc comments of `kind name` (`"struct"`, `"enum"`, `"mod"`) in `bus/src/messages.rs`.
pub(crate) fn item_docs(kind: &str, name: &str) -> Option<ItemDocs> {
    let opening = format!("pub {kind} {name} {{");
    let mut doc: Vec<&str> = Vec::new();
    let mut lines = MESSAGES_RS.lines();
    let mut item = None;
    for line in lines.by_ref() {
        let t = line.trim();
        if let Some(d) = t.strip_prefix("///") {
            doc.push(d.trim());
        } else if t.starts_with("#[") {
            // attributes between the doc comment and the item keep the doc
        } else if t == opening {
            item = Some(ItemDocs {
                doc: join(&doc),
                members: Vec::new(),
            });
            break;
        } else {
            doc.clear();
        }
    }
    let mut item = item?;
    doc.clear();
    // Brackets still open from an item that spans lines (a function's body, an array): its
    // lines are not members.
    let mut open = 0_i32;
    for line in lines {
        let t = line.trim();
        if open > 0 {
            open += nesting(t);
            continue;
        }
        if t == "}" {
            break;
        }
        if let Some(d) = t.strip_prefix("///") {
            doc.push(d.trim());
            continue;
        }
        if t.starts_with("#[") {
            continue;
        }
        let member = t
            .strip_prefix("pub const ")
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        // A member is a field, a variant or a constant on one line; a function, or an item
        // whose value goes on over the next lines, is none (its text is Rust, not a value).
        open = nesting(t);
        let is_fn = member.starts_with("fn ") || member.starts_with("const fn ");
        let split = member
            .find([':', '='])
            .filter(|_| !doc.is_empty() && open == 0 && !is_fn);
        if let Some(at) = split {
            let name = member[..at].trim().to_owned();
            let rest = member[at + 1..]
                .trim()
                .trim_end_matches([',', ';'])
                .trim()
                .to_owned();
            item.members.push((name, rest, join(&doc)));
        }
        doc.clear();
    }
    Some(item)
}

/// Brackets a line opens minus those it closes (`{`, `[`, `(`).
fn nesting(line: &str) -> i32 {
    line.chars()
        .map(|c| match c {
            '{' | '[' | '(' => 1,
            '}' | ']' | ')' => -1,
            _ => 0,
        })
        .sum()
}

fn join(lines: &[&str]) -> String {
    lines.join(" ")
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
    out.replace('`', "")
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

/// What a link to `name` expands to, when `name` is a list of flag bits, counter indices or
/// codes: "bit 0 HOLDING: ...; bit 1 FAULT: ...".
fn expansion(name: &str) -> Option<String> {
    if name == "LAYOUT_VERSION" {
        return Some(format!(
            "the layout version of every message, now {}",
            bus::messages::LAYOUT_VERSION
        ));
    }
    if let Some(m) = item_docs("mod", name) {
        let parts: Vec<String> = m
            .members
            .iter()
            // The named cause bits are the cause list's own entries, spelled out at CAUSE_SHIFT.
            .filter(|(constant, _, _)| {
                !(name == "plant_status"
                    && constant.starts_with("CAUSE_")
                    && *constant != "CAUSE_SHIFT")
            })
            .map(|(constant, value, doc)| {
                if name == "plant_status" && constant == "CAUSE_SHIFT" {
                    return fault_causes();
                }
                let value = value.rsplit('=').next().unwrap_or(value).trim();
                let at = match value.strip_prefix("1 << ") {
                    Some(bit) => format!("bit {bit}"),
                    None => format!("[{value}]"),
                };
                format!("{at} {constant}: {}", plain(doc).trim_end_matches('.'))
            })
            .collect();
        return Some(parts.join("; "));
    }
    if let Some(e) = item_docs("enum", name) {
        let parts: Vec<String> = e
            .members
            .iter()
            .map(|(variant, code, doc)| {
                format!("{code} {variant} ({})", plain(doc).trim_end_matches('.'))
            })
            .collect();
        return Some(parts.join("; "));
    }
    None
}

/// The fault's cause bits of `JointState.status`, from the names the monitor shows
/// (`plant_status::FAULT_CAUSES`, compiled in): "bits 8-15 the fault's causes: bit 8 position
/// limit, ...".
fn fault_causes() -> String {
    use bus::messages::plant_status::{CAUSE_SHIFT, FAULT_CAUSES};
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

fn scalar_schema(s: Scalar) -> Value {
    match s {
        Scalar::U8 => json!({"type": "integer", "minimum": 0, "maximum": u8::MAX}),
        Scalar::U32 => json!({"type": "integer", "minimum": 0, "maximum": u32::MAX}),
        Scalar::I32 => json!({"type": "integer", "minimum": i32::MIN, "maximum": i32::MAX}),
        Scalar::U64 => json!({"type": "integer", "minimum": 0}),
        Scalar::F64 => json!({"type": "number"}),
    }
}

fn kind_schema(k: Kind) -> Value {
    match k {
        Kind::Scalar(s) => scalar_schema(s),
        Kind::Array(s, n) => json!({
            "type": "array",
            "items": scalar_schema(s),
            "minItems": n,
            "maxItems": n,
        }),
    }
}

/// The JSON Schema (draft 2020-12) of `M`, as text.
pub(crate) fn json_schema<M: JsonMessage>() -> String {
    let docs = item_docs("struct", M::STRUCT).unwrap_or_default();
    let doc_of: BTreeMap<&str, &str> = docs
        .members
        .iter()
        .map(|(name, _, doc)| (name.as_str(), doc.as_str()))
        .collect();
    let mut properties = serde_json::Map::new();
    for (field, kind) in M::FIELDS {
        let mut schema = kind_schema(*kind);
        let doc = doc_of.get(field).copied().unwrap_or_default();
        schema["description"] = Value::String(field_description(field, doc));
        properties.insert((*field).to_owned(), schema);
    }
    let description = format!(
        "{} Bus type scara::{}, layout version {}; little-endian #[repr(C)] on the bus, JSON here. \
         Times are CLOCK_MONOTONIC nanoseconds of the machine. JSON has no literal for a \
         non-finite number: NaN, +inf and -inf are written as the strings \"NaN\", \"Infinity\" \
         and \"-Infinity\".",
        plain(&docs.doc),
        M::STRUCT,
        bus::messages::LAYOUT_VERSION,
    );
    let schema = json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": M::SCHEMA_NAME,
        "description": description,
        "type": "object",
        "properties": properties,
        "required": M::FIELDS.iter().map(|(f, _)| *f).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&schema).expect("a serde_json::Value always serializes")
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::messages::{Command, Health, JointState, LinkStatus, Reference};

    /// The field list of the codec is the struct's, in order, and every field has a doc comment.
    fn fields_match_the_source<M: JsonMessage>() {
        let docs = item_docs("struct", M::STRUCT).expect("the struct is in messages.rs");
        assert!(!docs.doc.is_empty(), "{} has no doc comment", M::STRUCT);
        let source: Vec<&str> = docs.members.iter().map(|(n, _, _)| n.as_str()).collect();
        let codec: Vec<&str> = M::FIELDS.iter().map(|(n, _)| *n).collect();
        assert_eq!(source, codec, "{}", M::STRUCT);
        for (name, _, doc) in &docs.members {
            assert!(!doc.is_empty(), "{}::{name} has no doc comment", M::STRUCT);
        }
    }

    #[test]
    fn every_message_field_is_documented_in_the_source_and_in_the_codec() {
        fields_match_the_source::<JointState>();
        fields_match_the_source::<Reference>();
        fields_match_the_source::<Command>();
        fields_match_the_source::<Health>();
        fields_match_the_source::<LinkStatus>();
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
