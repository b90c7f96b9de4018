//! Why the live planner refused a request: numbers only, so a refusal costs the loop no
//! allocation; its text is written where the answer is built (`Display`).

use core::fmt;

use crate::PlanError;

/// What the live planner is doing, as an operator sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Following a path.
    Moving,
    /// Slowing down on the path at the hold deceleration.
    Pausing,
    /// Stopped on the path, ready to resume.
    Paused,
    /// Speeding back up to the path's own timing.
    Resuming,
    /// At the end of the last move, holding.
    AtRest,
    /// The set's e-stop is latched: holding where the arm is.
    EStopped,
}

impl Phase {
    /// Lower-case words for answers and logs.
    pub fn words(self) -> &'static str {
        match self {
            Phase::Moving => "moving",
            Phase::Pausing => "pausing",
            Phase::Paused => "paused",
            Phase::Resuming => "resuming",
            Phase::AtRest => "at rest",
            Phase::EStopped => "e-stopped",
        }
    }
}

/// A request the live planner did not take, and why.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// The e-stop is latched: only a reset is taken.
    EStopped,
    /// A move needs the arm at rest (paused, or at the end of its move).
    Moving(Phase),
    /// `pause` with nothing moving, or already paused.
    NothingToPause(Phase),
    /// `resume` without a pause.
    NotPaused(Phase),
    /// An argument breaks its rule.
    Argument {
        /// The argument's name as on the command line.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule, in words.
        rule: &'static str,
    },
    /// The move's peak tip speed or acceleration would exceed the arm's limit.
    TooFast {
        /// "speed" or "acceleration".
        what: &'static str,
        /// The move's peak.
        peak: f64,
        /// The limit (`[arm]`).
        limit: f64,
        /// "m/s" or "m/s²".
        unit: &'static str,
    },
    /// Out of reach or through the singularity.
    Path(PlanError),
    /// The line leaves `[arm] joint_limits_rad`.
    JointLimit {
        /// 1 or 2.
        joint: usize,
        /// Where, metres.
        xy_m: [f64; 2],
        /// The angle it needs, rad.
        q_rad: f64,
        /// The limits, rad.
        limits_rad: [f64; 2],
    },
    /// A job starts elsewhere than where the arm rests.
    NotAtJobStart {
        /// Where the reference rests, metres.
        rest_xy_m: [f64; 2],
        /// Where the job starts, metres.
        start_xy_m: [f64; 2],
    },
    /// The move would not end before the run does.
    PastRunEnd {
        /// The tick it would end at.
        end_tick: u64,
        /// Ticks in the run.
        run_ticks: u64,
    },
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::EStopped => write!(f, "the e-stop is latched: reset first"),
            Refusal::Moving(p) => write!(
                f,
                "the arm is {}: pause it first, or wait for its move's end",
                p.words()
            ),
            Refusal::NothingToPause(p) => write!(f, "nothing to pause: the arm is {}", p.words()),
            Refusal::NotPaused(p) => write!(f, "nothing to resume: the arm is {}", p.words()),
            Refusal::Argument { name, value, rule } => write!(f, "{name} = {value}: {rule}"),
            Refusal::TooFast {
                what,
                peak,
                limit,
                unit,
            } => write!(
                f,
                "too fast: peak tip {what} {peak:.3} {unit} exceeds the arm's limit {limit} {unit}"
            ),
            Refusal::Path(e) => short_path_error(f, e),
            Refusal::JointLimit {
                joint,
                xy_m,
                q_rad,
                limits_rad,
            } => write!(
                f,
                "({:.3}, {:.3}) m needs θ{joint} = {q_rad:.3} rad, outside [{}, {}]",
                xy_m[0], xy_m[1], limits_rad[0], limits_rad[1]
            ),
            Refusal::NotAtJobStart {
                rest_xy_m: [x, y],
                start_xy_m: [sx, sy],
            } => write!(
                f,
                "the arm rests at ({x:.3}, {y:.3}) m, the job starts at ({sx:.3}, {sy:.3}): \
                 move-to {sx} {sy} first"
            ),
            Refusal::PastRunEnd {
                end_tick,
                run_ticks,
            } => write!(
                f,
                "the move would end at tick {end_tick}, after the run's last ({})",
                run_ticks.saturating_sub(1)
            ),
        }
    }
}

/// A path error in the few words an operator's answer holds.
pub(crate) fn brief_path_error(e: &PlanError) -> String {
    Refusal::Path(e.clone()).to_string()
}

/// A path error in the few words an operator's answer holds (it has 96 bytes).
fn short_path_error(f: &mut fmt::Formatter<'_>, e: &PlanError) -> fmt::Result {
    match e {
        PlanError::OutsideWorkspace {
            xy_m,
            radius_m,
            min_radius_m,
            max_radius_m,
            ..
        } => write!(
            f,
            "unreachable: ({:.3}, {:.3}) m is {radius_m:.3} m from the base, outside \
             [{min_radius_m:.3}, {max_radius_m:.3}]",
            xy_m[0], xy_m[1]
        ),
        PlanError::ThroughSingularity {
            xy_m,
            abs_sin_q2,
            min_abs_sin_q2,
            ..
        } => write!(
            f,
            "through the singularity at ({:.3}, {:.3}) m: |sin q2| {abs_sin_q2:.3} < \
             {min_abs_sin_q2}",
            xy_m[0], xy_m[1]
        ),
        other => write!(f, "{other}"),
    }
}
