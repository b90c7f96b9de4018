//! The services of a process set and their settings. Names are prefixed by the system name
//! (`scara/<system>/joint_state`), so two sets run side by side without seeing each other; the
//! settings are fixed here, because every participant — including a client in another language —
//! must open a service with the same ones.

use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as Pattern;

use crate::BusError;
use crate::messages::{Command, Control, Health, JointState, LinkStatus, Reference};
use crate::operator::{MAX_SERVERS, OperatorLogEntry};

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

impl StreamSpec {
    /// A stream whose readers are woken by its event service.
    const fn woken(name: &'static str, max_publishers: usize) -> Self {
        Self {
            name,
            max_publishers,
            has_event: true,
        }
    }

    /// A stream its readers poll: no event service.
    const fn polled(name: &'static str, max_publishers: usize) -> Self {
        Self {
            name,
            max_publishers,
            has_event: false,
        }
    }
}

/// The plant's joint states, woken by an event.
pub const JOINT_STATE: StreamSpec = StreamSpec::woken("joint_state", 1);
/// The planner's references. Read when the controller wakes on a joint state; the event lets a
/// lockstep controller wait for a reference that is not there yet.
pub const REFERENCE: StreamSpec = StreamSpec::woken("reference", 1);
/// The controller's commands, woken by an event (the plant waits on it in lockstep).
pub const COMMAND: StreamSpec = StreamSpec::woken("command", 1);
/// Every process's heartbeat.
pub const HEALTH: StreamSpec = StreamSpec::polled("health", 8);
/// The hardware bridge's link and drive status.
pub const LINK: StreamSpec = StreamSpec::polled("link", 1);
/// Operators' requests (`scara reset`), read by the plant side.
pub const CONTROL: StreamSpec = StreamSpec::polled("control", 4);
/// Every answer of the operator service with its request (`bus::operator`): one publisher per
/// server, read by recorders.
pub const OPERATOR_LOG: StreamSpec = StreamSpec::polled("operator_log", MAX_SERVERS);

/// The full service name of `spec` in system `system`.
pub fn service_name(system: &str, spec: &StreamSpec) -> String {
    format!("scara/{system}/{}", spec.name)
}

/// The full name of `spec`'s event service.
pub fn event_name(system: &str, spec: &StreamSpec) -> String {
    format!("scara/{system}/{}/event", spec.name)
}

/// Most samples a subscriber may hold at once (iceoryx2's default, fixed here so that every
/// participant's service has the same static configuration).
pub const MAX_BORROWED_SAMPLES: usize = 2;
/// Largest event id of an event service (iceoryx2's default, fixed here for the same reason).
pub const EVENT_ID_MAX: usize = 255;

/// An opened stream of `T`.
pub struct Stream<T: ZeroCopySend + Copy + core::fmt::Debug + 'static> {
    pub(crate) pubsub: PubSubFactory<ipc::Service, T, ()>,
    pub(crate) event: Option<EventFactory<ipc::Service>>,
}

type PubSubBuilder<T> = iceoryx2::service::builder::publish_subscribe::Builder<T, (), ipc::Service>;
type EventBuilder = iceoryx2::service::builder::event::Builder<ipc::Service>;

fn iox_name(name: &str) -> Result<ServiceName, BusError> {
    name.try_into()
        .map_err(|e| BusError::new(name, format!("invalid service name: {e:?}")))
}

