//! The operator's service of a set, `scara/<system>/operator`: iceoryx2 request-response. A
//! client (`scara ctl`) sends an [`OperatorRequest`]; iceoryx2 hands every request to every
//! server of the service, and the process that owns the request's kind answers it with an
//! [`OperatorAnswer`] (accepted, or refused with the reason); the others leave it alone. The
//! plant side owns `estop` and `reset` (it applies the voltage, so the e-stop takes effect there
//! at once). Layouts and settings: `docs/messages.md`.
//!
//! A server takes requests without blocking ([`OperatorServer::take`]): a real-time loop polls it
//! once per tick. A client waits for its answer ([`OperatorClient::ask`]): never in a loop.
//!
//! An answer goes to the asking client only, so every answer is also published, beside its
//! request, as one [`OperatorLogEntry`] on `scara/<system>/operator_log` (publish/subscribe,
//! polled: a recorder reads it), and written to the answering process's log (tracing) by a
//! logging thread of the server: both from inside [`OperatorServer::take`], so every owner logs
//! the same way without a line of its own. Neither allocates nor blocks in the loop: the entry
//! is copied into shared memory (safe overflow: a full or absent reader changes nothing) and
//! into a pre-allocated wait-free ring the logging thread drains. A request nobody owns gets no
//! answer and no entry there; a recorder sees every request with an [`OperatorWatcher`], a
//! server that never answers.

use core::time::Duration;
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Instant;

use iceoryx2::port::backpressure_strategy::BackpressureStrategy;
use iceoryx2::port::client::Client;
use iceoryx2::port::publisher::Publisher as IoxPublisher;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::request_response::PortFactory;

use crate::clock::monotonic_ns;
use crate::messages::{LAYOUT_VERSION, Role};
use crate::services::{self, OnStream, Stream};
use crate::{Bus, BusError, PortError};

/// The suffix of the service's name after `scara/<system>/`.
pub const OPERATOR_SERVICE: &str = "operator";
/// The suffix of the e-stop service's name: `estop` goes there, so that a flood of other
/// requests on the operator service cannot keep it from the plant side (iceoryx2 hands a server
/// its requests client by client in a fixed order, so a client that always has one waiting is
/// served first every time, and a loop that takes a few a tick never reaches the others). A
/// flood of e-stops stops the arm: the safe state. (`reset` stays on the operator service: a
/// flood there can delay it, and the arm stays stopped meanwhile; `scara reset` releases it
/// through the control stream.)
pub const ESTOP_SERVICE: &str = "estop";
/// Most servers of the e-stop service: the plant side, and one spare.
pub const MAX_ESTOP_SERVERS: usize = 2;
/// Most requests waiting on the e-stop service at once: every client's queue full. The plant
/// side takes them all each tick.
pub const MAX_ESTOP_WAITING: usize = MAX_CLIENTS * MAX_ACTIVE_REQUESTS_PER_CLIENT;
/// Most servers: the three loops that own requests (the plant side, the controller, the
/// planner), the two file desks beside them (`run` at the planner, `gains` at the controller)
/// and up to three recorders' [`OperatorWatcher`]s (a monitor with `--record`).
pub const MAX_SERVERS: usize = 8;
/// Most clients at once (operators' tools, the terminal UI).
pub const MAX_CLIENTS: usize = 8;
/// Most requests one client may have waiting for their answers.
pub const MAX_ACTIVE_REQUESTS_PER_CLIENT: usize = 4;
/// Most answers queued for one request (one per server).
pub const MAX_RESPONSE_BUFFER: usize = MAX_SERVERS;
/// Bytes of an answer's reason text.
pub const REASON_BYTES: usize = 96;
/// Most requests one [`OperatorServer::take`] takes: a flood costs a loop at most this many
/// per tick; the rest wait for the next ticks.
pub const MAX_TAKEN_PER_CALL: usize = 4;

