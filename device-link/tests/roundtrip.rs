//! Round trips over arbitrary fields: encode → decode gives back the datagram, and encode writes
//! every byte (what was in the buffer before does not matter).
//!
//! Volts are drawn as arbitrary bit patterns (`f32::from_bits`), so NaNs with any payload, both
//! infinities, subnormals and signed zeros are all included, and are compared bit for bit: the
//! codec promises to move bits, not values.

use device_link::{COMMAND_LEN, CommandDatagram, STATE_LEN, StateDatagram};
use proptest::prelude::*;

fn any_state() -> impl Strategy<Value = StateDatagram> {
    (
        any::<u32>(),
        any::<u64>(),
        any::<u64>(),
        any::<[i32; 2]>(),
        any::<[i32; 2]>(),
        any::<u16>(),
        any::<u16>(),
    )
        .prop_map(
            |(seq, tick, device_time_us, encoder_counts, velocity_counts_per_s, status, fault)| {
                StateDatagram {
                    seq,
                    tick,
                    device_time_us,
                    encoder_counts,
                    velocity_counts_per_s,
                    status,
                    fault,
                }
            },
        )
}

fn any_command() -> impl Strategy<Value = CommandDatagram> {
    (any::<u32>(), any::<u64>(), any::<[u32; 2]>(), any::<u16>()).prop_map(
        |(seq, tick, volt_bits, control)| CommandDatagram {
            seq,
            tick,
            volts: volt_bits.map(f32::from_bits),
            control,
        },
    )
}

/// Fields of a command with the volts as bits, so NaN compares equal to the same NaN.
fn command_bits(c: &CommandDatagram) -> (u32, u64, [u32; 2], u16) {
    (c.seq, c.tick, c.volts.map(f32::to_bits), c.control)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]

    #[test]
    fn state_round_trips(sent in any_state(), fill in any::<u8>()) {
        let mut bytes = [fill; STATE_LEN];
        sent.encode(&mut bytes);
        prop_assert_eq!(bytes, sent.encode_to_array());
        prop_assert_eq!(StateDatagram::decode(&bytes), Ok(sent));
    }

    #[test]
    fn command_round_trips_bit_for_bit(sent in any_command(), fill in any::<u8>()) {
        let mut bytes = [fill; COMMAND_LEN];
        sent.encode(&mut bytes);
        prop_assert_eq!(bytes, sent.encode_to_array());
        let got = CommandDatagram::decode(&bytes);
        prop_assert!(got.is_ok(), "{:?}", got);
        prop_assert_eq!(got.map(|c| command_bits(&c)), Ok(command_bits(&sent)));
    }

    /// Distinct datagrams give distinct bytes: no field is dropped or overlaps another.
    #[test]
    fn distinct_states_encode_differently(a in any_state(), b in any_state()) {
        prop_assume!(a != b);
        prop_assert_ne!(a.encode_to_array(), b.encode_to_array());
    }

    #[test]
    fn distinct_commands_encode_differently(a in any_command(), b in any_command()) {
        prop_assume!(command_bits(&a) != command_bits(&b));
        prop_assert_ne!(a.encode_to_array(), b.encode_to_array());
    }
}
