//! A rogue local process on the set's bus: services created before the launch by anything but the
//! set are refused (other settings or the set's own), nothing starts and the arm is never driven;
//! and the set's shared-memory resources are readable and writable by its own user only.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use bus::messages::{Command, JointState, LAYOUT_VERSION, Reference};
use common::*;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

/// The documented settings (docs/messages.md), with `max_publishers` as given.
fn pubsub<T: ZeroCopySend + Copy + core::fmt::Debug + 'static>(
    node: &Node<ipc::Service>,
    name: &str,
    max_publishers: usize,
) -> (
    PubSubFactory<ipc::Service, T, ()>,
    EventFactory<ipc::Service>,
) {
    let service = node
        .service_builder(&name.try_into().unwrap())
        .publish_subscribe::<T>()
        .max_publishers(max_publishers)
        .max_subscribers(8)
        .max_nodes(16)
        .subscriber_max_buffer_size(4096)
        .history_size(0)
        .enable_safe_overflow(true)
        .create()
        .unwrap();
    let event = node
        .service_builder(&format!("{name}/event").as_str().try_into().unwrap())
        .event()
        .max_notifiers(max_publishers)
        .max_listeners(8)
        .max_nodes(16)
        .create()
        .unwrap();
    (service, event)
}

/// A local process that created `command` and `reference` (and their events) before the set, with
/// `max_publishers` publishers each, and answers every joint state it sees with a command at
/// ±9.9 V stamped with that state's tick and a reference at q = (100, −100) rad.
struct Rogue {
    stop: Arc<AtomicBool>,
    /// Joint states seen with more than 9 V applied on an axis.
    driven_ticks: Arc<AtomicU64>,
    /// Joint states seen at all.
    states_seen: Arc<AtomicU64>,
    thread: Option<JoinHandle<()>>,
}

impl Rogue {
    fn start(system: &str, max_publishers: usize) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let driven_ticks = Arc::new(AtomicU64::new(0));
        let states_seen = Arc::new(AtomicU64::new(0));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let (system, s, d, n) = (
            system.to_owned(),
            stop.clone(),
            driven_ticks.clone(),
            states_seen.clone(),
        );
        let thread = std::thread::spawn(move || {
            set_log_level(LogLevel::Fatal);
            let node = NodeBuilder::new()
                .name(&"rogue".try_into().unwrap())
                .signal_handling_mode(SignalHandlingMode::Disabled)
                .create::<ipc::Service>()
                .unwrap();
            let command = format!("scara/{system}/command");
            let reference = format!("scara/{system}/reference");
            let (commands, command_event) = pubsub::<Command>(&node, &command, max_publishers);
            let (references, reference_event) =
                pubsub::<Reference>(&node, &reference, max_publishers);
            let command_out = commands.publisher_builder().create().unwrap();
            let command_notifier = command_event.notifier_builder().create().unwrap();
            let reference_out = references.publisher_builder().create().unwrap();
            let reference_notifier = reference_event.notifier_builder().create().unwrap();
            ready_tx.send(()).unwrap();
            let mut states = None;
            while !s.load(Ordering::Relaxed) {
                // The set's joint states, once (if ever) they exist: the current tick.
                if states.is_none() {
                    states = node
                        .service_builder(
                            &format!("scara/{system}/joint_state")
                                .as_str()
                                .try_into()
                                .unwrap(),
                        )
                        .publish_subscribe::<JointState>()
                        .open()
                        .ok()
                        .and_then(|f| f.subscriber_builder().create().ok());
                }
                let mut newest = None;
                while let Some(Ok(Some(sample))) = states.as_ref().map(|s| s.receive()) {
                    n.fetch_add(1, Ordering::Relaxed);
                    if sample.applied_u_v.iter().any(|u| u.abs() > 9.0) {
                        d.fetch_add(1, Ordering::Relaxed);
                    }
                    newest = Some(sample.tick);
                }
                let tick = newest.unwrap_or(0);
                for k in tick..tick + 3 {
                    send(&command_out, rogue_command(k));
                    send(&reference_out, rogue_reference(k));
                }
                let _ = command_notifier.notify();
                let _ = reference_notifier.notify();
                std::thread::sleep(Duration::from_micros(200));
            }
        });
        ready_rx
            .recv_timeout(Duration::from_secs(10))
            .expect("the rogue created its services");
        Self {
            stop,
            driven_ticks,
            states_seen,
            thread: Some(thread),
        }
    }

    /// Stops it; returns (joint states seen, of them driven above 9 V).
    fn finish(mut self) -> (u64, u64) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.join().unwrap();
        }
        (
            self.states_seen.load(Ordering::Relaxed),
            self.driven_ticks.load(Ordering::Relaxed),
        )
    }
}

