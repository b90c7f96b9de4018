//! Commissioning a new arm, as pure cores: the excitation `scara identify` runs ([`excitation`]),
//! the least-squares fit of the linear axis model to what was recorded ([`fit`], over the
//! zero-phase low-pass of [`filter`]), and the design of the sliding gains from the identified
//! model with a stated margin to the existence conditions, Eqs. 6-9 ([`design`]).
//!
//! The paper identifies J and B of each axis with the signal compression method (a swept
//! excitation), then designs the switching gains from J/k and B/k. Here the sweep is a chirp of
//! voltage on one axis at a time, the other held; the fit is an equation-error least squares on
//! the filtered angles and voltages, with the transport delay searched; the design centres each
//! switching-gain pair on its limit (Table 5's right column) with a margin.
//!
//! This crate must never depend on the bus, iceoryx2, the runtime, the plant or the planner,
//! clocks (`std::time`), threads, files or printing: deterministic functions over plain data
//! (the shells record, read, print and write).

pub mod config;
pub mod design;
pub mod excitation;
pub mod filter;
pub mod fit;

pub use config::IdentifyConfig;
pub use excitation::{ExcitationOutput, Exciter, Phase, Schedule};
pub use fit::{AxisFit, FitError, FitOptions, Recorded, fit};
