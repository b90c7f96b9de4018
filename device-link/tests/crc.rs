//! The checksum is CRC-32C as the protocol names it: the standard check value, the iSCSI test
//! vectors of RFC 3720 B.4, and agreement with a bit-by-bit implementation on arbitrary bytes.

mod common;

use common::reference_crc32c;
use device_link::{CRC32C_CHECK, crc32c};
use proptest::prelude::*;

#[test]
fn check_value_of_123456789() {
    assert_eq!(CRC32C_CHECK, 0xE306_9283);
    assert_eq!(crc32c(b"123456789"), 0xE306_9283);
    // The crate this codec builds on, used directly, agrees.
    let castagnoli = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);
    assert_eq!(castagnoli.checksum(b"123456789"), 0xE306_9283);
    // And so does the definition.
    assert_eq!(reference_crc32c(b"123456789"), 0xE306_9283);
}

#[test]
fn rfc_3720_test_vectors() {
    let ascending: Vec<u8> = (0..32).collect();
    let descending: Vec<u8> = (0..32).rev().collect();
    assert_eq!(crc32c(&[0x00; 32]), 0x8A91_36AA);
    assert_eq!(crc32c(&[0xFF; 32]), 0x62A8_AB43);
    assert_eq!(crc32c(&ascending), 0x46DD_794E);
    assert_eq!(crc32c(&descending), 0x113F_DB5C);
}

#[test]
fn empty_input() {
    assert_eq!(crc32c(&[]), 0);
}

proptest! {
    #[test]
    fn agrees_with_the_definition(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        prop_assert_eq!(crc32c(&bytes), reference_crc32c(&bytes));
    }
}
