//! `[plant.bridge]` and `[plant.bridge.emulator]`: the hardware bridge's configuration and its
//! rules. (`[plant.bridge.axis1]`/`axis2` are [`crate::AxisCalibration`], in `calibration.rs`.)

use std::net::SocketAddr;

use config_rules::{
    InvalidKey, Rule, count_in_range, each_positive_at_most, in_range, positive_at_most,
};
use serde::{Deserialize, Serialize};

use crate::calibration::{AxisCalibration, Calibration};

/// The protocol's tick: the device sends a state datagram every 1 ms (`device-link`).
pub const DEVICE_PERIOD_US: u64 = 1000;

/// Largest accepted `max_consecutive_losses`: 1 s of the arm running on without state at 1 kHz
/// is far past any hold that makes sense.
pub const MAX_CONSECUTIVE_LOSSES: u32 = 1000;

/// Largest accepted `emulator.delay_us`: 1 s, so the emulator's deadline arithmetic stays sane.
pub const MAX_EMULATOR_DELAY_US: u64 = 1_000_000;

/// Largest accepted `late_after_us`: 1 s.
pub const MAX_LATE_AFTER_US: u64 = 1_000_000;

/// Largest voltage limit (V).
pub const MAX_VOLTAGE_V: f64 = 100.0;

/// Largest velocity limit and encoder mismatch (rad/s): 100 rad/s is about 950 rpm at the joint.
pub const MAX_VELOCITY_RAD_S: f64 = 100.0;

/// Position limits lie within one turn either way (rad): a SCARA joint does not wind up.
pub const MAX_POSITION_RAD: f64 = std::f64::consts::TAU;

/// Largest `encoder_mismatch_ticks` and `enable_timeout_ticks`: 60 s at 1 kHz.
pub const MAX_TICKS: u32 = 60_000;

/// Largest accepted `emulator.core`: a Linux CPU set holds CPUs 0..=1023.
pub const MAX_CORE: usize = 1023;

/// `[plant.bridge]`: where the servo-controller board is, and the limits the bridge enforces
/// whatever the controller asks. No key has a default but `encoder_stall_v` (absent: off).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeConfig {
    /// The board's address, `host:port` (an IP address, not a name). The port is not 0.
    pub device_addr: String,
    /// The bridge's own socket, `host:port`. A fixed port (not 0): the device, as the clock
    /// master, sends its state datagrams there. Differs from `device_addr`.
    pub bind_addr: String,
    /// A state datagram not in this long (µs) after the previous one counts as a missing tick.
    /// More than one device period ([`DEVICE_PERIOD_US`]).
    pub late_after_us: u64,
    /// More missing ticks in a row than this: fault, zero volts. In [0, [`MAX_CONSECUTIVE_LOSSES`]].
    pub max_consecutive_losses: u32,
    /// Every command is clamped to ±this (V) per axis. Positive.
    pub voltage_limit_v: [f64; 2],
    /// Per axis `[min, max]` (rad), min < max; outside: fault, zero volts.
    pub position_limits_rad: [[f64; 2]; 2],
    /// |qd| above this (rad/s) per axis: fault, zero volts. Positive.
    pub velocity_limit_rad_s: [f64; 2],
    /// |position rate − reported velocity| above this (rad/s) ... Positive.
    pub encoder_mismatch_rad_s: f64,
    /// ... for this many ticks in a row: encoder fault. At least 1. Also the length of the stall
    /// check's run (`encoder_stall_v`).
    pub encoder_mismatch_ticks: u32,
    /// Per axis: a joint the board drives with at least this voltage (V, magnitude, one sign)
    /// must move; its encoder count unchanged for `encoder_mismatch_ticks` samples in a row under
    /// such a push is an encoder fault (a stuck encoder, or a jammed joint). Set it above the
    /// voltage that breaks the joint's static friction and load. In [0, `voltage_limit_v`]; 0:
    /// no stall check on that axis. The one key with a default: absent, [0, 0] (off).
    #[serde(default)]
    pub encoder_stall_v: [f64; 2],
    /// The drive must report enabled within this many state datagrams of the enable request (and a
    /// fault reset must complete as soon). At least 1.
    pub enable_timeout_ticks: u32,
    /// Calibration of axis 1.
    pub axis1: AxisCalibration,
    /// Calibration of axis 2.
    pub axis2: AxisCalibration,
    /// The device emulator (`scara device-emulator`), which stands in for the board.
    pub emulator: EmulatorConfig,
}

