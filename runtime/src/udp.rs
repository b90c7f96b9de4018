//! The UDP socket of the bridge and of the device emulator: non-blocking, with a bounded wait for
//! the next datagram (the device's datagram is the bridge's clock, as the timer is the plant's).

use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;

/// A non-blocking UDP socket bound to `bind`, sending to `peer`.
pub fn open(bind: SocketAddr, peer: SocketAddr) -> std::io::Result<UdpSocket> {
    let socket = UdpSocket::bind(bind)?;
    socket.connect(peer)?;
    socket.set_nonblocking(true)?;
    Ok(socket)
}

/// Sleeps until `socket` has a datagram or the CLOCK_MONOTONIC time `until_ns`, with
/// microsecond resolution (poll(2) counts in milliseconds: the last part is a ppoll).
pub fn wait_readable_until(socket: &UdpSocket, until_ns: u64) -> bool {
    let now = bus::clock::monotonic_ns();
    if now >= until_ns {
        return false;
    }
    let left = until_ns - now;
    let ts = libc::timespec {
        tv_sec: (left / 1_000_000_000) as libc::time_t,
        tv_nsec: (left % 1_000_000_000) as libc::c_long,
    };
    let mut fds = libc::pollfd {
        fd: socket.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    // SAFETY: one valid pollfd and a valid timespec for the duration of the call; no sigmask.
    #[allow(unsafe_code)]
    let n = unsafe { libc::ppoll(&mut fds, 1, &ts, std::ptr::null()) };
    n > 0 && fds.revents & libc::POLLIN != 0
}
