//! The event loop's one wait (`bus::wait::wait_loop`): it wakes on the stream's event, on the
//! interval when nothing comes, and its wake-ups reach the heap never (the loop thread's pool
//! serves what iceoryx2 allocates inside the wait).

use std::ops::ControlFlow;
use std::time::Duration;

use bus::Bus;
use bus::alloc_counter::{CountingAllocator, enable_pool, thread_allocations};
use bus::messages::JointState;
use bus::wait::{Wake, wait_loop};

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

fn system(tag: &str) -> String {
    format!("test-wait-{tag}-{}", std::process::id())
}

#[test]
fn with_nothing_sent_the_loop_wakes_on_its_interval() {
    let sys = system("idle");
    let bus = Bus::join(&sys, "p").unwrap();
    let sub = bus.subscriber::<JointState>(4).unwrap();
    let mut wakes = Vec::new();
    let n = wait_loop(&sub, Duration::from_millis(5), |w| {
        wakes.push(w);
        if wakes.len() == 3 {
            ControlFlow::Break(wakes.len())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap();
    assert_eq!(n, 3);
    assert_eq!(wakes, vec![Wake::Interval; 3]);
}

/// Each step sends the next message itself, while the loop is inside the step: its notification
/// is drained with the one that woke the step, so only the loop's look at the queue after the
/// step (`has_messages`) finds it; without that look the loop would sleep until the interval.
#[test]
fn a_sent_message_wakes_the_loop_with_an_event_and_no_heap_allocation() {
    std::thread::spawn(|| {
        assert!(enable_pool());
        let sys = system("event");
        let plant = Bus::join(&sys, "plant").unwrap();
        let ctl = Bus::join(&sys, "controller").unwrap();
        let sub = ctl.subscriber::<JointState>(4).unwrap();
        let publisher = plant.publisher::<JointState>().unwrap();
        // Warm up: the first send connects the ports (that allocates, once).
        publisher.send(JointState::default()).unwrap();
        while sub.receive().unwrap().is_some() {}
        let mut heap = None;
        let mut events = 0;
        let got = wait_loop(&sub, Duration::from_secs(10), |w| {
            assert_eq!(w, Wake::Event, "a 10 s interval cannot elapse here");
            let mut got = None;
            while let Some(s) = sub.receive().unwrap() {
                got = Some(s.tick);
            }
            events += 1;
            match (events, got) {
                // The first event is the warm-up's; from the second one on, count.
                (1, _) => {
                    heap = Some(thread_allocations());
                    publisher
                        .send(JointState {
                            tick: 1,
                            ..JointState::default()
                        })
                        .unwrap();
                    ControlFlow::Continue(())
                }
                (n, Some(t)) if n < 5 => {
                    publisher
                        .send(JointState {
                            tick: t + 1,
                            ..JointState::default()
                        })
                        .unwrap();
                    ControlFlow::Continue(())
                }
                (_, got) => ControlFlow::Break(got),
            }
        })
        .unwrap();
        assert_eq!(got, Some(4));
        let after = thread_allocations();
        assert_eq!(after - heap.unwrap(), 0, "the wake-ups reached the heap");
    })
    .join()
    .unwrap();
}
