//! The drive state machine, in the style of CiA 402: what the bridge asks of the servo-controller
//! board ([`device_link::control`] bits) from what the board reports ([`device_link::status`]).
//!
//! ```text
//!             READY                 ENABLED (ENABLE sent)
//!   Disabled ───────▶ Ready ──────────────────────────▶ Enabled      output only here
//!      ▲   ◀─────────  (READY gone)                        │
//!      │                                                   │ device FAULT, device dropped
//!      │ reset done: device FAULT clear                    │ ENABLED or COMMAND_TIMEOUT,
//!      │ and no bridge fault active                        ▼ a bridge fault, enable timeout
//!      └─────────────────────────────────────────────── Fault        (from any state)
//! ```
//!
//! - Disabled (switch-on disabled), Ready (ready to switch on), Enabled (operation enabled),
//!   Fault. One transition per tick.
//! - Control bits: `ENABLE` while enable is wanted and not faulted; `STOP` while faulted;
//!   `FAULT_RESET` while a reset is under way.
//! - The enable timeout counts ticks ([`Drive::step`] calls, one per new state datagram) from
//!   the enable request (or from a completed reset) until Enabled; `enable_timeout_ticks` of them
//!   without reaching Enabled latch [`BridgeFault::EnableTimeout`].
//! - A fault latches with its cause, and the first cause stays. Only an explicit
//!   [`Drive::request_reset`] leaves Fault: it sends `FAULT_RESET` until the device clears its
//!   `FAULT` and no bridge fault is active, then goes to Disabled (and from there, enable still
//!   wanted, to Ready and Enabled). A reset that has not completed within `enable_timeout_ticks`
//!   ends, and the drive stays in Fault until the next request: a reset pressed while the
//!   emergency stop is still open must not re-enable the arm minutes later when it closes. A fault
//!   latched during a reset ends the reset and becomes the cause (the reset acknowledged the old
//!   one).
//! - Leaving Enabled on its own (ENABLED dropped, or the device's `COMMAND_TIMEOUT`) is a fault,
//!   not a way back to Ready: the arm stopped mid-motion and must not resume without an operator.
//!   `COMMAND_TIMEOUT` outside Enabled is ignored (nothing is driven; a board may report it until
//!   the first command arrives). READY dropping in Ready goes back to Disabled.

use device_link::{control, device_fault, status};

use crate::fault::BridgeFault;

/// Where the drive is (CiA 402 names in the docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DriveState {
    /// Switch-on disabled: waiting for the device to report READY.
    #[default]
    Disabled,
    /// Ready to switch on: ENABLE is sent, waiting for the device to report ENABLED.
    Ready,
    /// Operation enabled: the amplifiers follow the commanded voltage.
    Enabled,
    /// A latched fault: STOP, zero volts, until an explicit reset.
    Fault,
}

/// The drive state machine. See the module doc.
#[derive(Debug, Clone)]
pub struct Drive {
    enable_timeout_ticks: u32,
    state: DriveState,
    enable_wanted: bool,
    /// Ticks since the enable request (or the completed reset) while not Enabled.
    enable_ticks: u32,
    fault: Option<BridgeFault>,
    /// Ticks into a reset under way.
    reset_ticks: Option<u32>,
}

impl Drive {
    /// A drive in Disabled with enable not yet requested.
    pub fn new(enable_timeout_ticks: u32) -> Self {
        Self {
            enable_timeout_ticks,
            state: DriveState::Disabled,
            enable_wanted: false,
            enable_ticks: 0,
            fault: None,
            reset_ticks: None,
        }
    }

    /// The bridge wants the drive enabled (at start). Starts the enable timeout if not already
    /// running.
    pub fn request_enable(&mut self) {
        if !self.enable_wanted {
            self.enable_wanted = true;
            self.enable_ticks = 0;
        }
    }

    /// An operator's explicit reset: in Fault, starts a reset (see the module doc); otherwise
    /// nothing.
    pub fn request_reset(&mut self) {
        if self.state == DriveState::Fault {
            self.reset_ticks = Some(0);
        }
    }

