//! The decoders on bytes nobody vouches for: any bytes of any length give a value or a clean
//! error, never a panic; a valid datagram with any one byte changed is never accepted, and the
//! error says which check caught it.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use common::reseal;
use device_link::{
    COMMAND_LEN, CommandDatagram, DecodeError, STATE_LEN, StateDatagram, command_layout,
    state_layout,
};
use proptest::prelude::*;

/// The error a valid datagram with byte `at` changed must give: the magic and the kind are
/// [`DecodeError::Magic`], the version [`DecodeError::Version`], everything else (the CRC field
/// included) [`DecodeError::Crc`]. CRC-32C detects every error burst of up to 32 bits, so a
/// single changed byte is always caught.
fn expected(at: usize, kind_at: usize, version_at: usize, bytes: &[u8]) -> DecodeError {
    if at < 4 || (kind_at..kind_at + 2).contains(&at) {
        DecodeError::Magic
    } else if (version_at..version_at + 2).contains(&at) {
        let got = u16::from_le_bytes([bytes[version_at], bytes[version_at + 1]]);
        DecodeError::Version { got }
    } else {
        let carried_at = bytes.len() - 4;
        let carried = u32::from_le_bytes(bytes[carried_at..].try_into().unwrap());
        let computed = common::reference_crc32c(&bytes[..carried_at]);
        DecodeError::Crc { computed, carried }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8192))]

    #[test]
    fn any_bytes_decode_or_fail_cleanly(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        match StateDatagram::decode(&bytes) {
            // Accepted only if it is exactly what the encoder would write.
            Ok(state) => prop_assert_eq!(&state.encode_to_array()[..], &bytes[..]),
            Err(DecodeError::Length { expected, got }) => {
                prop_assert_eq!(expected, STATE_LEN);
                prop_assert_eq!(got, bytes.len());
                prop_assert_ne!(got, STATE_LEN);
            }
            Err(_) => prop_assert_eq!(bytes.len(), STATE_LEN),
        }
        match CommandDatagram::decode(&bytes) {
            Ok(command) => {
                let mut zeroed = bytes.clone();
                zeroed[command_layout::RESERVED..command_layout::CRC].fill(0);
                reseal(&mut zeroed);
                prop_assert_eq!(&command.encode_to_array()[..], &zeroed[..]);
            }
            Err(DecodeError::Length { expected, got }) => {
                prop_assert_eq!(expected, COMMAND_LEN);
                prop_assert_eq!(got, bytes.len());
                prop_assert_ne!(got, COMMAND_LEN);
            }
            Err(_) => prop_assert_eq!(bytes.len(), COMMAND_LEN),
        }
    }

    /// Right-length bytes behind a valid header, so the decoders get past the cheap checks and the
    /// CRC (not the magic) does the rejecting.
    #[test]
    fn right_length_bytes_behind_a_valid_header(
        state_tail in proptest::collection::vec(any::<u8>(), STATE_LEN - 8),
        command_tail in proptest::collection::vec(any::<u8>(), COMMAND_LEN - 8),
        seal in any::<bool>(),
    ) {
        let mut bytes = [b'S', b'C', b'R', b'S', 1, 0, 1, 0].to_vec();
        bytes.extend_from_slice(&state_tail);
        if seal {
            reseal(&mut bytes);
            let state = StateDatagram::decode(&bytes);
            prop_assert!(state.is_ok(), "{:?}", state);
            prop_assert_eq!(&state.unwrap().encode_to_array()[..], &bytes[..]);
        } else {
            let got = StateDatagram::decode(&bytes);
            prop_assert!(matches!(got, Ok(_) | Err(DecodeError::Crc { .. })), "{:?}", got);
        }

        let mut bytes = [b'S', b'C', b'R', b'C', 1, 0, 2, 0].to_vec();
        bytes.extend_from_slice(&command_tail);
        if seal {
            reseal(&mut bytes);
            let command = CommandDatagram::decode(&bytes);
            prop_assert!(command.is_ok(), "{:?}", command);
        } else {
            let got = CommandDatagram::decode(&bytes);
            prop_assert!(matches!(got, Ok(_) | Err(DecodeError::Crc { .. })), "{:?}", got);
        }
    }

    #[test]
    fn a_state_with_one_byte_changed_is_rejected(
        seq in any::<u32>(), tick in any::<u64>(), time in any::<u64>(),
        encoders in any::<[i32; 2]>(), velocities in any::<[i32; 2]>(),
        status in any::<u16>(), fault in any::<u16>(),
        at in 0..STATE_LEN, flip in 1..=255_u8,
    ) {
        let sent = StateDatagram {
            seq, tick, device_time_us: time, encoder_counts: encoders,
            velocity_counts_per_s: velocities, status, fault,
        };
        let mut bytes = sent.encode_to_array();
        bytes[at] ^= flip;
        let want = expected(at, state_layout::KIND, state_layout::VERSION, &bytes);
        prop_assert_eq!(StateDatagram::decode(&bytes), Err(want));
    }

    #[test]
    fn a_command_with_one_byte_changed_is_rejected(
        seq in any::<u32>(), tick in any::<u64>(), volt_bits in any::<[u32; 2]>(),
        control in any::<u16>(), at in 0..COMMAND_LEN, flip in 1..=255_u8,
    ) {
        let sent = CommandDatagram { seq, tick, volts: volt_bits.map(f32::from_bits), control };
        let mut bytes = sent.encode_to_array();
        bytes[at] ^= flip;
        let want = expected(at, command_layout::KIND, command_layout::VERSION, &bytes);
        prop_assert_eq!(CommandDatagram::decode(&bytes), Err(want));
    }
}