/// Codes of [`OperatorRequest::kind`].
pub mod request_kind {
    /// Emergency stop: latched, zero volts at the plant side from the tick it arrives.
    pub const ESTOP: u32 = 1;
    /// Release the e-stop and clear a latched fault (the one semantics of `scara reset`).
    pub const RESET: u32 = 2;
    /// A controlled stop on the path (the planner).
    pub const PAUSE: u32 = 3;
    /// Continue the paused path from where the reference stopped, re-timed (the planner).
    pub const RESUME: u32 = 4;
    /// A straight line from the reference at rest to `args[0..2]` = x, y (m); `args[2]` the
    /// duration (s) or NaN, `args[3]` the tip's speed limit (m/s) or NaN (the planner).
    pub const MOVE_TO: u32 = 5;
    /// Switch the control law: `args[0]` a [`super::law_code`] (the controller).
    pub const LAW: u32 = 6;
    /// `pause` when moving, `resume` when paused (the terminal UI's space bar; the planner).
    pub const PAUSE_OR_RESUME: u32 = 7;
    /// Run a job: `args[0..2]` name its file (`crate::operator_files`; the planner).
    pub const RUN: u32 = 8;
    /// Load new gains for the running law: `args[0..2]` name the file (the controller).
    pub const GAINS: u32 = 9;

    /// The command-line name of a kind.
    pub fn name(kind: u32) -> &'static str {
        match kind {
            ESTOP => "estop",
            RESET => "reset",
            PAUSE => "pause",
            RESUME => "resume",
            MOVE_TO => "move-to",
            LAW => "law",
            PAUSE_OR_RESUME => "pause/resume",
            RUN => "run",
            GAINS => "gains",
            _ => "unknown",
        }
    }
}

/// Codes of a `law` request's `args[0]`.
pub mod law_code {
    /// The next law in the cycle fsmc → smc-two-dead-zones → pd → fsmc.
    pub const NEXT: f64 = 0.0;
    /// The fuzzy sliding-mode controller.
    pub const FSMC: f64 = 1.0;
    /// Sliding-mode control with two dead zones.
    pub const SMC_TWO_DEAD_ZONES: f64 = 2.0;
    /// The PD baseline.
    pub const PD: f64 = 3.0;
}

/// Codes of [`OperatorAnswer::verdict`] and [`OperatorLogEntry::verdict`].
pub mod verdict {
    /// No answer: an [`super::OperatorLogEntry`] of a request as a recorder saw it.
    pub const NONE: u32 = 0;
    /// Done, or under way.
    pub const ACCEPTED: u32 = 1;
    /// Not done: the reason says why.
    pub const REFUSED: u32 = 2;
}

/// An operator's request.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("scara::OperatorRequest")]
#[repr(C)]
pub struct OperatorRequest {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// [`request_kind`] code.
    pub kind: u32,
    /// The client's request number (its answer carries it back).
    pub seq: u64,
    /// When the client sent it.
    pub t_sent_ns: u64,
    /// The kind's arguments (none yet for `estop` and `reset`), 0 when unused.
    pub args: [f64; 4],
}

/// The answer of the process that owns a request.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("scara::OperatorAnswer")]
#[repr(C)]
pub struct OperatorAnswer {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// The [`Role`] code of the process that answers.
    pub role: u32,
    /// The request's `seq`.
    pub seq: u64,
    /// The tick the request took effect at (the e-stop: the first tick at zero volts).
    pub tick: u64,
    /// When the server took the request.
    pub t_arrived_ns: u64,
    /// When it answered.
    pub t_answered_ns: u64,
    /// [`verdict`] code.
    pub verdict: u32,
    /// The request's kind, echoed.
    pub kind: u32,
    /// What was done, or why not: UTF-8, padded with zero bytes.
    pub reason: [u8; REASON_BYTES],
}

impl Default for OperatorAnswer {
    fn default() -> Self {
        Self {
            layout_version: LAYOUT_VERSION,
            role: 0,
            seq: 0,
            tick: 0,
            t_arrived_ns: 0,
            t_answered_ns: 0,
            verdict: 0,
            kind: 0,
            reason: [0; REASON_BYTES],
        }
    }
}

impl OperatorAnswer {
    /// An answer of `role` to `request`, with `reason` cut to [`REASON_BYTES`] at a character
    /// boundary. No allocation: a real-time loop builds it.
    pub fn new(role: Role, request: &OperatorRequest, accepted: bool, reason: &str) -> Self {
        let mut a = Self {
            role: role as u32,
            seq: request.seq,
            kind: request.kind,
            verdict: if accepted {
                verdict::ACCEPTED
            } else {
                verdict::REFUSED
            },
            ..Self::default()
        };
        let mut n = reason.len().min(REASON_BYTES);
        while !reason.is_char_boundary(n) {
            n -= 1;
        }
        a.reason[..n].copy_from_slice(&reason.as_bytes()[..n]);
        a
    }

