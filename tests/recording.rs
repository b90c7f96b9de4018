//! MCAP recordings: the file as any MCAP reader sees it (the `mcap` crate's own reader, not ours):
//! six JSON channels with JSON Schemas, the counts, consecutive sequences, the messages' stamps as
//! times, the metadata records; the trace read back equals, bit for bit, the one the same messages
//! give through the launcher's `record`; a damaged file is an error naming it; `scara report` plots
//! recordings and run directories side by side.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use bus::messages::{
    Command, HEALTH_COUNTERS, Health, JointState, LAYOUT_VERSION, LinkStatus, Reference,
    plant_status,
};
use bus::operator::{OperatorAnswer, OperatorLogEntry, OperatorRequest, request_kind};
use monitor::{TickRecord, Trace};
use scara::launch::record;
use scara::recording::{self, Channel, McapRecorder, RecordingError};
use scara::run_dir::RunInfo;
use trajectory_planner::ScaraKinematics;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The paper's fuzzy-SMC run, offline: its configuration and trace.
fn offline_fsmc() -> (scara::config::LoadedConfig, Trace) {
    let loaded =
        scara::config::load(&root().join("configs/fsmc.toml"), &Default::default()).unwrap();
    let run = scara::offline::simulate(&loaded.config).unwrap();
    (loaded, run.trace)
}

/// The bus messages of one run, as the process set would publish them.
#[derive(Default)]
struct Messages {
    states: Vec<JointState>,
    references: Vec<Reference>,
    commands: Vec<Command>,
    health: Vec<Health>,
    links: Vec<LinkStatus>,
    /// The operator's requests and answers, each with the tick after whose joint state the
    /// recorder takes it.
    operator: Vec<(u64, OperatorLogEntry)>,
}

/// Uptime of the synthetic machine when the run starts: 5000 s, in ns.
const T0_NS: u64 = 5_000_000_000_000;

/// The messages whose trace is `trace`, `repeat` times over (the ticks go on), with realistic
/// stamps: the plant samples a few µs late, the controller answers 20-40 µs later, the planner
/// publishes 100 ticks ahead, three processes send heartbeats at 10 Hz.
fn messages_of(trace: &Trace, repeat: usize) -> Messages {
    let mut m = Messages::default();
    let n = trace.records.len() * repeat;
    let mut applied = [0.0; 2];
    for k in 0..n {
        let r = &trace.records[k % trace.records.len()];
        let tick = k as u64;
        let t_deadline_ns = T0_NS + tick * 1_000_000;
        let t_sample_ns = t_deadline_ns + 3_000 + (tick * 7919) % 40_000;
        m.states.push(JointState {
            layout_version: LAYOUT_VERSION,
            status: if k + 1 == n { plant_status::FINAL } else { 0 },
            tick,
            t_sample_ns,
            t_deadline_ns,
            q_rad: r.q_rad,
            qd_rad_s: r.qd_rad_s,
            applied_u_v: applied,
        });
        m.references.push(Reference {
            layout_version: LAYOUT_VERSION,
            flags: 0,
            tick,
            t_sent_ns: t_deadline_ns.saturating_sub(100_000_000) + 1_234,
            q_rad: r.q_ref_rad,
            qd_rad_s: r.qd_ref_rad_s,
            qdd_rad_s2: r.qdd_ref_rad_s2,
            xy_m: r.xy_ref_m,
        });
        let t_woke_ns = t_sample_ns + 18_000 + (tick * 104_729) % 9_000;
        m.commands.push(Command {
            layout_version: LAYOUT_VERSION,
            flags: 0,
            tick,
            t_sample_ns,
            t_woke_ns,
            t_sent_ns: t_woke_ns + 2_500,
            u_v: r.u_v,
            e_rad: r.e_rad,
            s: r.s,
            d: r.d,
            q_ref_rad: r.q_ref_rad,
            qd_ref_rad_s: r.qd_ref_rad_s,
            qdd_ref_rad_s2: r.qdd_ref_rad_s2,
            xy_ref_m: r.xy_ref_m,
            region: r.region,
            law: 1,
            reserved: [0; 5],
        });
        applied = r.u_v;
        if k % 100 == 0 && k > 0 {
            m.links.push(LinkStatus {
                layout_version: LAYOUT_VERSION,
                drive_state: 2,
                tick,
                t_ns: t_sample_ns + 40_000,
                received: tick + 1,
                lost: tick / 1000,
                max_consecutive_losses: 1,
                state_to_publish_p99_ns: 81_234,
                state_to_command_p99_ns: 70_999,
                ..LinkStatus::default()
            });
        }
        if k % 100 == 0 {
            for (role, pid) in [(1u32, 4101u32), (2, 4102), (3, 4103)] {
                let mut counters = [0u64; HEALTH_COUNTERS];
                counters[0] = tick;
                counters[1] = tick / 2;
                m.health.push(Health {
                    layout_version: LAYOUT_VERSION,
                    role,
                    pid,
                    state: 3,
                    seq: tick / 100,
                    t_ns: t_sample_ns + 50_000 + u64::from(role) * 1_000,
                    tick,
                    run_ticks: n as u64,
                    core: if role == 1 { 0 } else { 1 },
                    policy: i32::from(role != 1),
                    priority: if role == 2 { 81 } else { 80 },
                    memory_locked: 1,
                    loop_allocations: 0,
                    loop_pooled_blocks: tick * 3,
                    cpu_time_ns: tick * 26_000,
                    counters,
                });
            }
        }
    }
    m.operator = operator_entries(n as u64);
    m
}

