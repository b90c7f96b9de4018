//! The state datagram (device → bridge, every tick): its fields, its byte layout and its codec.
//! `core` only; it must never depend on an allocator or anything outside this crate.

use zerocopy::little_endian::{I32, U16, U32, U64};
use zerocopy::{FromBytes, Immutable, IntoBytes, KnownLayout, Unaligned};

use crate::wire;
use crate::{DecodeError, STATE_KIND, STATE_LEN, STATE_MAGIC, VERSION};

/// The state datagram as it is on the wire: little-endian fields, no padding, [`STATE_LEN`]
/// bytes (`docs/device-protocol.md`). [`StateDatagram`] is its value; this is its byte layout,
/// for a reader that maps received bytes in place (firmware, a capture tool).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, FromBytes, IntoBytes, KnownLayout, Immutable, Unaligned,
)]
#[repr(C)]
pub struct StateFrame {
    /// [`STATE_MAGIC`], `b"SCRS"`.
    pub magic: [u8; 4],
    /// Protocol version, [`crate::VERSION`].
    pub version: U16,
    /// Kind, [`STATE_KIND`].
    pub kind: U16,
    /// [`StateDatagram::seq`].
    pub seq: U32,
    /// [`StateDatagram::tick`].
    pub tick: U64,
    /// [`StateDatagram::device_time_us`].
    pub device_time_us: U64,
    /// [`StateDatagram::encoder_counts`] (axis 1, then axis 2).
    pub encoder_counts: [I32; 2],
    /// [`StateDatagram::velocity_counts_per_s`] (axis 1, then axis 2).
    pub velocity_counts_per_s: [I32; 2],
    /// [`StateDatagram::status`].
    pub status: U16,
    /// [`StateDatagram::fault`].
    pub fault: U16,
    /// CRC-32C of all the bytes before it; the last field.
    pub crc: U32,
}

wire::frame!(StateFrame, STATE_MAGIC, STATE_KIND);

const _: () = assert!(core::mem::size_of::<StateFrame>() == STATE_LEN);

/// Byte offsets of the fields of a state datagram: those of [`StateFrame`].
pub mod layout {
    use super::StateFrame;
    use core::mem::offset_of;

    /// `b"SCRS"`, 4 bytes.
    pub const MAGIC: usize = offset_of!(StateFrame, magic);
    /// Protocol version, u16.
    pub const VERSION: usize = offset_of!(StateFrame, version);
    /// Kind, u16 = [`crate::STATE_KIND`].
    pub const KIND: usize = offset_of!(StateFrame, kind);
    /// [`crate::StateDatagram::seq`], u32.
    pub const SEQ: usize = offset_of!(StateFrame, seq);
    /// [`crate::StateDatagram::tick`], u64.
    pub const TICK: usize = offset_of!(StateFrame, tick);
    /// [`crate::StateDatagram::device_time_us`], u64.
    pub const DEVICE_TIME_US: usize = offset_of!(StateFrame, device_time_us);
    /// [`crate::StateDatagram::encoder_counts`], i32 × 2 (axis 1, then axis 2).
    pub const ENCODER_COUNTS: usize = offset_of!(StateFrame, encoder_counts);
    /// [`crate::StateDatagram::velocity_counts_per_s`], i32 × 2 (axis 1, then axis 2).
    pub const VELOCITY_COUNTS_PER_S: usize = offset_of!(StateFrame, velocity_counts_per_s);
    /// [`crate::StateDatagram::status`], u16.
    pub const STATUS: usize = offset_of!(StateFrame, status);
    /// [`crate::StateDatagram::fault`], u16.
    pub const FAULT: usize = offset_of!(StateFrame, fault);
    /// CRC-32C of bytes `0..CRC`, u32; the last field.
    pub const CRC: usize = offset_of!(StateFrame, crc);
}

/// Device → bridge, every tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StateDatagram {
    /// Datagram counter of the sender, wrapping.
    pub seq: u32,
    /// The device's tick.
    pub tick: u64,
    /// The device's own clock (µs) when it sampled.
    pub device_time_us: u64,
    /// Encoder positions (counts, at the motor).
    pub encoder_counts: [i32; 2],
    /// Encoder velocities (counts/s, at the motor).
    pub velocity_counts_per_s: [i32; 2],
    /// [`status`](crate::status) bits.
    pub status: u16,
    /// [`device_fault`](crate::device_fault) bits.
    pub fault: u16,
}

impl StateDatagram {
    /// Writes the datagram into `out`: every byte of it, the CRC last. Cannot fail, allocates
    /// nothing.
    pub fn encode(&self, out: &mut [u8; STATE_LEN]) {
        let [enc1, enc2] = self.encoder_counts;
        let [vel1, vel2] = self.velocity_counts_per_s;
        let mut frame = StateFrame {
            magic: STATE_MAGIC,
            version: VERSION.into(),
            kind: STATE_KIND.into(),
            seq: self.seq.into(),
            tick: self.tick.into(),
            device_time_us: self.device_time_us.into(),
            encoder_counts: [enc1.into(), enc2.into()],
            velocity_counts_per_s: [vel1.into(), vel2.into()],
            status: self.status.into(),
            fault: self.fault.into(),
            crc: U32::ZERO,
        };
        frame.crc = wire::crc_before(&frame).into();
        // Same size, checked at compile time.
        *out = zerocopy::transmute!(frame);
    }

    /// The datagram's bytes, as [`encode`](Self::encode) writes them.
    #[must_use]
    pub fn encode_to_array(&self) -> [u8; STATE_LEN] {
        let mut out = [0; STATE_LEN];
        self.encode(&mut out);
        out
    }

    /// Reads a datagram from `bytes`; any input gives a value or an error, never a panic.
    ///
    /// # Errors
    ///
    /// The first check that fails, in this order: the length (exactly [`STATE_LEN`]), the magic,
    /// the version, the kind (a wrong kind is [`DecodeError::Magic`]), the CRC.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let f: &StateFrame = wire::open(bytes)?;
        Ok(Self {
            seq: f.seq.get(),
            tick: f.tick.get(),
            device_time_us: f.device_time_us.get(),
            encoder_counts: f.encoder_counts.map(I32::get),
            velocity_counts_per_s: f.velocity_counts_per_s.map(I32::get),
            status: f.status.get(),
            fault: f.fault.get(),
        })
    }
}
