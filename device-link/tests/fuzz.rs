//! A libFuzzer-free fuzz run: 1 000 000 byte strings from a fixed-seed xorshift through both
//! decoders. A panic fails the test; so does any accepted string that is not exactly what the
//! encoder writes, any damaged datagram that is accepted, and a run that never reached one of
//! the outcomes (so the run cannot quietly degenerate into 1 000 000 length errors).
//!
//! The strings come in six shapes, one sixth each: random length (0..=200) and bytes; random
//! bytes of exactly a datagram's length; a valid header and random body; a valid header, random
//! body and a correct CRC; a valid datagram with another version (and a correct CRC); and a valid
//! datagram with a burst of up to 32 bits changed, which any 32-bit CRC detects.

mod common;

use common::{XorShift64, reseal};
use device_link::{
    COMMAND_LEN, COMMAND_MAGIC, CommandDatagram, DecodeError, STATE_LEN, STATE_MAGIC,
    StateDatagram, command_layout,
};

const STRINGS: usize = 1_000_000;
const SEED: u64 = 0x9E37_79B9_7F4A_7C15;

#[derive(Default, Debug)]
struct Outcomes {
    ok: usize,
    length: usize,
    magic: usize,
    version: usize,
    crc: usize,
}

impl Outcomes {
    fn count<T>(&mut self, result: &Result<T, DecodeError>) {
        match result {
            Ok(_) => self.ok += 1,
            Err(DecodeError::Length { .. }) => self.length += 1,
            Err(DecodeError::Magic) => self.magic += 1,
            Err(DecodeError::Version { .. }) => self.version += 1,
            Err(DecodeError::Crc { .. }) => self.crc += 1,
        }
    }

    fn assert_all_reached(&self, what: &str) {
        let Self {
            ok,
            length,
            magic,
            version,
            crc,
        } = *self;
        for (outcome, n) in [
            ("ok", ok),
            ("length", length),
            ("magic", magic),
            ("version", version),
        ]
        .into_iter()
        .chain([("crc", crc)])
        {
            assert!(
                n > STRINGS / 100,
                "{what}: only {n} {outcome} outcomes: {self:?}"
            );
        }
    }
}

/// One string of the given `shape` for a datagram of `LEN` bytes with `header`.
fn string<const LEN: usize>(rng: &mut XorShift64, shape: u64, header: [u8; 8], buf: &mut Vec<u8>) {
    buf.clear();
    match shape {
        0 => buf.resize(rng.below(201) as usize, 0),
        _ => buf.resize(LEN, 0),
    }
    rng.fill(buf);
    match shape {
        0 | 1 => {}
        2 => buf[..8].copy_from_slice(&header),
        3 => {
            buf[..8].copy_from_slice(&header);
            reseal(buf);
        }
        4 => {
            buf[..8].copy_from_slice(&header);
            let version = loop {
                let v = rng.next_u64() as u16;
                if v != device_link::VERSION {
                    break v;
                }
            };
            buf[4..6].copy_from_slice(&version.to_le_bytes());
            reseal(buf);
        }
        _ => {
            buf[..8].copy_from_slice(&header);
            reseal(buf);
            // A burst: up to 4 consecutive bytes changed (not all of them by zero).
            let at = rng.below(LEN as u64 - 3) as usize;
            let mut flip = rng.next_u64() as u32;
            if flip == 0 {
                flip = 1;
            }
            for (byte, f) in buf[at..at + 4].iter_mut().zip(flip.to_le_bytes()) {
                *byte ^= f;
            }
        }
    }
}

#[test]
fn a_million_random_strings_through_both_decoders() {
    let mut rng = XorShift64(SEED);
    let mut buf = Vec::with_capacity(256);
    let mut state = Outcomes::default();
    let mut command = Outcomes::default();
    let state_header = [
        STATE_MAGIC[0],
        STATE_MAGIC[1],
        STATE_MAGIC[2],
        STATE_MAGIC[3],
        1,
        0,
        1,
        0,
    ];
    let command_header = [
        COMMAND_MAGIC[0],
        COMMAND_MAGIC[1],
        COMMAND_MAGIC[2],
        COMMAND_MAGIC[3],
        1,
        0,
        2,
        0,
    ];

    for i in 0..STRINGS {
        let shape = rng.below(6);
        // Both decoders see every string; the shapes alternate between the two datagrams.
        if i % 2 == 0 {
            string::<STATE_LEN>(&mut rng, shape, state_header, &mut buf);
        } else {
            string::<COMMAND_LEN>(&mut rng, shape, command_header, &mut buf);
        }

        let s = StateDatagram::decode(&buf);
        let c = CommandDatagram::decode(&buf);
        state.count(&s);
        command.count(&c);
        if shape == 5 {
            assert!(
                s.is_err() && c.is_err(),
                "string {i}: a damaged datagram was accepted"
            );
        }
        if let Ok(datagram) = s {
            assert_eq!(datagram.encode_to_array()[..], buf[..], "string {i}");
        }
        if let Ok(datagram) = c {
            let mut zeroed = buf.clone();
            zeroed[command_layout::RESERVED..command_layout::CRC].fill(0);
            reseal(&mut zeroed);
            assert_eq!(datagram.encode_to_array()[..], zeroed[..], "string {i}");
        }
    }

    state.assert_all_reached("state decoder");
    command.assert_all_reached("command decoder");
}
