//! The services of a process set and their settings. Names are prefixed by the system name
//! (`scara/<system>/joint_state`), so two sets run side by side without seeing each other; the
//! settings are fixed here, because every participant — including a client in another language —
//! must open a service with the same ones.

use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use crate::BusError;
use crate::messages::{Command, Control, Health, JointState, LinkStatus, Reference};

/// Most nodes (processes and tools) on one set's services.
pub const MAX_NODES: usize = 16;
/// Most subscribers per stream: controller, planner, launcher, monitor, and tools.
pub const MAX_SUBSCRIBERS: usize = 8;
/// Largest subscriber buffer a stream allows (a recorder keeps up to this many samples queued).
pub const MAX_BUFFER: usize = 4096;

/// A message stream: its pub/sub service and, where readers wait on it, its event service.
pub struct StreamSpec {
    /// Suffix after `scara/<system>/`.
    pub name: &'static str,
    /// Most publishers.
    pub max_publishers: usize,
    /// Whether it has a companion event service (`<name>/event`) to wake readers.
    pub has_event: bool,
}

/// The plant's joint states, woken by an event.
pub const JOINT_STATE: StreamSpec = StreamSpec {
    name: "joint_state",
    max_publishers: 1,
    has_event: true,
};
/// The planner's references. Read when the controller wakes on a joint state; the event lets a
/// lockstep controller wait for a reference that is not there yet.
pub const REFERENCE: StreamSpec = StreamSpec {
    name: "reference",
    max_publishers: 1,
    has_event: true,
};
/// The controller's commands, woken by an event (the plant waits on it in lockstep).
pub const COMMAND: StreamSpec = StreamSpec {
    name: "command",
    max_publishers: 1,
    has_event: true,
};
/// Every process's heartbeat.
pub const HEALTH: StreamSpec = StreamSpec {
    name: "health",
    max_publishers: 8,
    has_event: false,
};

/// The hardware bridge's link and drive status.
pub const LINK: StreamSpec = StreamSpec {
    name: "link",
    max_publishers: 1,
    has_event: false,
};

/// Operators' requests (`scara reset`), read by the plant side.
pub const CONTROL: StreamSpec = StreamSpec {
    name: "control",
    max_publishers: 4,
    has_event: false,
};

/// The full service name of `spec` in system `system`.
pub fn service_name(system: &str, spec: &StreamSpec) -> String {
    format!("scara/{system}/{}", spec.name)
}

/// The full name of `spec`'s event service.
pub fn event_name(system: &str, spec: &StreamSpec) -> String {
    format!("scara/{system}/{}/event", spec.name)
}

/// An opened stream of `T`.
pub struct Stream<T: ZeroCopySend + Copy + core::fmt::Debug + 'static> {
    pub(crate) pubsub: PubSubFactory<ipc::Service, T, ()>,
    pub(crate) event: Option<EventFactory<ipc::Service>>,
}

pub(crate) fn open<T: ZeroCopySend + Copy + core::fmt::Debug + 'static>(
    node: &Node<ipc::Service>,
    system: &str,
    spec: &StreamSpec,
) -> Result<Stream<T>, BusError> {
    let name = service_name(system, spec);
    let service_name: ServiceName = name
        .as_str()
        .try_into()
        .map_err(|e| BusError::new(&name, format!("invalid service name: {e:?}")))?;
    let pubsub = node
        .service_builder(&service_name)
        .publish_subscribe::<T>()
        .max_publishers(spec.max_publishers)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .subscriber_max_buffer_size(MAX_BUFFER)
        .history_size(0)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| BusError::new(&name, format!("{e:?}")))?;
    let event = if spec.has_event {
        let ename = event_name(system, spec);
        let event_service: ServiceName = ename
            .as_str()
            .try_into()
            .map_err(|e| BusError::new(&ename, format!("invalid service name: {e:?}")))?;
        Some(
            node.service_builder(&event_service)
                .event()
                .max_notifiers(spec.max_publishers)
                .max_listeners(MAX_SUBSCRIBERS)
                .max_nodes(MAX_NODES)
                .open_or_create()
                .map_err(|e| BusError::new(&ename, format!("{e:?}")))?,
        )
    } else {
        None
    };
    Ok(Stream { pubsub, event })
}

/// Type-level association of each message with its stream.
pub trait OnStream: ZeroCopySend + Copy + core::fmt::Debug + 'static {
    /// The stream the message travels on.
    const SPEC: StreamSpec;
}

impl OnStream for JointState {
    const SPEC: StreamSpec = JOINT_STATE;
}
impl OnStream for Reference {
    const SPEC: StreamSpec = REFERENCE;
}
impl OnStream for Command {
    const SPEC: StreamSpec = COMMAND;
}
impl OnStream for Health {
    const SPEC: StreamSpec = HEALTH;
}
impl OnStream for LinkStatus {
    const SPEC: StreamSpec = LINK;
}
impl OnStream for Control {
    const SPEC: StreamSpec = CONTROL;
}
