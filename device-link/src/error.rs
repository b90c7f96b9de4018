//! Why bytes are not a datagram: the one error type of the decoders. Plain data, `core` only.

use crate::VERSION;

/// Why bytes are not a datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecodeError {
    /// Not the datagram's length.
    Length {
        /// Bytes expected.
        expected: usize,
        /// Bytes received.
        got: usize,
    },
    /// Not this protocol (or not this kind of datagram).
    Magic,
    /// Another protocol version.
    Version {
        /// The version received.
        got: u16,
    },
    /// The CRC does not match: corrupted on the way.
    Crc {
        /// CRC computed over the bytes.
        computed: u32,
        /// CRC carried by the datagram.
        carried: u32,
    },
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Length { expected, got } => write!(f, "length {got}, expected {expected}"),
            Self::Magic => write!(f, "not a datagram of this protocol (bad magic)"),
            Self::Version { got } => write!(f, "protocol version {got}, expected {VERSION}"),
            Self::Crc { computed, carried } => {
                write!(
                    f,
                    "CRC {carried:#010x} does not match the bytes ({computed:#010x})"
                )
            }
        }
    }
}

impl core::error::Error for DecodeError {}
