//! [`BridgeCore`]: the composition the process shell calls once per datagram — link statistics,
//! the drive state machine, calibration and the safety layer — and the answer to the device.
//!
//! Per decoded state datagram:
//!
//! 1. [`BridgeCore::arrive`]: the link classifies it by sequence number ([`Arrival`]) and may
//!    latch a link loss — before anything else, so the shell runs its late-command gate only for
//!    a new datagram (a duplicate or a replay must not count as a tick without a command);
//! 2. [`BridgeCore::answer`], with the controller's voltage already through the shell's gate for
//!    a new one: a [`Arrival::New`] datagram is calibrated into joint angles and velocities, checked and
//!    its command clamped by the safety layer, and steps the drive state machine;
//! 3. the answer carries the safe voltage — non-zero only while the drive is Enabled, which it
//!    never is with a fault latched — and the drive's control bits.
//!
//! A duplicate or reordered datagram does not move the arm state backwards: it is answered with
//! the newest datagram's output (zero if a fault was latched since) and the current control bits,
//! its `q_rad`/`qd_rad_s` are the newest datagram's, and its [`BridgeTick::arrival`] tells the
//! shell not to publish it as a new joint state. An [`Arrival::OutOfWindow`] one is not answered
//! at all. The shell should restart its `late_after_us` timer only on [`Arrival::New`].
//!
//! A gated voltage that is not finite (NaN, ±∞) is answered with 0 V on that axis and reported in
//! [`BridgeTick::clamped`], not as a fault (see [`crate::safety`]).
//!
//! [`BridgeCore::on_state`] allocates nothing and never panics, whatever the datagram's values.

use config_rules::InvalidKey;
use device_link::{CommandDatagram, StateDatagram, control};

use crate::calibration::Calibration;
use crate::config::BridgeConfig;
use crate::drive::{Drive, DriveState};
use crate::fault::BridgeFault;
use crate::link::{Arrival, LinkCounters, LinkStats};
use crate::safety::{SafetyLayer, SafetyLimits};

/// The answer to one state datagram, and what the shell publishes from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BridgeTick {
    /// The device tick of the datagram answered.
    pub tick: u64,
    /// Joint angles of the newest state (rad).
    pub q_rad: [f64; 2],
    /// Joint velocities of the newest state (rad/s).
    pub qd_rad_s: [f64; 2],
    /// The voltage sent (V): exactly `command.volts`, widened.
    pub applied_u_v: [f64; 2],
    /// Axes whose gated voltage was clamped to the limit (or was not finite); always false for a
    /// duplicate or reordered datagram, whose answer uses no new voltage.
    pub clamped: [bool; 2],
    /// The command datagram to send: `seq` the bridge's own counter, `tick` the datagram's.
    pub command: CommandDatagram,
    /// The drive's state after this datagram.
    pub drive: DriveState,
    /// The latched fault, if any.
    pub fault: Option<BridgeFault>,
    /// How the datagram arrived.
    pub arrival: Arrival,
}

/// The hardware bridge's pure core. See the module doc.
#[derive(Debug, Clone)]
pub struct BridgeCore {
    calibration: Calibration,
    safety: SafetyLayer,
    link: LinkStats,
    drive: Drive,
    /// Largest `f32` not above each axis's voltage limit: the datagram's volts never exceed it.
    limit_f32_v: [f32; 2],
    next_seq: u32,
    q_rad: [f64; 2],
    qd_rad_s: [f64; 2],
    volts: [f32; 2],
}

impl BridgeCore {
    /// A core for `cfg`, which must have passed [`BridgeConfig::validate`] (it is not checked
    /// again; [`BridgeCore::from_config`] does both). Requests enable at start; the enable
    /// timeout counts state datagrams from the first one (before it, nothing is driven).
    pub fn new(cfg: &BridgeConfig) -> Self {
        let mut drive = Drive::new(cfg.enable_timeout_ticks);
        drive.request_enable();
        Self {
            calibration: cfg.calibration(),
            safety: SafetyLayer::new(SafetyLimits::from_config(cfg)),
            link: LinkStats::new(cfg.max_consecutive_losses),
            drive,
            limit_f32_v: cfg.voltage_limit_v.map(f32_at_most),
            next_seq: 0,
            q_rad: [0.0; 2],
            qd_rad_s: [0.0; 2],
            volts: [0.0; 2],
        }
    }

