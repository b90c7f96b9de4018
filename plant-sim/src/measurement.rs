//! What the encoders report to the controller at a tick.

use nalgebra::Vector2;

/// The joint angles and velocities the drive reports: the true state after encoder quantisation
/// and measurement noise, when those are on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMeasurement {
    /// Measured joint angles.
    pub q_rad: Vector2<f64>,
    /// Measured joint velocities.
    pub qd_rad_s: Vector2<f64>,
}
