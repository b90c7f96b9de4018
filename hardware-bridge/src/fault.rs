//! Why the bridge stopped driving the arm: [`BridgeFault`], its words and its status bit.
//!
//! Every fault latches: the output stays at zero volts until an operator's explicit reset
//! ([`crate::BridgeCore::request_reset`]). Axes are numbered as in the configuration, 1 and 2
//! (`axis1`, `axis2`).

use std::fmt;

use device_link::device_fault;

/// The stable status-word bit of each fault kind ([`BridgeFault::bit`]); the shell maps them onto
/// its bus status word. Bit positions 0..=6, never renumbered.
pub mod fault_bits {
    /// [`super::BridgeFault::PositionLimit`].
    pub const POSITION_LIMIT: u32 = 1 << 0;
    /// [`super::BridgeFault::VelocityLimit`].
    pub const VELOCITY_LIMIT: u32 = 1 << 1;
    /// [`super::BridgeFault::EncoderMismatch`].
    pub const ENCODER_MISMATCH: u32 = 1 << 2;
    /// [`super::BridgeFault::LinkLoss`].
    pub const LINK_LOSS: u32 = 1 << 3;
    /// [`super::BridgeFault::Device`].
    pub const DEVICE: u32 = 1 << 4;
    /// [`super::BridgeFault::EnableTimeout`].
    pub const ENABLE_TIMEOUT: u32 = 1 << 5;
    /// [`super::BridgeFault::CommandTimeout`].
    pub const COMMAND_TIMEOUT: u32 = 1 << 6;
    /// Every bit above.
    pub const ALL: u32 = 0x7f;
}

/// A latched reason for zero volts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BridgeFault {
    /// A joint outside `position_limits_rad`.
    PositionLimit {
        /// 1 or 2.
        axis: u8,
        /// The joint angle that tripped (rad).
        q_rad: f64,
    },
    /// A joint faster than `velocity_limit_rad_s`.
    VelocityLimit {
        /// 1 or 2.
        axis: u8,
        /// The joint velocity that tripped (rad/s).
        qd_rad_s: f64,
    },
    /// The encoder's position does not follow the reported velocity, or does not move under the
    /// voltage applied (a stuck encoder, or a jammed joint).
    EncoderMismatch {
        /// 1 or 2.
        axis: u8,
    },
    /// More state datagrams missing in a row than `max_consecutive_losses`.
    LinkLoss {
        /// Missing in a row when it tripped.
        consecutive: u32,
    },
    /// The device reports a fault, or switched its output off on its own.
    Device {
        /// [`device_link::device_fault`] bits as reported; the device's `COMMAND_TIMEOUT` status
        /// shows as [`device_fault::WATCHDOG`]. 0: the drive left "enabled" without a cause.
        bits: u16,
    },
    /// The drive did not report enabled within `enable_timeout_ticks` of the enable request.
    EnableTimeout,
    /// The controller's commands stopped: the late-command gate of the shell ran out of hold.
    CommandTimeout,
}

impl BridgeFault {
    /// The fault kind's stable bit (a mask with one of bits 0..=6 set; see [`fault_bits`]).
    pub fn bit(&self) -> u32 {
        match self {
            Self::PositionLimit { .. } => fault_bits::POSITION_LIMIT,
            Self::VelocityLimit { .. } => fault_bits::VELOCITY_LIMIT,
            Self::EncoderMismatch { .. } => fault_bits::ENCODER_MISMATCH,
            Self::LinkLoss { .. } => fault_bits::LINK_LOSS,
            Self::Device { .. } => fault_bits::DEVICE,
            Self::EnableTimeout => fault_bits::ENABLE_TIMEOUT,
            Self::CommandTimeout => fault_bits::COMMAND_TIMEOUT,
        }
    }
}

