//! Why a plan cannot be built, in terms a user can act on: the point, its radius, the limits.

use config_rules::InvalidKey;

/// A plan (or a kinematics query) that cannot be served.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A point of the path is beyond the arm's reach or inside the hole around the base.
    #[error(
        "the path passes ({x:.4}, {y:.4}) m, {radius_m:.4} m from the base, outside the arm's \
         workspace: every point must lie between {min_radius_m:.4} m (|L1 - L2|) and \
         {max_radius_m:.4} m (L1 + L2) from the base",
        x = .xy_m[0],
        y = .xy_m[1]
    )]
    OutsideWorkspace {
        /// The `[planner]` key most to blame (see [`PlanError::key`]); empty from a direct
        /// kinematics call.
        key: &'static str,
        /// The offending point (the path's farthest or nearest point to the base), metres.
        xy_m: [f64; 2],
        /// Its distance from the base, metres.
        radius_m: f64,
        /// Inner edge of the workspace, |L1 − L2|.
        min_radius_m: f64,
        /// Outer edge of the workspace, L1 + L2.
        max_radius_m: f64,
    },

    /// A point of the path is reachable but so close to the stretched or folded arm that
    /// `|sin q2| <` [`crate::MIN_ABS_SIN_Q2`]: the joint rates would blow up.
    #[error(
        "the path passes ({x:.4}, {y:.4}) m, {radius_m:.4} m from the base, where the arm is \
         nearly stretched or folded (|sin q2| = {abs_sin_q2:.4}, below {min_abs_sin_q2}): every \
         point must lie between {min_radius_m:.4} m and {max_radius_m:.4} m from the base",
        x = .xy_m[0],
        y = .xy_m[1]
    )]
    ThroughSingularity {
        /// The `[planner]` key most to blame (see [`PlanError::key`]).
        key: &'static str,
        /// The offending point, metres.
        xy_m: [f64; 2],
        /// Its distance from the base, metres.
        radius_m: f64,
        /// |sin q2| there.
        abs_sin_q2: f64,
        /// The threshold, [`crate::MIN_ABS_SIN_Q2`].
        min_abs_sin_q2: f64,
        /// Smallest radius where `|sin q2|` reaches the threshold.
        min_radius_m: f64,
        /// Largest radius where `|sin q2|` reaches the threshold.
        max_radius_m: f64,
    },

    /// Joint rates asked for at a (nearly) singular configuration.
    #[error(
        "the Jacobian at q = ({q1:.4}, {q2:.4}) rad is nearly singular: |sin q2| = \
         {abs_sin_q2:.4} is below {min_abs_sin_q2}",
        q1 = .q_rad[0],
        q2 = .q_rad[1]
    )]
    SingularJacobian {
        /// The configuration, radians.
        q_rad: [f64; 2],
        /// |sin q2| there.
        abs_sin_q2: f64,
        /// The threshold, [`crate::MIN_ABS_SIN_Q2`].
        min_abs_sin_q2: f64,
    },

    /// The sample period handed to the plan is not a positive number of seconds.
    #[error(
        "the sample (tick) period handed to the planner must be a positive, finite number of seconds (got {period_s})"
    )]
    InvalidPeriod {
        /// The period given.
        period_s: f64,
    },

    /// The run needs more precomputed samples than [`crate::MAX_SAMPLES`].
    #[error(
        "a run of {duration_s} s sampled every {period_s} s needs {samples} samples, more than \
         the {max_samples} the planner precomputes"
    )]
    TooManySamples {
        /// `duration_s` of the plan.
        duration_s: f64,
        /// The sample period.
        period_s: f64,
        /// Samples needed (a float: it may not fit an integer).
        samples: f64,
        /// The limit.
        max_samples: usize,
    },

    /// A segment of a job (1-based `index`) cannot be followed: out of reach, too near a
    /// singularity, outside the joint limits, or not a proper line or arc.
    #[error("segment {index} ({kind}): {problem}")]
    JobSegment {
        /// The segment, counted from 1.
        index: usize,
        /// `"line"`, `"arc"`, or `"blend at its end"` for the blend after that segment.
        kind: &'static str,
        /// What is wrong, with the point and the limit.
        problem: String,
        /// The same in few words, for an operator's answer ([`PlanError::brief`]).
        brief: String,
    },

    /// The job's `blend_radius_m` does not fit a corner between two lines.
    #[error(
        "corner {corner} (between segments {corner} and {next}): a blend of radius \
         {blend_radius_m} m does not fit the {turn_deg:.1}° turn there, the lines are too short; \
         at most about {max_radius_m:.4} m fits",
        next = .corner + 1,
        turn_deg = .turn_rad.to_degrees()
    )]
    BlendTooLarge {
        /// The corner, after segment `corner` (1-based).
        corner: usize,
        /// The radius asked for, metres.
        blend_radius_m: f64,
        /// How much the path turns there, rad.
        turn_rad: f64,
        /// About the largest radius that fits there, metres.
        max_radius_m: f64,
    },

    /// A configuration value breaks a rule.
    #[error(transparent)]
    Invalid(#[from] InvalidKey),
}

