//! The controller's desk on the operator service (`bus::operator`): it owns `law`
//! (`scara ctl law fsmc|smc-two-dead-zones|pd|next`). Polled once per tick by the controller,
//! after the tick's command is sent (the loop's latency is spent by then), so a switch taken
//! after the command of tick k shapes the command of tick k + 1 on: that tick is the answer's.
//! The switch itself is the core's ([`controller::Controller::switch_law`]): bumpless, every law
//! built at start, nothing allocated.
//!
//! Refused, with the reason: an unknown law code, the law already running, and any switch while
//! the joint states say `ESTOPPED` (while e-stopped everything but the reset is refused). Every
//! switch, refusal and transfer goes to the loop log. The answers' texts are written into the
//! answer's fixed buffer (no allocation in the loop).

use std::fmt::Write as _;

use bus::PortError;
use bus::clock::monotonic_ns;
use bus::messages::Role;
use bus::operator::{OperatorAnswer, OperatorRequest, OperatorServer, REASON_BYTES, request_kind};
use controller::{Controller, Law};

use super::loop_log::{LoopEvent, LoopLog};

/// Why a `law` request was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// The joint states say `ESTOPPED`.
    EStopped,
    /// `args[0]` is no law code.
    UnknownCode,
    /// The law asked for runs already.
    AlreadyRunning(Law),
}

impl Refusal {
    /// The answer's text.
    pub fn reason(self) -> &'static str {
        match self {
            Self::EStopped => {
                "e-stop latched: everything but `scara ctl reset` is refused until it is released"
            }
            Self::UnknownCode => {
                "unknown law code: expected 0 next, 1 fsmc, 2 smc-two-dead-zones, 3 pd"
            }
            Self::AlreadyRunning(Law::Fsmc) => "already running fsmc: nothing to switch",
            Self::AlreadyRunning(Law::SmcTwoDeadZones) => {
                "already running smc-two-dead-zones: nothing to switch"
            }
            Self::AlreadyRunning(Law::Pd) => "already running pd: nothing to switch",
        }
    }
}

/// The law a `law` request's `args[0]` asks for while `running` runs: 0 the next of the cycle,
/// 1-3 a law's code ([`Law::code`], `bus::operator::law_code`).
pub fn decide(code: f64, running: Law, estopped: bool) -> Result<Law, Refusal> {
    if estopped {
        return Err(Refusal::EStopped);
    }
    let asked = if code == 0.0 {
        running.next()
    } else if code.fract() == 0.0 && (1.0..=255.0).contains(&code) {
        Law::from_code(code as u8).ok_or(Refusal::UnknownCode)?
    } else {
        return Err(Refusal::UnknownCode);
    };
    if asked == running {
        return Err(Refusal::AlreadyRunning(running));
    }
    Ok(asked)
}

/// What the desk is lent for one tick.
pub struct LawDesk<'a> {
    /// The controller core.
    pub law: &'a mut Controller,
    /// Whether the newest joint state says `ESTOPPED`.
    pub estopped: bool,
    /// The tick of the command just sent: a switch shapes the next one on.
    pub tick: u64,
    /// The loop's log.
    pub log: &'a mut LoopLog,
    /// Switches taken (the heartbeat's counter).
    pub switches: &'a mut u64,
}

/// Takes the operator's requests that arrived and answers the `law` ones.
pub fn serve(server: &OperatorServer, desk: LawDesk<'_>) -> Result<(), PortError> {
    let LawDesk {
        law,
        estopped,
        tick,
        log,
        switches,
    } = desk;
    server.take(|request| {
        if request.kind != request_kind::LAW {
            return None;
        }
        let t_arrived_ns = monotonic_ns();
        let decided = decide(request.args[0], law.law(), estopped)
            .and_then(|to| law.switch_law(to).map_err(|_| Refusal::AlreadyRunning(to)));
        let mut a = match decided {
            Ok(switch) => {
                *switches += 1;
                let effective = tick + 1;
                log.push(LoopEvent::LawSwitched {
                    tick: effective,
                    seq: request.seq,
                    from: switch.from,
                    to: switch.to,
                });
                let mut text = Text::default();
                let _ = write!(
                    text,
                    "switched from {} to {} from the command of tick {effective} on, bumpless",
                    switch.from, switch.to
                );
                let mut a = OperatorAnswer::new(Role::Controller, request, true, text.as_str());
                a.tick = effective;
                a
            }
            Err(refusal) => {
                log.push(LoopEvent::LawRefused {
                    tick,
                    seq: request.seq,
                    reason: refusal.reason(),
                });
                refused(request, tick, refusal)
            }
        };
        a.t_arrived_ns = t_arrived_ns;
        a.t_answered_ns = monotonic_ns();
        Some(a)
    })
}