/// `[plant.bridge.emulator]`: the emulated board, and the faults it can inject. No key has a
/// default; "off" is 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmulatorConfig {
    /// The CPU the emulated board runs on, in [0, [`MAX_CORE`]].
    pub core: usize,
    /// 0: SCHED_OTHER; 1..=99: that SCHED_FIFO priority.
    pub priority: i32,
    /// Share of state datagrams not sent (%), in [0, 100].
    pub loss_percent: f64,
    /// Every state datagram is sent this late (µs), in [0, [`MAX_EMULATOR_DELAY_US`]].
    pub delay_us: u64,
    /// Share of state datagrams with a flipped byte (%), in [0, 100].
    pub corrupt_percent: f64,
    /// 0: none; 1 or 2: that encoder's position freezes from `stuck_from_tick` on.
    pub stuck_encoder_axis: u8,
    /// The tick the stuck encoder freezes at, counted from the emulator's start (its first state
    /// datagram is tick 0, whether or not the drive is enabled).
    pub stuck_from_tick: u64,
    /// Seed of the fault injection: the same seed gives the same run.
    pub seed: u64,
    /// The emulated board's command watchdog: no valid command for this many ticks switches the
    /// output off (and, while enabled, latches a watchdog fault).
    pub watchdog_ticks: u32,
    /// How long after sending a state the board waits for its answer before it integrates the
    /// tick on the voltage it holds (µs), in [100, [`MAX_ANSWER_WINDOW_US`]]. A board's is under
    /// its period; the tests that compare the bridge with `simulate` lengthen it so that the
    /// host's stalls (this emulator is no real-time board) delay the board's ticks instead of
    /// changing the arm's motion.
    pub answer_window_us: u64,
}

/// Longest `answer_window_us` accepted (µs): a second.
pub const MAX_ANSWER_WINDOW_US: u64 = 1_000_000;

/// `value` must parse as a `SocketAddr` with a port other than 0.
fn socket_addr(key: &str, value: &str) -> Result<SocketAddr, InvalidKey> {
    let addr: SocketAddr = value.parse().map_err(|_| {
        InvalidKey::new(
            key,
            format!("must be an IP address and port such as \"127.0.0.1:47000\" (got {value:?})"),
        )
    })?;
    if addr.port() == 0 {
        return Err(InvalidKey::new(
            key,
            format!("must name a port other than 0 (got {value:?})"),
        ));
    }
    Ok(addr)
}