    /// The same with `reason` formatted in place, cut at [`REASON_BYTES`] on a character
    /// boundary: no allocation, so a loop can say why with numbers in it.
    pub fn formatted(
        role: Role,
        request: &OperatorRequest,
        accepted: bool,
        reason: core::fmt::Arguments<'_>,
    ) -> Self {
        let mut a = Self::new(role, request, accepted, "");
        let mut w = ReasonWriter {
            buf: &mut a.reason,
            len: 0,
        };
        // A reason longer than the field is cut, which is no error.
        let _ = core::fmt::write(&mut w, reason);
        a
    }

    /// Whether it was accepted.
    pub fn accepted(&self) -> bool {
        self.verdict == verdict::ACCEPTED
    }

    /// The reason text.
    pub fn reason_text(&self) -> &str {
        reason_text(&self.reason)
    }
}

/// Writes into an answer's reason field, keeping whole characters, dropping what does not fit.
struct ReasonWriter<'a> {
    buf: &'a mut [u8; REASON_BYTES],
    len: usize,
}

impl core::fmt::Write for ReasonWriter<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let room = REASON_BYTES - self.len;
        let mut n = s.len().min(room);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        self.buf[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        if n < s.len() {
            return Err(core::fmt::Error);
        }
        Ok(())
    }
}

/// One request and its answer, as the answering server logs them on
/// `scara/<system>/operator_log` (and a recorder's request alone, as it saw it: `verdict` 0).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("scara::OperatorLogEntry")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[repr(C)]
pub struct OperatorLogEntry {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// The request's kind: [`request_kind`] code.
    pub kind: u32,
    /// The request's number (per client).
    pub seq: u64,
    /// When the client sent the request.
    pub t_sent_ns: u64,
    /// The request's arguments (see `kind`; NaN for an option not given, 0 when unused).
    pub args: [f64; 4],
    /// The process that answered: [`Role`] code (a recorder's entry: the monitor's).
    pub role: u32,
    /// The answer: [`verdict`] code (0: no answer, the request as a recorder saw it).
    pub verdict: u32,
    /// The tick the request took effect at (an e-stop: the first tick at zero volts; 0 without
    /// an answer).
    pub tick: u64,
    /// When the server (or the recorder) took the request.
    pub t_arrived_ns: u64,
    /// When it was answered (0 without an answer).
    pub t_answered_ns: u64,
    /// What was done, or why not: UTF-8, padded with zero bytes (empty without an answer).
    #[cfg_attr(feature = "schema", schemars(with = "String"))]
    pub reason: [u8; REASON_BYTES],
}

impl Default for OperatorLogEntry {
    fn default() -> Self {
        Self::seen(&OperatorRequest::default(), Role::Monitor, 0)
    }
}

impl OperatorLogEntry {
    /// `request` and its `answer`.
    pub fn answered(request: &OperatorRequest, answer: &OperatorAnswer) -> Self {
        Self {
            layout_version: LAYOUT_VERSION,
            kind: request.kind,
            seq: request.seq,
            t_sent_ns: request.t_sent_ns,
            args: request.args,
            role: answer.role,
            verdict: answer.verdict,
            tick: answer.tick,
            t_arrived_ns: answer.t_arrived_ns,
            t_answered_ns: answer.t_answered_ns,
            reason: answer.reason,
        }
    }

    /// `request` as `role` saw it at `t_arrived_ns`, without an answer.
    pub fn seen(request: &OperatorRequest, role: Role, t_arrived_ns: u64) -> Self {
        Self {
            layout_version: LAYOUT_VERSION,
            kind: request.kind,
            seq: request.seq,
            t_sent_ns: request.t_sent_ns,
            args: request.args,
            role: role as u32,
            verdict: verdict::NONE,
            tick: 0,
            t_arrived_ns,
            t_answered_ns: 0,
            reason: [0; REASON_BYTES],
        }
    }

    /// Whether it carries an answer.
    pub fn is_answer(&self) -> bool {
        self.verdict != verdict::NONE
    }

    /// Whether it is `request`'s (same kind, number and sending time).
    pub fn is_of(&self, request: &OperatorRequest) -> bool {
        (self.kind, self.seq, self.t_sent_ns) == (request.kind, request.seq, request.t_sent_ns)
    }

    /// Whether `other` is an entry of the same request (same kind, number and sending time).
    pub fn same_request(&self, other: &Self) -> bool {
        (self.kind, self.seq, self.t_sent_ns) == (other.kind, other.seq, other.t_sent_ns)
    }

