//! Whether a straight segment stays inside the arm's workspace and clear of its singularities.
//!
//! Exact, not sampled: along a segment the distance to the base is largest at an endpoint (it is
//! convex) and smallest at the foot of the perpendicular from the base, clamped to the segment.
//! |sin q2| depends on the radius only and is unimodal in it (cos q2 rises with r, law of cosines),
//! so its minimum over the segment is at one of those same two radii. Checking the two endpoints
//! and the nearest point therefore checks every point of the segment.

use nalgebra::Vector2;

use crate::{MIN_ABS_SIN_Q2, PlanError, ScaraKinematics};

/// The point of the segment `start`–`end` nearest the base (the origin).
pub fn nearest_point_to_base(start: Vector2<f64>, end: Vector2<f64>) -> Vector2<f64> {
    let along = end - start;
    let length2 = along.norm_squared();
    if length2 == 0.0 {
        return start;
    }
    // Foot of the perpendicular: minimise |start + u·along|², u = −start·along / |along|².
    let u = (-start.dot(&along) / length2).clamp(0.0, 1.0);
    start + along * u
}

/// Rejects a segment that leaves the workspace or comes within [`MIN_ABS_SIN_Q2`] of a singularity.
/// The error names the offending point; its key is `start_xy_m` for the start point, `end_xy_m`
/// for anything else (see [`PlanError::key`]).
pub fn check_segment(
    kin: &ScaraKinematics,
    start: Vector2<f64>,
    end: Vector2<f64>,
) -> Result<(), PlanError> {
    let candidates = [
        ("start_xy_m", start),
        ("end_xy_m", end),
        ("end_xy_m", nearest_point_to_base(start, end)),
    ];
    check_points(kin, &candidates)
}

