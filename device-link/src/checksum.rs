//! The datagram checksum: CRC-32C (Castagnoli; polynomial 0x1EDC6F41, reflected, init and xorout
//! 0xFFFFFFFF), the `crc` crate's `CRC_32_ISCSI`. A 1 KiB table built at compile time, in a
//! `static`; no allocation, `core` only.

use crc::{CRC_32_ISCSI, Crc};

/// CRC-32C of the ASCII bytes `123456789`: the algorithm's standard check value.
pub const CRC32C_CHECK: u32 = 0xE306_9283;

static CASTAGNOLI: Crc<u32> = Crc::<u32>::new(&CRC_32_ISCSI);

// The catalogue entry is the algorithm this protocol names, not a look-alike.
const _: () = {
    assert!(CRC_32_ISCSI.poly == 0x1EDC_6F41);
    assert!(CRC_32_ISCSI.init == 0xFFFF_FFFF);
    assert!(CRC_32_ISCSI.refin && CRC_32_ISCSI.refout);
    assert!(CRC_32_ISCSI.xorout == 0xFFFF_FFFF);
    assert!(CRC_32_ISCSI.check == CRC32C_CHECK);
};

/// CRC-32C of `bytes`, as carried by every datagram over the bytes before its CRC field.
#[must_use]
pub fn crc32c(bytes: &[u8]) -> u32 {
    CASTAGNOLI.checksum(bytes)
}
