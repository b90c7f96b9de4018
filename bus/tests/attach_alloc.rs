//! Peers joining and leaving a loop's services mid-run: the loop's ports update their
//! connections inside their next send, notify or receive, and iceoryx2 allocates for that. The
//! loop thread's pool must serve all of it: no heap allocation, with every subscriber slot of a
//! stream taken and released again and again.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::sync::{Arc, Barrier};

use bus::Bus;
use bus::alloc_counter::{
    BLOCKS_PER_CLASS, CLASS_BYTES, CountingAllocator, enable_pool, pool_high_water, pool_in_use,
    thread_allocations, thread_pooled,
};
use bus::messages::{Control, Health, JointState};
use bus::services::MAX_SUBSCRIBERS;

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

/// Attach and detach rounds.
const ROUNDS: usize = 5;

/// What the loop does each tick: publish a state and a heartbeat, wake the readers, read every
/// operator request. Returns (heap allocations, pooled allocations) it made.
fn one_tick(ports: &LoopPorts) -> (u64, u64) {
    let (heap, pooled) = (thread_allocations(), thread_pooled());
    ports.states.send(JointState::default()).unwrap();
    ports.health.send(Health::default()).unwrap();
    while ports.control.receive().unwrap().is_some() {}
    while ports.peers.receive().unwrap().is_some() {}
    (thread_allocations() - heap, thread_pooled() - pooled)
}

/// The ports of a plant-side loop: its states (with their event), its heartbeat, the operators'
/// requests and everyone's heartbeats.
struct LoopPorts {
    states: bus::Publisher<JointState>,
    health: bus::Publisher<Health>,
    control: bus::Subscriber<Control>,
    peers: bus::Subscriber<Health>,
}

/// The tools' side, all at once: every subscriber slot of the state stream (with its
/// listener), every free heartbeat subscriber slot, a heartbeat publisher (as a monitor has) and
/// an operator's request publisher (as `scara reset` has), each sending once.
fn attach(tool: &Bus) -> Box<dyn std::any::Any> {
    let states: Vec<_> = (0..MAX_SUBSCRIBERS)
        .map(|_| tool.subscriber::<JointState>(4).unwrap())
        .collect();
    let health: Vec<_> = (1..MAX_SUBSCRIBERS)
        .map(|_| tool.subscriber::<Health>(4).unwrap())
        .collect();
    let heartbeat = tool.publisher::<Health>().unwrap();
    heartbeat.send(Health::default()).unwrap();
    let requests = tool.publisher::<Control>().unwrap();
    requests.send(Control::default()).unwrap();
    Box::new((states, health, heartbeat, requests))
}