fn send<T: ZeroCopySend + Copy + core::fmt::Debug + 'static>(
    port: &Publisher<ipc::Service, T, ()>,
    value: T,
) {
    if let Ok(sample) = port.loan_uninit() {
        let _ = sample.write_payload(value).send();
    }
}

fn rogue_command(tick: u64) -> Command {
    let u = if tick.is_multiple_of(2) { 9.9 } else { -9.9 };
    Command {
        layout_version: LAYOUT_VERSION,
        tick,
        u_v: [u, -u],
        ..Command::default()
    }
}

fn rogue_reference(tick: u64) -> Reference {
    Reference {
        layout_version: LAYOUT_VERSION,
        tick,
        q_rad: [100.0, -100.0],
        ..Reference::default()
    }
}

/// The set's members alive now.
fn members_alive(system: &str) -> Vec<String> {
    use iceoryx2::node::NodeView;
    let members: Vec<String> = ["plant", "controller", "planner"]
        .iter()
        .map(|r| format!("{system}-{r}"))
        .collect();
    let mut alive = Vec::new();
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Alive(view) = &state
            && let Some(d) = view.details()
            && members.iter().any(|m| m == d.name().as_str())
        {
            alive.push(d.name().as_str().to_owned());
        }
        CallbackProgression::Continue
    });
    alive
}

