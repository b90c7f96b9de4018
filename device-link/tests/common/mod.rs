//! Helpers the test files share: a bit-by-bit CRC-32C written from the algorithm's definition
//! (independent of the `crc` crate), re-sealing a tampered frame, and the test's xorshift.

#![allow(dead_code)] // each test file uses a part

/// CRC-32C straight from its definition: reflected polynomial 0x1EDC6F41 (0x82F63B78 reversed),
/// init 0xFFFFFFFF, xorout 0xFFFFFFFF, one bit at a time.
pub fn reference_crc32c(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFF_u32;
    for &byte in bytes {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0x82F6_3B78
            } else {
                crc >> 1
            };
        }
    }
    crc ^ 0xFFFF_FFFF
}

/// Rewrites the last four bytes of `frame` as the CRC-32C of the others, so a tampered frame
/// passes the CRC check and reaches (or fails) the other checks on its own merits.
pub fn reseal(frame: &mut [u8]) {
    let at = frame.len() - 4;
    let crc = reference_crc32c(&frame[..at]);
    frame[at..].copy_from_slice(&crc.to_le_bytes());
}

/// Marsaglia's xorshift64 (13, 7, 17): a fixed-seed source of bytes, so runs repeat exactly.
pub struct XorShift64(pub u64);

impl XorShift64 {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    /// Uniform-enough in `0..n` for a fuzz test (n small against 2^64).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }

    pub fn fill(&mut self, out: &mut [u8]) {
        for chunk in out.chunks_mut(8) {
            let word = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&word[..chunk.len()]);
        }
    }
}