impl PlanError {
    /// The error in few words, the segment named first: what an operator's answer (96 bytes)
    /// says of a refused job. The whole text is the `Display`.
    pub fn brief(&self) -> String {
        match self {
            PlanError::JobSegment {
                index, kind, brief, ..
            } => format!("segment {index} ({kind}): {brief}"),
            other => crate::live_refusal::brief_path_error(other),
        }
    }

    /// The `[planner]` key most to blame, relative to the section.
    ///
    /// For a job: `segment` for a segment that cannot be followed, `blend_radius_m` for a blend
    /// that does not fit.
    /// For a path that leaves the workspace or nears the singularity: `start_xy_m` if the start
    /// point itself is bad, otherwise `end_xy_m` (the start being fine, the end is what sends the
    /// line there). `duration_s` for too many samples. Empty where no `[planner]` key is to blame:
    /// a bad period (it is the caller's, e.g. `system.tick_period_s`) or a direct kinematics call.
    pub fn key(&self) -> &str {
        match self {
            PlanError::OutsideWorkspace { key, .. } | PlanError::ThroughSingularity { key, .. } => {
                key
            }
            PlanError::TooManySamples { .. } => "duration_s",
            PlanError::JobSegment { .. } => "segment",
            PlanError::BlendTooLarge { .. } => "blend_radius_m",
            PlanError::SingularJacobian { .. } | PlanError::InvalidPeriod { .. } => "",
            PlanError::Invalid(invalid) => &invalid.key,
        }
    }
}

impl From<PlanError> for InvalidKey {
    /// The key from [`PlanError::key`] and the error's own words as the rule.
    fn from(error: PlanError) -> Self {
        match error {
            PlanError::Invalid(invalid) => invalid,
            other => InvalidKey::new(other.key(), other.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converts_to_invalid_key_with_the_point_and_limits() {
        let error = PlanError::OutsideWorkspace {
            key: "end_xy_m",
            xy_m: [0.7, 0.0],
            radius_m: 0.7,
            min_radius_m: 0.05,
            max_radius_m: 0.65,
        };
        assert_eq!(error.key(), "end_xy_m");
        let invalid = InvalidKey::from(error).within("planner");
        assert_eq!(invalid.key, "planner.end_xy_m");
        assert_eq!(
            invalid.rule,
            "the path passes (0.7000, 0.0000) m, 0.7000 m from the base, outside the arm's \
             workspace: every point must lie between 0.0500 m (|L1 - L2|) and 0.6500 m (L1 + L2) \
             from the base"
        );
    }

    #[test]
    fn a_config_rule_passes_through_unchanged() {
        let rule = InvalidKey::new("move_s", "must be positive (got 0)");
        let error = PlanError::from(rule.clone());
        assert_eq!(error.key(), "move_s");
        assert_eq!(error.to_string(), "`move_s`: must be positive (got 0)");
        assert_eq!(InvalidKey::from(error), rule);
    }
}