/// The publish/subscribe service `name` with every setting of the set's (docs/messages.md).
fn pubsub_builder<T: ZeroCopySend + Copy + core::fmt::Debug + 'static>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    spec: &StreamSpec,
) -> PubSubBuilder<T> {
    node.service_builder(name)
        .publish_subscribe::<T>()
        .max_publishers(spec.max_publishers)
        .max_subscribers(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .subscriber_max_buffer_size(MAX_BUFFER)
        .subscriber_max_borrowed_samples(MAX_BORROWED_SAMPLES)
        .history_size(0)
        .enable_safe_overflow(true)
}

/// The event service `name` with every setting of the set's.
fn event_builder(node: &Node<ipc::Service>, name: &ServiceName, spec: &StreamSpec) -> EventBuilder {
    node.service_builder(name)
        .event()
        .max_notifiers(spec.max_publishers)
        .max_listeners(MAX_SUBSCRIBERS)
        .max_nodes(MAX_NODES)
        .event_id_max_value(EVENT_ID_MAX)
        .disable_deadline()
        .disable_notifier_created_event()
        .disable_notifier_dropped_event()
        .disable_notifier_dead_event()
}

/// Opens `spec`'s services (creating them if they do not exist: a process started by hand) and
/// checks that their static configuration is exactly the set's: iceoryx2's own check on opening
/// accepts a service with *more* publishers, subscribers or buffer than asked for.
pub(crate) fn open<T: ZeroCopySend + Copy + core::fmt::Debug + 'static>(
    node: &Node<ipc::Service>,
    system: &str,
    spec: &StreamSpec,
) -> Result<Stream<T>, BusError> {
    let name = service_name(system, spec);
    let pubsub = pubsub_builder::<T>(node, &iox_name(&name)?, spec)
        .open_or_create()
        .map_err(|e| BusError::new(&name, format!("{e:?}")))?;
    check_pubsub::<T>(&name, spec, pubsub.static_config(), pubsub.attributes())?;
    let event = if spec.has_event {
        let ename = event_name(system, spec);
        let event = event_builder(node, &iox_name(&ename)?, spec)
            .open_or_create()
            .map_err(|e| BusError::new(&ename, format!("{e:?}")))?;
        check_event(&ename, spec, event.static_config(), event.attributes())?;
        Some(event)
    } else {
        None
    };
    Ok(Stream { pubsub, event })
}

/// The services of a set, created by its launcher and held for the run.
pub struct SetServices {
    _joint_state: Stream<JointState>,
    _reference: Stream<Reference>,
    _command: Stream<Command>,
    _health: Stream<Health>,
    _link: Stream<LinkStatus>,
    _control: Stream<Control>,
    _operator_log: Stream<OperatorLogEntry>,
}

/// Creates every service of `system` with the set's settings. A service that already exists is
/// accepted only if its static configuration is exactly the set's and, on a stream whose one
/// publisher is the set's own process (joint states, references, commands, link status and their
/// events), nothing publishes or notifies on it yet: readers may wait for the set (a monitor,
/// a recorder, the Python example), a publisher there can only be foreign. Call it after
/// removing what dead nodes left.
pub(crate) fn claim_all(node: &Node<ipc::Service>, system: &str) -> Result<SetServices, BusError> {
    // Every service is looked at before any is created: a refused launch leaves nothing behind.
    inspect::<JointState>(node, system)?;
    inspect::<Reference>(node, system)?;
    inspect::<Command>(node, system)?;
    inspect::<Health>(node, system)?;
    inspect::<LinkStatus>(node, system)?;
    inspect::<Control>(node, system)?;
    inspect::<OperatorLogEntry>(node, system)?;
    Ok(SetServices {
        _joint_state: claim(node, system)?,
        _reference: claim(node, system)?,
        _command: claim(node, system)?,
        _health: claim(node, system)?,
        _link: claim(node, system)?,
        _control: claim(node, system)?,
        _operator_log: claim(node, system)?,
    })
}

/// Checks `T`'s services where they exist: an error if one exists that this set may not run on.
fn inspect<T: OnStream>(node: &Node<ipc::Service>, system: &str) -> Result<(), BusError> {
    // A service another process removes meanwhile (the inner error) is no reason to refuse.
    let _ = try_service::<PubSub<T>>(node, &service_name(system, &T::SPEC), &T::SPEC, false)?;
    if T::SPEC.has_event {
        let _ = try_service::<Event>(node, &event_name(system, &T::SPEC), &T::SPEC, false)?;
    }
    Ok(())
}

/// A look that another process overtook (it created or removed the service meanwhile): retried.
type Overtaken = String;

/// One look at a service: its factory (`None`: it does not exist and was not to be created), an
/// overtaken look, or (outer) a service this set may not run on.
type Look<F> = Result<Result<Option<F>, Overtaken>, BusError>;

/// A service looked at: the node looking, its name (as text for errors, and iceoryx2's) and its
/// stream's settings.
struct At<'a> {
    node: &'a Node<ipc::Service>,
    name: &'a str,
    iox: &'a ServiceName,
    spec: &'a StreamSpec,
}

/// iceoryx2's error on creating or opening a service: the look was overtaken.
fn overtaken(e: impl core::fmt::Debug) -> Overtaken {
    format!("{e:?}")
}

type NodeIds = Vec<iceoryx2::identifiers::UniqueNodeId>;