/// An e-stop, a reset and an unknown request, as a recording monitor takes them: each request as
/// its watcher saw it, then the answer with its request; the unknown one gets none.
fn operator_entries(n: u64) -> Vec<(u64, OperatorLogEntry)> {
    use bus::messages::Role;
    let at = |tick: u64| T0_NS + tick * 1_000_000;
    let mut out = Vec::new();
    for (seq, (kind, tick, accepted, reason)) in [
        (
            request_kind::ESTOP,
            n / 3,
            true,
            "e-stop latched: zero volts until `scara ctl reset`",
        ),
        (
            request_kind::RESET,
            n / 2,
            false,
            "nothing to reset: \"quoted\" — ½",
        ),
        (99, 2 * n / 3, false, ""),
    ]
    .into_iter()
    .enumerate()
    {
        let request = OperatorRequest {
            layout_version: LAYOUT_VERSION,
            kind,
            seq: seq as u64 + 1,
            t_sent_ns: at(tick) - 300_123,
            args: [0.0, f64::NAN, 0.5, 0.0],
        };
        out.push((
            tick,
            OperatorLogEntry::seen(&request, Role::Monitor, at(tick) - 200_000),
        ));
        if kind == 99 {
            continue;
        }
        let mut answer = OperatorAnswer::new(Role::Plant, &request, accepted, reason);
        answer.tick = tick;
        answer.t_arrived_ns = at(tick) - 2_000;
        answer.t_answered_ns = at(tick) + 1_000;
        out.push((tick, OperatorLogEntry::answered(&request, &answer)));
    }
    out
}

/// The trace the launcher builds from these messages: each state with its command, by `record`.
fn trace_by_record(
    m: &Messages,
    period_s: f64,
    move_end_tick: u64,
    kin: &ScaraKinematics,
) -> Trace {
    Trace {
        period_s,
        move_end_tick,
        records: m
            .states
            .iter()
            .zip(&m.commands)
            .map(|(s, c)| record(s, c, period_s, kin))
            .collect(),
    }
}

/// Every field of a row as bits: equal rows are equal bit for bit (NaN included).
fn bits(r: &TickRecord) -> Vec<u64> {
    let mut v = vec![r.tick, r.t_s.to_bits()];
    for a in [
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
    ] {
        v.extend(a.map(f64::to_bits));
    }
    v.extend(r.region.map(u64::from));
    v.extend(r.in_dead_zone.map(u64::from));
    v
}

fn assert_same_trace(got: &Trace, want: &Trace) {
    assert_eq!(got.period_s.to_bits(), want.period_s.to_bits());
    assert_eq!(got.move_end_tick, want.move_end_tick);
    assert_eq!(got.records.len(), want.records.len(), "rows");
    for (g, w) in got.records.iter().zip(&want.records) {
        assert_eq!(bits(g), bits(w), "tick {}: {g:?} != {w:?}", w.tick);
    }
}

