//! The global allocator of the `scara` binary: the system allocator, plus two things a real-time
//! loop needs.
//!
//! - **Counting.** Every allocation that reaches the system heap is counted per thread, so a loop
//!   can prove it makes none: it reads [`thread_allocations`] when it reaches steady state and
//!   reports the difference in its heartbeat.
//! - **A per-thread real-time pool.** A loop thread calls [`enable_pool`] during set-up, before its
//!   memory is locked: it gets its own arena of fixed-size blocks in [`CLASSES`] size classes
//!   ([`CLASS_BYTES`]: 64 B to 4 KiB, [`BLOCKS_PER_CLASS`] blocks each), allocated once and locked
//!   with the rest of the process. From then on each of its allocations of up to 4 KiB is served
//!   from the smallest class that fits, with one compare-and-swap on that class's bitmap: no
//!   lock, no system call, bounded time. Any thread may free a pool block (one atomic `and`): it
//!   goes back to the pool it came from. Pooled allocations are counted apart
//!   ([`thread_pooled`]). A class that has run dry does not borrow from a larger one: the request
//!   falls back to the heap and is counted as a heap allocation, as is anything larger than 4 KiB.
//!
//! Two things allocate inside a loop, both inside iceoryx2 0.10 and neither avoidable from
//! outside it:
//!
//! - every loaned sample: one small reference-counted block (an `Rc` in the sample's shared
//!   state; upstream issue eclipse-iceoryx/iceoryx2#101), freed when the sample is sent. One
//!   64 B block in use at a time per publisher.
//! - every change of a port's peers. A publisher, notifier or subscriber updates its connections
//!   inside the next send, notify or receive after a subscriber, listener or publisher joins or
//!   leaves the service: opening a connection builds its name, clones configuration strings and
//!   formats an error context: tens of blocks of up to 1 KiB per attach, nearly all freed before
//!   the call returns. `bus/tests/attach_alloc.rs` shows the pool's high-water marks stay far
//!   below [`BLOCKS_PER_CLASS`] (at most 5 of 64 in any class) with every subscriber slot of a
//!   stream taken and released again and again. With `ipc::Service` the ports are single-threaded, so this cannot be moved to
//!   another thread without the mutex of `ipc_threadsafe::Service`, which the loop could then
//!   block on.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Size (and alignment) of the smallest pool block.
pub const BLOCK_BYTES: usize = CLASS_BYTES[0];
/// Blocks per size class: one bit each in a 64-bit map.
pub const BLOCKS_PER_CLASS: usize = 64;
/// Blocks of the smallest class (kept under its historical name).
pub const POOL_BLOCKS: usize = BLOCKS_PER_CLASS;
/// Size classes in a pool.
pub const CLASSES: usize = 7;
/// Block size of each class, smallest first (each a power of two, each block aligned to it).
pub const CLASS_BYTES: [usize; CLASSES] = [64, 128, 256, 512, 1024, 2048, 4096];
/// Largest request a pool serves.
pub const MAX_POOLED_BYTES: usize = CLASS_BYTES[CLASSES - 1];
/// Pools in the process (one per loop thread that asks).
const MAX_POOLS: usize = 16;
/// Bytes of a pool's arena: every class's blocks back to back.
pub const POOL_BYTES: usize = BLOCKS_PER_CLASS * sum_of_class_bytes();

const fn sum_of_class_bytes() -> usize {
    let mut sum = 0;
    let mut c = 0;
    while c < CLASSES {
        sum += CLASS_BYTES[c];
        c += 1;
    }
    sum
}

/// Offset of class `c`'s blocks in the arena. The largest class comes first, so every class
/// starts at a multiple of `BLOCKS_PER_CLASS × 64 B` = 4 KiB: with the arena page-aligned, each
/// block is aligned to its own size.
const fn class_offset(class: usize) -> usize {
    let mut offset = 0;
    let mut c = CLASSES;
    while c > class + 1 {
        c -= 1;
        offset += BLOCKS_PER_CLASS * CLASS_BYTES[c];
    }
    offset
}

const CLASS_OFFSET: [usize; CLASSES] = {
    let mut table = [0; CLASSES];
    let mut c = 0;
    while c < CLASSES {
        table[c] = class_offset(c);
        c += 1;
    }
    table
};
/// Alignment of the arena (a page: larger than every class).
const ARENA_ALIGN: usize = 4096;

/// Base address of each pool's arena (0: slot free).
static POOL_BASE: [AtomicUsize; MAX_POOLS] = [const { AtomicUsize::new(0) }; MAX_POOLS];
/// Which blocks of each class of each pool are in use.
static POOL_USED: [[AtomicU64; CLASSES]; MAX_POOLS] =
    [const { [const { AtomicU64::new(0) }; CLASSES] }; MAX_POOLS];