impl BridgeConfig {
    /// Checks every value; keys are relative to `[plant.bridge]` (`axis2.direction`).
    pub fn validate(&self) -> Result<(), InvalidKey> {
        let device = socket_addr("device_addr", &self.device_addr)?;
        let bind = socket_addr("bind_addr", &self.bind_addr)?;
        if device == bind {
            return Err(InvalidKey::new(
                "bind_addr",
                format!(
                    "must differ from device_addr: the bridge would talk to itself (got {:?})",
                    self.bind_addr
                ),
            ));
        }
        if self.late_after_us <= DEVICE_PERIOD_US || self.late_after_us > MAX_LATE_AFTER_US {
            return Err(InvalidKey::new(
                "late_after_us",
                format!(
                    "must be more than the device period of {DEVICE_PERIOD_US} µs, or every \
                     datagram would count as missing, and at most {MAX_LATE_AFTER_US} µs (got {})",
                    self.late_after_us
                ),
            ));
        }
        count_in_range(
            "max_consecutive_losses",
            self.max_consecutive_losses,
            0,
            MAX_CONSECUTIVE_LOSSES,
        )?;
        each_positive_at_most("voltage_limit_v", &self.voltage_limit_v, MAX_VOLTAGE_V)?;
        for (i, [min, max]) in self.position_limits_rad.iter().enumerate() {
            let key = format!("position_limits_rad[{i}]");
            in_range(
                &format!("{key}[0]"),
                *min,
                -MAX_POSITION_RAD,
                MAX_POSITION_RAD,
            )?;
            in_range(
                &format!("{key}[1]"),
                *max,
                -MAX_POSITION_RAD,
                MAX_POSITION_RAD,
            )?;
            if min >= max {
                return Err(InvalidKey::new(
                    key,
                    format!("min must be below max (got [{min}, {max}])"),
                ));
            }
        }
        each_positive_at_most(
            "velocity_limit_rad_s",
            &self.velocity_limit_rad_s,
            MAX_VELOCITY_RAD_S,
        )?;
        positive_at_most(
            "encoder_mismatch_rad_s",
            self.encoder_mismatch_rad_s,
            MAX_VELOCITY_RAD_S,
        )?;
        count_in_range(
            "encoder_mismatch_ticks",
            self.encoder_mismatch_ticks,
            1,
            MAX_TICKS,
        )?;
        for (i, (stall, limit)) in self
            .encoder_stall_v
            .iter()
            .zip(self.voltage_limit_v)
            .enumerate()
        {
            in_range(&format!("encoder_stall_v[{i}]"), *stall, 0.0, limit).map_err(|e| {
                InvalidKey::new(
                    e.key,
                    format!(
                        "{} (0: off; above voltage_limit_v it could never trip)",
                        e.rule
                    ),
                )
            })?;
        }
        count_in_range(
            "enable_timeout_ticks",
            self.enable_timeout_ticks,
            1,
            MAX_TICKS,
        )?;
        self.axis1.validate().map_err(|e| e.within("axis1"))?;
        self.axis2.validate().map_err(|e| e.within("axis2"))?;
        self.emulator.validate().map_err(|e| e.within("emulator"))
    }

    /// The calibration pair of `axis1`, `axis2`.
    pub fn calibration(&self) -> Calibration {
        Calibration::new(self.axis1, self.axis2)
    }
}

