//! The frame both datagrams share, as zerocopy wire types.
//!
//! Every datagram starts with magic (4 bytes), version (u16) and kind (u16), and ends with the
//! CRC-32C (u32) of all the bytes before it. Each datagram's wire form is a `#[repr(C)]` struct of
//! zerocopy's little-endian types ([`crate::StateFrame`], [`crate::CommandFrame`]): its derives
//! prove it has no padding and any bytes of its size are one, so the offsets are the struct's
//! (`offset_of!`), not numbers kept by hand. [`open`] checks a received frame in the protocol's
//! order; [`crc_before`] is the CRC a frame being sent carries.
//!
//! No code path here can panic. `core` only; it must never depend on an allocator.

use zerocopy::little_endian::U16;
use zerocopy::{FromBytes, Immutable, IntoBytes, KnownLayout, Unaligned};

use crate::{DecodeError, VERSION, crc32c};

/// A datagram's wire form: the common header first, its CRC last.
pub(crate) trait Frame: FromBytes + IntoBytes + KnownLayout + Immutable + Unaligned {
    /// The magic of this kind of datagram.
    const MAGIC: [u8; 4];
    /// The kind field of this kind of datagram.
    const KIND: u16;
    /// Magic, version and kind as carried.
    fn header(&self) -> ([u8; 4], u16, u16);
    /// The CRC as carried.
    fn crc(&self) -> u32;
}

/// Implements [`Frame`] for a wire struct with fields `magic`, `version`, `kind` first and `crc`
/// last, and checks at compile time that `crc` is last and the header is where [`Prefix`] reads
/// it.
macro_rules! frame {
    ($ty:ty, $magic:expr, $kind:expr) => {
        const _: () = {
            use core::mem::{offset_of, size_of};
            assert!(
                offset_of!($ty, crc) + 4 == size_of::<$ty>(),
                "the CRC is the last field"
            );
            assert!(offset_of!($ty, magic) == offset_of!($crate::wire::Prefix, magic));
            assert!(offset_of!($ty, version) == offset_of!($crate::wire::Prefix, version));
            assert!(offset_of!($ty, kind) == 8 - 2, "the header is 8 bytes");
        };

        impl $crate::wire::Frame for $ty {
            const MAGIC: [u8; 4] = $magic;
            const KIND: u16 = $kind;
            fn header(&self) -> ([u8; 4], u16, u16) {
                (self.magic, self.version.get(), self.kind.get())
            }
            fn crc(&self) -> u32 {
                self.crc.get()
            }
        }
    };
}
pub(crate) use frame;

/// CRC-32C of the bytes of `frame` before its CRC field, the last 4 bytes.
pub(crate) fn crc_before<F: Frame>(frame: &F) -> u32 {
    // A frame is at least its 4-byte CRC (checked where `Frame` is implemented); were the split
    // ever to fail, the empty prefix would give a CRC that matches nothing rather than a panic.
    let covered = frame
        .as_bytes()
        .split_last_chunk::<4>()
        .map_or(&[][..], |(covered, _)| covered);
    crc32c(covered)
}

/// Checks `bytes` as a frame `F`, in the protocol's order: length, magic, version, kind (a wrong
/// kind is [`DecodeError::Magic`]), CRC.
pub(crate) fn open<F: Frame>(bytes: &[u8]) -> Result<&F, DecodeError> {
    // `F` is `Unaligned`: the only way bytes are not an `F` is their length.
    let frame = F::ref_from_bytes(bytes).map_err(|_| DecodeError::Length {
        expected: size_of::<F>(),
        got: bytes.len(),
    })?;
    let (magic, version, kind) = frame.header();
    if magic != F::MAGIC {
        return Err(DecodeError::Magic);
    }
    if version != VERSION {
        return Err(DecodeError::Version { got: version });
    }
    if kind != F::KIND {
        return Err(DecodeError::Magic);
    }
    let computed = crc_before(frame);
    let carried = frame.crc();
    if computed != carried {
        return Err(DecodeError::Crc { computed, carried });
    }
    Ok(frame)
}

/// The first two fields of every datagram: what a later version keeps, whatever else it changes.
#[derive(FromBytes, KnownLayout, Immutable, Unaligned)]
#[repr(C)]
pub(crate) struct Prefix {
    /// Either datagram's magic.
    pub(crate) magic: [u8; 4],
    /// The protocol version.
    pub(crate) version: U16,
}

/// The version field of `bytes` if they start with either magic, whatever their length and CRC.
pub(crate) fn peek_version(bytes: &[u8]) -> Option<u16> {
    let (prefix, _) = Prefix::ref_from_prefix(bytes).ok()?;
    if prefix.magic != crate::STATE_MAGIC && prefix.magic != crate::COMMAND_MAGIC {
        return None;
    }
    Some(prefix.version.get())
}