#[test]
fn peers_joining_and_leaving_cost_the_loop_no_heap_allocation() {
    let sys = format!("test-attach-{}", std::process::id());
    let step = Arc::new(Barrier::new(2));
    let tool_step = Arc::clone(&step);
    let tool_sys = sys.clone();
    let loop_thread = std::thread::spawn(move || {
        // As a process does: its node and ports first, then the loop thread's pool.
        let node = Bus::join(&sys, "plant").unwrap();
        let ports = LoopPorts {
            states: node.publisher::<JointState>().unwrap(),
            health: node.publisher::<Health>().unwrap(),
            control: node.subscriber::<Control>(4).unwrap(),
            peers: node.subscriber::<Health>(64).unwrap(),
        };
        assert!(enable_pool());
        for _ in 0..10 {
            one_tick(&ports);
        }
        let mut heap_per_round = Vec::with_capacity(2 * ROUNDS);
        let mut pooled_on_attach = 0;
        let mut in_use_after_detach = Vec::with_capacity(ROUNDS);
        for _ in 0..ROUNDS {
            step.wait(); // the tool attaches
            step.wait();
            let (heap, pooled) = one_tick(&ports);
            let (again, _) = one_tick(&ports);
            heap_per_round.push(heap + again);
            pooled_on_attach += pooled;
            step.wait(); // the tool detaches
            step.wait();
            let (heap, _) = one_tick(&ports);
            let (again, _) = one_tick(&ports);
            heap_per_round.push(heap + again);
            in_use_after_detach.push(pool_in_use());
        }
        (
            heap_per_round,
            pooled_on_attach,
            in_use_after_detach,
            pool_high_water(),
        )
    });
    let tool = Bus::join(&tool_sys, "tool").unwrap();
    for _ in 0..ROUNDS {
        step_wait(&tool_step);
        let attached = attach(&tool);
        step_wait(&tool_step);
        step_wait(&tool_step);
        drop(attached);
        step_wait(&tool_step);
    }
    let (heap_per_round, pooled_on_attach, in_use, high_water) = loop_thread.join().unwrap();
    eprintln!("pool high-water marks per class {CLASS_BYTES:?} B: {high_water:?}");
    assert!(
        heap_per_round.iter().all(|&n| n == 0),
        "heap allocations in the loop per attach/detach: {heap_per_round:?}"
    );
    assert!(
        pooled_on_attach > 2 * ROUNDS as u64,
        "the attaches did reach the pool: {pooled_on_attach} pooled blocks"
    );
    assert!(
        in_use.iter().all(|n| *n == in_use[0]),
        "what an attach keeps is given back when it leaves (no slow drain): {in_use:?}"
    );
    assert!(
        high_water.iter().all(|&n| n <= BLOCKS_PER_CLASS / 2),
        "each class keeps half its blocks spare: {high_water:?}"
    );
}

fn step_wait(b: &Barrier) {
    b.wait();
}

#[test]
fn every_class_serves_its_sizes_aligned_and_a_dry_class_counts_as_heap() {
    std::thread::spawn(|| {
        assert!(enable_pool());
        for (class, &bytes) in CLASS_BYTES.iter().enumerate() {
            let before = pool_in_use();
            let (heap, pooled) = (thread_allocations(), thread_pooled());
            // The largest size of the class, at the class's own alignment.
            let layout = std::alloc::Layout::from_size_align(bytes, bytes).unwrap();
            // SAFETY: a non-zero-size layout, freed below with the same layout.
            #[allow(unsafe_code)]
            let p = unsafe { std::alloc::alloc(layout) };
            assert!(
                !p.is_null() && (p as usize).is_multiple_of(bytes),
                "{bytes} B aligned"
            );
            assert_eq!(
                (thread_allocations() - heap, thread_pooled() - pooled),
                (0, 1),
                "{bytes} B pooled"
            );
            assert_eq!(pool_in_use()[class], before[class] + 1, "{bytes} B class");
            // Freed on another thread: back to this pool.
            let addr = p as usize;
            std::thread::spawn(move || {
                // SAFETY: allocated above with this layout, freed once.
                #[allow(unsafe_code)]
                unsafe {
                    std::alloc::dealloc(addr as *mut u8, layout)
                };
            })
            .join()
            .unwrap();
            assert_eq!(pool_in_use(), before, "{bytes} B given back");
        }
        // A vector growing through the classes stays pooled and keeps its contents.
        let heap = thread_allocations();
        let mut v: Vec<u8> = Vec::with_capacity(16);
        for i in 0..4000u32 {
            v.push(i as u8);
        }
        assert_eq!(thread_allocations() - heap, 0, "grown within the pool");
        assert!(v.iter().enumerate().all(|(i, &b)| b == i as u8));
        drop(v);
        // A dry class does not borrow from a larger one: the heap, counted.
        let held: Vec<Box<[u8; 2000]>> =
            std::iter::repeat_with(|| std::hint::black_box(Box::new([3u8; 2000])))
                .take(BLOCKS_PER_CLASS)
                .collect();
        let heap = thread_allocations();
        let extra = std::hint::black_box(Box::new([4u8; 2000]));
        assert_eq!(thread_allocations() - heap, 1, "the 2 KiB class ran dry");
        assert!(held.iter().all(|b| b[1999] == 3) && extra[1999] == 4);
    })
    .join()
    .unwrap();
}
