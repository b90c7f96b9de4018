//! Which bus operations allocate (the real-time loops may use none that do).
#![allow(unsafe_code)]

use std::time::Duration;

use bus::Bus;
use bus::alloc_counter::{CountingAllocator, enable_pool, thread_allocations, thread_pooled};
use bus::messages::JointState;

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

/// Heap allocations made by `f` (pooled blocks are not heap allocations).
fn count<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let before = thread_allocations();
    let r = f();
    (r, thread_allocations() - before)
}

#[test]
fn without_the_pool_a_send_reaches_the_heap_once() {
    // The reason the pool exists: iceoryx2 0.10 allocates a small Rc per loaned sample. This test
    // runs on a thread with no pool; if it ever sees 0 here, the pool is no longer needed.
    std::thread::spawn(|| {
        let sys = format!("test-alloc-nopool-{}", std::process::id());
        let bus = Bus::join(&sys, "p").unwrap();
        let publisher = bus.publisher::<JointState>().unwrap();
        publisher.send_quietly(JointState::default()).unwrap();
        let (_, n) = count(|| publisher.send_quietly(JointState::default()).unwrap());
        assert_eq!(n, 1);
    })
    .join()
    .unwrap();
}

#[test]
fn the_pool_serves_small_blocks_and_takes_them_back_from_any_thread() {
    std::thread::spawn(|| {
        assert!(enable_pool());
        let pooled = thread_pooled();
        let (b, heap) = count(|| Box::new([0u8; 48]));
        assert_eq!((heap, thread_pooled() - pooled), (0, 1));
        // Freed on another thread: the block returns to this thread's pool.
        std::thread::spawn(move || drop(b)).join().unwrap();
        // Sixty-four blocks in use at once, then the heap.
        let held: Vec<Box<[u8; 32]>> = std::iter::repeat_with(|| Box::new([1u8; 32]))
            .take(64)
            .collect();
        let (extra, heap) = count(|| Box::new([2u8; 32]));
        assert_eq!(heap, 1, "a dry pool falls back to the heap, counted");
        assert!(held.iter().all(|b| b[0] == 1) && extra[0] == 2);
        // Blocks beyond the largest class never come from the pool.
        let (_v, heap) = count(|| vec![0u8; bus::alloc_counter::MAX_POOLED_BYTES + 1]);
        assert_eq!(heap, 1);
    })
    .join()
    .unwrap();
}

#[test]
fn steady_state_port_operations_allocate_nothing() {
    assert!(enable_pool());
    let sys = format!("test-alloc-{}", std::process::id());
    let bus = Bus::join(&sys, "p").unwrap();
    let sub = bus.subscriber::<JointState>(16).unwrap();
    let publisher = bus.publisher::<JointState>().unwrap();
    // Warm up.
    for _ in 0..10 {
        publisher.send(JointState::default()).unwrap();
        sub.wait(Duration::from_millis(1)).unwrap();
        while sub.receive().unwrap().is_some() {}
    }
    let (_, n) = count(|| publisher.send_quietly(JointState::default()).unwrap());
    assert_eq!(n, 0, "send_quietly");
    let (_, n) = count(|| publisher.notify().unwrap());
    assert_eq!(n, 0, "notify");
    let (_, n) = count(|| sub.wait(Duration::from_millis(1)).unwrap());
    assert_eq!(n, 0, "wait (woken)");
    let (_, n) = count(|| sub.receive().unwrap());
    assert_eq!(n, 0, "receive");
    let (_, n) = count(|| sub.receive().unwrap());
    assert_eq!(n, 0, "receive (empty)");
    let (_, n) = count(|| sub.wait(Duration::from_millis(1)).unwrap());
    assert_eq!(n, 0, "wait (timeout)");
    let (_, n) = count(|| sub.drain_notifications().unwrap());
    assert_eq!(n, 0, "drain");
}