/// Most blocks of each class of each pool ever in use at once.
static POOL_HIGH_WATER: [[AtomicUsize; CLASSES]; MAX_POOLS] =
    [const { [const { AtomicUsize::new(0) }; CLASSES] }; MAX_POOLS];

thread_local! {
    // `const` and free of destructors: reading them never allocates, even inside the allocator.
    static HEAP_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static POOLED: Cell<u64> = const { Cell::new(0) };
    static POOL_SLOT: Cell<usize> = const { Cell::new(usize::MAX) };
    static TRACING: Cell<bool> = const { Cell::new(false) };
    static IN_TRACE: Cell<bool> = const { Cell::new(false) };
}

/// Debugging aid: from now on, every heap allocation of the calling thread prints its size and a
/// backtrace to standard error (the loops turn it on at steady state when `SCARA_TRACE_ALLOC` is
/// set). Printing allocates itself (not counted): never on in production.
pub fn trace_heap_allocations(on: bool) {
    let _ = TRACING.try_with(|t| t.set(on));
}

/// Whether the calling thread is printing a trace (its allocations are the trace's own).
fn in_trace() -> bool {
    IN_TRACE.try_with(Cell::get).unwrap_or(true)
}

/// Counts a heap allocation of `bytes` and traces it if asked.
fn heap_allocation(bytes: usize) {
    if in_trace() {
        return;
    }
    bump(&HEAP_ALLOCATIONS);
    if TRACING.try_with(Cell::get).unwrap_or(false) {
        let _ = IN_TRACE.try_with(|c| c.set(true));
        eprintln!(
            "heap allocation of {bytes} B in a real-time loop:\n{}",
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

/// The smallest class whose blocks hold `layout` (size and alignment), if any.
fn class_of(layout: &Layout) -> Option<usize> {
    let need = layout.size().max(layout.align()).max(BLOCK_BYTES);
    if need > MAX_POOLED_BYTES {
        return None;
    }
    Some((need.next_power_of_two().trailing_zeros() - BLOCK_BYTES.trailing_zeros()) as usize)
}

/// A free block of class `class` of the calling thread's pool, if it has one.
fn pool_take(class: usize) -> Option<*mut u8> {
    let slot = POOL_SLOT.try_with(Cell::get).ok()?;
    if slot >= MAX_POOLS {
        return None;
    }
    let base = POOL_BASE[slot].load(Ordering::Acquire);
    let used = &POOL_USED[slot][class];
    let mut current = used.load(Ordering::Relaxed);
    loop {
        let free = (!current).trailing_zeros() as usize;
        if free >= BLOCKS_PER_CLASS {
            return None;
        }
        match used.compare_exchange_weak(
            current,
            current | (1 << free),
            Ordering::AcqRel,
            Ordering::Relaxed,
        ) {
            Ok(_) => {
                let in_use = (current.count_ones() + 1) as usize;
                POOL_HIGH_WATER[slot][class].fetch_max(in_use, Ordering::Relaxed);
                return Some((base + CLASS_OFFSET[class] + free * CLASS_BYTES[class]) as *mut u8);
            }
            Err(seen) => current = seen,
        }
    }
}

/// Where `ptr` lies in a pool: (slot, class, block), if it is a pool block.
fn pool_block_of(ptr: *mut u8) -> Option<(usize, usize, usize)> {
    let addr = ptr as usize;
    for (slot, pool_base) in POOL_BASE.iter().enumerate() {
        let base = pool_base.load(Ordering::Acquire);
        let offset = addr.wrapping_sub(base);
        if base != 0 && offset < POOL_BYTES {
            // The largest class lies first, so the classes' starts fall as their index rises: the
            // block's class is the first one that starts at or below its offset.
            let class = (0..CLASSES).find(|&c| CLASS_OFFSET[c] <= offset)?;
            let block = (offset - CLASS_OFFSET[class]) / CLASS_BYTES[class];
            return Some((slot, class, block));
        }
    }
    None
}

/// Returns `ptr` to its pool if it came from one (any thread may free it).
fn pool_give_back(ptr: *mut u8) -> bool {
    match pool_block_of(ptr) {
        Some((slot, class, block)) => {
            POOL_USED[slot][class].fetch_and(!(1 << block), Ordering::AcqRel);
            true
        }
        None => false,
    }
}

/// A pooled block for `layout` if the calling thread has a pool with one free.
fn pooled(layout: &Layout) -> Option<*mut u8> {
    let p = pool_take(class_of(layout)?)?;
    bump(&POOLED);
    Some(p)
}

#[allow(unsafe_code)]
// SAFETY: heap requests are forwarded unchanged to the system allocator; pool blocks are
// disjoint pieces of a live allocation that is never freed, handed out at most once at a time
// (the bitmap's compare-and-swap), and each is at least as large and as aligned as asked (its
// class's size is a power of two ≥ the size and the alignment, and it is aligned to that size).
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if let Some(p) = pooled(&layout) {
            return p;
        }
        heap_allocation(layout.size());
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if let Some(p) = pooled(&layout) {
            // SAFETY: `p` is a block of at least layout.size() bytes we own.
            unsafe { std::ptr::write_bytes(p, 0, layout.size()) };
            return p;
        }
        heap_allocation(layout.size());
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if let Some((_, class, _)) = pool_block_of(ptr) {
            if new_size <= CLASS_BYTES[class] {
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
        heap_allocation(new_size);
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // A pool block's layout is never larger than its class: a realloc past it moves out.
        if layout.size() <= MAX_POOLED_BYTES && pool_give_back(ptr) {
            return;
        }
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Gives the calling thread its own pool (see the module doc). Call it during set-up, before
/// memory is locked. Returns `false` if every pool slot is taken or the counting allocator is not
/// installed.
pub fn enable_pool() -> bool {
    if POOL_SLOT.try_with(Cell::get).unwrap_or(0) < MAX_POOLS {
        return true;
    }
    let Ok(layout) = Layout::from_size_align(POOL_BYTES, ARENA_ALIGN) else {
        return false;
    };
    // SAFETY: a non-zero-size layout; the arena is kept for the life of the process. Zeroed, so
    // its pages are touched now (and locked with the rest by mlockall), not on first use.
    #[allow(unsafe_code)]
    let base = unsafe { System.alloc_zeroed(layout) } as usize;
    if base == 0 {
        return false;
    }
    touch_pages(base);
    for slot in 0..MAX_POOLS {
        if POOL_BASE[slot]
            .compare_exchange(0, base, Ordering::AcqRel, Ordering::Relaxed)
            .is_ok()
        {
            for class in 0..CLASSES {
                POOL_USED[slot][class].store(0, Ordering::Release);
                POOL_HIGH_WATER[slot][class].store(0, Ordering::Relaxed);
            }
            let _ = POOL_SLOT.try_with(|s| s.set(slot));
            return is_counting();
        }
    }
    false
}

/// Writes one byte per page of the arena at `base`, so every page is resident before the loop
/// runs (calloc may hand out fresh, untouched zero pages).
fn touch_pages(base: usize) {
    for page in (0..POOL_BYTES).step_by(ARENA_ALIGN) {
        // SAFETY: inside the arena just allocated, which nobody else knows yet.
        #[allow(unsafe_code)]
        unsafe {
            std::ptr::write_volatile((base + page) as *mut u8, 0);
        }
    }
}

/// Allocations the calling thread made on the system heap (0 forever if the counting allocator
/// is not installed: check [`is_counting`]).
pub fn thread_allocations() -> u64 {
    HEAP_ALLOCATIONS.try_with(Cell::get).unwrap_or(0)
}

/// Allocations the calling thread had served by its pool.
pub fn thread_pooled() -> u64 {
    POOLED.try_with(Cell::get).unwrap_or(0)
}

/// The most blocks of each class ([`CLASS_BYTES`]) of the calling thread's pool ever in use at
/// once (all 0 without a pool).
pub fn pool_high_water() -> [usize; CLASSES] {
    per_class_of_own_pool(|slot, class| POOL_HIGH_WATER[slot][class].load(Ordering::Relaxed))
}

/// Blocks of each class ([`CLASS_BYTES`]) of the calling thread's pool in use now (all 0
/// without a pool).
pub fn pool_in_use() -> [usize; CLASSES] {
    per_class_of_own_pool(|slot, class| {
        POOL_USED[slot][class].load(Ordering::Relaxed).count_ones() as usize
    })
}

/// `figure(slot, class)` for each class of the calling thread's pool (`slot`); all 0 without a
/// pool.
fn per_class_of_own_pool(figure: impl Fn(usize, usize) -> usize) -> [usize; CLASSES] {
    let slot = POOL_SLOT.try_with(Cell::get).unwrap_or(usize::MAX);
    let mut figures = [0; CLASSES];
    if slot < MAX_POOLS {
        for (class, f) in figures.iter_mut().enumerate() {
            *f = figure(slot, class);
        }
    }
    figures
}

/// Whether the counting allocator is the global allocator of this program (an allocation moves
/// one of the counts).
pub fn is_counting() -> bool {
    let before = thread_allocations() + thread_pooled();
    let probe = std::hint::black_box(Box::new(0u8));
    drop(probe);
    thread_allocations() + thread_pooled() > before
}
