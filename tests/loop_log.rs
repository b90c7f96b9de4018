//! The loop log: what a real-time loop logs costs it no heap allocation (the counting allocator
//! of the `scara` binary, installed here too, counts the calling thread's allocations).

use bus::alloc_counter::{CountingAllocator, thread_allocations};
use hardware_bridge::BridgeFault;
use scara::process::loop_log::{self, LoopEvent};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

fn events(tick: u64) -> [LoopEvent; 5] {
    [
        LoopEvent::PlantFault { tick },
        LoopEvent::PlantReset { tick },
        LoopEvent::BridgeFault {
            tick,
            fault: BridgeFault::PositionLimit {
                axis: 1,
                q_rad: -1.0001,
            },
        },
        LoopEvent::BridgeReset { tick },
        LoopEvent::DriveEnabledAgain { tick },
    ]
}

#[test]
fn pushing_loop_events_allocates_nothing_where_formatting_them_does() {
    let (mut log, thread) = loop_log::start().unwrap();
    // The baseline, same thread, same run: formatting the line in the loop allocates.
    let before = thread_allocations();
    let line = format!("{:?} at tick {}", events(1)[2], 1);
    assert!(!line.is_empty());
    assert!(
        thread_allocations() > before,
        "the counter sees a format! (else this test proves nothing)"
    );
    let before = thread_allocations();
    for tick in 0..40 {
        for e in events(tick) {
            log.push(e);
        }
    }
    assert_eq!(
        thread_allocations() - before,
        0,
        "pushing 200 events allocated on the loop's thread"
    );
    assert_eq!(log.dropped(), 0, "200 events fit the ring");
    thread.finish(log, "test");
}
