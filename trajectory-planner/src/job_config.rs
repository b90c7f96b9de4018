//! A job: the tip's path as a sequence of segments (lines and arcs), with its limits, and the
//! rules on its own numbers.
//!
//! Rules that need the arm (reach, singularity, joint limits) and the geometry (arc radii, blend
//! radii that fit) are checked when the plan is built, [`crate::JobPlan::new`].

use config_rules::{InvalidKey, count_in_range, each_in_range, in_range, positive_at_most};
use serde::{Deserialize, Serialize};

use crate::config::{MAX_RUN_S, MAX_XY_M};
use crate::{ArmConfig, Elbow};

/// Most segments a job may have.
pub const MAX_SEGMENTS: usize = 1000;

/// Highest tip speed limit accepted (m/s): a typo guard, far above any SCARA.
pub const MAX_SPEED_LIMIT_M_S: f64 = 10.0;

/// Highest tip acceleration limit accepted (m/s²).
pub const MAX_ACCEL_LIMIT_M_S2: f64 = 200.0;

/// Largest blend radius accepted (m); whether it fits each corner is checked with the plan.
pub const MAX_BLEND_RADIUS_M: f64 = 1.0;

/// Largest |angle| of a joint limit (rad): two turns either way.
pub const MAX_JOINT_LIMIT_RAD: f64 = 4.0 * std::f64::consts::PI;

/// A job: from `start_xy_m`, follow the segments in order, each from where the previous ended.
///
/// As TOML: the keys below, then one `[[segment]]` table per segment.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct JobConfig {
    /// Where the tip starts, x-y in metres in the base frame; the arm is there at rest at t = 0.
    pub start_xy_m: [f64; 2],
    /// Inverse-kinematics branch, kept along the whole job.
    pub elbow: Elbow,
    /// Tip speed limit along the path, m/s; positive.
    pub max_speed_m_s: f64,
    /// Tip acceleration limit, m/s²; positive. Bounds the tangential acceleration, and the normal
    /// acceleration v²/r on arcs and blends (the speed is lowered there).
    pub max_accel_m_s2: f64,
    /// Radius of the circular blend replacing each corner without a dwell, m.
    /// 0 (the default) stops at every corner.
    #[serde(default)]
    pub blend_radius_m: f64,
    /// `[[min, max], [min, max]]` for θ1 and θ2 in rad, if the job must stay inside them.
    #[serde(default)]
    pub joint_limits_rad: Option<[[f64; 2]; 2]>,
    /// The segments, in order: at least one, at most [`MAX_SEGMENTS`].
    #[serde(rename = "segment")]
    pub segments: Vec<SegmentConfig>,
}

/// One segment of a job, from the end of the previous one (or the job's start).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum SegmentConfig {
    /// A straight line to `to_m`.
    Line {
        /// End point, metres.
        to_m: [f64; 2],
        /// Hold still at the end for this many seconds (the tip stops there even if 0).
        #[serde(default)]
        dwell_s: Option<f64>,
    },
    /// A circular arc around `center_m` to `to_m`; `to_m` equal to the start is a full circle.
    Arc {
        /// Centre of the circle, metres; the start and `to_m` must be equally far from it (1e-6 m).
        center_m: [f64; 2],
        /// End point, metres.
        to_m: [f64; 2],
        /// Clockwise (seen from +z) rather than counter-clockwise.
        clockwise: bool,
        /// Hold still at the end for this many seconds (the tip stops there even if 0).
        #[serde(default)]
        dwell_s: Option<f64>,
    },
}

impl SegmentConfig {
    /// `"line"` or `"arc"`, as in the `kind` key.
    pub fn kind(&self) -> &'static str {
        match self {
            SegmentConfig::Line { .. } => "line",
            SegmentConfig::Arc { .. } => "arc",
        }
    }

    /// End point, metres.
    pub fn to_m(&self) -> [f64; 2] {
        match *self {
            SegmentConfig::Line { to_m, .. } | SegmentConfig::Arc { to_m, .. } => to_m,
        }
    }

    /// The dwell at the end, if any.
    pub fn dwell_s(&self) -> Option<f64> {
        match *self {
            SegmentConfig::Line { dwell_s, .. } | SegmentConfig::Arc { dwell_s, .. } => dwell_s,
        }
    }

    /// Finite points within [`MAX_XY_M`], dwell in [0, [`MAX_RUN_S`]]. Keys relative to the segment.
    pub fn validate(&self) -> Result<(), InvalidKey> {
        each_in_range("to_m", &self.to_m(), -MAX_XY_M, MAX_XY_M)?;
        if let SegmentConfig::Arc { center_m, .. } = self {
            each_in_range("center_m", center_m, -MAX_XY_M, MAX_XY_M)?;
        }
        if let Some(dwell_s) = self.dwell_s() {
            in_range("dwell_s", dwell_s, 0.0, MAX_RUN_S)?;
        }
        Ok(())
    }
}