    /// The reason text.
    pub fn reason_text(&self) -> &str {
        reason_text(&self.reason)
    }

    /// "accepted", "refused" or "no answer".
    pub fn verdict_name(&self) -> &'static str {
        match self.verdict {
            verdict::ACCEPTED => "accepted",
            verdict::REFUSED => "refused",
            verdict::NONE => "no answer",
            _ => "unknown verdict",
        }
    }
}

/// The text of a zero-padded reason.
fn reason_text(reason: &[u8; REASON_BYTES]) -> &str {
    let end = reason.iter().position(|b| *b == 0).unwrap_or(REASON_BYTES);
    core::str::from_utf8(&reason[..end]).unwrap_or("(not UTF-8)")
}

type Factory = PortFactory<ipc::Service, OperatorRequest, (), OperatorAnswer, ()>;

/// Which of the two services.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Channel {
    /// `scara/<system>/operator`: every request but `estop`.
    Operator,
    /// `scara/<system>/estop`: `estop`, served by the plant side only.
    EStop,
}

impl Channel {
    /// The channel a request of `kind` goes on.
    fn of(kind: u32) -> Self {
        match kind {
            request_kind::ESTOP => Channel::EStop,
            _ => Channel::Operator,
        }
    }

    fn suffix(self) -> &'static str {
        match self {
            Channel::Operator => OPERATOR_SERVICE,
            Channel::EStop => ESTOP_SERVICE,
        }
    }

    fn max_servers(self) -> usize {
        match self {
            Channel::Operator => MAX_SERVERS,
            Channel::EStop => MAX_ESTOP_SERVERS,
        }
    }
}

/// `scara/<system>/<suffix>` as an iceoryx2 service name, and as text for errors.
pub(crate) fn service_name(bus: &Bus, suffix: &str) -> Result<(ServiceName, String), BusError> {
    let name = format!("scara/{}/{suffix}", bus.system());
    let service_name = name
        .as_str()
        .try_into()
        .map_err(|e| BusError::new(&name, format!("invalid service name: {e:?}")))?;
    Ok((service_name, name))
}

/// Opens one of the two services of `bus`'s system with the set's settings
/// (`docs/messages.md`).
fn open_channel(bus: &Bus, channel: Channel) -> Result<(Factory, String), BusError> {
    let (service_name, name) = service_name(bus, channel.suffix())?;
    let factory = bus
        .node()
        .service_builder(&service_name)
        .request_response::<OperatorRequest, OperatorAnswer>()
        .max_servers(channel.max_servers())
        .max_clients(MAX_CLIENTS)
        .max_nodes(crate::services::MAX_NODES)
        .max_active_requests_per_client(MAX_ACTIVE_REQUESTS_PER_CLIENT)
        .max_response_buffer_size(channel.max_servers())
        .max_loaned_requests(MAX_ACTIVE_REQUESTS_PER_CLIENT)
        .enable_safe_overflow_for_requests(true)
        .enable_safe_overflow_for_responses(true)
        .open_or_create()
        .map_err(|e| BusError::new(&name, format!("{e:?}")))?;
    Ok((factory, name))
}

type OperatorServerPort = Server<ipc::Service, OperatorRequest, (), OperatorAnswer, ()>;

/// A server on `bus`'s operator service, with the service's factory that must outlive it.
fn open_server(bus: &Bus) -> Result<(Factory, OperatorServerPort), BusError> {
    open_channel_server(bus, Channel::Operator)
}

/// A server on one of the two services, with its factory.
fn open_channel_server(
    bus: &Bus,
    channel: Channel,
) -> Result<(Factory, OperatorServerPort), BusError> {
    let (factory, name) = open_channel(bus, channel)?;
    let server = factory
        .server_builder()
        .create()
        .map_err(|e| BusError::new(&name, format!("cannot create a server: {e:?}")))?;
    Ok((factory, server))
}

/// A process's server on the operator service. Each answer it sends is also logged: published
/// on `scara/<system>/operator_log` and written to the process's log by the server's logging
/// thread (see the module doc).
pub struct OperatorServer {
    _factory: Factory,
    server: OperatorServerPort,
    /// The plant side's server on the e-stop service, taken whole before the operator service.
    estop: Option<(Factory, OperatorServerPort)>,
    log: AnswerLog,
}

