//! The command datagram (bridge → device, one per state datagram): its fields, its byte layout
//! and its codec. `core` only; it must never depend on an allocator or anything outside this
//! crate.
//!
//! The codec moves bytes and judges no values: a NaN or infinite voltage is encoded and decoded
//! bit for bit, NaN payload included. Range and finiteness are for the bridge (before sending)
//! and the device (before applying) to judge.

use crate::wire::{self, Reader, Writer};
use crate::{COMMAND_KIND, COMMAND_LEN, COMMAND_MAGIC, DecodeError};

/// Byte offsets of the fields of a command datagram (little-endian, no padding).
///
/// The offsets follow one another with no gap and end at [`COMMAND_LEN`]; a compile-time check
/// holds them to it.
pub mod layout {
    /// `b"SCRC"`, 4 bytes.
    pub const MAGIC: usize = 0;
    /// Protocol version, u16.
    pub const VERSION: usize = 4;
    /// Kind, u16 = [`crate::COMMAND_KIND`].
    pub const KIND: usize = 6;
    /// [`crate::CommandDatagram::seq`], u32.
    pub const SEQ: usize = 8;
    /// [`crate::CommandDatagram::tick`], u64.
    pub const TICK: usize = 12;
    /// [`crate::CommandDatagram::volts`], IEEE-754 binary32 × 2 (axis 1, then axis 2).
    pub const VOLTS: usize = 20;
    /// [`crate::CommandDatagram::control`], u16.
    pub const CONTROL: usize = 28;
    /// Reserved, u16: written 0, ignored on decode (covered by the CRC all the same).
    pub const RESERVED: usize = 30;
    /// CRC-32C of bytes `0..CRC`, u32; the last field.
    pub const CRC: usize = 32;
}

use layout as at;

const _: () = {
    assert!(at::MAGIC == wire::MAGIC_AT);
    assert!(at::VERSION == wire::VERSION_AT);
    assert!(at::KIND == wire::KIND_AT);
    assert!(at::SEQ == wire::HEADER_END);
    assert!(at::TICK == at::SEQ + 4);
    assert!(at::VOLTS == at::TICK + 8);
    assert!(at::CONTROL == at::VOLTS + 2 * 4);
    assert!(at::RESERVED == at::CONTROL + 2);
    assert!(at::CRC == at::RESERVED + 2);
    assert!(COMMAND_LEN == at::CRC + 4);
};

/// Bridge → device, one per state datagram.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CommandDatagram {
    /// Datagram counter of the sender, wrapping.
    pub seq: u32,
    /// The tick of the state datagram this answers.
    pub tick: u64,
    /// Voltage per axis (V), applied from receipt until the next command.
    pub volts: [f32; 2],
    /// [`control`](crate::control) bits.
    pub control: u16,
}

impl CommandDatagram {
    /// Writes the datagram into `out`: every byte of it, the reserved field 0, the CRC last.
    /// Cannot fail, allocates nothing; non-finite volts are written as they are.
    pub fn encode(&self, out: &mut [u8; COMMAND_LEN]) {
        let mut w = Writer::start(out, COMMAND_MAGIC, COMMAND_KIND);
        w.u32::<{ at::SEQ }>(self.seq);
        w.u64::<{ at::TICK }>(self.tick);
        let [volts1, volts2] = self.volts;
        w.f32::<{ at::VOLTS }>(volts1);
        w.f32::<{ at::VOLTS + 4 }>(volts2);
        w.u16::<{ at::CONTROL }>(self.control);
        w.u16::<{ at::RESERVED }>(0);
        w.seal::<{ at::CRC }>();
    }

    /// The datagram's bytes, as [`encode`](Self::encode) writes them.
    #[must_use]
    pub fn encode_to_array(&self) -> [u8; COMMAND_LEN] {
        let mut out = [0; COMMAND_LEN];
        self.encode(&mut out);
        out
    }

    /// Reads a datagram from `bytes`; any input gives a value or an error, never a panic.
    ///
    /// The reserved field is ignored (whatever it holds, as long as the CRC covers it); non-finite
    /// volts decode as they were sent.
    ///
    /// # Errors
    ///
    /// The first check that fails, in this order: the length (exactly [`COMMAND_LEN`]), the magic,
    /// the version, the kind (a wrong kind is [`DecodeError::Magic`]), the CRC.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let r: Reader<'_, COMMAND_LEN> =
            wire::open::<COMMAND_LEN, { at::CRC }>(bytes, COMMAND_MAGIC, COMMAND_KIND)?;
        Ok(Self {
            seq: r.u32::<{ at::SEQ }>(),
            tick: r.u64::<{ at::TICK }>(),
            volts: [r.f32::<{ at::VOLTS }>(), r.f32::<{ at::VOLTS + 4 }>()],
            control: r.u16::<{ at::CONTROL }>(),
        })
    }
}
