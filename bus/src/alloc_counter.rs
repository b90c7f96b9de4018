//! The global allocator of the `scara` binary: the system allocator, plus two things a real-time
//! loop needs.
//!
//! - **Counting.** Every allocation that reaches the system heap is counted per thread, so a loop
//!   can prove it makes none: it reads [`thread_allocations`] when it reaches steady state and
//!   reports the difference in its heartbeat.
//! - **A per-thread block pool.** iceoryx2 0.10 allocates one small reference-counted block per
//!   loaned sample (an `Rc` in its sample's shared state; upstream issue eclipse-iceoryx/iceoryx2#101)
//!   and frees it when the sample is sent, once per publish. A loop thread calls [`enable_pool`]
//!   during set-up: from then on its allocations of up to [`BLOCK_BYTES`] are served from a
//!   pre-allocated, memory-locked pool of [`POOL_BLOCKS`] blocks with one atomic operation, and
//!   never reach malloc (no lock, no system call, bounded time). They are counted apart
//!   ([`thread_pooled`]); a pool that runs dry falls back to the heap, and that is counted as a
//!   heap allocation.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Size (and alignment) of a pool block.
pub const BLOCK_BYTES: usize = 64;
/// Blocks per pool: one bit each in a 64-bit map.
pub const POOL_BLOCKS: usize = 64;
/// Pools in the process (one per loop thread that asks).
const MAX_POOLS: usize = 16;
const POOL_BYTES: usize = BLOCK_BYTES * POOL_BLOCKS;

/// Base address of each pool (0: slot free). A pool is aligned to its size, so the pool of any
/// pointer is found by masking its address.
static POOL_BASE: [AtomicUsize; MAX_POOLS] = [const { AtomicUsize::new(0) }; MAX_POOLS];
/// Which blocks of each pool are in use.
static POOL_USED: [AtomicU64; MAX_POOLS] = [const { AtomicU64::new(0) }; MAX_POOLS];

thread_local! {
    // `const` and free of destructors: reading them never allocates, even inside the allocator.
    static HEAP_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static POOLED: Cell<u64> = const { Cell::new(0) };
    static POOL_SLOT: Cell<usize> = const { Cell::new(usize::MAX) };
    static TRACING: Cell<bool> = const { Cell::new(false) };
    static IN_TRACE: Cell<bool> = const { Cell::new(false) };
}

/// Debugging aid: from now on, every heap allocation of the calling thread prints a backtrace
/// to standard error (the loops turn it on at steady state when `SCARA_TRACE_ALLOC` is set).
/// Printing allocates itself: never on in production.
pub fn trace_heap_allocations(on: bool) {
    let _ = TRACING.try_with(|t| t.set(on));
}

fn trace() {
    let tracing = TRACING.try_with(Cell::get).unwrap_or(false);
    let nested = IN_TRACE.try_with(Cell::get).unwrap_or(true);
    if tracing && !nested {
        let _ = IN_TRACE.try_with(|c| c.set(true));
        eprintln!(
            "heap allocation in a real-time loop:\n{}",
            std::backtrace::Backtrace::force_capture()
        );
        let _ = IN_TRACE.try_with(|c| c.set(false));
    }
}

/// The system allocator, counting, with per-thread pools. See the module doc.
pub struct CountingAllocator;

fn bump(counter: &'static std::thread::LocalKey<Cell<u64>>) {
    let _ = counter.try_with(|c| c.set(c.get() + 1));
}

fn fits(layout: &Layout) -> bool {
    layout.size() <= BLOCK_BYTES && layout.align() <= BLOCK_BYTES
}

/// A free block of the calling thread's pool, if it has one.
fn pool_take() -> Option<*mut u8> {
    let slot = POOL_SLOT.try_with(Cell::get).ok()?;
    if slot >= MAX_POOLS {
        return None;
    }
    let base = POOL_BASE[slot].load(Ordering::Acquire);
    let used = &POOL_USED[slot];
    let mut current = used.load(Ordering::Relaxed);
    loop {
        let free = (!current).trailing_zeros() as usize;
        if free >= POOL_BLOCKS {
            return None;
        }
        match used.compare_exchange_weak(
            current,
            current | (1 << free),
            Ordering::AcqRel,
            Ordering::Relaxed,
        ) {
            Ok(_) => return Some((base + free * BLOCK_BYTES) as *mut u8),
            Err(seen) => current = seen,
        }
    }
}