/// Writes `m` into `path`, interleaved as the monitor would see them; tells it of `missed`.
fn write(
    path: &Path,
    info: &RunInfo,
    config: &str,
    m: &Messages,
    missed: &[(Channel, u64)],
) -> recording::RecordingStats {
    let mut rec = McapRecorder::create(path, info, config).unwrap();
    let mut health = m.health.iter().peekable();
    let mut links = m.links.iter().peekable();
    let mut operator = m.operator.iter().peekable();
    for (k, (s, c)) in m.states.iter().zip(&m.commands).enumerate() {
        if k + 100 < m.references.len() || k == 0 {
            for r in &m.references[if k == 0 { 0..101 } else { k + 100..k + 101 }] {
                rec.reference(r).unwrap();
            }
        }
        rec.joint_state(s).unwrap();
        rec.command(c).unwrap();
        while let Some(h) = health.next_if(|h| h.tick <= s.tick) {
            rec.health(h).unwrap();
        }
        while let Some(l) = links.next_if(|l| l.tick <= s.tick) {
            rec.link(l).unwrap();
        }
        while let Some((_, e)) = operator.next_if(|(tick, _)| *tick <= s.tick) {
            rec.operator(e).unwrap();
        }
    }
    for &(channel, n) in missed {
        rec.note_missed(channel, n);
    }
    rec.finish().unwrap()
}

struct Fixture {
    _dir: tempfile::TempDir,
    path: PathBuf,
    info: RunInfo,
    config: String,
    messages: Messages,
    kinematics: ScaraKinematics,
    offline: Trace,
}

/// A recording of the offline fuzzy-SMC run (3001 ticks), with 2 joint states and 1 heartbeat
/// said to be missed.
fn fixture() -> Fixture {
    let (loaded, trace) = offline_fsmc();
    let info = RunInfo::new(&loaded, "launch", &trace);
    let config = loaded.effective_toml();
    let messages = messages_of(&trace, 1);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let stats = write(
        &path,
        &info,
        &config,
        &messages,
        &[(Channel::JointState, 2), (Channel::Health, 1)],
    );
    assert_eq!(stats.of(Channel::JointState).messages, 3001);
    assert_eq!(stats.of(Channel::JointState).missed, 2);
    assert_eq!(stats.of(Channel::Command).missed, 0);
    Fixture {
        _dir: dir,
        path,
        info,
        config,
        kinematics: ScaraKinematics::new(&loaded.config.arm).unwrap(),
        messages,
        offline: trace,
    }
}

const FIELDS: [(&str, &str, &[&str]); 6] = [
    (
        "/scara/joint_state",
        "scara.JointState",
        &[
            "layout_version",
            "status",
            "tick",
            "t_sample_ns",
            "t_deadline_ns",
            "q_rad",
            "qd_rad_s",
            "applied_u_v",
        ],
    ),
    (
        "/scara/reference",
        "scara.Reference",
        &[
            "layout_version",
            "flags",
            "tick",
            "t_sent_ns",
            "q_rad",
            "qd_rad_s",
            "qdd_rad_s2",
            "xy_m",
        ],
    ),
    (
        "/scara/command",
        "scara.Command",
        &[
            "layout_version",
            "flags",
            "tick",
            "t_sample_ns",
            "t_woke_ns",
            "t_sent_ns",
            "u_v",
            "e_rad",
            "s",
            "d",
            "q_ref_rad",
            "qd_ref_rad_s",
            "qdd_ref_rad_s2",
            "xy_ref_m",
            "region",
            "law",
            "reserved",
        ],
    ),
    (
        "/scara/health",
        "scara.Health",
        &[
            "layout_version",
            "role",
            "pid",
            "state",
            "seq",
            "t_ns",
            "tick",
            "run_ticks",
            "core",
            "policy",
            "priority",
            "memory_locked",
            "loop_allocations",
            "loop_pooled_blocks",
            "cpu_time_ns",
            "counters",
        ],
    ),
    (
        "/scara/link",
        "scara.LinkStatus",
        &[
            "layout_version",
            "drive_state",
            "tick",
            "t_ns",
            "received",
            "lost",
            "duplicates",
            "reordered",
            "corrupt",
            "foreign",
            "consecutive_losses",
            "max_consecutive_losses",
            "clamped_ticks",
            "state_to_publish_p99_ns",
            "state_to_command_p99_ns",
            "fault_causes",
            "reserved",
        ],
    ),
    (
        "/scara/operator",
        "scara.OperatorLogEntry",
        &[
            "layout_version",
            "kind",
            "seq",
            "t_sent_ns",
            "args",
            "role",
            "verdict",
            "tick",
            "t_arrived_ns",
            "t_answered_ns",
            "reason",
        ],
    ),
];

