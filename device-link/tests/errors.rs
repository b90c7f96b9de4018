//! Each decode error, produced on purpose and matched exactly, and the order of the checks:
//! length, magic, version, kind, CRC.

mod common;

use common::reseal;
use device_link::{
    COMMAND_LEN, CommandDatagram, DecodeError, STATE_LEN, StateDatagram, VERSION, command_layout,
    control, peek_version, state_layout, status,
};

fn state() -> StateDatagram {
    StateDatagram {
        seq: 0xDEAD_BEEF,
        tick: 42,
        device_time_us: 42_000,
        encoder_counts: [1, -1],
        velocity_counts_per_s: [100, -100],
        status: status::READY,
        fault: 0,
    }
}

fn command() -> CommandDatagram {
    CommandDatagram {
        seq: 7,
        tick: 42,
        volts: [0.25, -0.5],
        control: control::ENABLE,
    }
}

#[test]
fn length_errors() {
    let bytes = state().encode_to_array();
    for len in [0, 1, 8, STATE_LEN - 1] {
        assert_eq!(
            StateDatagram::decode(&bytes[..len]),
            Err(DecodeError::Length {
                expected: STATE_LEN,
                got: len
            })
        );
    }
    let mut long = bytes.to_vec();
    long.push(0);
    assert_eq!(
        StateDatagram::decode(&long),
        Err(DecodeError::Length {
            expected: STATE_LEN,
            got: STATE_LEN + 1
        })
    );

    let bytes = command().encode_to_array();
    for len in [0, 3, COMMAND_LEN - 1] {
        assert_eq!(
            CommandDatagram::decode(&bytes[..len]),
            Err(DecodeError::Length {
                expected: COMMAND_LEN,
                got: len
            })
        );
    }
    let mut long = bytes.to_vec();
    long.extend_from_slice(&[0; 16]);
    assert_eq!(
        CommandDatagram::decode(&long),
        Err(DecodeError::Length {
            expected: COMMAND_LEN,
            got: COMMAND_LEN + 16
        })
    );
}

#[test]
fn a_datagram_of_the_other_kind_is_a_length_error() {
    assert_eq!(
        StateDatagram::decode(&command().encode_to_array()),
        Err(DecodeError::Length {
            expected: STATE_LEN,
            got: COMMAND_LEN
        })
    );
    assert_eq!(
        CommandDatagram::decode(&state().encode_to_array()),
        Err(DecodeError::Length {
            expected: COMMAND_LEN,
            got: STATE_LEN
        })
    );
}

#[test]
fn magic_errors() {
    // Another protocol, with a valid CRC: still not ours.
    let mut bytes = state().encode_to_array();
    bytes[..4].copy_from_slice(b"XCRS");
    reseal(&mut bytes);
    assert_eq!(StateDatagram::decode(&bytes), Err(DecodeError::Magic));

    // The command magic in a state-sized datagram.
    let mut bytes = state().encode_to_array();
    bytes[..4].copy_from_slice(b"SCRC");
    reseal(&mut bytes);
    assert_eq!(StateDatagram::decode(&bytes), Err(DecodeError::Magic));

    let mut bytes = command().encode_to_array();
    bytes[..4].copy_from_slice(b"SCRS");
    reseal(&mut bytes);
    assert_eq!(CommandDatagram::decode(&bytes), Err(DecodeError::Magic));
}

#[test]
fn a_wrong_kind_is_a_magic_error() {
    for kind in [0_u16, 2, 3, 0xFFFF] {
        let mut bytes = state().encode_to_array();
        bytes[state_layout::KIND..][..2].copy_from_slice(&kind.to_le_bytes());
        reseal(&mut bytes);
        assert_eq!(
            StateDatagram::decode(&bytes),
            Err(DecodeError::Magic),
            "kind {kind}"
        );
    }
    for kind in [0_u16, 1, 3, 0x0200] {
        let mut bytes = command().encode_to_array();
        bytes[command_layout::KIND..][..2].copy_from_slice(&kind.to_le_bytes());
        reseal(&mut bytes);
        assert_eq!(
            CommandDatagram::decode(&bytes),
            Err(DecodeError::Magic),
            "kind {kind}"
        );
    }
}

#[test]
fn version_errors() {
    for version in [0_u16, VERSION + 1, 0x0100, 0xFFFF] {
        let mut bytes = state().encode_to_array();
        bytes[state_layout::VERSION..][..2].copy_from_slice(&version.to_le_bytes());
        reseal(&mut bytes);
        assert_eq!(
            StateDatagram::decode(&bytes),
            Err(DecodeError::Version { got: version })
        );

        let mut bytes = command().encode_to_array();
        bytes[command_layout::VERSION..][..2].copy_from_slice(&version.to_le_bytes());
        reseal(&mut bytes);
        assert_eq!(
            CommandDatagram::decode(&bytes),
            Err(DecodeError::Version { got: version })
        );
    }
}