impl OperatorServer {
    /// A server on `bus`'s operator service, with its publisher on the operator log and its
    /// logging thread (which leaves real-time scheduling and core pinning at once, should the
    /// caller hold them already).
    pub fn new(bus: &Bus) -> Result<Self, BusError> {
        let (factory, server) = open_server(bus)?;
        Ok(Self {
            _factory: factory,
            server,
            estop: None,
            log: AnswerLog::new(bus)?,
        })
    }

    /// The plant side's server: [`Self::new`], and a server on the e-stop service, whose
    /// requests [`Self::take_estops`] takes, all of them each call (at most
    /// [`MAX_ESTOP_WAITING`]): an e-stop is taken at the first poll after it arrives, whatever
    /// floods the operator service.
    pub fn for_plant_side(bus: &Bus) -> Result<Self, BusError> {
        let mut s = Self::new(bus)?;
        s.estop = Some(open_channel_server(bus, Channel::EStop)?);
        Ok(s)
    }

    /// Takes the requests that arrived, at most [`MAX_TAKEN_PER_CALL`], without blocking:
    /// `decide` answers the ones this process owns (`Some`) and leaves the others (`None`). A
    /// request of another layout version is left alone. An answer whose `t_arrived_ns` or `t_answered_ns` `decide` left
    /// at 0 gets the time the request was taken, or the time it is sent. Each answer goes to its
    /// client, then to the operator log with its request (no allocation, never blocking).
    pub fn take(
        &self,
        mut decide: impl FnMut(&OperatorRequest) -> Option<OperatorAnswer>,
    ) -> Result<(), PortError> {
        self.take_from(&self.server, MAX_TAKEN_PER_CALL, &mut decide)
    }

    /// The plant side's server ([`Self::for_plant_side`]): takes every request waiting on the
    /// e-stop service (at most [`MAX_ESTOP_WAITING`]), as [`Self::take`] does; nothing for
    /// another server.
    pub fn take_estops(
        &self,
        mut decide: impl FnMut(&OperatorRequest) -> Option<OperatorAnswer>,
    ) -> Result<(), PortError> {
        match &self.estop {
            Some((_, estop)) => self.take_from(estop, MAX_ESTOP_WAITING, &mut decide),
            None => Ok(()),
        }
    }

    /// Takes at most `most` requests from `server` ([`Self::take`]).
    fn take_from(
        &self,
        server: &OperatorServerPort,
        most: usize,
        decide: &mut impl FnMut(&OperatorRequest) -> Option<OperatorAnswer>,
    ) -> Result<(), PortError> {
        for _ in 0..most {
            let Some(active) = server.receive().map_err(|_| PortError::Receive)? else {
                break;
            };
            let t_taken_ns = monotonic_ns();
            let request = *active.payload();
            if request.layout_version != LAYOUT_VERSION {
                continue;
            }
            if let Some(mut answer) = decide(&request) {
                if answer.t_arrived_ns == 0 {
                    answer.t_arrived_ns = t_taken_ns;
                }
                if answer.t_answered_ns == 0 {
                    answer.t_answered_ns = monotonic_ns();
                }
                // A client that has gone is no failure of the loop.
                let _ = active.send_copy(answer);
                self.log
                    .record(&OperatorLogEntry::answered(&request, &answer));
            }
        }
        Ok(())
    }

    /// Answers not published on the operator log (its publisher could not loan a sample) and
    /// not written to the process's log (the logging thread's ring was full), so far.
    pub fn unlogged(&self) -> (u64, u64) {
        (
            self.log.counts.unpublished.load(Ordering::Relaxed),
            self.log.counts.dropped.load(Ordering::Relaxed),
        )
    }
}

/// Entries the logging thread of a server can have outstanding.
pub const LOG_RING: usize = 64;

/// What a server's log could not take.
#[derive(Debug, Default)]
struct LogCounts {
    unpublished: AtomicU64,
    dropped: AtomicU64,
}

/// A server's operator log: its publisher, and the ring to its logging thread.
struct AnswerLog {
    publisher: IoxPublisher<ipc::Service, OperatorLogEntry, ()>,
    _stream: Stream<OperatorLogEntry>,
    /// The loop's end of the ring: locked with `try_lock` only (it never waits), and never
    /// contended (the server takes requests on one thread). `None` once the server is dropped.
    ring: Mutex<Option<rtrb::Producer<OperatorLogEntry>>>,
    counts: Arc<LogCounts>,
    thread: Option<JoinHandle<()>>,
}