/// `key` = `[[min, max], [min, max]]`: each within ±[`MAX_JOINT_LIMIT_RAD`], min < max.
/// The error names `key[axis]`.
pub(crate) fn validate_joint_limits(key: &str, limits: &[[f64; 2]; 2]) -> Result<(), InvalidKey> {
    for (axis, [min, max]) in limits.iter().enumerate() {
        let key = format!("{key}[{axis}]");
        let range = [*min, *max];
        each_in_range(&key, &range, -MAX_JOINT_LIMIT_RAD, MAX_JOINT_LIMIT_RAD)?;
        if min >= max {
            return Err(InvalidKey::new(
                key,
                format!("must be [min, max] with min < max (got [{min}, {max}])"),
            ));
        }
    }
    Ok(())
}

impl JobConfig {
    /// The job's own numbers: finite points, positive limits, blend radius in
    /// [0, [`MAX_BLEND_RADIUS_M`]], ordered joint limits, 1 to [`MAX_SEGMENTS`] segments.
    /// A segment's key is `segment[i].key`, i counted from 0 as in the file.
    pub fn validate(&self) -> Result<(), InvalidKey> {
        each_in_range("start_xy_m", &self.start_xy_m, -MAX_XY_M, MAX_XY_M)?;
        positive_at_most("max_speed_m_s", self.max_speed_m_s, MAX_SPEED_LIMIT_M_S)?;
        positive_at_most("max_accel_m_s2", self.max_accel_m_s2, MAX_ACCEL_LIMIT_M_S2)?;
        in_range(
            "blend_radius_m",
            self.blend_radius_m,
            0.0,
            MAX_BLEND_RADIUS_M,
        )?;
        if let Some(limits) = &self.joint_limits_rad {
            validate_joint_limits("joint_limits_rad", limits)?;
        }
        count_in_range("segment", self.segments.len(), 1, MAX_SEGMENTS)?;
        for (i, segment) in self.segments.iter().enumerate() {
            segment
                .validate()
                .map_err(|e| e.within(&format!("segment[{i}]")))?;
        }
        Ok(())
    }

    /// The job as this arm runs it: its limits within `[arm]`'s (`max_tip_speed_m_s`,
    /// `max_tip_accel_m_s2`: refused if above; `joint_limits_rad`: the two intersected). The
    /// key of an error is the job's.
    pub fn within_arm(&self, arm: &ArmConfig) -> Result<JobConfig, InvalidKey> {
        let above = |key: &str, value: f64, arm_key: &str, limit: f64| {
            InvalidKey::new(
                key,
                format!("{value} exceeds the arm's limit [arm] {arm_key} = {limit}"),
            )
        };
        if self.max_speed_m_s > arm.max_tip_speed_m_s {
            let (v, l) = (self.max_speed_m_s, arm.max_tip_speed_m_s);
            return Err(above("max_speed_m_s", v, "max_tip_speed_m_s", l));
        }
        if self.max_accel_m_s2 > arm.max_tip_accel_m_s2 {
            let (v, l) = (self.max_accel_m_s2, arm.max_tip_accel_m_s2);
            return Err(above("max_accel_m_s2", v, "max_tip_accel_m_s2", l));
        }
        let mut job = self.clone();
        job.joint_limits_rad = match (self.joint_limits_rad, arm.joint_limits_rad) {
            (Some(own), Some(arm)) => Some(intersect_limits(own, arm)?),
            (own, arm) => own.or(arm),
        };
        Ok(job)
    }
}