/// Names of the device's fault bits, in bit order.
const DEVICE_FAULT_NAMES: [(u16, &str); 4] = [
    (device_fault::OVER_CURRENT, "over-current"),
    (device_fault::ENCODER, "encoder error"),
    (device_fault::EMERGENCY_STOP, "emergency stop open"),
    (device_fault::WATCHDOG, "command watchdog expired"),
];

impl fmt::Display for BridgeFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::PositionLimit { axis, q_rad } => write!(
                f,
                "joint {axis} at {q_rad:.4} rad is outside its position limits"
            ),
            Self::VelocityLimit { axis, qd_rad_s } => write!(
                f,
                "joint {axis} moves at {qd_rad_s:.3} rad/s, faster than its velocity limit"
            ),
            Self::EncoderMismatch { axis } => write!(
                f,
                "joint {axis}: the encoder position does not follow the reported velocity or \
                 does not move under the applied voltage (stuck encoder?)"
            ),
            Self::LinkLoss { consecutive } => write!(
                f,
                "link lost: {consecutive} state datagrams missing in a row"
            ),
            Self::Device { bits: 0 } => write!(
                f,
                "the device faulted or left operation enabled without giving a cause"
            ),
            Self::Device { bits } => {
                write!(f, "the device reports a fault:")?;
                let mut sep = " ";
                for (bit, name) in DEVICE_FAULT_NAMES {
                    if bits & bit != 0 {
                        write!(f, "{sep}{name}")?;
                        sep = ", ";
                    }
                }
                let known = DEVICE_FAULT_NAMES.iter().fold(0, |m, (b, _)| m | b);
                if bits & !known != 0 {
                    write!(f, "{sep}unknown bits {:#06x}", bits & !known)?;
                }
                Ok(())
            }
            Self::EnableTimeout => write!(
                f,
                "the drive did not report enabled within enable_timeout_ticks of the enable request"
            ),
            Self::CommandTimeout => write!(
                f,
                "no usable command from the controller: the late-command hold ran out"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all() -> [BridgeFault; 7] {
        [
            BridgeFault::PositionLimit {
                axis: 2,
                q_rad: 2.95,
            },
            BridgeFault::VelocityLimit {
                axis: 1,
                qd_rad_s: -3.5,
            },
            BridgeFault::EncoderMismatch { axis: 2 },
            BridgeFault::LinkLoss { consecutive: 11 },
            BridgeFault::Device {
                bits: device_fault::EMERGENCY_STOP,
            },
            BridgeFault::EnableTimeout,
            BridgeFault::CommandTimeout,
        ]
    }

    #[test]
    fn each_kind_has_its_own_stable_bit() {
        let bits: Vec<u32> = all().iter().map(BridgeFault::bit).collect();
        assert_eq!(bits, [1, 2, 4, 8, 16, 32, 64]);
        assert_eq!(bits.iter().fold(0, |m, b| m | b), fault_bits::ALL);
    }

    #[test]
    fn display_names_axis_value_and_cause() {
        let text: Vec<String> = all().iter().map(ToString::to_string).collect();
        assert_eq!(
            text[0],
            "joint 2 at 2.9500 rad is outside its position limits"
        );
        assert!(text[1].contains("joint 1") && text[1].contains("-3.500 rad/s"));
        assert!(text[2].contains("joint 2") && text[2].contains("stuck encoder"));
        assert!(text[3].contains("11 state datagrams missing"));
        assert_eq!(text[4], "the device reports a fault: emergency stop open");
        assert!(text[5].contains("enable_timeout_ticks"));
        assert!(text[6].contains("late-command hold"));
    }

    #[test]
    fn device_fault_lists_every_bit_and_unknown_ones() {
        let f = BridgeFault::Device {
            bits: device_fault::OVER_CURRENT | device_fault::WATCHDOG | 0x0100,
        };
        assert_eq!(
            f.to_string(),
            "the device reports a fault: over-current, command watchdog expired, \
             unknown bits 0x0100"
        );
        assert!(
            BridgeFault::Device { bits: 0 }
                .to_string()
                .contains("without giving a cause")
        );
    }
}