#[test]
fn the_mcap_crate_reads_six_json_channels_with_schemas_counts_sequences_and_metadata() {
    let f = fixture();
    let bytes = std::fs::read(&f.path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");

    // Channels, schemas, encodings.
    let topics: BTreeSet<&str> = summary
        .channels
        .values()
        .map(|c| c.topic.as_str())
        .collect();
    let expected: BTreeSet<&str> = FIELDS.iter().map(|(t, _, _)| *t).collect();
    assert_eq!(topics, expected);
    let stats = summary.stats.as_ref().expect("statistics");
    let counts = BTreeMap::from([
        ("/scara/joint_state", 3001u64),
        ("/scara/reference", 3001),
        ("/scara/command", 3001),
        ("/scara/health", 31 * 3),
        ("/scara/link", 30),
        ("/scara/operator", 5),
    ]);
    for (topic, schema_name, fields) in FIELDS {
        let c = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        assert_eq!(c.message_encoding, "json", "{topic}");
        let schema = c.schema.as_ref().expect("a schema");
        assert_eq!(schema.encoding, "jsonschema", "{topic}");
        assert_eq!(schema.name, schema_name);
        let s: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(s["type"], "object");
        let props = s["properties"].as_object().unwrap();
        let names: Vec<&str> = props.keys().map(String::as_str).collect();
        let mut want: Vec<&str> = fields.to_vec();
        want.sort_unstable();
        let mut got = names.clone();
        got.sort_unstable();
        assert_eq!(got, want, "{topic}: schema properties");
        for (name, p) in props {
            assert!(p["type"].is_string(), "{topic}.{name}: {p}");
            let d = p["description"].as_str().unwrap_or_default();
            assert!(d.len() > 3, "{topic}.{name} has no description: {p}");
        }
        assert_eq!(
            stats.channel_message_counts[&c.id], counts[topic],
            "{topic}: messages"
        );
    }
    // Units come from the messages' documentation.
    let schema_of = |topic: &str| -> serde_json::Value {
        let c = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        serde_json::from_slice(&c.schema.as_ref().unwrap().data).unwrap()
    };
    let js = schema_of("/scara/joint_state");
    assert!(
        js["properties"]["q_rad"]["description"]
            .as_str()
            .unwrap()
            .contains("(rad)")
    );
    assert_eq!(js["properties"]["q_rad"]["type"], "array");
    assert_eq!(js["properties"]["q_rad"]["items"]["type"], "number");
    let cmd = schema_of("/scara/command");
    assert!(
        cmd["properties"]["u_v"]["description"]
            .as_str()
            .unwrap()
            .contains("(V)")
    );
    assert!(
        cmd["properties"]["t_sent_ns"]["description"]
            .as_str()
            .unwrap()
            .contains("ns")
    );
    // zstd chunks.
    assert!(!summary.chunk_indexes.is_empty());
    for c in &summary.chunk_indexes {
        assert_eq!(c.compression, "zstd");
    }

    // Messages: JSON, sequence = tick (health: seq, per process), times = the message's own stamp.
    let mut per_topic: BTreeMap<String, Vec<(u32, u64, u64, serde_json::Value)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        per_topic.entry(m.channel.topic.clone()).or_default().push((
            m.sequence,
            m.log_time,
            m.publish_time,
            v,
        ));
    }
    for (topic, stamp) in [
        ("/scara/joint_state", "t_sample_ns"),
        ("/scara/reference", "t_sent_ns"),
        ("/scara/command", "t_sent_ns"),
    ] {
        let msgs = &per_topic[topic];
        assert_eq!(msgs.len(), 3001, "{topic}");
        for (i, (seq, log, publish, v)) in msgs.iter().enumerate() {
            assert_eq!(*seq as usize, i, "{topic}: sequences are consecutive ticks");
            assert_eq!(v["tick"], i as u64, "{topic}");
            assert_eq!(v["layout_version"], 1, "{topic}");
            assert_eq!(
                Some(*log),
                v[stamp].as_u64(),
                "{topic}: log time is {stamp}"
            );
            assert_eq!(log, publish, "{topic}");
        }
    }
    let js = &per_topic["/scara/joint_state"];
    let s = &f.messages.states[1234];
    assert_eq!(js[1234].3["q_rad"][1].as_f64(), Some(s.q_rad[1]));
    let mut by_role: BTreeMap<u64, Vec<u32>> = BTreeMap::new();
    for (seq, log, _, v) in &per_topic["/scara/health"] {
        assert_eq!(Some(*log), v["t_ns"].as_u64());
        by_role
            .entry(v["role"].as_u64().unwrap())
            .or_default()
            .push(*seq);
    }
    assert_eq!(by_role.len(), 3);
    for seqs in by_role.values() {
        assert_eq!(*seqs, (0..31).collect::<Vec<u32>>(), "heartbeats in order");
    }
    let links = &per_topic["/scara/link"];
    for ((seq, log, _, v), sent) in links.iter().zip(&f.messages.links) {
        assert_eq!(u64::from(*seq), sent.tick);
        assert_eq!(Some(*log), v["t_ns"].as_u64());
        assert_eq!(v["received"].as_u64(), Some(sent.received));
        assert_eq!(v["state_to_publish_p99_ns"], 81_234);
    }
    // The operator channel: sequence = the request's number, log time = when it was answered
    // (a request alone: when it was sent), the reason a JSON string.
    let ops = &per_topic["/scara/operator"];
    assert_eq!(ops.len(), f.messages.operator.len());
    for ((seq, log, _, v), (_, sent)) in ops.iter().zip(&f.messages.operator) {
        assert_eq!(u64::from(*seq), sent.seq);
        let stamp = if sent.is_answer() {
            "t_answered_ns"
        } else {
            "t_sent_ns"
        };
        assert_eq!(Some(*log), v[stamp].as_u64(), "{v}");
        assert_eq!(v["reason"].as_str(), Some(sent.reason_text()), "{v}");
        assert_eq!(v["verdict"].as_u64(), Some(u64::from(sent.verdict)));
        assert_eq!(v["args"][1], "NaN");
    }

    // Metadata: the run, the configuration, the counts.
    let metadata: BTreeMap<String, BTreeMap<String, String>> = summary
        .metadata_indexes
        .iter()
        .map(|i| {
            let m = mcap::read::metadata(&bytes, i).unwrap();
            (m.name, m.metadata)
        })
        .collect();
    let names: Vec<&str> = metadata.keys().map(String::as_str).collect();
    assert_eq!(names, ["scara.config", "scara.recording", "scara.run"]);
    let run = &metadata["scara.run"];
    assert_eq!(run["law"], "\"fsmc\"");
    assert_eq!(run["label"], "\"fsmc\"");
    assert_eq!(run["move_end_tick"], f.info.move_end_tick.to_string());
    assert_eq!(
        serde_json::from_str::<f64>(&run["period_s"]).unwrap(),
        f.info.period_s
    );
    let phase: Vec<scara::run_dir::PhasePlaneLines> =
        serde_json::from_str(&run["phase_plane"]).unwrap();
    assert_eq!(phase, f.info.phase_plane.to_vec());
    assert_eq!(metadata["scara.config"]["config.toml"], f.config);
    let counts = &metadata["scara.recording"];
    assert_eq!(counts["joint_state.messages"], "3001");
    assert_eq!(counts["joint_state.missed"], "2");
    assert_eq!(counts["command.messages"], "3001");
    assert_eq!(counts["command.missed"], "0");
    assert_eq!(counts["health.messages"], "93");
    assert_eq!(counts["health.missed"], "1");
    assert_eq!(counts["reference.missed"], "0");
    assert_eq!(counts["operator.messages"], "5");
    assert_eq!(counts["operator.missed"], "0");
}