impl AnswerLog {
    fn new(bus: &Bus) -> Result<Self, BusError> {
        let spec = OperatorLogEntry::SPEC;
        let name = services::service_name(bus.system(), &spec);
        let stream = services::open::<OperatorLogEntry>(bus.node(), bus.system(), &spec)?;
        let publisher = stream
            .pubsub
            .publisher_builder()
            // Safe overflow already overwrites a full reader's oldest entry; this says it again
            // for the case it would not: the entry is dropped, the loop never waits.
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| BusError::new(&name, format!("cannot create a publisher: {e:?}")))?;
        let (producer, consumer) = rtrb::RingBuffer::new(LOG_RING);
        let counts = Arc::new(LogCounts::default());
        let thread = {
            let counts = Arc::clone(&counts);
            std::thread::Builder::new()
                .name("operator-log".to_owned())
                .spawn(move || write_log(consumer, &counts))
                .map_err(|e| {
                    BusError::new(&name, format!("cannot start its logging thread: {e}"))
                })?
        };
        Ok(Self {
            publisher,
            _stream: stream,
            ring: Mutex::new(Some(producer)),
            counts,
            thread: Some(thread),
        })
    }

    /// Publishes `entry` and hands it to the logging thread: no allocation, no waiting.
    fn record(&self, entry: &OperatorLogEntry) {
        let published = match self.publisher.loan_uninit() {
            Ok(sample) => sample.write_payload(*entry).send().is_ok(),
            Err(_) => false,
        };
        if !published {
            self.counts.unpublished.fetch_add(1, Ordering::Relaxed);
        }
        let pushed = match self.ring.try_lock() {
            Ok(mut ring) => ring.as_mut().is_some_and(|p| p.push(*entry).is_ok()),
            Err(_) => false,
        };
        if !pushed {
            self.counts.dropped.fetch_add(1, Ordering::Relaxed);
        }
        if let Some(t) = &self.thread {
            t.thread().unpark();
        }
    }
}

impl Drop for AnswerLog {
    fn drop(&mut self) {
        // Closing the ring ends the thread once it has written what is left.
        if let Ok(ring) = self.ring.get_mut() {
            ring.take();
        }
        if let Some(t) = self.thread.take() {
            t.thread().unpark();
            let _ = t.join();
        }
    }
}

/// The logging thread of a server: one line per answer, until the ring is closed.
fn write_log(mut consumer: rtrb::Consumer<OperatorLogEntry>, counts: &LogCounts) {
    crate::realtime::leave_realtime();
    loop {
        while let Ok(e) = consumer.pop() {
            log_entry(&e);
        }
        if consumer.is_abandoned() {
            while let Ok(e) = consumer.pop() {
                log_entry(&e);
            }
            break;
        }
        std::thread::park_timeout(Duration::from_millis(250));
    }
    let unpublished = counts.unpublished.load(Ordering::Relaxed);
    let dropped = counts.dropped.load(Ordering::Relaxed);
    if unpublished + dropped > 0 {
        tracing::warn!(
            "operator: {unpublished} answers not published on the operator log, {dropped} not written to this log (its ring was full)"
        );
    }
}

/// One request and its answer, as the log line of the process that answered.
pub fn log_line(e: &OperatorLogEntry) -> String {
    let name = request_kind::name(e.kind);
    let args = match e.kind {
        request_kind::MOVE_TO | request_kind::LAW => format!(" {:?}", e.args),
        _ => String::new(),
    };
    let who = Role::from_code(e.role).map_or("?", Role::name);
    if !e.is_answer() {
        return format!(
            "operator: {name}{args} (request {}): seen by the {who}, no answer",
            e.seq
        );
    }
    format!(
        "operator: {name}{args} (request {}) {} by the {who} at tick {}: {} ({} us from sent to answered)",
        e.seq,
        e.verdict_name(),
        e.tick,
        e.reason_text(),
        e.t_answered_ns.saturating_sub(e.t_sent_ns) / 1000
    )
}

fn log_entry(e: &OperatorLogEntry) {
    let line = log_line(e);
    if e.verdict == verdict::ACCEPTED {
        tracing::info!("{line}");
    } else {
        tracing::warn!("{line}");
    }
}

/// A server that never answers: a recorder's view of every request of the set, those nobody
/// owns included (iceoryx2 hands every request to every server). Not for a real-time loop.
pub struct OperatorWatcher {
    _factory: Factory,
    server: OperatorServerPort,
}

