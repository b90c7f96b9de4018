//! The heap of a long-running reader (the launcher, the monitor): what it keeps resident.

/// Has glibc serve every allocation of 128 KiB or more from a mapping of its own, returned to the
/// OS when freed. Its default raises that threshold to the largest block freed so far, which moves
/// the once-a-minute temporaries of the whole-run metrics (a chunk's columns and filter outputs,
/// ~0.5 MB each) onto the heap, where fragmentation keeps them resident; a reader that runs for
/// hours (the launcher, the monitor) calls this before it starts.
pub fn return_large_blocks_to_the_os() {
    // SAFETY: mallopt(3) only sets a parameter of the allocator; called before the reader's
    // threads allocate concurrently, and glibc serialises it with its own locks anyway.
    // Unsafe because mallopt is glibc's allocator, not a system call: neither rustix nor nix
    // wraps it.
    #[allow(unsafe_code)]
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 128 * 1024);
    }
}