/// What one look at a service needs of its kind: publish/subscribe of `T` ([`PubSub`]), or
/// event ([`Event`]).
trait ServiceKind {
    /// Its factory, once opened or created.
    type Factory;
    /// Its messaging pattern, to look it up.
    const PATTERN: MessagingPattern;
    /// What its one writer does on it, for an error: "publishes", "notifies".
    const WRITES: &'static str;
    /// Creates it with the set's settings.
    fn create(at: &At) -> Result<Self::Factory, Overtaken>;
    /// Opens it with the set's settings.
    fn open(at: &At) -> Result<Self::Factory, Overtaken>;
    /// An error if the existing service is of another pattern or not of the set's configuration.
    fn check(at: &At, details: &ServiceDetails<ipc::Service>) -> Result<(), BusError>;
    /// The nodes that write on it now: its publishers, or its notifiers.
    fn writers(factory: &Self::Factory) -> NodeIds;
}

/// The publish/subscribe service of `T`.
struct PubSub<T>(core::marker::PhantomData<T>);
/// An event service.
struct Event;

impl<T: OnStream> ServiceKind for PubSub<T> {
    type Factory = PubSubFactory<ipc::Service, T, ()>;
    const PATTERN: MessagingPattern = MessagingPattern::PublishSubscribe;
    const WRITES: &'static str = "publishes";
    fn create(at: &At) -> Result<Self::Factory, Overtaken> {
        pubsub_builder::<T>(at.node, at.iox, at.spec)
            .create()
            .map_err(overtaken)
    }
    fn open(at: &At) -> Result<Self::Factory, Overtaken> {
        pubsub_builder::<T>(at.node, at.iox, at.spec)
            .open()
            .map_err(overtaken)
    }
    fn check(at: &At, details: &ServiceDetails<ipc::Service>) -> Result<(), BusError> {
        let Pattern::PublishSubscribe(cfg) = details.static_details.messaging_pattern() else {
            return Err(other_pattern(at.name));
        };
        check_pubsub::<T>(at.name, at.spec, cfg, details.static_details.attributes())
    }
    fn writers(factory: &Self::Factory) -> NodeIds {
        let mut ids = Vec::new();
        factory.dynamic_config().list_publishers(|p| {
            ids.push(p.node_id);
            CallbackProgression::Continue
        });
        ids
    }
}

impl ServiceKind for Event {
    type Factory = EventFactory<ipc::Service>;
    const PATTERN: MessagingPattern = MessagingPattern::Event;
    const WRITES: &'static str = "notifies";
    fn create(at: &At) -> Result<Self::Factory, Overtaken> {
        event_builder(at.node, at.iox, at.spec)
            .create()
            .map_err(overtaken)
    }
    fn open(at: &At) -> Result<Self::Factory, Overtaken> {
        event_builder(at.node, at.iox, at.spec)
            .open()
            .map_err(overtaken)
    }
    fn check(at: &At, details: &ServiceDetails<ipc::Service>) -> Result<(), BusError> {
        let Pattern::Event(cfg) = details.static_details.messaging_pattern() else {
            return Err(other_pattern(at.name));
        };
        check_event(at.name, at.spec, cfg, details.static_details.attributes())
    }
    fn writers(factory: &Self::Factory) -> NodeIds {
        let mut ids = Vec::new();
        factory.dynamic_config().list_notifiers(|n| {
            ids.push(n.node_id);
            CallbackProgression::Continue
        });
        ids
    }
}

/// One look at service `name` of kind `K`: opened and checked if it exists, created if it does
/// not and `create` says so (`Ok(None)` otherwise). On a stream whose one publisher is the set's
/// own process, an existing service that something already writes on is refused.
fn try_service<K: ServiceKind>(
    node: &Node<ipc::Service>,
    name: &str,
    spec: &StreamSpec,
    create: bool,
) -> Look<K::Factory> {
    let iox = iox_name(name)?;
    let at = At {
        node,
        name,
        iox: &iox,
        spec,
    };
    let Some(details) = existing(node, name, K::PATTERN)? else {
        if !create {
            return Ok(Ok(None));
        }
        return Ok(K::create(&at).map(Some));
    };
    K::check(&at, &details)?;
    let factory = match K::open(&at) {
        Ok(f) => f,
        Err(e) => return Ok(Err(e)),
    };
    if spec.max_publishers == 1 {
        refuse_publishers(name, K::WRITES, &K::writers(&factory), &details)?;
    }
    Ok(Ok(Some(factory)))
}