    /// Validates `cfg`, then [`BridgeCore::new`]; keys are relative to `[plant.bridge]`.
    pub fn from_config(cfg: &BridgeConfig) -> Result<Self, InvalidKey> {
        cfg.validate()?;
        Ok(Self::new(cfg))
    }

    /// One state datagram (already decoded) and the gated voltage for it: [`BridgeCore::arrive`]
    /// then [`BridgeCore::answer`]. For a shell that has no gate to spare (before the run, at
    /// the end); the run's loop calls the two itself, so that only a new datagram reaches its
    /// late-command gate.
    pub fn on_state(&mut self, d: &StateDatagram, gated_u_v: [f64; 2]) -> BridgeTick {
        let arrival = self.arrive(d);
        self.answer(d, arrival, gated_u_v)
    }

    /// Step 1: how the datagram arrived, by its sequence number (the link's statistics; a gap
    /// may latch the link loss). Judged before anything else: only an [`Arrival::New`] one may
    /// move the arm state, step the drive or take a command.
    pub fn arrive(&mut self, d: &StateDatagram) -> Arrival {
        let (arrival, link_tripped) = self.link.on_datagram(d.seq);
        if let Some(f) = link_tripped {
            self.drive.latch(f);
        }
        arrival
    }

    /// Step 2: the answer to a datagram of `arrival` (from [`BridgeCore::arrive`]). A new one is
    /// calibrated, checked, clamped, steps the drive and is answered with `gated_u_v` made safe;
    /// any other is answered with the newest output (`gated_u_v` unused). The command of an
    /// [`Arrival::OutOfWindow`] datagram is not to be sent (it does not use up a `seq`).
    pub fn answer(
        &mut self,
        d: &StateDatagram,
        arrival: Arrival,
        gated_u_v: [f64; 2],
    ) -> BridgeTick {
        let mut clamped = [false; 2];
        if arrival == Arrival::New {
            let q_rad = self.calibration.q_rad(d.encoder_counts);
            let qd_rad_s = self.calibration.qd_rad_s(d.velocity_counts_per_s);
            // `volts` still holds the last answer: what the board applied since the previous
            // sample (zero while the drive may not drive), the stall check's push.
            let applied_u_v = self.volts.map(f64::from);
            let safe = self
                .safety
                .check(d.tick, q_rad, qd_rad_s, gated_u_v, applied_u_v);
            if let Some(f) = safe.tripped {
                self.drive.latch(f);
            }
            let bridge_fault_active = self.safety.fault().is_some() || self.link.fault().is_some();
            self.drive.step(d.status, d.fault, bridge_fault_active);
            self.q_rad = q_rad;
            self.qd_rad_s = qd_rad_s;
            clamped = safe.clamped;
            self.volts = [0, 1].map(|i| to_f32_within(safe.u_v[i], self.limit_f32_v[i]));
        }
        let command = self.command(d.tick);
        if arrival.is_answered() {
            self.next_seq = self.next_seq.wrapping_add(1);
        }
        BridgeTick {
            tick: d.tick,
            q_rad: self.q_rad,
            qd_rad_s: self.qd_rad_s,
            applied_u_v: self.volts.map(f64::from),
            clamped,
            command,
            drive: self.drive.state(),
            fault: self.drive.fault(),
            arrival,
        }
    }

    /// The command the bridge would send now for device tick `tick` (zero volts unless the drive
    /// may drive), with the next `seq`; does not use the `seq` up.
    fn command(&mut self, tick: u64) -> CommandDatagram {
        if !self.drive.output_allowed() {
            self.volts = [0.0; 2];
        }
        CommandDatagram {
            seq: self.next_seq,
            tick,
            volts: self.volts,
            control: self.drive.control(),
        }
    }

    /// A command of its own accord, outside the exchange: STOP at zero volts for device tick
    /// `tick` (the newest seen), sent when a fault latches while no datagram comes (a link
    /// silence), so a board that hears it switches off at once rather than at its watchdog.
    pub fn stop_command(&mut self, tick: u64) -> CommandDatagram {
        let mut c = self.command(tick);
        c.volts = [0.0; 2];
        c.control |= control::STOP;
        self.next_seq = self.next_seq.wrapping_add(1);
        c
    }

