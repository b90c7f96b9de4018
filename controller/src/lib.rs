//! The controller of the SCARA arm: the hierarchical sliding-mode control of the paper
//! ("Design of a Fuzzy–Sliding Mode Controller for a SCARA Robot to Reduce Chattering") and a
//! PD + feed-forward baseline, as a pure, deterministic step function.
//!
//! Every tick [`Controller::step`] turns a [`JointReference`] (θd, θ̇d, θ̈d) and a [`JointState`]
//! (θ, θ̇) into a [`ControlOutput`]: the joint voltages, clamped to `u_limit_v`, with the error,
//! the switching line `s` (Eq. 3), the distance `d` to it (Eq. 10) and the [`Region`] each axis is
//! in. Three laws, chosen by [`Law`]:
//!
//! - **`smc-two-dead-zones`**, the paper's reference: Eq. 4 with the disturbance term ψf reduced
//!   in two nested dead zones around the switching line ([`dead_zones`]).
//! - **`fsmc`**, the paper's proposal: Eq. 11, where ψf is replaced inside the fuzzy dead zone by
//!   the output of a fuzzy inference ([`fuzzy`], Table 1, Eqs. 12-13) on `s` and its per-sample
//!   change ([`fsmc`]).
//! - **`pd`**: PD plus inverse-model feed-forward on the identified linear model ([`pd`]).
//!
//! All three are built from the same section at construction, so the law can be switched on the
//! running arm ([`Controller::switch_law`]) without allocation, bumpless: the new law's output is
//! reached from the old one's last by a transfer whose steps are bounded by the largest change of
//! the 100 outputs before ([`law_switch`]).
//!
//! Both sliding laws run the hybrid hierarchy of Section 2.1 ([`hierarchy`]): axis 1 slides from
//! the start, axis 2 runs proportional control until axis 1 nears its switching line.
//! [`existence`] evaluates the sliding-mode existence conditions (Eqs. 5-9) for a configuration.
//!
//! Between the encoder and the law sits an [`estimator`] (`[controller.estimator]`): none (the
//! measured state, the paper's setting), a filtered difference, a model-based observer or Levant's
//! differentiator; under any but none the fuzzy input `ṡ_f` comes from the estimated state.
//!
//! All parameters, the fuzzy rule base included, come from the `[controller]` section of the
//! configuration ([`ControllerConfig`]), validated once at construction.
//!
//! This crate must never depend on hardware, IPC, the bus, clocks (`std::time`), threads, files or
//! printing: it sees only joint references and joint states, so the simulated arm and the real
//! drive are indistinguishable to it. The step and the fuzzy inference allocate nothing.

pub mod config;
pub mod controller;
pub mod dead_zones;
pub mod disturbance;
pub mod estimator;
pub mod existence;
pub mod fsmc;
pub mod fuzzy;
pub mod hierarchy;
pub mod joint;
pub mod law_switch;
pub mod pd;
pub mod reference_feed;
pub mod region;
pub mod switching_gains;
pub mod switching_line;

pub use config::{
    AxisConfig, ControllerConfig, DeadZonesConfig, FuzzyScalingConfig, HierarchyConfig,
    IdentifiedModel, Law, PdConfig, SlidingConfig,
};
pub use controller::{ControlOutput, Controller};
pub use estimator::{Estimate, Estimator, EstimatorConfig, EstimatorKind};
pub use fuzzy::{FuzzyEngine, RuleBaseConfig};
pub use joint::{JointReference, JointState};
pub use law_switch::{LawSwitch, SwitchRefused, Transfer};
pub use reference_feed::{Planned, ReferenceFeed, ReferenceSource};
pub use region::Region;

#[cfg(test)]
pub(crate) mod test_support;
