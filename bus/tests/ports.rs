//! The bus wiring in one process: typed publish/subscribe, event wake-ups, safe overflow, and
//! isolation by system name.

use std::time::Duration;

use bus::Bus;
use bus::messages::{JointState, LAYOUT_VERSION, Reference};

fn system(tag: &str) -> String {
    format!("test-ports-{tag}-{}", std::process::id())
}

fn state(tick: u64) -> JointState {
    JointState {
        layout_version: LAYOUT_VERSION,
        tick,
        q_rad: [tick as f64, -(tick as f64)],
        ..JointState::default()
    }
}

#[test]
fn a_sent_state_is_received_and_wakes_the_reader() {
    let sys = system("wake");
    let plant = Bus::join(&sys, "plant").unwrap();
    let ctl = Bus::join(&sys, "controller").unwrap();
    let sub = ctl.subscriber::<JointState>(4).unwrap();
    let publisher = plant.publisher::<JointState>().unwrap();
    assert!(
        !sub.wait(Duration::from_millis(20)).unwrap(),
        "nothing sent yet"
    );
    publisher.send(state(7)).unwrap();
    assert!(
        sub.wait(Duration::from_secs(2)).unwrap(),
        "the notify must wake the reader"
    );
    assert_eq!(sub.receive().unwrap(), Some(state(7)));
    assert_eq!(sub.receive().unwrap(), None);
    // Notifications were drained by the wait: the next wait times out.
    assert!(!sub.wait(Duration::from_millis(20)).unwrap());
}

#[test]
fn a_full_buffer_overwrites_the_oldest_and_never_blocks_the_publisher() {
    let sys = system("overflow");
    let bus = Bus::join(&sys, "p").unwrap();
    let sub = bus.subscriber::<JointState>(4).unwrap();
    let publisher = bus.publisher::<JointState>().unwrap();
    for k in 0..10 {
        publisher.send(state(k)).unwrap();
    }
    let got: Vec<u64> = std::iter::from_fn(|| sub.receive().unwrap())
        .map(|s| s.tick)
        .collect();
    assert_eq!(
        got,
        vec![6, 7, 8, 9],
        "the newest 4 survive; the gap is visible in the ticks"
    );
}

#[test]
fn two_systems_do_not_see_each_other() {
    let (a, b) = (system("iso-a"), system("iso-b"));
    let bus_a = Bus::join(&a, "x").unwrap();
    let bus_b = Bus::join(&b, "x").unwrap();
    let sub_b = bus_b.subscriber::<Reference>(8).unwrap();
    let pub_a = bus_a.publisher::<Reference>().unwrap();
    pub_a.send(Reference::default()).unwrap();
    assert_eq!(sub_b.receive().unwrap(), None);
    let sub_a = bus_a.subscriber::<Reference>(8).unwrap();
    pub_a
        .send(Reference {
            tick: 3,
            ..Reference::default()
        })
        .unwrap();
    assert_eq!(sub_a.receive().unwrap().map(|r| r.tick), Some(3));
}

#[test]
fn pid_of_finds_a_joined_node_by_system_and_process_only() {
    let sys = system("pid");
    assert_eq!(
        bus::ports::pid_of(&sys, "plant"),
        None,
        "nothing joined yet"
    );
    let plant = Bus::join(&sys, "plant").unwrap();
    assert_eq!(bus::ports::pid_of(&sys, "plant"), Some(std::process::id()));
    assert_eq!(bus::ports::pid_of(&sys, "controller"), None);
    assert_eq!(bus::ports::pid_of(&system("other"), "plant"), None);
    drop(plant);
    assert_eq!(bus::ports::pid_of(&sys, "plant"), None, "the node left");
}