    /// No state datagram within `late_after_us`. Returns the link-loss fault if this latched it.
    pub fn on_missing_tick(&mut self) -> Option<BridgeFault> {
        let tripped = self.link.on_missing_tick();
        if let Some(f) = tripped {
            self.drive.latch(f);
        }
        tripped
    }

    /// A datagram that did not decode (length, magic, CRC).
    pub fn on_corrupt(&mut self) {
        self.link.on_corrupt();
    }

    /// A datagram of another protocol version.
    pub fn on_foreign(&mut self) {
        self.link.on_foreign();
    }

    /// Latches a fault from outside the core, e.g. the shell's `CommandTimeout` from its gate.
    pub fn latch(&mut self, fault: BridgeFault) {
        self.drive.latch(fault);
    }

    /// An operator's explicit reset. In Fault: clears the safety layer's and the link's latches
    /// and starts the drive's reset (`FAULT_RESET` until the device is clear; see
    /// [`crate::drive`]); a cause still present trips again. Otherwise nothing (it must not wipe
    /// a building encoder-mismatch run). The shell resets its own gate alongside.
    pub fn request_reset(&mut self) {
        if self.drive.state() == DriveState::Fault {
            self.safety.reset();
            self.link.clear_fault();
            self.drive.request_reset();
        }
    }

    /// The link's counters.
    pub fn counters(&self) -> LinkCounters {
        self.link.counters()
    }