#[test]
fn read_operator_log_gives_back_every_request_and_answer_in_order() {
    let f = fixture();
    let got = recording::read_operator_log(&f.path).unwrap();
    let want: Vec<OperatorLogEntry> = f.messages.operator.iter().map(|(_, e)| *e).collect();
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        // Field for field (NaN arguments by their bits).
        assert_eq!(g.args.map(f64::to_bits), w.args.map(f64::to_bits));
        let (mut g, mut w) = (*g, *w);
        (g.args, w.args) = ([0.0; 4], [0.0; 4]);
        assert_eq!(g, w);
    }
    assert_eq!(got[3].reason_text(), "nothing to reset: \"quoted\" — ½");
    // A recording of the trace channels only (as before the operator channel) has none.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-operator.mcap");
    let mut rec = McapRecorder::create(&path, &f.info, &f.config).unwrap();
    rec.joint_state(&f.messages.states[0]).unwrap();
    rec.command(&f.messages.commands[0]).unwrap();
    rec.finish().unwrap();
    assert!(recording::read_operator_log(&path).unwrap().is_empty());
}

#[test]
fn read_recording_rebuilds_the_trace_bit_for_bit() {
    let f = fixture();
    let want = trace_by_record(
        &f.messages,
        f.info.period_s,
        f.info.move_end_tick,
        &f.kinematics,
    );
    // The messages are those of the offline run: `record` gives its trace back.
    assert_eq!(want, f.offline);
    let run = recording::read_recording(&f.path).unwrap();
    assert_same_trace(&run.trace, &want);
    assert_eq!(run.info, f.info);
    assert_eq!(run.dir, f.path);
    let stats = recording::read_stats(&f.path).unwrap().unwrap();
    assert_eq!(stats.of(Channel::JointState).missed, 2);
    assert_eq!(stats.of(Channel::Reference).messages, 3001);
}