/// How often the claim of one service looks again when another process created or removed it
/// between the look and the creation, and how long it waits between looks.
const CLAIM_ATTEMPTS: u32 = 50;
const CLAIM_RETRY: core::time::Duration = core::time::Duration::from_millis(10);

/// Creates `T`'s services, or opens them where a reader created them first, and checks them.
fn claim<T: OnStream>(node: &Node<ipc::Service>, system: &str) -> Result<Stream<T>, BusError> {
    let spec = T::SPEC;
    let name = service_name(system, &spec);
    let pubsub = with_retries(&name, || try_service::<PubSub<T>>(node, &name, &spec, true))?;
    check_pubsub::<T>(&name, &spec, pubsub.static_config(), pubsub.attributes())?;
    let event = if spec.has_event {
        let ename = event_name(system, &spec);
        let event = with_retries(&ename, || try_service::<Event>(node, &ename, &spec, true))?;
        check_event(&ename, &spec, event.static_config(), event.attributes())?;
        Some(event)
    } else {
        None
    };
    Ok(Stream { pubsub, event })
}

/// Runs `attempt` until it opens or creates the service. Its outer error (a service this set may
/// not run on) ends the claim at once; an overtaken look is retried, [`CLAIM_ATTEMPTS`] times
/// at most.
fn with_retries<F>(name: &str, mut attempt: impl FnMut() -> Look<F>) -> Result<F, BusError> {
    let mut last = String::new();
    for _ in 0..CLAIM_ATTEMPTS {
        match attempt()? {
            Ok(Some(factory)) => return Ok(factory),
            Ok(None) => last = "it vanished".to_owned(),
            Err(e) => last = e,
        }
        std::thread::sleep(CLAIM_RETRY);
    }
    Err(not_created(name, &last))
}

/// A service whose static configuration names another messaging pattern than its name says.
fn other_pattern(name: &str) -> BusError {
    BusError::new(
        name,
        "its static configuration is of another messaging pattern: the service was not created by this set; refusing to run on it".to_owned(),
    )
}

/// Creating or opening `name` kept failing: other processes keep creating and removing it.
fn not_created(name: &str, why: &str) -> BusError {
    BusError::new(
        name,
        format!(
            "cannot create or open it ({why}): another process keeps creating or removing it, so it was not created by this set; refusing to run on it"
        ),
    )
}

/// The details of service `name`, if it exists.
fn existing(
    node: &Node<ipc::Service>,
    name: &str,
    pattern: MessagingPattern,
) -> Result<Option<ServiceDetails<ipc::Service>>, BusError> {
    <ipc::Service as Service>::details(&iox_name(name)?, node.config(), pattern)
        .map_err(|e| BusError::new(name, format!("cannot look the service up: {e:?}")))
}

/// An error if any node `publishers` (which `does` on service `name`: "publishes", "notifies")
/// is there before the set: the set's own process is to be the stream's one publisher.
fn refuse_publishers(
    name: &str,
    does: &str,
    publishers: &[iceoryx2::identifiers::UniqueNodeId],
    details: &ServiceDetails<ipc::Service>,
) -> Result<(), BusError> {
    if publishers.is_empty() {
        return Ok(());
    }
    let who: Vec<String> = publishers
        .iter()
        .map(|id| describe_node(id, details))
        .collect();
    Err(BusError::new(
        name,
        format!(
            "the service already exists and was not created by this set: {} {does} on it, where the set's own process must be the only one; refusing to run on it (stop that process, or give this set another name with --system NAME)",
            who.join(", ")
        ),
    ))
}

/// Node `id` of service `details`, by name, pid and executable where iceoryx2 knows them.
fn describe_node(
    id: &iceoryx2::identifiers::UniqueNodeId,
    details: &ServiceDetails<ipc::Service>,
) -> String {
    use iceoryx2::node::NodeView;
    let nodes = details
        .dynamic_details
        .as_ref()
        .map_or(&[][..], |d| &d.nodes[..]);
    for state in nodes {
        match state {
            NodeState::Alive(view) if view.id() == id => {
                if let Some(d) = view.details() {
                    return format!(
                        "node `{}` (pid {}, {})",
                        d.name().as_str(),
                        d.process_id().value(),
                        d.executable()
                    );
                }
            }
            NodeState::Dead(view) if view.id() == id => {
                return format!("the node {id:?} of a dead process that could not be cleaned up");
            }
            _ => {}
        }
    }
    format!("node {id:?}")
}