    /// The drive's state.
    pub fn drive_state(&self) -> DriveState {
        self.drive.state()
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<BridgeFault> {
        self.drive.fault()
    }
}

/// The largest `f32` not above `limit` (`limit` ≥ 0).
fn f32_at_most(limit: f64) -> f32 {
    let l = limit as f32;
    if f64::from(l) > limit {
        l.next_down()
    } else {
        l
    }
}

/// `u_v` (already within the f64 limit) narrowed to `f32` and kept within ±`limit_f32_v`.
fn to_f32_within(u_v: f64, limit_f32_v: f32) -> f32 {
    (u_v as f32).max(-limit_f32_v).min(limit_f32_v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::AxisCalibration;
    use crate::config::EmulatorConfig;
    use device_link::{control, device_fault, status};

    pub(crate) fn config() -> BridgeConfig {
        let axis = |gear_ratio, direction| AxisCalibration {
            counts_per_rev: 4096,
            gear_ratio,
            zero_offset_counts: 0,
            direction,
        };
        BridgeConfig {
            device_addr: "127.0.0.1:47000".into(),
            bind_addr: "127.0.0.1:47001".into(),
            late_after_us: 1500,
            max_consecutive_losses: 10,
            voltage_limit_v: [10.0, 10.0],
            position_limits_rad: [[-2.6, 2.6], [0.3, 2.8]],
            velocity_limit_rad_s: [3.0, 3.0],
            encoder_mismatch_rad_s: 0.5,
            encoder_mismatch_ticks: 50,
            encoder_stall_v: [0.0; 2],
            enable_timeout_ticks: 500,
            axis1: axis(100.0, 1),
            axis2: axis(80.0, -1),
            emulator: EmulatorConfig {
                core: 0,
                priority: 70,
                loss_percent: 0.0,
                delay_us: 0,
                corrupt_percent: 0.0,
                stuck_encoder_axis: 0,
                stuck_from_tick: 0,
                seed: 1,
                watchdog_ticks: 20,
                answer_window_us: 800,
            },
        }
    }

    /// Counts of q = [0.5, 1.0] rad under [`config`]'s calibration.
    fn counts_at_rest(cfg: &BridgeConfig) -> [i32; 2] {
        cfg.calibration().counts([0.5, 1.0])
    }

    /// The device's datagram at `tick`, at rest, with `status` bits.
    fn state(cfg: &BridgeConfig, tick: u64, status_bits: u16) -> StateDatagram {
        StateDatagram {
            seq: tick as u32,
            tick,
            device_time_us: tick * 1000,
            encoder_counts: counts_at_rest(cfg),
            velocity_counts_per_s: [0, 0],
            status: status_bits,
            fault: 0,
        }
    }

    const READY: u16 = status::READY;
    const ENABLED: u16 = status::READY | status::ENABLED;

    /// A core brought to Enabled at ticks 0 and 1.
    fn enabled_core(cfg: &BridgeConfig) -> BridgeCore {
        let mut core = BridgeCore::new(cfg);
        core.on_state(&state(cfg, 0, READY), [1.0, 1.0]);
        let t = core.on_state(&state(cfg, 1, ENABLED), [1.0, 1.0]);
        assert_eq!(t.drive, DriveState::Enabled);
        core
    }

    #[test]
    fn output_is_zero_until_the_device_reports_enabled_then_the_clamped_gated_voltage() {
        let cfg = config();
        let mut core = BridgeCore::new(&cfg);
        let t = core.on_state(&state(&cfg, 0, 0), [3.0, -4.0]);
        assert_eq!((t.drive, t.applied_u_v), (DriveState::Disabled, [0.0, 0.0]));
        assert_eq!(t.command.control, control::ENABLE);
        let t = core.on_state(&state(&cfg, 1, READY), [3.0, -4.0]);
        assert_eq!((t.drive, t.applied_u_v), (DriveState::Ready, [0.0, 0.0]));
        assert_eq!(t.command.volts, [0.0, 0.0]);
        let t = core.on_state(&state(&cfg, 2, ENABLED), [3.0, -4.0]);
        assert_eq!((t.drive, t.applied_u_v), (DriveState::Enabled, [3.0, -4.0]));
        assert_eq!(t.command.volts, [3.0, -4.0]);
        assert_eq!(t.command.control, control::ENABLE);
        assert_eq!((t.command.tick, t.tick), (2, 2));
        assert_eq!(t.clamped, [false, false]);
        assert_eq!(t.fault, None);
        // The joint state is calibrated (to within a count of the angle the counts came from).
        assert!((t.q_rad[0] - 0.5).abs() < 2e-5 && (t.q_rad[1] - 1.0).abs() < 2e-5);
        let t = core.on_state(&state(&cfg, 3, ENABLED), [25.0, f64::NAN]);
        assert_eq!(t.applied_u_v, [10.0, 0.0]);
        assert_eq!(t.clamped, [true, true]);
        assert_eq!(t.fault, None);
        // The bridge's own sequence counts every answer.
        assert_eq!(t.command.seq, 3);
    }

    #[test]
    fn the_stall_check_judges_the_voltage_sent_not_the_one_asked_for() {
        let mut cfg = config();
        cfg.encoder_stall_v = [0.5, 0.5];
        // Asked for 2 V while the drive is not enabled: 0 V is sent and the unmoving arm is
        // plausible, however long it lasts.
        let mut core = BridgeCore::new(&cfg);
        for tick in 0..200 {
            let t = core.on_state(&state(&cfg, tick, READY), [2.0, 0.0]);
            assert_eq!((t.applied_u_v, t.fault), ([0.0; 2], None), "at {tick}");
        }
        // Enabled: 2 V is sent on axis 1 and its count never moves; the first sample after the
        // enable had 0 V behind it, so the 50th push is the sample 51 ticks after it.
        let t = core.on_state(&state(&cfg, 200, ENABLED), [2.0, 0.0]);
        assert_eq!(t.applied_u_v, [2.0, 0.0]);
        for tick in 201..250 {
            let t = core.on_state(&state(&cfg, tick, ENABLED), [2.0, 0.0]);
            assert_eq!(t.fault, None, "at {tick}");
        }
        let t = core.on_state(&state(&cfg, 250, ENABLED), [2.0, 0.0]);
        assert_eq!(t.fault, Some(BridgeFault::EncoderMismatch { axis: 1 }));
        assert_eq!(t.applied_u_v, [0.0, 0.0]);
    }

    #[test]
    fn the_sent_voltage_never_exceeds_the_limit_after_narrowing_to_f32() {
        let mut cfg = config();
        cfg.voltage_limit_v = [9.7, 0.1];
        let mut core = enabled_core(&cfg);
        let t = core.on_state(&state(&cfg, 2, ENABLED), [50.0, -50.0]);
        assert!(f64::from(t.command.volts[0]) <= 9.7);
        assert!(f64::from(t.command.volts[1]) >= -0.1);
        assert!((f64::from(t.command.volts[0]) - 9.7).abs() < 1e-6);
        assert_eq!(t.applied_u_v, t.command.volts.map(f64::from));
    }

    #[test]
    fn zero_after_any_fault_and_back_after_a_reset() {
        let cfg = config();
        /// Brings the fault about; returns the datagram that shows it.
        type Trip = fn(&BridgeConfig, &mut BridgeCore) -> StateDatagram;
        let faults: [(&str, Trip); 5] = [
            ("position", |cfg, _| {
                let mut d = state(cfg, 2, ENABLED);
                d.encoder_counts[0] = cfg.calibration().counts([2.7, 1.0])[0];
                d
            }),
            ("device", |cfg, _| StateDatagram {
                fault: device_fault::OVER_CURRENT,
                ..state(cfg, 2, status::FAULT)
            }),
            ("link", |cfg, core| {
                for _ in 0..11 {
                    core.on_missing_tick();
                }
                state(cfg, 2, ENABLED)
            }),
            ("gap", |cfg, _| state(cfg, 13, ENABLED)),
            ("command timeout", |cfg, core| {
                core.latch(BridgeFault::CommandTimeout);
                state(cfg, 2, ENABLED)
            }),
        ];
        for (name, trip) in faults {
            let mut core = enabled_core(&cfg);
            let d = trip(&cfg, &mut core);
            let t = core.on_state(&d, [5.0, 5.0]);
            assert_eq!(t.applied_u_v, [0.0, 0.0], "{name}");
            assert_eq!(t.drive, DriveState::Fault, "{name}");
            assert!(t.fault.is_some(), "{name}");
            assert_eq!(t.command.control & control::STOP, control::STOP, "{name}");
            // Stays zero on healthy datagrams.
            let mut tick = d.tick;
            for _ in 0..50 {
                tick += 1;
                let t = core.on_state(&state(&cfg, tick, ENABLED), [5.0, 5.0]);
                assert_eq!(t.applied_u_v, [0.0, 0.0], "{name}");
            }
            // Reset: FAULT_RESET, then Disabled, Ready, Enabled and the voltage again.
            core.request_reset();
            let mut drive = vec![];
            let mut last = None;
            for status_bits in [ENABLED, READY, READY, ENABLED] {
                tick += 1;
                let t = core.on_state(&state(&cfg, tick, status_bits), [5.0, 5.0]);
                drive.push(t.drive);
                last = Some(t);
            }
            assert_eq!(
                drive,
                [
                    DriveState::Disabled,
                    DriveState::Ready,
                    DriveState::Ready,
                    DriveState::Enabled
                ],
                "{name}"
            );
            let last = last.unwrap();
            assert_eq!((last.applied_u_v, last.fault), ([5.0, 5.0], None), "{name}");
        }
    }

    #[test]
    fn reset_sends_fault_reset_while_the_device_is_faulted() {
        let cfg = config();
        let mut core = enabled_core(&cfg);
        let faulted = StateDatagram {
            fault: device_fault::EMERGENCY_STOP,
            ..state(&cfg, 2, status::FAULT)
        };
        core.on_state(&faulted, [1.0, 1.0]);
        core.request_reset();
        let t = core.on_state(
            &StateDatagram {
                seq: 3,
                tick: 3,
                ..faulted
            },
            [1.0, 1.0],
        );
        assert_eq!(t.command.control, control::STOP | control::FAULT_RESET);
        assert_eq!(t.applied_u_v, [0.0, 0.0]);
        let t = core.on_state(&state(&cfg, 4, READY), [1.0, 1.0]);
        assert_eq!(
            (t.drive, t.command.control),
            (DriveState::Disabled, control::ENABLE)
        );
    }

    #[test]
    fn a_cause_still_present_trips_again_after_reset() {
        let cfg = config();
        let mut core = enabled_core(&cfg);
        let mut out = state(&cfg, 2, ENABLED);
        out.encoder_counts[1] = cfg.calibration().counts([0.0, 0.1])[1];
        core.on_state(&out, [1.0, 1.0]);
        core.request_reset();
        out.seq = 3;
        out.tick = 3;
        let t = core.on_state(&out, [1.0, 1.0]);
        assert_eq!(t.drive, DriveState::Fault);
        assert!(matches!(
            t.fault,
            Some(BridgeFault::PositionLimit { axis: 2, .. })
        ));
        assert_eq!(t.applied_u_v, [0.0, 0.0]);
    }

    #[test]
    fn duplicates_and_reordered_do_not_move_the_state_back() {
        let cfg = config();
        let mut core = enabled_core(&cfg);
        let new = core.on_state(&state(&cfg, 2, ENABLED), [2.0, 2.0]);
        let mut moved = state(&cfg, 4, ENABLED);
        moved.encoder_counts[0] += 100;
        let newest = core.on_state(&moved, [3.0, -3.0]);
        assert_eq!(newest.arrival, Arrival::New);
        assert_ne!(newest.q_rad, new.q_rad);
        // 3 comes late, 4 again, and 2 again.
        for (seq, arrival) in [
            (3, Arrival::Reordered),
            (4, Arrival::Duplicate),
            (2, Arrival::Duplicate),
        ] {
            let mut old = state(&cfg, seq, READY);
            old.encoder_counts[0] -= 5000;
            let t = core.on_state(&old, [9.0, 9.0]);
            assert_eq!(t.arrival, arrival, "{seq}");
            assert_eq!(t.q_rad, newest.q_rad);
            assert_eq!(t.qd_rad_s, newest.qd_rad_s);
            assert_eq!(t.applied_u_v, [3.0, -3.0]);
            assert_eq!(t.clamped, [false, false]);
            // The old datagram's status does not step the drive.
            assert_eq!(t.drive, DriveState::Enabled);
            assert_eq!(t.command.tick, seq);
        }
        let c = core.counters();
        assert_eq!((c.duplicates, c.reordered, c.lost), (2, 1, 0));
        // A fault latched since: the answer to a duplicate is zero.
        core.latch(BridgeFault::CommandTimeout);
        let t = core.on_state(&state(&cfg, 4, ENABLED), [3.0, 3.0]);
        assert_eq!((t.arrival, t.applied_u_v), (Arrival::Duplicate, [0.0, 0.0]));
        assert_eq!(t.command.control, control::STOP);
    }

    #[test]
    fn enable_timeout_faults_a_drive_that_never_enables() {
        let mut cfg = config();
        cfg.enable_timeout_ticks = 20;
        let mut core = BridgeCore::new(&cfg);
        for tick in 0..19 {
            assert_eq!(
                core.on_state(&state(&cfg, tick, READY), [1.0; 2]).fault,
                None
            );
        }
        let t = core.on_state(&state(&cfg, 19, READY), [1.0; 2]);
        assert_eq!(t.fault, Some(BridgeFault::EnableTimeout));
        assert_eq!(core.fault(), Some(BridgeFault::EnableTimeout));
    }

    #[test]
    fn missing_ticks_and_bad_datagrams_are_counted() {
        let cfg = config();
        let mut core = enabled_core(&cfg);
        core.on_corrupt();
        core.on_foreign();
        core.on_foreign();
        for _ in 0..10 {
            assert_eq!(core.on_missing_tick(), None);
        }
        assert_eq!(
            core.on_missing_tick(),
            Some(BridgeFault::LinkLoss { consecutive: 11 })
        );
        assert_eq!(core.drive_state(), DriveState::Fault);
        let c = core.counters();
        assert_eq!((c.received, c.corrupt, c.foreign), (2, 1, 2));
        assert_eq!(c.consecutive_losses, 11);
    }

    #[test]
    fn from_config_validates() {
        let mut cfg = config();
        assert!(BridgeCore::from_config(&cfg).is_ok());
        cfg.axis2.direction = 3;
        assert_eq!(
            BridgeCore::from_config(&cfg).unwrap_err().key,
            "axis2.direction"
        );
    }

    #[test]
    fn extreme_datagram_values_do_not_panic() {
        let cfg = config();
        let mut core = enabled_core(&cfg);
        for (i, counts) in [i32::MIN, i32::MAX, 0, -1].into_iter().enumerate() {
            let d = StateDatagram {
                seq: u32::MAX - i as u32,
                tick: u64::MAX - i as u64,
                device_time_us: u64::MAX,
                encoder_counts: [counts, counts],
                velocity_counts_per_s: [counts, -counts.saturating_add(1)],
                status: u16::MAX,
                fault: u16::MAX,
            };
            let t = core.on_state(&d, [f64::MAX, f64::MIN_POSITIVE]);
            assert!(t.applied_u_v.iter().all(|v| v.abs() <= 10.0));
        }
    }
}
