//! The UDP socket of the bridge and of the device emulator: non-blocking, with a bounded wait for
//! the next datagram (the device's datagram is the bridge's clock, as the timer is the plant's).

use std::net::{SocketAddr, UdpSocket};

use rustix::event::{PollFd, PollFlags};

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
    let ts = rustix::time::Timespec {
        tv_sec: (left / 1_000_000_000) as i64,
        tv_nsec: (left % 1_000_000_000) as i64,
    };
    let mut fds = [PollFd::new(socket, PollFlags::IN)];
    // rustix's poll with a timespec is ppoll(2) (no signal mask): microsecond resolution.
    let ready = rustix::event::poll(&mut fds, Some(&ts)).is_ok_and(|n| n > 0);
    ready && fds[0].revents().contains(PollFlags::IN)
}
