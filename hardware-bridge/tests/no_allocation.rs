#![allow(unsafe_code)]
#![allow(clippy::unwrap_used)]
//! `BridgeCore::on_state` (and the other per-tick calls) allocate nothing: a counting global
//! allocator counts this thread's allocations over a run that goes through the enable sequence,
//! clamping, duplicates, reordering, losses, a fault, a reset and back.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use device_link::{StateDatagram, status};
use hardware_bridge::{BridgeConfig, BridgeCore, BridgeFault, DriveState};

/// Counts allocations per thread (the test harness runs other threads).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the thread-local may be gone while a thread exits.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

// SAFETY: every call is forwarded unchanged to the system allocator; counting touches only a
// const-initialised thread-local `Cell`, which never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract for `alloc` is passed on unchanged.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

fn shipped_config() -> BridgeConfig {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/bridge.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let file: toml::Table = toml::from_str(&text).unwrap();
    file["plant"]["bridge"].clone().try_into().unwrap()
}

#[test]
fn the_allocator_counts() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert_eq!(allocations(), before + 1);
    drop(v);
}

#[test]
fn per_tick_calls_allocate_nothing() {
    let cfg = shipped_config();
    let mut core = BridgeCore::from_config(&cfg).unwrap();
    let cal = cfg.calibration();
    let ready = status::READY;
    let enabled = status::READY | status::ENABLED;
    let datagram = |seq: u32, q_rad: [f64; 2], status_bits: u16| StateDatagram {
        seq,
        tick: u64::from(seq),
        device_time_us: u64::from(seq) * 1000,
        encoder_counts: cal.counts(q_rad),
        velocity_counts_per_s: [0, 0],
        status: status_bits,
        fault: 0,
    };
    let home = [0.0, 1.5];

    let before = allocations();
    let mut zero_ticks = 0u32;
    let mut seq = 0u32;
    let mut step = |core: &mut BridgeCore, seq: u32, q: [f64; 2], s: u16, u: [f64; 2]| {
        let t = core.on_state(&datagram(seq, q, s), u);
        if t.applied_u_v == [0.0, 0.0] {
            zero_ticks += 1;
        }
        t
    };
    step(&mut core, seq, home, ready, [1.0, 1.0]);
    for _ in 0..1000 {
        seq += 1;
        let u = [f64::from(seq % 30) - 15.0, f64::NAN];
        // Now and then a swapped pair and a duplicate.
        if seq.is_multiple_of(97) {
            step(&mut core, seq + 1, home, enabled, u);
            step(&mut core, seq, home, enabled, u);
            seq += 1;
        }
        step(&mut core, seq, home, enabled, u);
        // A hole now and then.
        if seq.is_multiple_of(101) {
            core.on_missing_tick();
            seq += 1;
        }
    }
    core.on_corrupt();
    core.on_foreign();
    // A joint past its limit, a reset, back to Enabled.
    seq += 1;
    let t = step(&mut core, seq, [2.7, 1.5], enabled, [1.0, 1.0]);
    let tripped = t.fault;
    core.request_reset();
    for s in [enabled, ready, enabled, enabled] {
        seq += 1;
        step(&mut core, seq, home, s, [1.0, 1.0]);
    }
    for _ in 0..20 {
        core.on_missing_tick();
    }
    core.latch(BridgeFault::CommandTimeout);
    let counters = core.counters();
    let after = allocations();

    assert_eq!(after - before, 0, "allocations in the per-tick calls");
    // The run went where it was meant to.
    assert!(matches!(
        tripped,
        Some(BridgeFault::PositionLimit { axis: 1, .. })
    ));
    assert_eq!(core.drive_state(), DriveState::Fault);
    assert!(counters.duplicates >= 10, "{counters:?}");
    assert!(counters.reordered >= 10, "{counters:?}");
    assert!(counters.lost >= 9, "{counters:?}");
    assert!(zero_ticks < 100, "{zero_ticks}");
}
