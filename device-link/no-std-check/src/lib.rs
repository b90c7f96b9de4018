//! Builds `device-link` the way board firmware would: into a `#![no_std]` static library with
//! its own panic handler and no allocator. The build is the check (`scripts/test.sh` runs
//! `cargo build -p device-link-no-std-check`): if `device-link` or anything it depends on links
//! `std` (an `extern crate std`, a dependency's `std` feature), the link finds a second
//! `panic_impl` lang item and fails; if it links `alloc`, it finds no global allocator and fails.
//! Nothing here is for use.

#![no_std]

use device_link::{COMMAND_LEN, CommandDatagram, StateDatagram};

/// Decodes a state datagram and answers it with a zero-volt command, as the bridge does (the
/// code paths firmware shares with it: decode, CRC, encode). `false`: the datagram was rejected.
pub fn answer_at_zero_volts(state: &[u8], out: &mut [u8; COMMAND_LEN]) -> bool {
    let Ok(state) = StateDatagram::decode(state) else {
        return false;
    };
    let command = CommandDatagram {
        seq: state.seq,
        tick: state.tick,
        volts: [0.0; 2],
        control: 0,
    };
    command.encode(out);
    CommandDatagram::decode(out).is_ok()
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