    /// Latches `fault` (a bridge fault from the safety layer, the link or the shell). In Fault
    /// already, the first cause stays, unless a reset is under way: then the reset ends and
    /// `fault` is the cause.
    pub fn latch(&mut self, fault: BridgeFault) {
        if self.state != DriveState::Fault || self.reset_ticks.is_some() {
            self.state = DriveState::Fault;
            self.fault = Some(fault);
            self.reset_ticks = None;
        }
    }

    /// One tick with the device's `status` and `fault` bits; `bridge_fault_active`: a fault of the
    /// safety layer or the link is still latched (a reset cannot complete). Returns the fault
    /// latched at this tick, if one was.
    pub fn step(
        &mut self,
        status_bits: u16,
        fault_bits: u16,
        bridge_fault_active: bool,
    ) -> Option<BridgeFault> {
        let device_faulted = status_bits & status::FAULT != 0;
        if self.state == DriveState::Fault {
            self.step_fault(device_faulted, fault_bits, bridge_fault_active);
            return None;
        }
        if device_faulted {
            return Some(self.trip(BridgeFault::Device { bits: fault_bits }));
        }
        let ready = status_bits & (status::READY | status::ENABLED) != 0;
        let enabled = status_bits & status::ENABLED != 0;
        match self.state {
            DriveState::Disabled if ready => self.state = DriveState::Ready,
            DriveState::Ready if !ready => self.state = DriveState::Disabled,
            DriveState::Ready if enabled && self.enable_wanted => {
                self.state = DriveState::Enabled;
            }
            DriveState::Enabled if status_bits & status::COMMAND_TIMEOUT != 0 => {
                return Some(self.trip(BridgeFault::Device {
                    bits: fault_bits | device_fault::WATCHDOG,
                }));
            }
            DriveState::Enabled if !enabled => {
                return Some(self.trip(BridgeFault::Device { bits: fault_bits }));
            }
            _ => {}
        }
        if self.enable_wanted && self.state != DriveState::Enabled {
            self.enable_ticks = self.enable_ticks.saturating_add(1);
            if self.enable_ticks >= self.enable_timeout_ticks {
                return Some(self.trip(BridgeFault::EnableTimeout));
            }
        }
        None
    }

    fn step_fault(&mut self, device_faulted: bool, fault_bits: u16, bridge_fault_active: bool) {
        let Some(ticks) = self.reset_ticks else {
            return;
        };
        if !device_faulted && !bridge_fault_active {
            self.state = DriveState::Disabled;
            self.fault = None;
            self.reset_ticks = None;
            self.enable_ticks = 0;
            return;
        }
        let ticks = ticks.saturating_add(1);
        if ticks >= self.enable_timeout_ticks {
            // The reset did not take: stay in Fault, with what stands in the way now.
            self.reset_ticks = None;
            if device_faulted {
                self.fault = Some(BridgeFault::Device { bits: fault_bits });
            }
        } else {
            self.reset_ticks = Some(ticks);
        }
    }

    fn trip(&mut self, fault: BridgeFault) -> BridgeFault {
        self.latch(fault);
        fault
    }

    /// The [`device_link::control`] bits to send now.
    pub fn control(&self) -> u16 {
        match self.state {
            DriveState::Fault if self.reset_ticks.is_some() => control::STOP | control::FAULT_RESET,
            DriveState::Fault => control::STOP,
            _ if self.enable_wanted => control::ENABLE,
            _ => 0,
        }
    }

    /// Whether the output may be non-zero: only in Enabled.
    pub fn output_allowed(&self) -> bool {
        self.state == DriveState::Enabled
    }

    /// Where the drive is.
    pub fn state(&self) -> DriveState {
        self.state
    }

    /// The latched cause, in Fault.
    pub fn fault(&self) -> Option<BridgeFault> {
        self.fault
    }

