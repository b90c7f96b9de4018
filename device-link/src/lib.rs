//! The link between the hardware bridge and the arm's servo-controller board (the role of the
//! paper's DSP board): fixed-size little-endian UDP datagrams with a magic, a version, a sequence
//! number, the tick, and a CRC. The device is the clock master: every 1 ms it sends a
//! [`StateDatagram`]; the bridge answers each with a [`CommandDatagram`]. The byte layout is in
//! `docs/device-protocol.md`.
//!
//! `no_std` and allocation-free, so firmware on the board side can use the same code. It must
//! never depend on `std`, an allocator, the bus, or any other crate of the stack (its only
//! dependencies are `crc` and `zerocopy`, `scripts/check-deps.sh`). A build proves
//! the first two: `scripts/test.sh` links this crate into a `no_std` static library with its own
//! panic handler and no allocator (`device-link/no-std-check`).
//!
//! - [`StateDatagram::encode`] / [`CommandDatagram::encode`] write every byte of a fixed-size
//!   array and cannot fail; `encode_to_array` returns a fresh array.
//! - [`StateDatagram::decode`] / [`CommandDatagram::decode`] check, in this order, the length, the
//!   magic, the version, the kind (a wrong kind is [`DecodeError::Magic`]) and the CRC; they never
//!   panic, whatever the bytes.
//! - The codec moves bytes and judges no values: a non-finite voltage decodes as it was sent (bit
//!   for bit); the device and the bridge decide what to do with it.
//! - The wire form of each datagram is a zerocopy struct of little-endian fields ([`StateFrame`],
//!   [`CommandFrame`]): its derives prove there is no padding, and the public field offsets
//!   ([`state_layout`], [`command_layout`]) are its `offset_of!`, its size the datagram's length
//!   (checked at compile time). `tests/docs_device_protocol_md.rs` holds
//!   `docs/device-protocol.md`'s tables to them.

#![no_std]

mod checksum;
mod command;
mod error;
mod state;
mod wire;

pub use checksum::{CRC32C_CHECK, crc32c};
pub use command::{CommandDatagram, CommandFrame, layout as command_layout};
pub use error::DecodeError;
pub use state::{StateDatagram, StateFrame, layout as state_layout};

/// Protocol version carried by every datagram.
pub const VERSION: u16 = 1;

/// Magic of a state datagram (device → bridge).
pub const STATE_MAGIC: [u8; 4] = *b"SCRS";
/// Magic of a command datagram (bridge → device).
pub const COMMAND_MAGIC: [u8; 4] = *b"SCRC";

/// `kind` field of a state datagram.
pub const STATE_KIND: u16 = 1;
/// `kind` field of a command datagram.
pub const COMMAND_KIND: u16 = 2;

/// The version field of `bytes` if they start with the state or the command magic, whatever their
/// length and CRC; `None` otherwise (fewer than 6 bytes, or another magic). Never panics.
///
/// For sorting out what a decoder rejected: a later version may change a datagram's length, and
/// [`StateDatagram::decode`] checks the length first. Bytes with our magic and
/// `peek_version(bytes) != Some(VERSION)` are another version's, not corrupted ones. Nothing else
/// in them is checked, so nothing else may be read from them.
#[must_use]
pub fn peek_version(bytes: &[u8]) -> Option<u16> {
    wire::peek_version(bytes)
}

/// Bytes in a state datagram.
pub const STATE_LEN: usize = 52;
/// Bytes in a command datagram.
pub const COMMAND_LEN: usize = 36;

/// Bits of [`StateDatagram::status`]: the drive's state as the device reports it (CiA 402 style).
pub mod status {
    /// Powered and ready to be enabled.
    pub const READY: u16 = 1 << 0;
    /// Enabled: the amplifiers follow the commanded voltage.
    pub const ENABLED: u16 = 1 << 1;
    /// A device fault is latched (see [`super::StateDatagram::fault`]); output is off.
    pub const FAULT: u16 = 1 << 2;
    /// The device saw no valid command within its own watchdog and switched the output off.
    pub const COMMAND_TIMEOUT: u16 = 1 << 3;
}

/// Bits of [`StateDatagram::fault`]: why the device faulted.
pub mod device_fault {
    /// Over-current in an amplifier.
    pub const OVER_CURRENT: u16 = 1 << 0;
    /// An encoder reports an error.
    pub const ENCODER: u16 = 1 << 1;
    /// The emergency stop input is open.
    pub const EMERGENCY_STOP: u16 = 1 << 2;
    /// Its command watchdog expired.
    pub const WATCHDOG: u16 = 1 << 3;
}

/// Bits of [`CommandDatagram::control`]: what the bridge asks of the drive.
pub mod control {
    /// Enable the amplifiers (Ready → Enabled); clear to disable.
    pub const ENABLE: u16 = 1 << 0;
    /// Stop now: output off, whatever else is set.
    pub const STOP: u16 = 1 << 1;
    /// Clear a latched device fault (Fault → Disabled).
    pub const FAULT_RESET: u16 = 1 << 2;
}