/// Returns `ptr` to its pool if it came from one (any thread may free it).
fn pool_give_back(ptr: *mut u8) -> bool {
    let addr = ptr as usize;
    let base = addr & !(POOL_BYTES - 1);
    for slot in 0..MAX_POOLS {
        if POOL_BASE[slot].load(Ordering::Acquire) == base && base != 0 {
            let block = (addr - base) / BLOCK_BYTES;
            POOL_USED[slot].fetch_and(!(1 << block), Ordering::AcqRel);
            return true;
        }
    }
    false
}

#[allow(unsafe_code)]
// SAFETY: heap requests are forwarded unchanged to the system allocator; pool blocks are
// disjoint 64-byte pieces of a live allocation that is never freed, handed out at most once at a
// time (the bitmap's compare-and-swap), and each is at least as large and as aligned as asked.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if fits(&layout)
            && let Some(p) = pool_take()
        {
            bump(&POOLED);
            return p;
        }
        bump(&HEAP_ALLOCATIONS);
        trace();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if fits(&layout)
            && let Some(p) = pool_take()
        {
            bump(&POOLED);
            // SAFETY: `p` is a block of BLOCK_BYTES ≥ layout.size() bytes we own.
            unsafe { std::ptr::write_bytes(p, 0, layout.size()) };
            return p;
        }
        bump(&HEAP_ALLOCATIONS);
        trace();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let addr = ptr as usize;
        let in_pool = POOL_BASE.iter().any(|b| {
            b.load(Ordering::Acquire) == addr & !(POOL_BYTES - 1) && addr & !(POOL_BYTES - 1) != 0
        });
        if in_pool {
            if new_size <= BLOCK_BYTES {
                return ptr;
            }
            // SAFETY: a valid layout: the old alignment with the new size (the caller's promise).
            let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
            // SAFETY: forwarded to ourselves with a valid layout.
            let fresh = unsafe { self.alloc(new_layout) };
            if !fresh.is_null() {
                // SAFETY: both blocks are live and at least layout.size() long; they do not overlap.
                unsafe { std::ptr::copy_nonoverlapping(ptr, fresh, layout.size()) };
                pool_give_back(ptr);
            }
            return fresh;
        }
        bump(&HEAP_ALLOCATIONS);
        trace();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if fits(&layout) && pool_give_back(ptr) {
            return;
        }
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Gives the calling thread its own block pool (see the module doc). Call it during set-up,
/// before memory is locked. Returns `false` if every pool slot is taken or the counting
/// allocator is not installed.
pub fn enable_pool() -> bool {
    if POOL_SLOT.try_with(Cell::get).unwrap_or(0) < MAX_POOLS {
        return true;
    }
    let Ok(layout) = Layout::from_size_align(POOL_BYTES, POOL_BYTES) else {
        return false;
    };
    // SAFETY: a non-zero-size layout; the block is kept for the life of the process.
    #[allow(unsafe_code)]
    let base = unsafe { System.alloc(layout) } as usize;
    if base == 0 {
        return false;
    }
    for slot in 0..MAX_POOLS {
        if POOL_BASE[slot]
            .compare_exchange(0, base, Ordering::AcqRel, Ordering::Relaxed)
            .is_ok()
        {
            POOL_USED[slot].store(0, Ordering::Release);
            let _ = POOL_SLOT.try_with(|s| s.set(slot));
            return is_counting();
        }
    }
    false
}

/// Allocations the calling thread made on the system heap (0 forever if the counting allocator
/// is not installed: check [`is_counting`]).
pub fn thread_allocations() -> u64 {
    HEAP_ALLOCATIONS.try_with(Cell::get).unwrap_or(0)
}

/// Allocations the calling thread had served by its block pool.
pub fn thread_pooled() -> u64 {
    POOLED.try_with(Cell::get).unwrap_or(0)
}

/// Whether the counting allocator is the global allocator of this program (an allocation moves
/// one of the counts).
pub fn is_counting() -> bool {
    let before = thread_allocations() + thread_pooled();
    let probe = std::hint::black_box(Box::new(0u8));
    drop(probe);
    thread_allocations() + thread_pooled() > before
}
