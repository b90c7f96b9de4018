//! A process's node on the bus and its typed ports. A publisher sends a message and then notifies
//! the stream's event, so a reader sleeping on it wakes at once; a subscriber copies messages out
//! (they are small and plain) and can wait on the event with a timeout.

use core::time::Duration;

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher as IoxPublisher;
use iceoryx2::port::subscriber::Subscriber as IoxSubscriber;
use iceoryx2::prelude::*;

use crate::BusError;
use crate::services::{self, OnStream, Stream};

/// A failure on a port inside the loop: no allocation, just what failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PortError {
    /// Loaning or sending a sample failed.
    #[error("send failed")]
    Send,
    /// Notifying the stream's event failed.
    #[error("notify failed")]
    Notify,
    /// Receiving failed.
    #[error("receive failed")]
    Receive,
    /// Waiting on the stream's event failed.
    #[error("wait failed")]
    Wait,
}

/// The process id of `<system>-<process>` (the node [`Bus::join`] names) if such a node is alive
/// now, from iceoryx2's node registry. Takes milliseconds: never call it from a real-time loop.
pub fn pid_of(system: &str, process: &str) -> Option<u32> {
    use iceoryx2::node::NodeView;
    let name = format!("{system}-{process}");
    let mut found = None;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Alive(view) = &state
            && let Some(d) = view.details()
            && d.name().as_str() == name
        {
            found = Some(d.process_id().value() as u32);
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    found
}

/// One process's node on a system's bus.
pub struct Bus {
    node: Node<ipc::Service>,
    system: String,
}

impl Bus {
    /// Joins system `system` as `process` (the node is `<system>-<process>`). iceoryx2's own
    /// signal handling is disabled: the process installs its own ([`crate::stop::StopFlag`]).
    /// Creating the node also removes what dead nodes of earlier runs left behind.
    pub fn join(system: &str, process: &str) -> Result<Self, BusError> {
        set_log_level(LogLevel::Error);
        let node_name = format!("{system}-{process}");
        let name: NodeName = node_name
            .as_str()
            .try_into()
            .map_err(|e| BusError::new(&node_name, format!("invalid node name: {e:?}")))?;
        let node = NodeBuilder::new()
            .name(&name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| BusError::new(&node_name, format!("cannot create the node: {e:?}")))?;
        Ok(Self {
            node,
            system: system.to_owned(),
        })
    }

    /// The system name.
    pub fn system(&self) -> &str {
        &self.system
    }

    /// The node (for the operator service's ports).
    pub(crate) fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// Removes the shared-memory resources of every dead node (a crashed earlier run). Returns
    /// (cleaned, failed). Takes milliseconds: never call it from a real-time loop.
    pub fn clean_dead_nodes(&self) -> (u64, u64) {
        let state = self.node.try_cleanup_dead_nodes();
        (state.cleanups, state.failed_cleanups)
    }

    /// Creates every service of the system with the set's settings and holds them while the
    /// returned value lives (the launcher's, before any process of the set starts). Refused,
    /// naming the service, if one already exists and was not created by this set: other settings,
    /// or a publisher already on a stream whose one publisher is the set's own process (see
    /// [`services::SetServices`]). Call it after [`Self::clean_dead_nodes`], so that nothing a
    /// crashed run left counts.
    pub fn claim_services(&self) -> Result<services::SetServices, BusError> {
        services::claim_all(&self.node, &self.system)
    }

    fn stream<T: OnStream>(&self) -> Result<Stream<T>, BusError> {
        services::open::<T>(&self.node, &self.system, &T::SPEC)
    }

    /// A publisher of `T` (and the notifier of its event, if the stream has one).
    pub fn publisher<T: OnStream>(&self) -> Result<Publisher<T>, BusError> {
        let stream = self.stream::<T>()?;
        let name = services::service_name(&self.system, &T::SPEC);
        let port = stream
            .pubsub
            .publisher_builder()
            .create()
            .map_err(|e| BusError::new(&name, format!("cannot create a publisher: {e:?}")))?;
        let notifier =
            match &stream.event {
                Some(event) => Some(event.notifier_builder().create().map_err(|e| {
                    BusError::new(&name, format!("cannot create a notifier: {e:?}"))
                })?),
                None => None,
            };
        Ok(Publisher {
            port,
            notifier,
            _stream: stream,
        })
    }

    /// A subscriber of `T` queueing up to `buffer` samples (older ones are overwritten: never
    /// back-pressure), with the listener of its event if the stream has one.
    pub fn subscriber<T: OnStream>(&self, buffer: usize) -> Result<Subscriber<T>, BusError> {
        let stream = self.stream::<T>()?;
        let name = services::service_name(&self.system, &T::SPEC);
        let port = stream
            .pubsub
            .subscriber_builder()
            .buffer_size(buffer.clamp(1, services::MAX_BUFFER))
            .create()
            .map_err(|e| BusError::new(&name, format!("cannot create a subscriber: {e:?}")))?;
        let listener =
            match &stream.event {
                Some(event) => Some(event.listener_builder().create().map_err(|e| {
                    BusError::new(&name, format!("cannot create a listener: {e:?}"))
                })?),
                None => None,
            };
        Ok(Subscriber {
            port,
            listener,
            _stream: stream,
        })
    }
}

/// Sends `T` on its stream.
pub struct Publisher<T: OnStream> {
    port: IoxPublisher<ipc::Service, T, ()>,
    notifier: Option<Notifier<ipc::Service>>,
    _stream: Stream<T>,
}

impl<T: OnStream> Publisher<T> {
    /// Writes `value` into a loaned shared-memory sample, sends it, and wakes the readers.
    pub fn send(&self, value: T) -> Result<(), PortError> {
        self.send_quietly(value)?;
        self.notify()
    }

    /// Sends without waking the readers (for a batch: call [`Self::notify`] once after it).
    pub fn send_quietly(&self, value: T) -> Result<(), PortError> {
        let sample = self.port.loan_uninit().map_err(|_| PortError::Send)?;
        sample
            .write_payload(value)
            .send()
            .map(|_| ())
            .map_err(|_| PortError::Send)
    }

    /// Wakes the readers waiting on the stream's event (no-op for a stream without one).
    pub fn notify(&self) -> Result<(), PortError> {
        if let Some(n) = &self.notifier {
            n.notify().map_err(|_| PortError::Notify)?;
        }
        Ok(())
    }
}

/// Receives `T` from its stream.
pub struct Subscriber<T: OnStream> {
    port: IoxSubscriber<ipc::Service, T, ()>,
    listener: Option<Listener<ipc::Service>>,
    _stream: Stream<T>,
}

impl<T: OnStream> Subscriber<T> {
    /// The oldest queued message, if any.
    pub fn receive(&self) -> Result<Option<T>, PortError> {
        match self.port.receive() {
            Ok(Some(sample)) => Ok(Some(*sample)),
            Ok(None) => Ok(None),
            Err(_) => Err(PortError::Receive),
        }
    }

    /// Whether messages are queued (without taking one).
    pub fn has_messages(&self) -> Result<bool, PortError> {
        self.port.has_samples().map_err(|_| PortError::Receive)
    }

    /// Sleeps until the stream's event fires or `timeout` passes, then drains every pending
    /// notification (else the next wait would return at once). Returns whether it was woken.
    /// A signal (SIGTERM, SIGINT) ends the sleep early, as a wake-up without an event: the caller
    /// then sees its stop flag. A stream without an event just sleeps for `timeout`.
    pub fn wait(&self, timeout: Duration) -> Result<bool, PortError> {
        match &self.listener {
            Some(l) => match l.timed_wait(|_| {}, timeout) {
                Ok(n) => Ok(n > 0),
                Err(ListenerWaitError::InterruptSignal) => Ok(false),
                Err(_) => Err(PortError::Wait),
            },
            None => {
                std::thread::sleep(timeout);
                Ok(false)
            }
        }
    }

    /// The stream's event, if it has one (for [`crate::wait::wait_loop`]).
    pub(crate) fn listener(&self) -> Option<&Listener<ipc::Service>> {
        self.listener.as_ref()
    }

    /// Drains pending notifications without blocking.
    pub fn drain_notifications(&self) -> Result<(), PortError> {
        if let Some(l) = &self.listener {
            match l.try_wait(|_| {}) {
                Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                Err(_) => return Err(PortError::Wait),
            }
        }
        Ok(())
    }
}
