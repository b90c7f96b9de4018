//! The state datagram (device → bridge, every tick): its fields, its byte layout and its codec.
//! `core` only; it must never depend on an allocator or anything outside this crate.

use crate::wire::{self, Reader, Writer};
use crate::{DecodeError, STATE_KIND, STATE_LEN, STATE_MAGIC};

/// Byte offsets of the fields of a state datagram (little-endian, no padding).
///
/// The offsets follow one another with no gap and end at [`STATE_LEN`]; a compile-time check
/// holds them to it.
pub mod layout {
    /// `b"SCRS"`, 4 bytes.
    pub const MAGIC: usize = 0;
    /// Protocol version, u16.
    pub const VERSION: usize = 4;
    /// Kind, u16 = [`crate::STATE_KIND`].
    pub const KIND: usize = 6;
    /// [`crate::StateDatagram::seq`], u32.
    pub const SEQ: usize = 8;
    /// [`crate::StateDatagram::tick`], u64.
    pub const TICK: usize = 12;
    /// [`crate::StateDatagram::device_time_us`], u64.
    pub const DEVICE_TIME_US: usize = 20;
    /// [`crate::StateDatagram::encoder_counts`], i32 × 2 (axis 1, then axis 2).
    pub const ENCODER_COUNTS: usize = 28;
    /// [`crate::StateDatagram::velocity_counts_per_s`], i32 × 2 (axis 1, then axis 2).
    pub const VELOCITY_COUNTS_PER_S: usize = 36;
    /// [`crate::StateDatagram::status`], u16.
    pub const STATUS: usize = 44;
    /// [`crate::StateDatagram::fault`], u16.
    pub const FAULT: usize = 46;
    /// CRC-32C of bytes `0..CRC`, u32; the last field.
    pub const CRC: usize = 48;
}

use layout as at;

const _: () = {
    assert!(at::MAGIC == wire::MAGIC_AT);
    assert!(at::VERSION == wire::VERSION_AT);
    assert!(at::KIND == wire::KIND_AT);
    assert!(at::SEQ == wire::HEADER_END);
    assert!(at::TICK == at::SEQ + 4);
    assert!(at::DEVICE_TIME_US == at::TICK + 8);
    assert!(at::ENCODER_COUNTS == at::DEVICE_TIME_US + 8);
    assert!(at::VELOCITY_COUNTS_PER_S == at::ENCODER_COUNTS + 2 * 4);
    assert!(at::STATUS == at::VELOCITY_COUNTS_PER_S + 2 * 4);
    assert!(at::FAULT == at::STATUS + 2);
    assert!(at::CRC == at::FAULT + 2);
    assert!(STATE_LEN == at::CRC + 4);
};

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
        let mut w = Writer::start(out, STATE_MAGIC, STATE_KIND);
        w.u32::<{ at::SEQ }>(self.seq);
        w.u64::<{ at::TICK }>(self.tick);
        w.u64::<{ at::DEVICE_TIME_US }>(self.device_time_us);
        let [enc1, enc2] = self.encoder_counts;
        w.i32::<{ at::ENCODER_COUNTS }>(enc1);
        w.i32::<{ at::ENCODER_COUNTS + 4 }>(enc2);
        let [vel1, vel2] = self.velocity_counts_per_s;
        w.i32::<{ at::VELOCITY_COUNTS_PER_S }>(vel1);
        w.i32::<{ at::VELOCITY_COUNTS_PER_S + 4 }>(vel2);
        w.u16::<{ at::STATUS }>(self.status);
        w.u16::<{ at::FAULT }>(self.fault);
        w.seal::<{ at::CRC }>();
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
        let r: Reader<'_, STATE_LEN> =
            wire::open::<STATE_LEN, { at::CRC }>(bytes, STATE_MAGIC, STATE_KIND)?;
        Ok(Self {
            seq: r.u32::<{ at::SEQ }>(),
            tick: r.u64::<{ at::TICK }>(),
            device_time_us: r.u64::<{ at::DEVICE_TIME_US }>(),
            encoder_counts: [
                r.i32::<{ at::ENCODER_COUNTS }>(),
                r.i32::<{ at::ENCODER_COUNTS + 4 }>(),
            ],
            velocity_counts_per_s: [
                r.i32::<{ at::VELOCITY_COUNTS_PER_S }>(),
                r.i32::<{ at::VELOCITY_COUNTS_PER_S + 4 }>(),
            ],
            status: r.u16::<{ at::STATUS }>(),
            fault: r.u16::<{ at::FAULT }>(),
        })
    }
}
