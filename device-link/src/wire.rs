//! The frame both datagrams share, and little-endian fields at fixed offsets.
//!
//! Every datagram starts with magic (4 bytes), version (u16) and kind (u16), and ends with the
//! CRC-32C (u32) of all the bytes before it. [`open`] checks a received frame in the protocol's
//! order; [`Writer`] fills one and [`Writer::seal`] appends the CRC.
//!
//! Offsets are const generic parameters, so a field that would not fit in its datagram is a
//! compile error, and the copies use iterators, not indexing: no code path here can panic. `core`
//! only; it must never depend on an allocator.

use crate::{DecodeError, VERSION, crc32c};

/// Offset of the magic, in both datagrams.
pub(crate) const MAGIC_AT: usize = 0;
/// Offset of the version, in both datagrams.
pub(crate) const VERSION_AT: usize = 4;
/// Offset of the kind, in both datagrams.
pub(crate) const KIND_AT: usize = 6;
/// First byte after the common header (the sequence number, in both datagrams).
pub(crate) const HEADER_END: usize = 8;

/// Bytes `AT..AT + N` of `frame`.
fn get<const AT: usize, const N: usize, const LEN: usize>(frame: &[u8; LEN]) -> [u8; N] {
    const { assert!(AT + N <= LEN, "field outside the datagram") };
    let mut field = [0; N];
    for (dst, src) in field.iter_mut().zip(frame.iter().skip(AT)) {
        *dst = *src;
    }
    field
}

/// Writes `field` to bytes `AT..AT + N` of `frame`.
fn put<const AT: usize, const N: usize, const LEN: usize>(frame: &mut [u8; LEN], field: [u8; N]) {
    const { assert!(AT + N <= LEN, "field outside the datagram") };
    for (dst, src) in frame.iter_mut().skip(AT).zip(field) {
        *dst = src;
    }
}

/// CRC-32C of bytes `0..CRC_AT` of `frame`, where `CRC_AT` is the offset of its CRC field.
fn crc_before<const CRC_AT: usize, const LEN: usize>(frame: &[u8; LEN]) -> u32 {
    const { assert!(CRC_AT + 4 == LEN, "the CRC is the last field") };
    // `CRC_AT < LEN` by the assertion, so the split always succeeds; were it ever to fail, the
    // empty prefix would give a CRC that matches nothing rather than a panic.
    let covered = frame
        .split_at_checked(CRC_AT)
        .map_or(&[][..], |(covered, _)| covered);
    crc32c(covered)
}

/// A received frame whose length, magic, version, kind and CRC are checked.
pub(crate) struct Reader<'a, const LEN: usize>(&'a [u8; LEN]);

impl<const LEN: usize> Reader<'_, LEN> {
    /// The u16 at `AT`.
    pub(crate) fn u16<const AT: usize>(&self) -> u16 {
        u16::from_le_bytes(get::<AT, 2, LEN>(self.0))
    }

    /// The u32 at `AT`.
    pub(crate) fn u32<const AT: usize>(&self) -> u32 {
        u32::from_le_bytes(get::<AT, 4, LEN>(self.0))
    }

    /// The u64 at `AT`.
    pub(crate) fn u64<const AT: usize>(&self) -> u64 {
        u64::from_le_bytes(get::<AT, 8, LEN>(self.0))
    }

    /// The i32 at `AT`.
    pub(crate) fn i32<const AT: usize>(&self) -> i32 {
        i32::from_le_bytes(get::<AT, 4, LEN>(self.0))
    }

    /// The IEEE-754 binary32 at `AT`, bit for bit (NaN payloads included).
    pub(crate) fn f32<const AT: usize>(&self) -> f32 {
        f32::from_le_bytes(get::<AT, 4, LEN>(self.0))
    }
}

/// Checks `bytes` as a frame of `LEN` bytes with the CRC at `CRC_AT`, in the protocol's order:
/// length, magic, version, kind (a wrong kind is [`DecodeError::Magic`]), CRC.
pub(crate) fn open<const LEN: usize, const CRC_AT: usize>(
    bytes: &[u8],
    magic: [u8; 4],
    kind: u16,
) -> Result<Reader<'_, LEN>, DecodeError> {
    let frame: &[u8; LEN] = bytes.try_into().map_err(|_| DecodeError::Length {
        expected: LEN,
        got: bytes.len(),
    })?;
    let frame = Reader(frame);
    if get::<MAGIC_AT, 4, LEN>(frame.0) != magic {
        return Err(DecodeError::Magic);
    }
    let version = frame.u16::<VERSION_AT>();
    if version != VERSION {
        return Err(DecodeError::Version { got: version });
    }
    if frame.u16::<KIND_AT>() != kind {
        return Err(DecodeError::Magic);
    }
    let computed = crc_before::<CRC_AT, LEN>(frame.0);
    let carried = frame.u32::<CRC_AT>();
    if computed != carried {
        return Err(DecodeError::Crc { computed, carried });
    }
    Ok(frame)
}

/// A frame being written: header first ([`Writer::start`]), then the fields, then the CRC
/// ([`Writer::seal`]).
pub(crate) struct Writer<'a, const LEN: usize>(&'a mut [u8; LEN]);

impl<'a, const LEN: usize> Writer<'a, LEN> {
    /// Writes the header (magic, [`VERSION`], kind) into `frame`.
    pub(crate) fn start(frame: &'a mut [u8; LEN], magic: [u8; 4], kind: u16) -> Self {
        let mut writer = Self(frame);
        put::<MAGIC_AT, 4, LEN>(writer.0, magic);
        writer.u16::<VERSION_AT>(VERSION);
        writer.u16::<KIND_AT>(kind);
        writer
    }

    /// Writes `value` at `AT`.
    pub(crate) fn u16<const AT: usize>(&mut self, value: u16) {
        put::<AT, 2, LEN>(self.0, value.to_le_bytes());
    }

    /// Writes `value` at `AT`.
    pub(crate) fn u32<const AT: usize>(&mut self, value: u32) {
        put::<AT, 4, LEN>(self.0, value.to_le_bytes());
    }

    /// Writes `value` at `AT`.
    pub(crate) fn u64<const AT: usize>(&mut self, value: u64) {
        put::<AT, 8, LEN>(self.0, value.to_le_bytes());
    }

    /// Writes `value` at `AT`.
    pub(crate) fn i32<const AT: usize>(&mut self, value: i32) {
        put::<AT, 4, LEN>(self.0, value.to_le_bytes());
    }

    /// Writes `value` at `AT`, bit for bit (NaN payloads included).
    pub(crate) fn f32<const AT: usize>(&mut self, value: f32) {
        put::<AT, 4, LEN>(self.0, value.to_le_bytes());
    }

    /// Writes the CRC-32C of all bytes before `CRC_AT` at `CRC_AT`, the last field.
    pub(crate) fn seal<const CRC_AT: usize>(self) {
        let crc = crc_before::<CRC_AT, LEN>(self.0);
        put::<CRC_AT, 4, LEN>(self.0, crc.to_le_bytes());
    }
}

/// The version field of `bytes` if they start with either magic, whatever their length and CRC.
pub(crate) fn peek_version(bytes: &[u8]) -> Option<u16> {
    let (magic, rest) = bytes.split_first_chunk::<4>()?;
    if *magic != crate::STATE_MAGIC && *magic != crate::COMMAND_MAGIC {
        return None;
    }
    let (version, _) = rest.split_first_chunk::<2>()?;
    Some(u16::from_le_bytes(*version))
}
