//! Golden bytes: one datagram of each kind written out by hand, field by field, from the layout of
//! `docs/device-protocol.md` (the same two examples as there). A change of layout, byte order,
//! magic, version, kind or checksum breaks these.

mod common;

use common::reference_crc32c;
use device_link::{
    COMMAND_LEN, CommandDatagram, STATE_LEN, StateDatagram, command_layout, control, crc32c,
    state_layout, status,
};

/// The state datagram of the example: seq 1001, tick 1000, enabled and ready.
fn example_state() -> StateDatagram {
    StateDatagram {
        seq: 1001,
        tick: 1000,
        device_time_us: 1_000_037,
        encoder_counts: [204_800, -81_920],
        velocity_counts_per_s: [4096, -12_288],
        status: status::READY | status::ENABLED,
        fault: 0,
    }
}

/// Its CRC-32C over bytes 0..48 (computed outside Rust, bit by bit).
const STATE_CRC: u32 = 0xE840_DFF4;

#[rustfmt::skip]
const STATE_BYTES: [u8; STATE_LEN] = [
    b'S', b'C', b'R', b'S',                         // 0  magic
    0x01, 0x00,                                     // 4  version 1
    0x01, 0x00,                                     // 6  kind 1 (state)
    0xE9, 0x03, 0x00, 0x00,                         // 8  seq 1001
    0xE8, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // 12 tick 1000
    0x65, 0x42, 0x0F, 0x00, 0x00, 0x00, 0x00, 0x00, // 20 device_time_us 1 000 037
    0x00, 0x20, 0x03, 0x00,                         // 28 encoder_counts[0] 204 800
    0x00, 0xC0, 0xFE, 0xFF,                         // 32 encoder_counts[1] -81 920
    0x00, 0x10, 0x00, 0x00,                         // 36 velocity_counts_per_s[0] 4096
    0x00, 0xD0, 0xFF, 0xFF,                         // 40 velocity_counts_per_s[1] -12 288
    0x03, 0x00,                                     // 44 status READY | ENABLED
    0x00, 0x00,                                     // 46 fault none
    0xF4, 0xDF, 0x40, 0xE8,                         // 48 crc 0xE840DFF4
];

/// The command answering it: the bridge's seq 998, tick 1000, 1.5 V and -2.25 V, enable.
fn example_command() -> CommandDatagram {
    CommandDatagram {
        seq: 998,
        tick: 1000,
        volts: [1.5, -2.25],
        control: control::ENABLE,
    }
}

/// Its CRC-32C over bytes 0..32 (computed outside Rust, bit by bit).
const COMMAND_CRC: u32 = 0x3EEC_7428;

#[rustfmt::skip]
const COMMAND_BYTES: [u8; COMMAND_LEN] = [
    b'S', b'C', b'R', b'C',                         // 0  magic
    0x01, 0x00,                                     // 4  version 1
    0x02, 0x00,                                     // 6  kind 2 (command)
    0xE6, 0x03, 0x00, 0x00,                         // 8  seq 998
    0xE8, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // 12 tick 1000
    0x00, 0x00, 0xC0, 0x3F,                         // 20 volts[0] 1.5 (0x3FC00000)
    0x00, 0x00, 0x10, 0xC0,                         // 24 volts[1] -2.25 (0xC0100000)
    0x01, 0x00,                                     // 28 control ENABLE
    0x00, 0x00,                                     // 30 reserved 0
    0x28, 0x74, 0xEC, 0x3E,                         // 32 crc 0x3EEC7428
];

#[test]
fn state_encodes_to_the_golden_bytes() {
    assert_eq!(example_state().encode_to_array(), STATE_BYTES);
    let mut out = [0xA5; STATE_LEN];
    example_state().encode(&mut out);
    assert_eq!(out, STATE_BYTES);
}

#[test]
fn state_decodes_from_the_golden_bytes() {
    assert_eq!(StateDatagram::decode(&STATE_BYTES), Ok(example_state()));
}

#[test]
fn command_encodes_to_the_golden_bytes() {
    assert_eq!(example_command().encode_to_array(), COMMAND_BYTES);
    let mut out = [0xA5; COMMAND_LEN];
    example_command().encode(&mut out);
    assert_eq!(out, COMMAND_BYTES);
}

#[test]
fn command_decodes_from_the_golden_bytes() {
    assert_eq!(
        CommandDatagram::decode(&COMMAND_BYTES),
        Ok(example_command())
    );
}

#[test]
fn golden_crcs_are_crc32c_of_the_bytes_before_them() {
    assert_eq!(crc32c(&STATE_BYTES[..state_layout::CRC]), STATE_CRC);
    assert_eq!(
        reference_crc32c(&STATE_BYTES[..state_layout::CRC]),
        STATE_CRC
    );
    assert_eq!(crc32c(&COMMAND_BYTES[..command_layout::CRC]), COMMAND_CRC);
    assert_eq!(
        reference_crc32c(&COMMAND_BYTES[..command_layout::CRC]),
        COMMAND_CRC
    );
}

#[test]
fn layout_constants_are_the_documented_offsets() {
    let state = [
        state_layout::MAGIC,
        state_layout::VERSION,
        state_layout::KIND,
        state_layout::SEQ,
        state_layout::TICK,
        state_layout::DEVICE_TIME_US,
        state_layout::ENCODER_COUNTS,
        state_layout::VELOCITY_COUNTS_PER_S,
        state_layout::STATUS,
        state_layout::FAULT,
        state_layout::CRC,
    ];
    assert_eq!(state, [0, 4, 6, 8, 12, 20, 28, 36, 44, 46, 48]);
    let command = [
        command_layout::MAGIC,
        command_layout::VERSION,
        command_layout::KIND,
        command_layout::SEQ,
        command_layout::TICK,
        command_layout::VOLTS,
        command_layout::CONTROL,
        command_layout::RESERVED,
        command_layout::CRC,
    ];
    assert_eq!(command, [0, 4, 6, 8, 12, 20, 28, 30, 32]);
    assert_eq!((STATE_LEN, COMMAND_LEN), (52, 36));
}

/// `docs/device-protocol.md` prints these two examples in hex (16 bytes a line); the document
/// must not drift from the code.
#[test]
fn the_protocol_document_shows_these_bytes() {
    fn hex(bytes: &[u8]) -> String {
        bytes
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/device-protocol.md");
    let doc = std::fs::read_to_string(path).expect("docs/device-protocol.md is in the repository");
    let flat = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains(&hex(&STATE_BYTES)),
        "state example missing from {path}"
    );
    assert!(
        flat.contains(&hex(&COMMAND_BYTES)),
        "command example missing from {path}"
    );
}