impl OperatorWatcher {
    /// A watcher on `bus`'s operator service (one of its [`MAX_SERVERS`]).
    pub fn new(bus: &Bus) -> Result<Self, BusError> {
        let (factory, server) = open_server(bus)?;
        Ok(Self {
            _factory: factory,
            server,
        })
    }

    /// Hands every request that arrived to `seen`, without answering it and without blocking.
    /// A request of another layout version is left alone.
    pub fn take(&self, mut seen: impl FnMut(&OperatorRequest)) -> Result<(), PortError> {
        while let Some(active) = self.server.receive().map_err(|_| PortError::Receive)? {
            let request = *active.payload();
            if request.layout_version == LAYOUT_VERSION {
                seen(&request);
            }
        }
        Ok(())
    }
}

/// An operator's client on the operator service (not for a real-time loop: it waits).
type OperatorClientPort = Client<ipc::Service, OperatorRequest, (), OperatorAnswer, ()>;

/// A client's port on one of the two services, with its factory and name.
struct ClientPort {
    _factory: Factory,
    client: OperatorClientPort,
    name: String,
}

impl ClientPort {
    fn new(bus: &Bus, channel: Channel) -> Result<Self, BusError> {
        let (factory, name) = open_channel(bus, channel)?;
        let client = factory
            .client_builder()
            .create()
            .map_err(|e| BusError::new(&name, format!("cannot create a client: {e:?}")))?;
        Ok(Self {
            _factory: factory,
            client,
            name,
        })
    }
}

/// An operator's client: `estop` goes on the e-stop service, every other request on the
/// operator service.
pub struct OperatorClient {
    operator: ClientPort,
    estop: ClientPort,
    seq: u64,
    last: Option<OperatorRequest>,
}

/// Why a request got no answer.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AskError {
    /// No server is on the service: no set of that name runs.
    #[error("no process of the set serves {0}")]
    NoServer(String),
    /// Servers are there, but none owning the request answered in time.
    #[error("no answer within {0:?}")]
    NoAnswer(Duration),
    /// The bus failed.
    #[error("{0}")]
    Bus(String),
}

impl OperatorClient {
    /// A client on `bus`'s operator service.
    pub fn new(bus: &Bus) -> Result<Self, BusError> {
        Ok(Self {
            operator: ClientPort::new(bus, Channel::Operator)?,
            estop: ClientPort::new(bus, Channel::EStop)?,
            seq: 0,
            last: None,
        })
    }

    /// The port a request of `kind` goes on.
    fn port(&self, kind: u32) -> &ClientPort {
        match Channel::of(kind) {
            Channel::Operator => &self.operator,
            Channel::EStop => &self.estop,
        }
    }

    /// The last request sent (to tell its entry on the operator log from others').
    pub fn last_sent(&self) -> Option<OperatorRequest> {
        self.last
    }

    /// The next request of `kind` with `args`, numbered and stamped now (kept as the last sent).
    fn next_request(&mut self, kind: u32, args: [f64; 4]) -> OperatorRequest {
        self.seq += 1;
        let request = OperatorRequest {
            layout_version: LAYOUT_VERSION,
            kind,
            seq: self.seq,
            t_sent_ns: crate::clock::monotonic_ns(),
            args,
        };
        self.last = Some(request);
        request
    }

    /// Sends a request of `kind` with `args` and drops it without waiting for an answer (what
    /// a rogue or careless client does; `scara bench flood` measures it). Returns whether the
    /// service took it (a client with too many requests under way is refused by iceoryx2).
    pub fn send_and_forget(&mut self, kind: u32, args: [f64; 4]) -> bool {
        let request = self.next_request(kind, args);
        self.port(kind).client.send_copy(request).is_ok()
    }

