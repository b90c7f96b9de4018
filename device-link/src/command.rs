//! The command datagram (bridge → device, one per state datagram): its fields, its byte layout
//! and its codec. `core` only; it must never depend on an allocator or anything outside this
//! crate.
//!
//! The codec moves bytes and judges no values: a NaN or infinite voltage is encoded and decoded
//! bit for bit, NaN payload included. Range and finiteness are for the bridge (before sending)
//! and the device (before applying) to judge.

use zerocopy::little_endian::{F32, U16, U32, U64};
use zerocopy::{FromBytes, Immutable, IntoBytes, KnownLayout, Unaligned};

use crate::wire;
use crate::{COMMAND_KIND, COMMAND_LEN, COMMAND_MAGIC, DecodeError, VERSION};

/// The command datagram as it is on the wire: little-endian fields, no padding, [`COMMAND_LEN`]
/// bytes (`docs/device-protocol.md`). [`CommandDatagram`] is its value; this is its byte layout.
#[derive(Debug, Clone, Copy, FromBytes, IntoBytes, KnownLayout, Immutable, Unaligned)]
#[repr(C)]
pub struct CommandFrame {
    /// [`COMMAND_MAGIC`], `b"SCRC"`.
    pub magic: [u8; 4],
    /// Protocol version, [`crate::VERSION`].
    pub version: U16,
    /// Kind, [`COMMAND_KIND`].
    pub kind: U16,
    /// [`CommandDatagram::seq`].
    pub seq: U32,
    /// [`CommandDatagram::tick`].
    pub tick: U64,
    /// [`CommandDatagram::volts`], IEEE-754 binary32 (axis 1, then axis 2).
    pub volts: [F32; 2],
    /// [`CommandDatagram::control`].
    pub control: U16,
    /// Written 0, ignored on decode (covered by the CRC all the same).
    pub reserved: U16,
    /// CRC-32C of all the bytes before it; the last field.
    pub crc: U32,
}

wire::frame!(CommandFrame, COMMAND_MAGIC, COMMAND_KIND);

const _: () = assert!(core::mem::size_of::<CommandFrame>() == COMMAND_LEN);

/// Byte offsets of the fields of a command datagram: those of [`CommandFrame`].
pub mod layout {
    use super::CommandFrame;
    use core::mem::offset_of;

    /// `b"SCRC"`, 4 bytes.
    pub const MAGIC: usize = offset_of!(CommandFrame, magic);
    /// Protocol version, u16.
    pub const VERSION: usize = offset_of!(CommandFrame, version);
    /// Kind, u16 = [`crate::COMMAND_KIND`].
    pub const KIND: usize = offset_of!(CommandFrame, kind);
    /// [`crate::CommandDatagram::seq`], u32.
    pub const SEQ: usize = offset_of!(CommandFrame, seq);
    /// [`crate::CommandDatagram::tick`], u64.
    pub const TICK: usize = offset_of!(CommandFrame, tick);
    /// [`crate::CommandDatagram::volts`], IEEE-754 binary32 × 2 (axis 1, then axis 2).
    pub const VOLTS: usize = offset_of!(CommandFrame, volts);
    /// [`crate::CommandDatagram::control`], u16.
    pub const CONTROL: usize = offset_of!(CommandFrame, control);
    /// Reserved, u16: written 0, ignored on decode (covered by the CRC all the same).
    pub const RESERVED: usize = offset_of!(CommandFrame, reserved);
    /// CRC-32C of bytes `0..CRC`, u32; the last field.
    pub const CRC: usize = offset_of!(CommandFrame, crc);
}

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
        let [volts1, volts2] = self.volts;
        let mut frame = CommandFrame {
            magic: COMMAND_MAGIC,
            version: VERSION.into(),
            kind: COMMAND_KIND.into(),
            seq: self.seq.into(),
            tick: self.tick.into(),
            volts: [volts1.into(), volts2.into()],
            control: self.control.into(),
            reserved: U16::ZERO,
            crc: U32::ZERO,
        };
        frame.crc = wire::crc_before(&frame).into();
        // Same size, checked at compile time.
        *out = zerocopy::transmute!(frame);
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
        let f: &CommandFrame = wire::open(bytes)?;
        Ok(Self {
            seq: f.seq.get(),
            tick: f.tick.get(),
            volts: f.volts.map(F32::get),
            control: f.control.get(),
        })
    }
}
