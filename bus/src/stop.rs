//! Stop requests: SIGINT and SIGTERM set a flag that every loop checks each tick, so a process
//! finishes its tick, goes safe and releases its shared memory instead of dying mid-write. The
//! handler is the project's own (iceoryx2's is disabled), installed once per process.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A flag raised by SIGINT or SIGTERM (or by the program itself).
#[derive(Debug, Clone)]
pub struct StopFlag(Arc<AtomicBool>);

impl StopFlag {
    /// Installs the handlers for SIGINT and SIGTERM and returns the flag they raise.
    pub fn install() -> std::io::Result<Self> {
        let flag = Arc::new(AtomicBool::new(false));
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(signal, Arc::clone(&flag))?;
        }
        Ok(Self(flag))
    }

    /// A flag no signal raises (for tests and in-process use).
    pub fn new() -> Self {
        Self(Arc::new(AtomicBool::new(false)))
    }

    /// Whether a stop was requested.
    pub fn is_raised(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Requests a stop.
    pub fn raise(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

impl Default for StopFlag {
    fn default() -> Self {
        Self::new()
    }
}

/// Restores the default action of SIGPIPE (terminate quietly), as command-line tools expect:
/// `scara check f.toml | head` ends without a panic when `head` stops reading.
pub fn default_sigpipe() {
    // SAFETY: resetting a signal's disposition to its default has no preconditions.
    // Unsafe because no crate of the project has a safe call that sets a disposition back to
    // SIG_DFL: rustix has none outside its unsafe `runtime` module, nix's `signal` is an unsafe
    // fn, signal-hook only installs handlers (std's `#[unix_sigpipe]` is unstable).
    #[allow(unsafe_code)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Asks the kernel to send this process SIGTERM when its parent (the launcher) dies, so a set
/// whose launcher was killed goes safe and stops instead of running on unsupervised.
pub fn terminate_with_parent() {
    // Fails only on a signal number the kernel does not know; SIGTERM is one it knows.
    let _ = rustix::process::set_parent_process_death_signal(Some(rustix::process::Signal::TERM));
}
