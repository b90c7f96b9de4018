//! One sample of the joint reference the controller tracks.

use nalgebra::Vector2;

/// Desired joint state at one instant, with the tip position it puts the arm at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReference {
    /// θd: joint angles, rad.
    pub q_rad: Vector2<f64>,
    /// θ̇d: joint velocities, rad/s.
    pub qd_rad_s: Vector2<f64>,
    /// θ̈d: joint accelerations, rad/s².
    pub qdd_rad_s2: Vector2<f64>,
    /// Tip position on the path, metres in the base frame.
    pub xy_m: Vector2<f64>,
}

impl JointReference {
    /// The same pose, at rest: zero velocity and acceleration.
    #[must_use]
    pub fn held(self) -> Self {
        Self {
            qd_rad_s: Vector2::zeros(),
            qdd_rad_s2: Vector2::zeros(),
            ..self
        }
    }
}