/// One static setting of a service that differs from the set's: (key, the set's, the service's).
type Mismatch = (&'static str, String, String);

fn differs<V: PartialEq + core::fmt::Debug>(
    key: &'static str,
    ours: V,
    theirs: V,
) -> Option<Mismatch> {
    (ours != theirs).then(|| (key, format!("{ours:?}"), format!("{theirs:?}")))
}

fn refuse_mismatches(name: &str, mismatches: Vec<Mismatch>) -> Result<(), BusError> {
    if mismatches.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = mismatches
        .iter()
        .map(|(key, ours, theirs)| format!("its {key} is {theirs}, the set's is {ours}"))
        .collect();
    Err(BusError::new(
        name,
        format!(
            "{}: the service was not created by this set with its settings (docs/messages.md); refusing to use it (stop the process that created it, or give this set another name with --system NAME)",
            list.join("; ")
        ),
    ))
}

/// Checks that a publish/subscribe service's static configuration is exactly the set's for `T`.
fn check_pubsub<T: ZeroCopySend + Copy + core::fmt::Debug + 'static>(
    name: &str,
    spec: &StreamSpec,
    cfg: &iceoryx2::service::static_config::publish_subscribe::StaticConfig,
    attributes: &AttributeSet,
) -> Result<(), BusError> {
    let payload = &cfg.message_type_details().payload;
    let user_header = &cfg.message_type_details().user_header;
    let mismatches = [
        differs("max_publishers", spec.max_publishers, cfg.max_publishers()),
        differs("max_subscribers", MAX_SUBSCRIBERS, cfg.max_subscribers()),
        differs("max_nodes", MAX_NODES, cfg.max_nodes()),
        differs(
            "subscriber_max_buffer_size",
            MAX_BUFFER,
            cfg.subscriber_max_buffer_size(),
        ),
        differs(
            "subscriber_max_borrowed_samples",
            MAX_BORROWED_SAMPLES,
            cfg.subscriber_max_borrowed_samples(),
        ),
        differs("history_size", 0, cfg.history_size()),
        differs("enable_safe_overflow", true, cfg.has_safe_overflow()),
        differs("payload size", core::mem::size_of::<T>(), payload.size()),
        differs(
            "payload alignment",
            core::mem::align_of::<T>(),
            payload.alignment(),
        ),
        differs("user header size", 0, user_header.size()),
        differs("attributes", 0, attributes.number_of_attributes()),
    ];
    refuse_mismatches(name, mismatches.into_iter().flatten().collect())
}

/// Checks that an event service's static configuration is exactly the set's.
fn check_event(
    name: &str,
    spec: &StreamSpec,
    cfg: &iceoryx2::service::static_config::event::StaticConfig,
    attributes: &AttributeSet,
) -> Result<(), BusError> {
    let mismatches = [
        differs("max_notifiers", spec.max_publishers, cfg.max_notifiers()),
        differs("max_listeners", MAX_SUBSCRIBERS, cfg.max_listeners()),
        differs("max_nodes", MAX_NODES, cfg.max_nodes()),
        differs("event_id_max_value", EVENT_ID_MAX, cfg.event_id_max_value()),
        differs("deadline", None, cfg.deadline()),
        differs("notifier_created_event", None, cfg.notifier_created_event()),
        differs("notifier_dropped_event", None, cfg.notifier_dropped_event()),
        differs("notifier_dead_event", None, cfg.notifier_dead_event()),
        differs("attributes", 0, attributes.number_of_attributes()),
    ];
    refuse_mismatches(name, mismatches.into_iter().flatten().collect())
}

/// Type-level association of each message with its stream.
pub trait OnStream: ZeroCopySend + Copy + core::fmt::Debug + 'static {
    /// The stream the message travels on.
    const SPEC: StreamSpec;
}

macro_rules! on_stream {
    ($($message:ty => $spec:expr),* $(,)?) => {$(
        impl OnStream for $message {
            const SPEC: StreamSpec = $spec;
        }
    )*};
}

on_stream!(
    JointState => JOINT_STATE,
    Reference => REFERENCE,
    Command => COMMAND,
    Health => HEALTH,
    LinkStatus => LINK,
    Control => CONTROL,
    OperatorLogEntry => OPERATOR_LOG,
);
