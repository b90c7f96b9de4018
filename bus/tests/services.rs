//! The set's services: a participant opens a service only if its static configuration is exactly
//! the set's (iceoryx2 itself accepts one with more publishers than asked for), and the
//! launcher's claim refuses a service it did not create.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use bus::Bus;
use bus::messages::{Command, JointState};
use bus::services;
use iceoryx2::prelude::*;

fn system(tag: &str) -> String {
    format!("test-services-{tag}-{}", std::process::id())
}

fn rogue_node() -> Node<ipc::Service> {
    set_log_level(LogLevel::Fatal);
    NodeBuilder::new()
        .name(&"rogue".try_into().unwrap())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

fn name(s: &str) -> ServiceName {
    s.try_into().unwrap()
}

#[test]
fn a_command_service_with_four_publishers_is_refused_by_a_process_started_by_hand() {
    let sys = system("four");
    let rogue = rogue_node();
    let command = services::service_name(&sys, &services::COMMAND);
    let _service = rogue
        .service_builder(&name(&command))
        .publish_subscribe::<Command>()
        .max_publishers(4)
        .max_subscribers(services::MAX_SUBSCRIBERS)
        .max_nodes(services::MAX_NODES)
        .subscriber_max_buffer_size(services::MAX_BUFFER)
        .history_size(0)
        .enable_safe_overflow(true)
        .create()
        .unwrap();
    let controller = Bus::join(&sys, "controller").unwrap();
    let err = controller.publisher::<Command>().err().expect("refused");
    assert_eq!(err.resource, command);
    assert!(
        err.problem.contains("max_publishers is 4, the set's is 1")
            && err.problem.contains("not created by this set"),
        "{err}"
    );
    let plant = Bus::join(&sys, "plant").unwrap();
    assert!(
        plant.subscriber::<Command>(4).is_err(),
        "readers refuse it too"
    );
}

#[test]
fn an_event_service_with_other_settings_is_refused() {
    let sys = system("event");
    let rogue = rogue_node();
    let event = services::event_name(&sys, &services::JOINT_STATE);
    let _event = rogue
        .service_builder(&name(&event))
        .event()
        .max_notifiers(1)
        .max_listeners(services::MAX_SUBSCRIBERS * 2)
        .max_nodes(services::MAX_NODES)
        .create()
        .unwrap();
    let controller = Bus::join(&sys, "controller").unwrap();
    let err = controller
        .subscriber::<JointState>(4)
        .err()
        .expect("refused");
    assert_eq!(err.resource, event);
    assert!(
        err.problem.contains("max_listeners is 16, the set's is 8"),
        "{err}"
    );
}

#[test]
fn the_claim_creates_every_service_and_processes_then_open_them() {
    let sys = system("claim");
    let launcher = Bus::join(&sys, "launcher").unwrap();
    let held = launcher.claim_services().unwrap();
    let plant = Bus::join(&sys, "plant").unwrap();
    let publisher = plant.publisher::<JointState>().unwrap();
    let sub = launcher.subscriber::<JointState>(4).unwrap();
    publisher.send(JointState::default()).unwrap();
    assert!(sub.receive().unwrap().is_some());
    drop(held);
    // A second claim while the first set's plant publishes is refused, naming the plant.
    let again = Bus::join(&sys, "launcher-2").unwrap();
    let err = again.claim_services().err().expect("refused");
    assert_eq!(
        err.resource,
        services::service_name(&sys, &services::JOINT_STATE)
    );
    assert!(err.problem.contains("not created by this set"), "{err}");
    assert!(err.problem.contains(&format!("`{sys}-plant`")), "{err}");
}

#[test]
fn the_claim_accepts_readers_waiting_for_the_set_and_refuses_a_publisher() {
    let sys = system("reader");
    let monitor = Bus::join(&sys, "monitor").unwrap();
    let _states = monitor.subscriber::<JointState>(4).unwrap();
    let _commands = monitor.subscriber::<Command>(4).unwrap();
    let _heartbeat = monitor.publisher::<bus::messages::Health>().unwrap();
    let launcher = Bus::join(&sys, "launcher").unwrap();
    let held = launcher
        .claim_services()
        .expect("readers (and heartbeats) may wait");
    drop(held);
    drop(launcher);
    let rogue = Bus::join(&sys, "rogue").unwrap();
    let _out = rogue.publisher::<Command>().unwrap();
    let launcher = Bus::join(&sys, "launcher").unwrap();
    let err = launcher.claim_services().err().expect("refused");
    assert_eq!(
        err.resource,
        services::service_name(&sys, &services::COMMAND)
    );
    assert!(
        err.problem.contains(&format!("`{sys}-rogue`")) && err.problem.contains("publishes"),
        "{err}"
    );
}
