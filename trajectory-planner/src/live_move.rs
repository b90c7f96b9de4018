//! A live `move-to`: a straight line from the pose at rest to a target, timed and checked.
//!
//! Timing (trapezoidal, [`Profile::Trapezoidal`]): with a duration T the profile accelerates
//! over a quarter of it ([`DEFAULT_ACCEL_FRACTION`]); its peak speed L / (T (1 − f)) and
//! acceleration v / (f T) must stay within the arm's limits. Without one, the fastest the limits
//! allow: cruise at V after accelerating at A (T = L/V + V/A, f = (V/A)/T) when the line is long
//! enough to reach V (L ≥ V²/A), else a triangle (T = 2 √(L/A), f = ½).
//! Checks: reach and singularity exactly ([`crate::check_segment`]), and the joint limits at
//! points [`JOINT_LIMIT_STEP_M`] apart at most. Allocates nothing, also when it refuses.

use nalgebra::Vector2;

use crate::config::{MAX_RUN_S, MAX_XY_M};
use crate::{
    DEFAULT_ACCEL_FRACTION, Elbow, JOINT_LIMIT_STEP_M, LinePlan, LiveLimits, Profile, Refusal,
    ScaraKinematics, TimeScaling,
};

/// The shortest move, seconds: a target where the reference already stands takes this long.
pub const MIN_MOVE_S: f64 = 1e-3;

/// A `move-to` as the operator asked for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoveRequest {
    /// The target, metres in the base frame.
    pub xy_m: [f64; 2],
    /// The move's duration, if given (s).
    pub duration_s: Option<f64>,
    /// The tip's speed limit for this move, if given (m/s); at most the arm's.
    pub max_speed_m_s: Option<f64>,
}

/// The line from `here` (at rest, on the `elbow` branch) to the request's target.
pub fn plan(
    kin: &ScaraKinematics,
    elbow: Elbow,
    limits: &LiveLimits,
    here_q_rad: Vector2<f64>,
    request: &MoveRequest,
) -> Result<LinePlan, Refusal> {
    check_arguments(limits, request)?;
    let end = Vector2::from(request.xy_m);
    let length_m = (end - kin.forward(here_q_rad)).norm();
    let scaling = timing(limits, request, length_m)?;
    let line = LinePlan::from_pose(kin, here_q_rad, end, scaling, elbow).map_err(Refusal::Path)?;
    if let Some(l) = &limits.joint_limits_rad {
        check_joint_limits(&line, length_m, l)?;
    }
    Ok(line)
}

fn check_arguments(limits: &LiveLimits, r: &MoveRequest) -> Result<(), Refusal> {
    let bad = |name, value, rule| Err(Refusal::Argument { name, value, rule });
    for (name, v) in [("x", r.xy_m[0]), ("y", r.xy_m[1])] {
        if !(v.is_finite() && v.abs() <= MAX_XY_M) {
            return bad(name, v, "must be a finite number of metres within ±10");
        }
    }
    if let Some(t) = r.duration_s
        && !(t > 0.0 && t <= MAX_RUN_S)
    {
        return bad("--duration", t, "must be positive and at most 600 s");
    }
    if let Some(v) = r.max_speed_m_s
        && !(v > 0.0 && v <= limits.max_tip_speed_m_s)
    {
        return bad(
            "--max-velocity",
            v,
            "must be positive and at most the arm's max_tip_speed_m_s",
        );
    }
    Ok(())
}

/// The time scaling of a line of `length_m` (see the module docs).
fn timing(limits: &LiveLimits, r: &MoveRequest, length_m: f64) -> Result<TimeScaling, Refusal> {
    let accel = limits.max_tip_accel_m_s2;
    let (move_s, fraction) = match r.duration_s {
        Some(t) => {
            let f = DEFAULT_ACCEL_FRACTION;
            let peak = length_m / (t * (1.0 - f));
            check_peak("speed", peak, limits.max_tip_speed_m_s, "m/s")?;
            check_peak("acceleration", peak / (f * t), accel, "m/s²")?;
            (t, f)
        }
        None => {
            let v = r.max_speed_m_s.unwrap_or(limits.max_tip_speed_m_s);
            if length_m >= v * v / accel {
                let t = length_m / v + v / accel;
                (t, (v / accel) / t)
            } else {
                (2.0 * (length_m / accel).sqrt(), 0.5)
            }
        }
    };
    TimeScaling::new(Profile::Trapezoidal, move_s.max(MIN_MOVE_S), fraction).map_err(|_| {
        Refusal::Argument {
            name: "--duration",
            value: move_s,
            rule: "gives no valid time scaling",
        }
    })
}

fn check_peak(
    what: &'static str,
    peak: f64,
    limit: f64,
    unit: &'static str,
) -> Result<(), Refusal> {
    // A rounding hair above the limit is the limit.
    if peak > limit * (1.0 + 1e-9) {
        return Err(Refusal::TooFast {
            what,
            peak,
            limit,
            unit,
        });
    }
    Ok(())
}

fn check_joint_limits(
    line: &LinePlan,
    length_m: f64,
    limits: &[[f64; 2]; 2],
) -> Result<(), Refusal> {
    let steps = (length_m / JOINT_LIMIT_STEP_M).ceil().max(1.0) as usize;
    for k in 0..=steps {
        let f = k as f64 / steps as f64;
        let q = line.q_at_fraction(f);
        for axis in 0..2 {
            let [min, max] = limits[axis];
            if !(min..=max).contains(&q[axis]) {
                let xy = line.start_xy_m().lerp(&line.end_xy_m(), f);
                return Err(Refusal::JointLimit {
                    joint: axis + 1,
                    xy_m: [xy.x, xy.y],
                    q_rad: q[axis],
                    limits_rad: limits[axis],
                });
            }
        }
    }
    Ok(())
}
