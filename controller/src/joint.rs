//! What the controller sees of the world: the joint reference and the measured joint state.

use nalgebra::Vector2;

/// The desired joint trajectory at one tick: θd, θ̇d, θ̈d per axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointReference {
    /// Desired joint angles θd.
    pub q_rad: Vector2<f64>,
    /// Desired joint velocities θ̇d.
    pub qd_rad_s: Vector2<f64>,
    /// Desired joint accelerations θ̈d.
    pub qdd_rad_s2: Vector2<f64>,
}

/// The measured joint state at one tick: θ, θ̇ per axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointState {
    /// Measured joint angles θ.
    pub q_rad: Vector2<f64>,
    /// Measured joint velocities θ̇.
    pub qd_rad_s: Vector2<f64>,
}
