//! The operator's service of a set, `scara/<system>/operator`: iceoryx2 request-response. A
//! client (`scara ctl`) sends an [`OperatorRequest`]; iceoryx2 hands every request to every
//! server of the service, and the process that owns the request's kind answers it with an
//! [`OperatorAnswer`] (accepted, or refused with the reason); the others leave it alone. The
//! plant side owns `estop` and `reset` (it applies the voltage, so the e-stop takes effect there
//! at once); the controller owns `law`. Layouts and settings: `docs/messages.md`.
//!
//! A server takes requests without blocking ([`OperatorServer::take`]): a real-time loop polls it
//! once per tick. A client waits for its answer ([`OperatorClient::ask`]): never in a loop.

use core::time::Duration;
use std::time::Instant;

use iceoryx2::port::client::Client;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::request_response::PortFactory;

use crate::messages::{LAYOUT_VERSION, Role};
use crate::{Bus, BusError, PortError};

/// The suffix of the service's name after `scara/<system>/`.
pub const OPERATOR_SERVICE: &str = "operator";
/// Most servers: the plant side, the controller, the planner, and one more.
pub const MAX_SERVERS: usize = 4;
/// Most clients at once (operators' tools, the terminal UI).
pub const MAX_CLIENTS: usize = 8;
/// Most requests one client may have waiting for their answers.
pub const MAX_ACTIVE_REQUESTS_PER_CLIENT: usize = 4;
/// Most answers queued for one request (one per server).
pub const MAX_RESPONSE_BUFFER: usize = MAX_SERVERS;
/// Most requests one [`OperatorServer::take`] takes: a flood costs a loop at most this many
/// per tick; the rest wait for the next ticks.
pub const MAX_TAKEN_PER_CALL: usize = 4;
/// Bytes of an answer's reason text.
pub const REASON_BYTES: usize = 96;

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

/// Codes of [`OperatorAnswer::verdict`].
pub mod verdict {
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
    /// The tick the request took effect at (the e-stop: the first tick at zero volts; a law
    /// switch: the tick of the first command it shapes).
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
        let end = self
            .reason
            .iter()
            .position(|b| *b == 0)
            .unwrap_or(REASON_BYTES);
        core::str::from_utf8(&self.reason[..end]).unwrap_or("(not UTF-8)")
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

type Factory = PortFactory<ipc::Service, OperatorRequest, (), OperatorAnswer, ()>;

/// Opens the operator service of `bus`'s system with the set's settings (`docs/messages.md`).
fn open(bus: &Bus) -> Result<(Factory, String), BusError> {
    let name = format!("scara/{}/{OPERATOR_SERVICE}", bus.system());
    let service_name: ServiceName = name
        .as_str()
        .try_into()
        .map_err(|e| BusError::new(&name, format!("invalid service name: {e:?}")))?;
    let factory = bus
        .node()
        .service_builder(&service_name)
        .request_response::<OperatorRequest, OperatorAnswer>()
        .max_servers(MAX_SERVERS)
        .max_clients(MAX_CLIENTS)
        .max_nodes(crate::services::MAX_NODES)
        .max_active_requests_per_client(MAX_ACTIVE_REQUESTS_PER_CLIENT)
        .max_response_buffer_size(MAX_RESPONSE_BUFFER)
        .max_loaned_requests(MAX_ACTIVE_REQUESTS_PER_CLIENT)
        .enable_safe_overflow_for_requests(true)
        .enable_safe_overflow_for_responses(true)
        .open_or_create()
        .map_err(|e| BusError::new(&name, format!("{e:?}")))?;
    Ok((factory, name))
}

/// A process's server on the operator service.
pub struct OperatorServer {
    _factory: Factory,
    server: Server<ipc::Service, OperatorRequest, (), OperatorAnswer, ()>,
}

impl OperatorServer {
    /// A server on `bus`'s operator service.
    pub fn new(bus: &Bus) -> Result<Self, BusError> {
        let (factory, name) = open(bus)?;
        let server = factory
            .server_builder()
            .create()
            .map_err(|e| BusError::new(&name, format!("cannot create a server: {e:?}")))?;
        Ok(Self {
            _factory: factory,
            server,
        })
    }

    /// Takes every request that arrived, without blocking: `decide` answers the ones this
    /// process owns (`Some`) and leaves the others (`None`). A request of another layout
    /// version is left alone.
    pub fn take(
        &self,
        mut decide: impl FnMut(&OperatorRequest) -> Option<OperatorAnswer>,
    ) -> Result<(), PortError> {
        for _ in 0..MAX_TAKEN_PER_CALL {
            let Some(active) = self.server.receive().map_err(|_| PortError::Receive)? else {
                break;
            };
            let request = *active.payload();
            if request.layout_version != LAYOUT_VERSION {
                continue;
            }
            if let Some(answer) = decide(&request) {
                // A client that has gone is no failure of the loop.
                let _ = active.send_copy(answer);
            }
        }
        Ok(())
    }
}

/// An operator's client on the operator service (not for a real-time loop: it waits).
pub struct OperatorClient {
    _factory: Factory,
    client: Client<ipc::Service, OperatorRequest, (), OperatorAnswer, ()>,
    name: String,
    seq: u64,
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
        let (factory, name) = open(bus)?;
        let client = factory
            .client_builder()
            .create()
            .map_err(|e| BusError::new(&name, format!("cannot create a client: {e:?}")))?;
        Ok(Self {
            _factory: factory,
            client,
            name,
            seq: 0,
        })
    }

    /// Sends a request of `kind` with `args` and drops it without waiting for an answer (what
    /// a rogue or careless client does; `scara bench flood` measures it). Returns whether the
    /// service took it (a client with too many requests under way is refused by iceoryx2).
    pub fn send_and_forget(&mut self, kind: u32, args: [f64; 4]) -> bool {
        self.seq += 1;
        let request = OperatorRequest {
            layout_version: LAYOUT_VERSION,
            kind,
            seq: self.seq,
            t_sent_ns: crate::clock::monotonic_ns(),
            args,
        };
        self.client.send_copy(request).is_ok()
    }

    /// Sends a request of `kind` with `args` and waits up to `timeout` for the first answer.
    pub fn ask(
        &mut self,
        kind: u32,
        args: [f64; 4],
        timeout: Duration,
    ) -> Result<OperatorAnswer, AskError> {
        self.seq += 1;
        let request = OperatorRequest {
            layout_version: LAYOUT_VERSION,
            kind,
            seq: self.seq,
            t_sent_ns: crate::clock::monotonic_ns(),
            args,
        };
        let pending = self
            .client
            .send_copy(request)
            .map_err(|e| AskError::Bus(format!("{}: sending: {e:?}", self.name)))?;
        if pending.number_of_server_connections() == 0 {
            return Err(AskError::NoServer(self.name.clone()));
        }
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            while let Some(r) = pending
                .receive()
                .map_err(|e| AskError::Bus(format!("{}: receiving: {e:?}", self.name)))?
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
}
