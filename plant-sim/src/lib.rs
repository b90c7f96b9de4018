//! The simulated SCARA arm: the nonlinear two-link manipulator in the horizontal plane that the
//! paper's simplified model (Eq. 1, `J q̈ + B q̇ + F = k u`) linearises, as a pure, deterministic
//! step function.
//!
//! The model (`docs/model.md`, "The plant"):
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + B q̇ + Fc ⊙ tanh(q̇ / v_s) = k ⊙ sat(u, ±u_max)
//! ```
//!
//! with the rigid-body terms from uniform rods, an optional point payload at the tip and a fitted
//! inertia scale λ ([`parameters`], [`dynamics`]), integrated by RK4 substeps under a zero-order
//! hold of the voltage over each tick ([`integrator`]). A real arm is not ideal, so the plant also
//! offers, all off in the paper configurations: extra transport delay ([`delay_line`]), a
//! first-order actuator lag ([`actuator_lag`]), encoder quantisation with backward-difference
//! velocity ([`encoder`]) and seeded Gaussian measurement noise ([`noise`]).
//!
//! [`ScaraPlant`] composes them; every parameter comes from the `[plant.sim]` section of the
//! configuration ([`SimConfig`]), validated once at construction. [`ScaraPlant::advance`]
//! allocates nothing and never panics.
//!
//! The plant does not model the loop's inherent one-tick transport delay: the composition feeds
//! [`ScaraPlant::advance`] the command computed from the previous sample. What the plant does when
//! that command is late or bad — hold, then zero volts and a latched fault — is the `command-gate`
//! crate, shared with the hardware bridge.
//!
//! This crate must never depend on the controller, the planner, hardware, IPC, the bus, clocks
//! (`std::time`), threads, files or printing: it sees only voltages in and joint measurements out,
//! so it can stand in for the real drive bit for bit in offline, lockstep and real-time runs.

pub mod actuator_lag;
pub mod config;
pub mod delay_line;
pub mod dynamics;
pub mod encoder;
pub mod integrator;
pub mod measurement;
pub mod noise;
pub mod parameters;
pub mod plant;

pub use config::{
    MAX_EXTRA_DELAY_TICKS, MAX_INITIAL_OFFSET_RAD, MAX_PAYLOAD_STEP_AT_S, MAX_SUBSTEPS,
    NonIdealConfig, PayloadStep, SimConfig,
};
pub use measurement::JointMeasurement;
pub use parameters::{DynamicParameters, inertia_parameters};
pub use plant::ScaraPlant;

#[cfg(test)]
pub(crate) mod test_support;