    /// Whether a reset is under way.
    pub fn resetting(&self) -> bool {
        self.reset_ticks.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use DriveState::{Disabled, Enabled, Fault, Ready};

    const READY: u16 = status::READY;
    const ENABLED: u16 = status::READY | status::ENABLED;
    const FAULTED: u16 = status::FAULT;

    fn enabled_drive() -> Drive {
        let mut d = Drive::new(500);
        d.request_enable();
        d.step(READY, 0, false);
        d.step(ENABLED, 0, false);
        assert_eq!(d.state(), Enabled);
        d
    }

    #[test]
    fn whole_enable_sequence() {
        let mut d = Drive::new(500);
        assert_eq!((d.state(), d.control()), (Disabled, 0));
        d.request_enable();
        assert_eq!(d.control(), control::ENABLE);
        assert!(!d.output_allowed());
        // Not ready yet: stays Disabled, keeps asking.
        assert_eq!(d.step(0, 0, false), None);
        assert_eq!((d.state(), d.control()), (Disabled, control::ENABLE));
        assert_eq!(d.step(READY, 0, false), None);
        assert_eq!((d.state(), d.control()), (Ready, control::ENABLE));
        assert!(!d.output_allowed());
        assert_eq!(d.step(ENABLED, 0, false), None);
        assert_eq!((d.state(), d.control()), (Enabled, control::ENABLE));
        assert!(d.output_allowed());
        // Steady.
        for _ in 0..1000 {
            assert_eq!(d.step(ENABLED, 0, false), None);
        }
        assert_eq!(d.state(), Enabled);
        assert_eq!(d.fault(), None);
    }

    #[test]
    fn one_transition_per_tick_and_ready_can_fall_back() {
        let mut d = Drive::new(500);
        d.request_enable();
        // Already enabled when first heard: Disabled → Ready → Enabled over two ticks.
        d.step(ENABLED, 0, false);
        assert_eq!(d.state(), Ready);
        assert!(!d.output_allowed());
        d.step(READY, 0, false);
        assert_eq!(d.state(), Ready);
        d.step(0, 0, false);
        assert_eq!(d.state(), Disabled);
        d.step(READY, 0, false);
        d.step(ENABLED, 0, false);
        assert_eq!(d.state(), Enabled);
    }

    #[test]
    fn without_enable_request_it_never_enables() {
        let mut d = Drive::new(5);
        for _ in 0..20 {
            assert_eq!(d.step(ENABLED, 0, false), None);
        }
        assert_eq!((d.state(), d.control()), (Ready, 0));
    }

    #[test]
    fn device_fault_latches_from_any_state() {
        for pre in [0u16, READY, ENABLED] {
            let mut d = Drive::new(500);
            d.request_enable();
            d.step(READY, 0, false);
            if pre == ENABLED {
                d.step(ENABLED, 0, false);
            }
            let bits = device_fault::OVER_CURRENT;
            assert_eq!(
                d.step(FAULTED, bits, false),
                Some(BridgeFault::Device { bits })
            );
            assert_eq!((d.state(), d.control()), (Fault, control::STOP));
            assert!(!d.output_allowed());
            assert_eq!(d.fault(), Some(BridgeFault::Device { bits }));
        }
    }

    #[test]
    fn leaving_enabled_on_its_own_is_a_fault() {
        let mut d = enabled_drive();
        assert_eq!(
            d.step(READY, 0, false),
            Some(BridgeFault::Device { bits: 0 })
        );
        assert_eq!(d.state(), Fault);
        let mut d = enabled_drive();
        assert_eq!(
            d.step(ENABLED | status::COMMAND_TIMEOUT, 0, false),
            Some(BridgeFault::Device {
                bits: device_fault::WATCHDOG
            })
        );
        // Outside Enabled, COMMAND_TIMEOUT is not a fault.
        let mut d = Drive::new(500);
        d.request_enable();
        d.step(READY | status::COMMAND_TIMEOUT, 0, false);
        d.step(ENABLED | status::COMMAND_TIMEOUT, 0, false);
        assert_eq!((d.state(), d.fault()), (Enabled, None));
    }

    #[test]
    fn enable_timeout_after_exactly_enable_timeout_ticks() {
        let mut d = Drive::new(10);
        d.request_enable();
        for _ in 0..9 {
            assert_eq!(d.step(READY, 0, false), None);
        }
        assert_eq!(d.state(), Ready);
        assert_eq!(d.step(READY, 0, false), Some(BridgeFault::EnableTimeout));
        assert_eq!((d.state(), d.control()), (Fault, control::STOP));
        // Enabled on the last allowed tick is in time.
        let mut d = Drive::new(10);
        d.request_enable();
        for _ in 0..9 {
            d.step(READY, 0, false);
        }
        assert_eq!(d.step(ENABLED, 0, false), None);
        assert_eq!(d.state(), Enabled);
        // And once Enabled the timeout is over.
        for _ in 0..100 {
            assert_eq!(d.step(ENABLED, 0, false), None);
        }
    }

    #[test]
    fn fault_is_latched_until_reset_and_reset_goes_through_disabled_and_ready() {
        let mut d = enabled_drive();
        d.latch(BridgeFault::PositionLimit {
            axis: 1,
            q_rad: 2.7,
        });
        // A later fault does not replace the first cause.
        d.latch(BridgeFault::CommandTimeout);
        // The device is fine and no bridge fault is active any more: still latched.
        for _ in 0..2000 {
            assert_eq!(d.step(ENABLED, 0, false), None);
            assert_eq!((d.state(), d.control()), (Fault, control::STOP));
        }
        assert!(matches!(d.fault(), Some(BridgeFault::PositionLimit { .. })));
        d.request_reset();
        assert_eq!(d.control(), control::STOP | control::FAULT_RESET);
        let mut seen = vec![];
        for status_bits in [READY, READY, ENABLED, ENABLED] {
            d.step(status_bits, 0, false);
            seen.push(d.state());
        }
        assert_eq!(seen, [Disabled, Ready, Enabled, Enabled]);
        assert_eq!(d.fault(), None);
        assert_eq!(d.control(), control::ENABLE);
    }

    #[test]
    fn reset_waits_for_the_device_and_the_bridge() {
        let bits = device_fault::EMERGENCY_STOP;
        let mut d = enabled_drive();
        d.step(FAULTED, bits, false);
        d.request_reset();
        // The device still faulted: FAULT_RESET goes on.
        for _ in 0..5 {
            d.step(FAULTED, bits, false);
            assert_eq!(
                (d.state(), d.control()),
                (Fault, control::STOP | control::FAULT_RESET)
            );
        }
        // Device clear, but a bridge fault still active: no.
        d.step(READY, 0, true);
        assert_eq!(d.state(), Fault);
        d.step(READY, 0, false);
        assert_eq!((d.state(), d.control()), (Disabled, control::ENABLE));
    }

    #[test]
    fn a_reset_that_does_not_take_ends_and_needs_a_new_request() {
        let mut d = enabled_drive();
        d.latch(BridgeFault::CommandTimeout);
        d.request_reset();
        let bits = device_fault::EMERGENCY_STOP;
        for _ in 0..500 {
            d.step(FAULTED, bits, false);
        }
        assert!(!d.resetting());
        assert_eq!(d.control(), control::STOP);
        // What stands in the way now is the cause.
        assert_eq!(d.fault(), Some(BridgeFault::Device { bits }));
        // The emergency stop closes: no surprise re-enable.
        for _ in 0..100 {
            d.step(READY, 0, false);
        }
        assert_eq!(d.state(), Fault);
        d.request_reset();
        d.step(READY, 0, false);
        assert_eq!(d.state(), Disabled);
    }

    #[test]
    fn a_fault_during_a_reset_ends_it_and_becomes_the_cause() {
        let mut d = enabled_drive();
        d.latch(BridgeFault::CommandTimeout);
        d.request_reset();
        d.latch(BridgeFault::EncoderMismatch { axis: 2 });
        assert!(!d.resetting());
        assert_eq!(d.fault(), Some(BridgeFault::EncoderMismatch { axis: 2 }));
        d.step(READY, 0, false);
        assert_eq!(d.state(), Fault);
    }

    #[test]
    fn reset_outside_fault_does_nothing() {
        let mut d = enabled_drive();
        d.request_reset();
        assert!(!d.resetting());
        assert_eq!(d.control(), control::ENABLE);
    }

    #[test]
    fn enable_timeout_restarts_after_a_reset() {
        let mut d = Drive::new(10);
        d.request_enable();
        for _ in 0..10 {
            d.step(READY, 0, false);
        }
        assert_eq!(d.fault(), Some(BridgeFault::EnableTimeout));
        d.request_reset();
        d.step(READY, 0, false);
        assert_eq!(d.state(), Disabled);
        for _ in 0..9 {
            assert_eq!(d.step(READY, 0, false), None);
        }
        assert_eq!(d.step(READY, 0, false), Some(BridgeFault::EnableTimeout));
    }
}