#[test]
fn crc_errors_carry_both_values() {
    let good = state().encode_to_array();
    let mut bytes = good;
    bytes[state_layout::STATUS] ^= 0x04; // FAULT appears: the kind of flip a CRC must catch
    let carried = u32::from_le_bytes(good[state_layout::CRC..].try_into().unwrap());
    let computed = device_link::crc32c(&bytes[..state_layout::CRC]);
    assert_ne!(computed, carried);
    assert_eq!(
        StateDatagram::decode(&bytes),
        Err(DecodeError::Crc { computed, carried })
    );

    // A damaged CRC field itself.
    let mut bytes = command().encode_to_array();
    bytes[COMMAND_LEN - 1] ^= 0x80;
    let carried = u32::from_le_bytes(bytes[command_layout::CRC..].try_into().unwrap());
    let computed = device_link::crc32c(&bytes[..command_layout::CRC]);
    assert_eq!(
        CommandDatagram::decode(&bytes),
        Err(DecodeError::Crc { computed, carried })
    );
}

#[test]
fn checks_come_in_order_length_magic_version_kind_crc() {
    // Everything wrong: the length wins.
    let bytes = [0xFF_u8; STATE_LEN - 1];
    assert!(matches!(
        StateDatagram::decode(&bytes),
        Err(DecodeError::Length { .. })
    ));

    // Right length; magic, version, kind and CRC wrong: magic.
    let mut bytes = state().encode_to_array();
    bytes[0] = b'X';
    bytes[state_layout::VERSION] = 9;
    bytes[state_layout::KIND] = 9;
    assert_eq!(StateDatagram::decode(&bytes), Err(DecodeError::Magic));

    // Magic right; version, kind and CRC wrong: version.
    bytes[0] = b'S';
    assert_eq!(
        StateDatagram::decode(&bytes),
        Err(DecodeError::Version { got: 9 })
    );

    // Version right; kind and CRC wrong: kind (as magic), not CRC.
    bytes[state_layout::VERSION] = 1;
    assert_eq!(StateDatagram::decode(&bytes), Err(DecodeError::Magic));

    // Kind right; CRC wrong (the frame was changed after sealing): CRC.
    bytes[state_layout::KIND] = 1;
    bytes[state_layout::SEQ] ^= 1;
    assert!(matches!(
        StateDatagram::decode(&bytes),
        Err(DecodeError::Crc { .. })
    ));

    // The same for a command.
    let mut bytes = command().encode_to_array();
    bytes[3] = b'S';
    bytes[command_layout::VERSION + 1] = 1;
    bytes[command_layout::KIND] = 1;
    assert_eq!(CommandDatagram::decode(&bytes), Err(DecodeError::Magic));
    bytes[3] = b'C';
    assert_eq!(
        CommandDatagram::decode(&bytes),
        Err(DecodeError::Version { got: 0x0101 })
    );
    bytes[command_layout::VERSION + 1] = 0;
    assert_eq!(CommandDatagram::decode(&bytes), Err(DecodeError::Magic));
    bytes[command_layout::KIND] = 2;
    bytes[command_layout::CONTROL] ^= 1;
    assert!(matches!(
        CommandDatagram::decode(&bytes),
        Err(DecodeError::Crc { .. })
    ));
}

#[test]
fn reserved_is_written_zero_and_ignored_on_decode() {
    let bytes = command().encode_to_array();
    assert_eq!(bytes[command_layout::RESERVED..command_layout::CRC], [0, 0]);

    let mut bytes = bytes;
    bytes[command_layout::RESERVED..command_layout::CRC].copy_from_slice(&[0x34, 0x12]);
    reseal(&mut bytes);
    assert_eq!(CommandDatagram::decode(&bytes), Ok(command()));
}

#[test]
fn non_finite_volts_pass_through() {
    for volts in [
        [f32::NAN, 0.0],
        [f32::INFINITY, f32::NEG_INFINITY],
        [-0.0, f32::MAX],
    ] {
        let sent = CommandDatagram { volts, ..command() };
        let got = CommandDatagram::decode(&sent.encode_to_array()).unwrap();
        assert_eq!(got.volts.map(f32::to_bits), volts.map(f32::to_bits));
    }
}

#[test]
fn errors_display_their_values() {
    let shown = |e: DecodeError| e.to_string();
    assert_eq!(
        shown(DecodeError::Length {
            expected: 52,
            got: 3
        }),
        "length 3, expected 52"
    );
    assert_eq!(
        shown(DecodeError::Version { got: 7 }),
        "protocol version 7, expected 1"
    );
    assert_eq!(
        shown(DecodeError::Crc {
            computed: 0x1234,
            carried: 0xABCD_EF01
        }),
        "CRC 0xabcdef01 does not match the bytes (0x00001234)"
    );
    let as_error: &dyn std::error::Error = &DecodeError::Magic;
    assert!(as_error.to_string().contains("magic"));
}

#[test]
fn peek_version_tells_another_version_from_corruption() {
    assert_eq!(peek_version(&state().encode_to_array()), Some(VERSION));
    assert_eq!(peek_version(&command().encode_to_array()), Some(VERSION));

    // A longer "version 2" state datagram: the decoder sees a length error, the peek sees v2.
    let mut v2 = state().encode_to_array().to_vec();
    v2[state_layout::VERSION..][..2].copy_from_slice(&2_u16.to_le_bytes());
    v2.extend_from_slice(&[0; 8]);
    assert!(matches!(
        StateDatagram::decode(&v2),
        Err(DecodeError::Length { .. })
    ));
    assert_eq!(peek_version(&v2), Some(2));
    assert_eq!(peek_version(&v2[..6]), Some(2));

    assert_eq!(peek_version(&v2[..5]), None);
    assert_eq!(peek_version(&[]), None);
    assert_eq!(peek_version(b"XCRS\x01\x00\x01\x00"), None);
}