/// Both joint ranges at once; an error if they do not overlap on an axis.
fn intersect_limits(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> Result<[[f64; 2]; 2], InvalidKey> {
    let mut both = a;
    for axis in 0..2 {
        both[axis] = [a[axis][0].max(b[axis][0]), a[axis][1].min(b[axis][1])];
        if both[axis][0] >= both[axis][1] {
            return Err(InvalidKey::new(
                format!("joint_limits_rad[{axis}]"),
                format!(
                    "[{}, {}] does not overlap the arm's [arm] joint_limits_rad[{axis}] = [{}, {}]",
                    a[axis][0], a[axis][1], b[axis][0], b[axis][1]
                ),
            ));
        }
    }
    Ok(both)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A valid one-line job for the paper arm.
    pub(crate) fn one_line() -> JobConfig {
        JobConfig {
            start_xy_m: [0.4, 0.15],
            elbow: Elbow::Positive,
            max_speed_m_s: 0.2,
            max_accel_m_s2: 1.0,
            blend_radius_m: 0.0,
            joint_limits_rad: None,
            segments: vec![SegmentConfig::Line {
                to_m: [0.4, -0.15],
                dwell_s: None,
            }],
        }
    }

    #[test]
    fn validation_names_the_bad_key() {
        type Spoil = fn(&mut JobConfig);
        let cases: [(Spoil, &str); 9] = [
            (|c| c.max_speed_m_s = 0.0, "max_speed_m_s"),
            (|c| c.max_speed_m_s = f64::NAN, "max_speed_m_s"),
            (|c| c.max_accel_m_s2 = -1.0, "max_accel_m_s2"),
            (|c| c.blend_radius_m = -0.01, "blend_radius_m"),
            (|c| c.start_xy_m[1] = f64::INFINITY, "start_xy_m[1]"),
            (|c| c.segments.clear(), "segment"),
            (
                |c| c.joint_limits_rad = Some([[-1.0, 1.0], [2.0, 1.0]]),
                "joint_limits_rad[1]",
            ),
            (
                |c| {
                    c.segments.push(SegmentConfig::Arc {
                        center_m: [f64::NAN, 0.0],
                        to_m: [0.4, 0.15],
                        clockwise: false,
                        dwell_s: None,
                    });
                },
                "segment[1].center_m[0]",
            ),
            (
                |c| {
                    c.segments[0] = SegmentConfig::Line {
                        to_m: [0.4, 0.0],
                        dwell_s: Some(-1.0),
                    };
                },
                "segment[0].dwell_s",
            ),
        ];
        for (spoil, key) in cases {
            let mut cfg = one_line();
            spoil(&mut cfg);
            let err = cfg.validate().expect_err("spoiled job must be rejected");
            assert_eq!(err.key, key, "{err}");
        }
        assert_eq!(one_line().validate(), Ok(()));
        let mut many = one_line();
        many.segments = vec![many.segments[0]; MAX_SEGMENTS + 1];
        assert_eq!(many.validate().expect_err("too many").key, "segment");
    }

    #[test]
    fn the_arm_limits_bound_a_job() {
        let arm = |limits| ArmConfig {
            link_lengths_m: [0.35, 0.30],
            joint_limits_rad: limits,
            max_tip_speed_m_s: 0.3,
            max_tip_accel_m_s2: 1.0,
        };
        let job = one_line();
        assert_eq!(job.within_arm(&arm(None)), Ok(job.clone()));
        let fast = JobConfig {
            max_speed_m_s: 0.31,
            ..one_line()
        };
        let err = fast.within_arm(&arm(None)).expect_err("above the arm");
        assert_eq!(err.key, "max_speed_m_s");
        assert!(err.rule.contains("[arm] max_tip_speed_m_s = 0.3"), "{err}");
        let hard = JobConfig {
            max_accel_m_s2: 1.5,
            ..one_line()
        };
        let err = hard.within_arm(&arm(None)).expect_err("above the arm");
        assert_eq!(err.key, "max_accel_m_s2");
        let arm_limits = Some([[-1.0, 1.0], [0.2, 2.0]]);
        let inherited = job.within_arm(&arm(arm_limits)).expect("within");
        assert_eq!(inherited.joint_limits_rad, arm_limits);
        let own = JobConfig {
            joint_limits_rad: Some([[-2.0, 0.5], [0.1, 1.5]]),
            ..one_line()
        };
        let both = own.within_arm(&arm(arm_limits)).expect("overlapping");
        assert_eq!(both.joint_limits_rad, Some([[-1.0, 0.5], [0.2, 1.5]]));
        let apart = JobConfig {
            joint_limits_rad: Some([[1.5, 2.0], [0.1, 1.5]]),
            ..one_line()
        };
        let err = apart.within_arm(&arm(arm_limits)).expect_err("no overlap");
        assert_eq!(err.key, "joint_limits_rad[0]");
    }

    #[test]
    fn parses_from_toml_segment_tables() {
        let text = r#"
            start_xy_m = [0.4, 0.15]
            elbow = "positive"
            max_speed_m_s = 0.2
            max_accel_m_s2 = 1.0
            blend_radius_m = 0.02
            joint_limits_rad = [[-3.0, 3.0], [0.1, 3.0]]

            [[segment]]
            kind = "line"
            to_m = [0.4, -0.15]
            dwell_s = 0.5

            [[segment]]
            kind = "arc"
            center_m = [0.3, -0.15]
            to_m = [0.2, -0.15]
            clockwise = true
        "#;
        let job: JobConfig = toml::from_str(text).expect("a complete job");
        assert_eq!(job.blend_radius_m, 0.02);
        assert_eq!(job.joint_limits_rad, Some([[-3.0, 3.0], [0.1, 3.0]]));
        assert_eq!(
            job.segments,
            vec![
                SegmentConfig::Line {
                    to_m: [0.4, -0.15],
                    dwell_s: Some(0.5)
                },
                SegmentConfig::Arc {
                    center_m: [0.3, -0.15],
                    to_m: [0.2, -0.15],
                    clockwise: true,
                    dwell_s: None
                },
            ]
        );
        assert_eq!(job.validate(), Ok(()));
        // Unknown keys, in the job or in a segment, and unknown kinds are refused.
        for spoiled in [
            text.replace("blend_radius_m", "blend_m"),
            text.replace("dwell_s = 0.5", "dwell_ms = 500"),
            text.replace("kind = \"line\"", "kind = \"spline\""),
        ] {
            assert!(toml::from_str::<JobConfig>(&spoiled).is_err(), "{spoiled}");
        }
    }
}