    /// Sends a request of `kind` with `args` and waits up to `timeout` for the first answer.
    pub fn ask(
        &mut self,
        kind: u32,
        args: [f64; 4],
        timeout: Duration,
    ) -> Result<OperatorAnswer, AskError> {
        let request = self.next_request(kind, args);
        let port = self.port(kind);
        let pending = port
            .client
            .send_copy(request)
            .map_err(|e| AskError::Bus(format!("{}: sending: {e:?}", port.name)))?;
        if pending.number_of_server_connections() == 0 {
            return Err(AskError::NoServer(port.name.clone()));
        }
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            while let Some(r) = pending
                .receive()
                .map_err(|e| AskError::Bus(format!("{}: receiving: {e:?}", port.name)))?
            {
                let a = *r.payload();
                if a.layout_version == LAYOUT_VERSION && a.seq == request.seq {
                    return Ok(a);
                }
            }
            std::thread::sleep(Duration::from_micros(500));
        }
        Err(AskError::NoAnswer(timeout))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_formatted_reason_is_written_in_place_and_cut_on_a_character_boundary() {
        let request = OperatorRequest {
            kind: request_kind::MOVE_TO,
            seq: 7,
            ..OperatorRequest::default()
        };
        let a = OperatorAnswer::formatted(
            Role::Planner,
            &request,
            false,
            format_args!("θ{} = {:.3} rad", 1, 1.23456),
        );
        assert_eq!(a.reason_text(), "θ1 = 1.235 rad");
        assert_eq!(
            (a.seq, a.kind, a.accepted()),
            (7, request_kind::MOVE_TO, false)
        );
        // 95 ASCII bytes, then a 2-byte θ that does not fit: cut before it.
        let long = OperatorAnswer::formatted(
            Role::Planner,
            &request,
            true,
            format_args!("{}θ", "x".repeat(95)),
        );
        assert_eq!(long.reason_text(), "x".repeat(95));
    }

    fn request(kind: u32, seq: u64) -> OperatorRequest {
        OperatorRequest {
            layout_version: LAYOUT_VERSION,
            kind,
            seq,
            t_sent_ns: 1_000_000,
            args: [0.3, 0.1, f64::NAN, f64::NAN],
        }
    }

    #[test]
    fn the_log_line_says_the_request_the_verdict_the_tick_and_the_reason() {
        let r = request(request_kind::ESTOP, 3);
        let mut a = OperatorAnswer::new(Role::Plant, &r, true, "e-stop latched");
        a.tick = 42;
        a.t_answered_ns = 1_250_000;
        assert_eq!(
            log_line(&OperatorLogEntry::answered(&r, &a)),
            "operator: estop (request 3) accepted by the plant at tick 42: e-stop latched (250 us from sent to answered)"
        );
        let r = request(request_kind::MOVE_TO, 4);
        let a = OperatorAnswer::new(Role::Planner, &r, false, "out of reach");
        let line = log_line(&OperatorLogEntry::answered(&r, &a));
        assert!(
            line.starts_with(
                "operator: move-to [0.3, 0.1, NaN, NaN] (request 4) refused by the planner at tick 0: out of reach"
            ),
            "{line}"
        );
        let seen = OperatorLogEntry::seen(&request(request_kind::PAUSE, 5), Role::Monitor, 9);
        assert_eq!(
            log_line(&seen),
            "operator: pause (request 5): seen by the monitor, no answer"
        );
        assert!(!seen.is_answer() && seen.reason_text().is_empty());
    }

    #[test]
    fn the_layouts_are_pinned_for_layout_version_1() {
        use core::mem::{align_of, offset_of, size_of};
        assert_eq!(LAYOUT_VERSION, 1);
        assert_eq!(
            (size_of::<OperatorRequest>(), align_of::<OperatorRequest>()),
            (56, 8)
        );
        assert_eq!(
            (size_of::<OperatorAnswer>(), align_of::<OperatorAnswer>()),
            (144, 8)
        );
        assert_eq!(
            (
                size_of::<OperatorLogEntry>(),
                align_of::<OperatorLogEntry>()
            ),
            (184, 8)
        );
        assert_eq!(offset_of!(OperatorLogEntry, role), 56);
        assert_eq!(offset_of!(OperatorLogEntry, reason), 88);
    }

    #[test]
    fn an_entry_is_its_request_and_its_answer() {
        let r = request(request_kind::LAW, 9);
        let mut a = OperatorAnswer::new(Role::Controller, &r, true, "law pd");
        (a.tick, a.t_arrived_ns, a.t_answered_ns) = (7, 11, 12);
        let e = OperatorLogEntry::answered(&r, &a);
        assert_eq!((e.kind, e.seq, e.t_sent_ns), (r.kind, r.seq, r.t_sent_ns));
        assert_eq!(e.args.map(f64::to_bits), r.args.map(f64::to_bits));
        assert_eq!(
            (e.role, e.verdict, e.tick),
            (Role::Controller as u32, verdict::ACCEPTED, 7)
        );
        assert_eq!((e.t_arrived_ns, e.t_answered_ns), (11, 12));
        assert_eq!(e.reason, a.reason);
        assert!(e.is_answer() && e.is_of(&r));
    }
}
