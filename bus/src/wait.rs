//! One wait for an event-driven loop: an iceoryx2 [`WaitSet`] on the stream's event and an
//! interval, instead of a timed wait on the listener and a poll of the stop flag. The loop says
//! what it waits for — the next message of one stream, or the interval elapsing (a heartbeat is
//! due when nothing came) — and a signal (SIGINT, SIGTERM) ends the wait at once, as
//! [`Wake::Signal`], so the caller looks at its stop flag only when there is something to see.
//!
//! The wait set is built once, before the loop; each wake-up then costs one `epoll_wait` and, inside
//! iceoryx2 0.10, two small vectors of the triggered descriptors (served by the loop thread's
//! pool, see [`crate::alloc_counter`], never the heap). On an event the step runs before the
//! listener's notifications are read: draining them first put two reads on the socket between the
//! sample and the command (the runner's first version measured 1.24× the sample→command p50 of the
//! listener loop before it; README, *How the shells are built*).

use core::ops::ControlFlow;
use core::time::Duration;

use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;

use crate::PortError;
use crate::ports::Subscriber;
use crate::services::OnStream;

/// Why the loop woke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// The stream's event fired: messages are waiting, and the step takes every one. Its
    /// notifications are drained after the step returns (the step's latency never pays for the
    /// listener's reads), and the step runs again while messages still wait.
    Event,
    /// The interval elapsed.
    Interval,
    /// A signal interrupted the wait: the caller looks at its stop flag.
    Signal,
}

/// Calls `on_wake` at each wake-up — the event of `stream`, every `interval`, a signal — until it
/// breaks, and returns what it broke with. A stream without an event (none is declared for it)
/// wakes only on the interval, and each interval then counts as an [`Wake::Event`] too, so the
/// loop polls it.
pub fn wait_loop<T: OnStream, B>(
    stream: &Subscriber<T>,
    interval: Duration,
    mut on_wake: impl FnMut(Wake) -> ControlFlow<B>,
) -> Result<B, PortError> {
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|_| PortError::Wait)?;
    let listener = stream.listener();
    let event_guard = match listener {
        Some(l) => Some(
            waitset
                .attach_notification(l)
                .map_err(|_| PortError::Wait)?,
        ),
        None => None,
    };
    let interval_guard = waitset
        .attach_interval(interval)
        .map_err(|_| PortError::Wait)?;
    let mut broke: Option<B> = None;
    let mut failed = false;
    loop {
        let mut dispatch = |id: WaitSetAttachmentId<ipc::Service>| {
            let event = event_guard.as_ref().is_some_and(|g| id.has_event_from(g));
            let flow = if event {
                on_event(stream, &mut on_wake)
            } else if id.has_event_from(&interval_guard) {
                let polled = event_guard.is_none();
                match on_wake(Wake::Interval) {
                    ControlFlow::Continue(()) if polled => Ok(on_wake(Wake::Event)),
                    // Messages waiting whose notification never came (a listener the notifier
                    // could not reach while this process was starved): taken now, not never.
                    ControlFlow::Continue(()) => match stream.has_messages() {
                        Ok(true) => on_event(stream, &mut on_wake),
                        Ok(false) => Ok(ControlFlow::Continue(())),
                        Err(_) => Err(()),
                    },
                    flow => Ok(flow),
                }
            } else {
                return CallbackProgression::Continue;
            };
            match flow {
                Ok(ControlFlow::Continue(())) => CallbackProgression::Continue,
                Ok(ControlFlow::Break(b)) => {
                    broke = Some(b);
                    CallbackProgression::Stop
                }
                Err(()) => {
                    failed = true;
                    CallbackProgression::Stop
                }
            }
        };
        let result = waitset
            .wait_and_process_once(&mut dispatch)
            .map_err(|_| PortError::Wait)?;
        if failed {
            return Err(PortError::Wait);
        }
        if let Some(b) = broke.take() {
            return Ok(b);
        }
        if matches!(
            result,
            WaitSetRunResult::Interrupt | WaitSetRunResult::TerminationRequest
        ) && let ControlFlow::Break(b) = on_wake(Wake::Signal)
        {
            return Ok(b);
        }
    }
}

/// The stream's event fired: the step runs first, and only then are the notifications drained,
/// so that the step's latency (sample to command) never pays for the listener's reads. A message
/// that came while the step ran had its notification drained with the others: while messages
/// wait, the step runs again.
fn on_event<T: OnStream, B>(
    stream: &Subscriber<T>,
    on_wake: &mut impl FnMut(Wake) -> ControlFlow<B>,
) -> Result<ControlFlow<B>, ()> {
    loop {
        if let ControlFlow::Break(b) = on_wake(Wake::Event) {
            return Ok(ControlFlow::Break(b));
        }
        stream.drain_notifications().map_err(|_| ())?;
        if !stream.has_messages().map_err(|_| ())? {
            return Ok(ControlFlow::Continue(()));
        }
    }
}