#[test]
fn awkward_and_non_finite_floats_survive_bit_for_bit_and_unpaired_ticks_have_no_row() {
    let f = fixture();
    let mut m = messages_of(&f.offline, 1);
    let awkward = [
        0.1 + 0.2,
        -0.0,
        5e-324,
        f64::MAX,
        -f64::MIN_POSITIVE,
        1e-300,
        1.0 / 3.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    for (i, x) in awkward.iter().enumerate() {
        m.states[100 + i].q_rad[0] = *x;
        m.states[200 + i].qd_rad_s[1] = *x;
        m.commands[300 + i].u_v[1] = *x;
        m.commands[400 + i].d[0] = *x;
    }
    // A NaN answer, as in the fault tests.
    m.commands[500].u_v = [f64::NAN, f64::NAN];
    let want = trace_by_record(&m, f.info.period_s, f.info.move_end_tick, &f.kinematics);
    // The recorder lost the command of tick 700 and the state of tick 800.
    let want = Trace {
        records: want
            .records
            .into_iter()
            .filter(|r| r.tick != 700 && r.tick != 800)
            .collect(),
        ..want
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd.mcap");
    let mut rec = McapRecorder::create(&path, &f.info, &f.config).unwrap();
    for (s, c) in m.states.iter().zip(&m.commands) {
        if s.tick != 800 {
            rec.joint_state(s).unwrap();
        }
        if c.tick != 700 {
            rec.command(c).unwrap();
        }
    }
    rec.note_missed(Channel::JointState, 1);
    rec.note_missed(Channel::Command, 1);
    let stats = rec.finish().unwrap();
    assert_eq!(stats.of(Channel::JointState).messages, 3000);
    assert_eq!(stats.of(Channel::Reference).messages, 0);
    let run = recording::read_recording(&path).unwrap();
    assert_eq!(run.trace.records.len(), 2999);
    assert_same_trace(&run.trace, &want);
    assert!(run.trace.records[500].u_v[0].is_nan());

    // Infinite errors and velocities do not stop the plots (the phase plane's axes stay finite).
    let mut inf = messages_of(&f.offline, 1);
    inf.commands[1000].e_rad = [f64::INFINITY, f64::NEG_INFINITY];
    inf.commands[1001].s = [f64::NAN, f64::INFINITY];
    let path = dir.path().join("inf.mcap");
    write(&path, &f.info, &f.config, &inf, &[]);
    let plots = dir.path().join("plots");
    let o = scara(&[
        "report",
        path.to_str().unwrap(),
        "--out",
        plots.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::metadata(plots.join("phase-plane.png"))
            .unwrap()
            .len()
            > 10_000
    );
}

#[test]
fn a_recorder_dropped_without_finish_leaves_a_readable_recording_with_its_counts() {
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dropped.mcap");
    {
        let mut rec = McapRecorder::create(&path, &f.info, &f.config).unwrap();
        for (s, c) in f
            .messages
            .states
            .iter()
            .zip(&f.messages.commands)
            .take(1500)
        {
            rec.joint_state(s).unwrap();
            rec.command(c).unwrap();
        }
        rec.note_missed(Channel::Command, 7);
    }
    let run = recording::read_recording(&path).unwrap();
    assert_same_trace(
        &run.trace,
        &Trace {
            records: f.offline.records[..1500].to_vec(),
            ..f.offline.clone()
        },
    );
    let stats = recording::read_stats(&path).unwrap().unwrap();
    assert_eq!(stats.of(Channel::Command).messages, 1500);
    assert_eq!(stats.of(Channel::Command).missed, 7);
}

fn expect_error_naming(path: &Path) -> RecordingError {
    let e = recording::read_recording(path).expect_err("a damaged recording is an error");
    let text = e.to_string();
    assert!(
        text.contains(&path.display().to_string()),
        "the error names the file: {text}"
    );
    e
}

#[test]
fn a_truncated_or_corrupt_recording_is_an_error_naming_the_file() {
    let f = fixture();
    let bytes = std::fs::read(&f.path).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for cut in [
        0,
        4,
        8,
        100,
        bytes.len() / 3,
        bytes.len() / 2,
        bytes.len() - 9,
        bytes.len() - 1,
    ] {
        let path = dir.path().join(format!("cut-{cut}.mcap"));
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let e = expect_error_naming(&path);
        if cut >= 8 {
            assert!(recording::is_recording(&path), "starts like MCAP");
            assert!(
                matches!(e, RecordingError::Truncated { .. }),
                "cut at {cut}: {e}"
            );
        }
    }

    // A byte flipped inside each chunk's compressed data: CRC or decompression failure.
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let chunks = &summary.chunk_indexes;
    assert!(chunks.len() >= 2, "several chunks: {}", chunks.len());
    for (i, c) in chunks.iter().enumerate() {
        let mut damaged = bytes.clone();
        let at = c.compressed_data_offset().unwrap() as usize + c.compressed_size as usize / 2;
        damaged[at] ^= 0x5a;
        let path = dir.path().join(format!("flipped-{i}.mcap"));
        std::fs::write(&path, &damaged).unwrap();
        expect_error_naming(&path);
    }

    // A message that is not the JSON of a joint state.
    let path = dir.path().join("bad-message.mcap");
    {
        let mut w = mcap::Writer::new(std::io::BufWriter::new(
            std::fs::File::create(&path).unwrap(),
        ))
        .unwrap();
        let schema = w
            .add_schema("scara.JointState", "jsonschema", b"{}")
            .unwrap();
        let ch = w
            .add_channel(schema, "/scara/joint_state", "json", &BTreeMap::new())
            .unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: 0,
                log_time: 0,
                publish_time: 0,
            },
            br#"{"tick": 0}"#,
        )
        .unwrap();
        w.finish().unwrap();
    }
    let e = expect_error_naming(&path);
    assert!(e.to_string().contains("layout_version"), "{e}");

    // Not MCAP at all, whatever the name says.
    let path = dir.path().join("notes.mcap");
    std::fs::write(&path, "tick,q1\n0,0.1\n").unwrap();
    assert!(!recording::is_recording(&path));
    let e = expect_error_naming(&path);
    assert!(matches!(e, RecordingError::NotMcap { .. }), "{e}");
    let missing = dir.path().join("missing.mcap");
    expect_error_naming(&missing);
}

#[test]
fn is_recording_checks_the_magic_not_the_name() {
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    let renamed = dir.path().join("recording.bin");
    std::fs::copy(&f.path, &renamed).unwrap();
    assert!(recording::is_recording(&f.path));
    assert!(recording::is_recording(&renamed));
    assert!(recording::read_recording(&renamed).is_ok());
    assert!(!recording::is_recording(dir.path()), "a directory");
    assert!(!recording::is_recording(&dir.path().join("nothing.mcap")));
    let csv = dir.path().join("trace.mcap");
    std::fs::write(&csv, "tick\n").unwrap();
    assert!(!recording::is_recording(&csv));
}

/// Runs `scara args`; a run that has not ended after a minute is killed and fails the test.
fn scara(args: &[&str]) -> std::process::Output {
    use std::process::Stdio;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_scara"))
        .current_dir(root())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + std::time::Duration::from_secs(60);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            child.kill().unwrap();
            panic!("scara {args:?} hangs");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn scara_report_plots_recordings_and_run_directories_together() {
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("smc");
    let o = scara(&[
        "simulate",
        "--config",
        "configs/smc-two-dead-zones.toml",
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plots = dir.path().join("plots");
    let o = scara(&[
        "report",
        f.path.to_str().unwrap(),
        sim.to_str().unwrap(),
        "--out",
        plots.to_str().unwrap(),
    ]);
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("missed 2 messages on /scara/joint_state"),
        "{err}"
    );
    for name in [
        "joint-angles.png",
        "joint-velocities.png",
        "control-input.png",
        "velocity-error.png",
        "tracking-error.png",
        "phase-plane.png",
    ] {
        let bytes = std::fs::read(plots.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(&bytes[1..4], b"PNG", "{name} is a PNG");
        assert!(bytes.len() > 10_000, "{name} has content");
        assert!(out.contains(name), "{out}");
    }

    // A recording alone plots the same as the run directory of the same run: the plots of the
    // offline run's own directory are byte for byte those of its recording.
    let fsmc = dir.path().join("fsmc");
    let o = scara(&[
        "simulate",
        "--config",
        "configs/fsmc.toml",
        "--out",
        fsmc.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for (input, out) in [(&f.path, &a), (&fsmc, &b)] {
        let o = scara(&[
            "report",
            input.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for name in ["joint-angles.png", "control-input.png", "phase-plane.png"] {
        assert!(
            std::fs::read(a.join(name)).unwrap() == std::fs::read(b.join(name)).unwrap(),
            "{name}: the recording plots as its run does"
        );
    }

    // A damaged recording: the command fails and names the file.
    let bytes = std::fs::read(&f.path).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = scara(&[
        "report",
        sim.to_str().unwrap(),
        cut.to_str().unwrap(),
        "--out",
        plots.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(cut.to_str().unwrap()), "{err}");
    assert!(err.contains("truncated"), "{err}");
    // A recording of a set that never ran: nothing to plot, said with the file's name.
    let empty = dir.path().join("empty.mcap");
    McapRecorder::create(&empty, &f.info, &f.config)
        .unwrap()
        .finish()
        .unwrap();
    let o = scara(&["report", empty.to_str().unwrap(), "--out", "unused"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(empty.to_str().unwrap()), "{err}");
    assert!(err.contains("nothing to plot"), "{err}");
    let other = dir.path().join("notes.txt");
    std::fs::write(&other, "hello").unwrap();
    let o = scara(&["report", other.to_str().unwrap(), "--out", "unused"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(other.to_str().unwrap()), "{err}");
}

/// Not a timed test: it prints how long writing a minute of all four channels takes (run with
/// `--nocapture` to see it) and checks that all of it reads back.
#[test]
fn sixty_thousand_ticks_of_all_channels_write_and_read_back() {
    let (loaded, trace) = offline_fsmc();
    let info = RunInfo::new(&loaded, "launch", &trace);
    let config = loaded.effective_toml();
    let mut m = messages_of(&trace, 20);
    m.states.truncate(60_000);
    m.commands.truncate(60_000);
    m.references.truncate(60_000);
    m.health.retain(|h| h.tick < 60_000);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("minute.mcap");
    let started = Instant::now();
    let stats = write(&path, &info, &config, &m, &[]);
    let elapsed = started.elapsed();
    let bytes = std::fs::metadata(&path).unwrap().len();
    let started = Instant::now();
    let run = recording::read_recording(&path).unwrap();
    let read = started.elapsed();
    let messages: u64 = stats.channels.iter().map(|c| c.messages).sum();
    println!(
        "wrote 60000 ticks ({messages} messages, 4 channels) in {:.3} s: {:.2} µs per tick, \
         {:.2} µs per message; file {:.2} MiB ({:.0} bytes per tick); read back in {:.3} s",
        elapsed.as_secs_f64(),
        elapsed.as_secs_f64() * 1e6 / 60_000.0,
        elapsed.as_secs_f64() * 1e6 / messages as f64,
        bytes as f64 / (1024.0 * 1024.0),
        bytes as f64 / 60_000.0,
        read.as_secs_f64(),
    );
    assert_eq!(stats.of(Channel::JointState).messages, 60_000);
    assert_eq!(stats.of(Channel::Health).messages, 1800);
    assert_eq!(run.trace.records.len(), 60_000);
    assert_eq!(run.trace.records[59_999].tick, 59_999);
    assert_eq!(
        bits(&run.trace.records[45_678]),
        bits(&record(
            &m.states[45_678],
            &m.commands[45_678],
            info.period_s,
            &ScaraKinematics::new(&loaded.config.arm).unwrap()
        ))
    );
}