/// Rejects the first of `candidates` out of reach, then the first too near a singularity, each
/// error with that candidate's key. A set of points that holds a path's nearest and farthest
/// points from the base checks the whole path (see the module docs).
pub(crate) fn check_points(
    kin: &ScaraKinematics,
    candidates: &[(&'static str, Vector2<f64>)],
) -> Result<(), PlanError> {
    // Out of reach is the more basic fault: report it before any singularity.
    for &(key, point) in candidates {
        let radius_m = point.norm();
        if radius_m > kin.max_reach_m() || radius_m < kin.min_reach_m() {
            return Err(PlanError::OutsideWorkspace {
                key,
                xy_m: point.into(),
                radius_m,
                min_radius_m: kin.min_reach_m(),
                max_radius_m: kin.max_reach_m(),
            });
        }
    }
    // |cos q2| may not exceed this where |sin q2| = MIN_ABS_SIN_Q2.
    let max_abs_cos = (1.0 - MIN_ABS_SIN_Q2 * MIN_ABS_SIN_Q2).sqrt();
    for &(key, point) in candidates {
        let radius_m = point.norm();
        let cos_q2 = kin.cos_q2_at_radius(radius_m).clamp(-1.0, 1.0);
        let abs_sin_q2 = (1.0 - cos_q2 * cos_q2).sqrt();
        if abs_sin_q2 < MIN_ABS_SIN_Q2 {
            return Err(PlanError::ThroughSingularity {
                key,
                xy_m: point.into(),
                radius_m,
                abs_sin_q2,
                min_abs_sin_q2: MIN_ABS_SIN_Q2,
                min_radius_m: kin.radius_at_cos_q2(-max_abs_cos),
                max_radius_m: kin.radius_at_cos_q2(max_abs_cos),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::paper_arm;
    use approx::assert_abs_diff_eq;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    #[test]
    fn nearest_point_is_interior_or_an_endpoint() {
        assert_eq!(
            nearest_point_to_base(v(-0.3, 0.1), v(0.3, 0.1)),
            v(0.0, 0.1)
        );
        assert_eq!(nearest_point_to_base(v(0.2, 0.1), v(0.4, 0.1)), v(0.2, 0.1));
        assert_eq!(nearest_point_to_base(v(0.4, 0.1), v(0.2, 0.1)), v(0.2, 0.1));
        assert_eq!(nearest_point_to_base(v(0.4, 0.1), v(0.4, 0.1)), v(0.4, 0.1));
        // Oblique: from (0.4, 0) to (0, 0.4) the foot is (0.2, 0.2).
        assert_abs_diff_eq!(
            nearest_point_to_base(v(0.4, 0.0), v(0.0, 0.4)),
            v(0.2, 0.2),
            epsilon = 1e-15
        );
    }

    #[test]
    fn the_paper_segment_is_accepted() {
        assert_eq!(
            check_segment(&paper_arm(), v(0.4, 0.15), v(0.4, -0.15)),
            Ok(())
        );
    }

    #[test]
    fn beyond_reach_names_the_endpoint() {
        let kin = paper_arm();
        match check_segment(&kin, v(0.4, 0.15), v(0.7, 0.0)) {
            Err(PlanError::OutsideWorkspace { key, xy_m, .. }) => {
                assert_eq!(key, "end_xy_m");
                assert_eq!(xy_m, [0.7, 0.0]);
            }
            other => panic!("accepted or wrong error: {other:?}"),
        }
        match check_segment(&kin, v(0.0, 0.66), v(0.4, 0.15)) {
            Err(PlanError::OutsideWorkspace { key, .. }) => assert_eq!(key, "start_xy_m"),
            other => panic!("accepted or wrong error: {other:?}"),
        }
    }

    #[test]
    fn crossing_the_base_hole_names_the_interior_point() {
        // Both ends reachable, the line passes 1 cm from the base: inside the 5 cm hole.
        match check_segment(&paper_arm(), v(-0.3, 0.01), v(0.3, 0.01)) {
            Err(PlanError::OutsideWorkspace {
                key,
                xy_m,
                radius_m,
                min_radius_m,
                ..
            }) => {
                assert_eq!(key, "end_xy_m");
                assert_abs_diff_eq!(xy_m[0], 0.0, epsilon = 1e-15);
                assert_abs_diff_eq!(xy_m[1], 0.01, epsilon = 1e-15);
                assert_abs_diff_eq!(radius_m, 0.01, epsilon = 1e-15);
                assert_abs_diff_eq!(min_radius_m, 0.05, epsilon = 1e-15);
            }
            other => panic!("accepted or wrong error: {other:?}"),
        }
    }

    #[test]
    fn touching_the_outer_boundary_is_singular() {
        // 0.6495 m < L1 + L2 = 0.65 m: reachable, but |sin q2| ≈ 0.079.
        match check_segment(&paper_arm(), v(0.4, 0.0), v(0.6495, 0.0)) {
            Err(PlanError::ThroughSingularity {
                key,
                xy_m,
                abs_sin_q2,
                max_radius_m,
                ..
            }) => {
                assert_eq!(key, "end_xy_m");
                assert_eq!(xy_m, [0.6495, 0.0]);
                assert!(abs_sin_q2 < MIN_ABS_SIN_Q2);
                assert!(max_radius_m < 0.6495 && max_radius_m > 0.649);
            }
            other => panic!("accepted or wrong error: {other:?}"),
        }
    }

    #[test]
    fn grazing_the_inner_boundary_is_singular_at_the_interior_point() {
        // Passes 5.1 cm from the base, just outside the 5 cm hole: the folded arm, |sin q2| ≈ 0.03.
        match check_segment(&paper_arm(), v(-0.3, 0.051), v(0.3, 0.051)) {
            Err(PlanError::ThroughSingularity {
                key,
                xy_m,
                min_radius_m,
                ..
            }) => {
                assert_eq!(key, "end_xy_m");
                assert_abs_diff_eq!(xy_m[0], 0.0, epsilon = 1e-15);
                assert!(min_radius_m > 0.051);
            }
            other => panic!("accepted or wrong error: {other:?}"),
        }
    }

    #[test]
    fn the_singular_band_edges_sit_at_the_threshold() {
        let kin = paper_arm();
        let Err(PlanError::ThroughSingularity {
            min_radius_m,
            max_radius_m,
            ..
        }) = check_segment(&kin, v(0.4, 0.0), v(0.6495, 0.0))
        else {
            panic!("expected a singularity error");
        };
        for r in [min_radius_m, max_radius_m] {
            let c = kin.cos_q2_at_radius(r);
            assert_abs_diff_eq!((1.0 - c * c).sqrt(), MIN_ABS_SIN_Q2, epsilon = 1e-9);
        }
        // Just inside the band edges the segment is accepted.
        let inside = v(max_radius_m - 1e-6, 0.0);
        assert_eq!(check_segment(&kin, v(0.4, 0.0), inside), Ok(()));
    }
}