impl EmulatorConfig {
    /// Checks every value; keys are relative to `[plant.bridge.emulator]`.
    pub fn validate(&self) -> Rule {
        count_in_range("core", self.core, 0, MAX_CORE)?;
        count_in_range("priority", self.priority, 0, 99)?;
        in_range("loss_percent", self.loss_percent, 0.0, 100.0)?;
        count_in_range("delay_us", self.delay_us, 0, MAX_EMULATOR_DELAY_US)?;
        in_range("corrupt_percent", self.corrupt_percent, 0.0, 100.0)?;
        count_in_range("stuck_encoder_axis", self.stuck_encoder_axis, 0, 2)?;
        count_in_range("watchdog_ticks", self.watchdog_ticks, 1, 10_000)?;
        count_in_range(
            "answer_window_us",
            self.answer_window_us,
            100,
            MAX_ANSWER_WINDOW_US,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[plant.bridge]` of `configs/bridge.toml`, as the loader would hand it over.
    fn shipped_config() -> BridgeConfig {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/bridge.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let mut file: toml::Table = toml::from_str(&text).unwrap();
        let mut plant = file.remove("plant").unwrap();
        let bridge = plant.as_table_mut().unwrap().remove("bridge").unwrap();
        bridge.try_into().unwrap()
    }

    #[test]
    fn shipped_bridge_table_deserializes_and_validates() {
        let cfg = shipped_config();
        assert_eq!(cfg.device_addr, "127.0.0.1:47000");
        assert_eq!(cfg.bind_addr, "127.0.0.1:47001");
        assert_eq!(cfg.late_after_us, 1500);
        assert_eq!(cfg.max_consecutive_losses, 10);
        assert_eq!(cfg.voltage_limit_v, [10.0, 10.0]);
        assert_eq!(cfg.position_limits_rad, [[-2.6, 2.6], [0.3, 2.8]]);
        assert_eq!(cfg.velocity_limit_rad_s, [3.0, 3.0]);
        assert_eq!(cfg.encoder_mismatch_rad_s, 0.5);
        assert_eq!(cfg.encoder_mismatch_ticks, 50);
        assert_eq!(cfg.enable_timeout_ticks, 500);
        assert_eq!(
            cfg.axis1,
            AxisCalibration {
                counts_per_rev: 4096,
                gear_ratio: 100.0,
                zero_offset_counts: 0,
                direction: 1
            }
        );
        assert_eq!(cfg.axis2.gear_ratio, 80.0);
        assert_eq!(cfg.axis2.direction, -1);
        assert_eq!(
            cfg.emulator,
            EmulatorConfig {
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
            }
        );
        assert_eq!(cfg.validate(), Ok(()));
    }

    fn shipped_toml() -> String {
        toml::to_string(&shipped_config()).unwrap()
    }

    #[test]
    fn unknown_keys_are_rejected_at_every_level() {
        for (table, typo) in [
            ("", "late_after_ms = 2\n"),
            ("[axis2]\n", "zero_offset = 1\n"),
            ("[emulator]\n", "loss = 1.0\n"),
        ] {
            // Insert the typo at the top of its table.
            let text = shipped_toml();
            let text = if table.is_empty() {
                format!("{typo}{text}")
            } else {
                text.replace(table, &format!("{table}{typo}"))
            };
            let err = toml::from_str::<BridgeConfig>(&text).unwrap_err();
            let name = typo.split(' ').next().unwrap();
            assert!(err.to_string().contains(name), "{err}");
        }
    }

    #[test]
    fn missing_keys_are_rejected() {
        let text = shipped_toml().replace("enable_timeout_ticks = 500\n", "");
        let err = toml::from_str::<BridgeConfig>(&text).unwrap_err();
        assert!(err.to_string().contains("enable_timeout_ticks"), "{err}");
        let text = shipped_toml().replace("seed = 1\n", "");
        let err = toml::from_str::<BridgeConfig>(&text).unwrap_err();
        assert!(err.to_string().contains("seed"), "{err}");
    }

    /// Applies `edit` to the shipped config and returns what validation says.
    fn rejected(edit: impl FnOnce(&mut BridgeConfig)) -> InvalidKey {
        let mut cfg = shipped_config();
        edit(&mut cfg);
        cfg.validate().unwrap_err()
    }

    #[test]
    fn addresses_must_be_socket_addresses_with_a_port() {
        let e = rejected(|c| c.device_addr = "board.local:47000".into());
        assert_eq!(e.key, "device_addr");
        assert!(e.rule.contains("\"board.local:47000\""), "{}", e.rule);
        assert_eq!(
            rejected(|c| c.device_addr = "127.0.0.1".into()).key,
            "device_addr"
        );
        assert_eq!(
            rejected(|c| c.bind_addr = "127.0.0.1:0".into()).key,
            "bind_addr"
        );
        assert_eq!(rejected(|c| c.bind_addr = "".into()).key, "bind_addr");
        let e = rejected(|c| c.bind_addr = c.device_addr.clone());
        assert_eq!(e.key, "bind_addr");
        assert!(e.rule.contains("differ from device_addr"), "{}", e.rule);
        // IPv6 is an address too.
        let mut cfg = shipped_config();
        cfg.device_addr = "[::1]:47000".into();
        assert_eq!(cfg.validate(), Ok(()));
    }

    #[test]
    fn validation_names_the_bad_key_and_value() {
        let e = rejected(|c| c.late_after_us = 1000);
        assert_eq!(e.key, "late_after_us");
        assert!(e.rule.contains("got 1000"), "{}", e.rule);
        assert_eq!(
            rejected(|c| c.max_consecutive_losses = 1001).key,
            "max_consecutive_losses"
        );
        let e = rejected(|c| c.voltage_limit_v[1] = -1.0);
        assert_eq!(e.key, "voltage_limit_v[1]");
        assert_eq!(e.rule, "must be positive (got -1)");
        let e = rejected(|c| c.position_limits_rad[1] = [2.8, 0.3]);
        assert_eq!(e.key, "position_limits_rad[1]");
        assert_eq!(e.rule, "min must be below max (got [2.8, 0.3])");
        assert_eq!(
            rejected(|c| c.position_limits_rad[0] = [1.0, 1.0]).key,
            "position_limits_rad[0]"
        );
        assert_eq!(
            rejected(|c| c.position_limits_rad[0][1] = f64::INFINITY).key,
            "position_limits_rad[0][1]"
        );
        assert_eq!(
            rejected(|c| c.velocity_limit_rad_s[0] = 0.0).key,
            "velocity_limit_rad_s[0]"
        );
        assert_eq!(
            rejected(|c| c.encoder_mismatch_rad_s = f64::NAN).key,
            "encoder_mismatch_rad_s"
        );
        assert_eq!(
            rejected(|c| c.encoder_mismatch_ticks = 0).key,
            "encoder_mismatch_ticks"
        );
        assert_eq!(
            rejected(|c| c.enable_timeout_ticks = 0).key,
            "enable_timeout_ticks"
        );
        let e = rejected(|c| c.axis2.direction = 0);
        assert_eq!(e.key, "axis2.direction");
        assert_eq!(e.rule, "must be 1 or -1 (got 0)");
        assert_eq!(
            rejected(|c| c.axis1.counts_per_rev = 0).key,
            "axis1.counts_per_rev"
        );
    }

    #[test]
    fn the_stall_voltage_is_off_when_absent_and_lies_within_the_voltage_limit() {
        // The shipped file sets 0.1 V on both axes; without the line: off on both.
        assert_eq!(shipped_config().encoder_stall_v, [0.1, 0.1]);
        let absent: String = shipped_toml()
            .lines()
            .filter(|l| !l.starts_with("encoder_stall_v"))
            .map(|l| format!("{l}\n"))
            .collect();
        let cfg: BridgeConfig = toml::from_str(&absent).unwrap();
        assert_eq!(cfg.encoder_stall_v, [0.0, 0.0]);
        let text = shipped_toml().replace(
            "encoder_stall_v = [0.1, 0.1]",
            "encoder_stall_v = [0.1, 0.2]",
        );
        assert!(text.contains("[0.1, 0.2]"), "{text}");
        let cfg: BridgeConfig = toml::from_str(&text).unwrap();
        assert_eq!(cfg.encoder_stall_v, [0.1, 0.2]);
        assert_eq!(cfg.validate(), Ok(()));
        let e = rejected(|c| c.encoder_stall_v = [0.0, 10.5]);
        assert_eq!(e.key, "encoder_stall_v[1]");
        assert_eq!(
            e.rule,
            "must lie in [0, 10] (got 10.5) (0: off; above voltage_limit_v it could never trip)"
        );
        assert_eq!(
            rejected(|c| c.encoder_stall_v = [-0.1, 0.0]).key,
            "encoder_stall_v[0]"
        );
        assert_eq!(
            rejected(|c| c.encoder_stall_v = [f64::NAN, 0.0]).key,
            "encoder_stall_v[0]"
        );
        // The limit itself is accepted.
        let mut cfg = shipped_config();
        cfg.encoder_stall_v = [10.0, 0.0];
        assert_eq!(cfg.validate(), Ok(()));
    }

    #[test]
    fn emulator_validation_names_the_bad_key() {
        let e = rejected(|c| c.emulator.priority = 100);
        assert_eq!(e.key, "emulator.priority");
        assert_eq!(e.rule, "must lie in [0, 99] (got 100)");
        assert_eq!(
            rejected(|c| c.emulator.priority = -1).key,
            "emulator.priority"
        );
        assert_eq!(rejected(|c| c.emulator.core = 1024).key, "emulator.core");
        assert_eq!(
            rejected(|c| c.emulator.loss_percent = 100.5).key,
            "emulator.loss_percent"
        );
        assert_eq!(
            rejected(|c| c.emulator.corrupt_percent = -0.1).key,
            "emulator.corrupt_percent"
        );
        assert_eq!(
            rejected(|c| c.emulator.delay_us = 2_000_000).key,
            "emulator.delay_us"
        );
        assert_eq!(
            rejected(|c| c.emulator.stuck_encoder_axis = 3).key,
            "emulator.stuck_encoder_axis"
        );
        // The edges are accepted.
        let mut cfg = shipped_config();
        cfg.emulator.priority = 99;
        cfg.emulator.loss_percent = 100.0;
        cfg.emulator.stuck_encoder_axis = 2;
        cfg.max_consecutive_losses = 0;
        assert_eq!(cfg.validate(), Ok(()));
    }
}