fn refused(request: &OperatorRequest, tick: u64, refusal: Refusal) -> OperatorAnswer {
    let mut a = OperatorAnswer::new(Role::Controller, request, false, refusal.reason());
    a.tick = tick;
    a
}

/// The transfer's start and end, for the loop log: `since` is the tick the transfer under way
/// began at; `transfer` and `law_code` are what the command of `tick` says (its `LAW_TRANSFER`
/// flag and `law` byte).
pub fn note_transfer(
    transfer: bool,
    law_code: u8,
    law: &Controller,
    tick: u64,
    since: &mut Option<u64>,
    log: &mut LoopLog,
) {
    match (transfer, *since) {
        (true, None) => {
            *since = Some(tick);
            if let Some(t) = law.transfer() {
                log.push(LoopEvent::LawTransferStarted {
                    tick,
                    law: t.to,
                    bound_v: [t.bound_v.x, t.bound_v.y],
                    rate_v: [t.rate_v.x, t.rate_v.y],
                    offset_v: [t.offset_v.x, t.offset_v.y],
                });
            }
        }
        (false, Some(start)) => {
            *since = None;
            if let Some(law) = Law::from_code(law_code) {
                log.push(LoopEvent::LawTransferDone {
                    tick,
                    law,
                    ticks: tick - start,
                });
            }
        }
        _ => {}
    }
}

/// An answer's text, written in place: at most [`REASON_BYTES`], cut at a character boundary.
struct Text {
    bytes: [u8; REASON_BYTES],
    len: usize,
}

impl Default for Text {
    fn default() -> Self {
        Self {
            bytes: [0; REASON_BYTES],
            len: 0,
        }
    }
}

impl Text {
    fn as_str(&self) -> &str {
        std::str::from_utf8(&self.bytes[..self.len]).unwrap_or_default()
    }
}

impl std::fmt::Write for Text {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let mut n = s.len().min(REASON_BYTES - self.len);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        self.bytes[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::operator::law_code;

    #[test]
    fn the_codes_the_cycle_and_the_refusals() {
        for law in Law::ALL {
            assert_eq!(decide(law_code::NEXT, law, false), Ok(law.next()));
            assert_eq!(
                decide(f64::from(law.code()), law, false),
                Err(Refusal::AlreadyRunning(law))
            );
            assert!(Refusal::AlreadyRunning(law).reason().contains(law.name()));
            for other in Law::ALL.into_iter().filter(|o| *o != law) {
                assert_eq!(decide(f64::from(other.code()), law, false), Ok(other));
                assert_eq!(
                    decide(f64::from(other.code()), law, true),
                    Err(Refusal::EStopped)
                );
            }
        }
        // The bus's codes are the core's.
        assert_eq!(law_code::FSMC, f64::from(Law::Fsmc.code()));
        assert_eq!(
            law_code::SMC_TWO_DEAD_ZONES,
            f64::from(Law::SmcTwoDeadZones.code())
        );
        assert_eq!(law_code::PD, f64::from(Law::Pd.code()));
        for bad in [4.0, 1.5, -1.0, f64::NAN, f64::INFINITY, 256.0, 1e300] {
            assert_eq!(
                decide(bad, Law::Fsmc, false),
                Err(Refusal::UnknownCode),
                "{bad}"
            );
        }
        assert_eq!(
            decide(law_code::NEXT, Law::Pd, true),
            Err(Refusal::EStopped)
        );
    }

    #[test]
    fn the_text_is_cut_at_a_character_boundary() {
        let mut t = Text::default();
        let _ = write!(t, "{}", "é".repeat(60));
        assert_eq!(t.as_str().len(), REASON_BYTES);
        let mut t = Text::default();
        let _ = write!(t, "x{}", "é".repeat(60));
        assert_eq!(t.as_str().len(), REASON_BYTES - 1, "no half character");
    }
}
