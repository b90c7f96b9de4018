//! A general fuzzy inference engine, everything from configuration (Section 2.2, Eqs. 12-13).
//!
//! N input variables (1 to [`MAX_INPUTS`]) on the universe [−1, 1], each with named triangular
//! sets ([`membership`]); named output singletons; rules given as a 2-input table (Table 1) or
//! as an explicit list ([`rule_base`]); firing strength by a t-norm (Eq. 12) and height
//! defuzzification (Eq. 13) in [`engine`].

pub mod engine;
pub mod membership;
pub mod rule_base;

pub use engine::FuzzyEngine;
pub use membership::Triangle;
pub use rule_base::{
    Defuzzifier, FuzzySetConfig, InputVariableConfig, OutputVariableConfig, RuleBaseConfig,
    RuleConfig, RuleTableConfig, SingletonConfig, TNorm,
};

/// The most input variables a rule base may have (the inference keeps its scratch on the stack).
pub const MAX_INPUTS: usize = 4;

/// The most sets one input variable may have.
pub const MAX_SETS_PER_INPUT: usize = 16;

/// The universe of discourse of every input and of the output: inputs are clipped to it, output
/// singletons must lie in it, and the input sets must cover it.
pub const UNIVERSE: [f64; 2] = [-1.0, 1.0];