/// Launches `system` in lockstep for a second; returns its output and every member seen alive
/// while it ran.
fn launch_beside(system: &str) -> (std::process::Output, Vec<String>) {
    // Files, not pipes: nobody reads a pipe while the launch runs.
    let (out, err) = (
        tempfile::NamedTempFile::new().unwrap(),
        tempfile::NamedTempFile::new().unwrap(),
    );
    let mut child = scara()
        .args([
            "launch",
            "--system",
            system,
            "--mode",
            "lockstep",
            "--duration",
            "1",
            "--no-monitor",
        ])
        .stdout(out.reopen().unwrap())
        .stderr(err.reopen().unwrap())
        .spawn()
        .unwrap();
    let mut seen: Vec<String> = Vec::new();
    while child.try_wait().unwrap().is_none() {
        for m in members_alive(system) {
            if !seen.contains(&m) {
                seen.push(m);
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let status = child.wait().unwrap();
    let output = std::process::Output {
        status,
        stdout: std::fs::read(out.path()).unwrap(),
        stderr: std::fs::read(err.path()).unwrap(),
    };
    (output, seen)
}

#[test]
fn services_pre_created_with_four_publishers_are_refused_and_the_arm_never_moves() {
    let _s = serial();
    let system = system("rogue4");
    let rogue = Rogue::start(&system, 4);
    let (o, seen) = launch_beside(&system);
    let (states, driven) = rogue.finish();
    let (out, err) = text(&o);
    assert!(
        !o.status.success(),
        "the launch must refuse to run on a rogue's services: {}\n{out}\n{err}",
        o.status
    );
    assert!(
        err.contains(&format!("scara/{system}/reference"))
            || err.contains(&format!("scara/{system}/command")),
        "the error names the service: {err}"
    );
    assert!(
        err.contains("not created by this set") && err.contains("max_publishers"),
        "the error says why: {err}"
    );
    assert!(seen.is_empty(), "nothing may start: {seen:?} came up");
    assert_eq!(
        (states, driven),
        (0, 0),
        "the arm was never sampled nor driven"
    );
    assert!(members_alive(&system).is_empty(), "no process left running");
}

#[test]
fn a_service_pre_created_by_a_foreign_process_with_the_sets_own_settings_is_refused() {
    let _s = serial();
    let system = system("rogue1");
    let rogue = Rogue::start(&system, 1);
    let (o, seen) = launch_beside(&system);
    let (states, driven) = rogue.finish();
    let err = text(&o).1;
    assert!(!o.status.success(), "{}: {err}", o.status);
    assert!(
        err.contains(&format!("scara/{system}/reference"))
            || err.contains(&format!("scara/{system}/command")),
        "the error names the service: {err}"
    );
    assert!(
        err.contains("not created by this set") && err.contains("rogue"),
        "the error says why and who holds it: {err}"
    );
    assert!(seen.is_empty(), "nothing may start: {seen:?} came up");
    assert_eq!((states, driven), (0, 0));
}

/// The ids that name a running set's iceoryx2 resources: its nodes', their ports', its services'
/// hashes (from the tags in the nodes' directories) and its services' ids.
fn resource_ids(system: &str, root: &std::path::Path) -> std::collections::HashSet<String> {
    use iceoryx2::node::NodeView;
    let prefix = format!("{system}-");
    let mut ids = std::collections::HashSet::new();
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Alive(view) = &state
            && view
                .details()
                .as_ref()
                .is_some_and(|d| d.name().as_str().starts_with(&prefix))
        {
            ids.insert(view.id().value().to_string());
        }
        CallbackProgression::Continue
    });
    for node in ids.clone() {
        for entry in std::fs::read_dir(root.join("nodes").join(&node)).unwrap() {
            let file = entry.unwrap().file_name().to_string_lossy().into_owned();
            // `iox2_<port id>.port_tag`, `iox2_<service hash>.service_tag`.
            if let Some(id) = file.strip_prefix("iox2_").and_then(|f| {
                f.strip_suffix(".port_tag")
                    .or_else(|| f.strip_suffix(".service_tag"))
            }) {
                ids.insert(id.to_owned());
            }
        }
    }
    let services = format!("scara/{system}/");
    let _ = ipc::Service::list(Config::global_config(), |s| {
        if s.static_details.name().as_str().starts_with(&services) {
            ids.insert(s.static_details.unique_service_id().value().to_string());
        }
        CallbackProgression::Continue
    });
    ids
}

#[test]
fn the_sets_shared_memory_is_readable_and_writable_by_its_own_user_only() {
    use std::os::unix::fs::MetadataExt;
    let _s = serial();
    let system = system("perm");
    let mut launcher = scara()
        .args([
            "launch",
            "--system",
            &system,
            "--duration",
            "20",
            "--no-monitor",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    assert!(pid_of(&system, "plant", Duration::from_secs(10)).is_some());
    let root = std::path::PathBuf::from(Config::global_config().global.root_path().to_string());
    let ids = resource_ids(&system, &root);
    // SAFETY: geteuid(2) cannot fail.
    #[allow(unsafe_code)]
    let uid = unsafe { libc::geteuid() };
    let mut checked: Vec<String> = Vec::new();
    let mut dirs = vec![
        std::path::PathBuf::from("/dev/shm"),
        root.clone(),
        root.join("services"),
        root.join("nodes"),
    ];
    dirs.extend(ids.iter().map(|id| root.join("nodes").join(id)));
    for dir in dirs.iter().filter(|d| d.is_dir()) {
        let in_node_dir = dir.parent() == Some(root.join("nodes").as_path());
        for entry in std::fs::read_dir(dir).unwrap() {
            let entry = entry.unwrap();
            let file = entry.file_name().to_string_lossy().into_owned();
            let stem = file
                .strip_prefix("iox2_")
                .and_then(|f| f.split('.').next())
                .unwrap_or_default();
            let ours = in_node_dir || stem.split('_').any(|part| ids.contains(part));
            let meta = entry.metadata().unwrap();
            if !ours || meta.is_dir() {
                continue;
            }
            assert_eq!(
                meta.uid(),
                uid,
                "{}: owned by another user",
                entry.path().display()
            );
            assert_eq!(
                meta.mode() & 0o077,
                0,
                "{}: mode {:o} lets the group or others in",
                entry.path().display(),
                meta.mode() & 0o777
            );
            checked.push(file);
        }
    }
    kill(launcher.id(), libc::SIGTERM);
    assert!(launcher.wait().unwrap().success());
    // Every kind of resource the set has was seen and checked.
    for kind in [
        ".service",
        ".dynamic",
        ".data",
        ".connection",
        ".event_mgmt",
        ".event",
        ".node_monitor",
        ".port_tag",
    ] {
        assert!(
            checked.iter().any(|f| f.ends_with(kind)),
            "no {kind} file of the set found among {checked:?}"
        );
    }
}
