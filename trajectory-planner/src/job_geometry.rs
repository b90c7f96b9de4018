//! A job's path as pieces of constant curvature (lines and circular arcs) parametrised by arc
//! length, with the corners between two lines replaced by circular blends.
//!
//! A blend of radius r at a corner is a circular arc tangent to both pieces (see
//! [`crate::job_fillet`]): between two lines turning by δ it touches each at r·tan(|δ|/2) from
//! the corner. The pieces are shortened by what the blend replaces. Corners that are already
//! tangent (collinear lines, a line or arc meeting the next piece in the same direction) are
//! passed through. Corners with a dwell, and all corners when the blend radius is 0, are stops.

use nalgebra::Vector2;

use crate::job_fillet::fillet;
use crate::{JobConfig, PlanError, SegmentConfig};

/// Start and `to_m` of an arc may differ in radius by this much, metres.
pub const ARC_RADIUS_TOLERANCE_M: f64 = 1e-6;

/// Two directions closer than this (rad) are the same: the corner needs no blend and no stop.
const TANGENT_TOLERANCE_RAD: f64 = 1e-9;

/// Pieces shorter than this (m) are dropped: a line shortened to nothing by two blends.
const MIN_PIECE_M: f64 = 1e-12;

/// Where a piece came from, for error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PieceOrigin {
    /// Part of segment `index` (1-based).
    Segment(usize),
    /// The blend at the corner after segment `index` (1-based).
    Blend(usize),
}

/// A piece of path of constant curvature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// From `start_m` along the unit vector `dir`.
    Line {
        /// Start point, metres.
        start_m: Vector2<f64>,
        /// Unit direction.
        dir: Vector2<f64>,
    },
    /// Around `center_m` at `radius_m`, from polar angle `start_rad`, turning `sign` (+1 ccw).
    Arc {
        /// Centre, metres.
        center_m: Vector2<f64>,
        /// Radius, metres.
        radius_m: f64,
        /// Polar angle of the start about the centre, rad.
        start_rad: f64,
        /// +1 counter-clockwise, −1 clockwise.
        sign: f64,
    },
}

/// Position, unit tangent and curvature vector (κ N, pointing to the centre) at one arc length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Position, metres.
    pub xy_m: Vector2<f64>,
    /// Unit tangent.
    pub tangent: Vector2<f64>,
    /// Curvature vector, 1/m: zero on lines, (centre − point)/r² on arcs.
    pub curvature_per_m: Vector2<f64>,
}

/// One piece: a shape, its length, whether the tip must stop at its end, and the dwell there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// The geometry.
    pub shape: Shape,
    /// Arc length, metres.
    pub length_m: f64,
    /// The tip comes to rest at the end of this piece.
    pub stop_after: bool,
    /// Time held at rest at the end, seconds (0 unless a dwell).
    pub dwell_s: f64,
    /// The segment or blend it belongs to.
    pub origin: PieceOrigin,
}

impl Shape {
    /// Radius of curvature, metres (infinite on lines).
    pub fn radius_m(&self) -> f64 {
        match *self {
            Shape::Line { .. } => f64::INFINITY,
            Shape::Arc { radius_m, .. } => radius_m,
        }
    }

    /// Position, tangent and curvature at arc length `s_m` from the piece start.
    pub fn at(&self, s_m: f64) -> PathPoint {
        match *self {
            Shape::Line { start_m, dir } => PathPoint {
                xy_m: start_m + dir * s_m,
                tangent: dir,
                curvature_per_m: Vector2::zeros(),
            },
            Shape::Arc {
                center_m,
                radius_m,
                start_rad,
                sign,
            } => {
                let (sin, cos) = (start_rad + sign * s_m / radius_m).sin_cos();
                let radial = Vector2::new(cos, sin);
                PathPoint {
                    xy_m: center_m + radial * radius_m,
                    tangent: Vector2::new(-sin, cos) * sign,
                    curvature_per_m: -radial / radius_m,
                }
            }
        }
    }
}

/// One segment before blending: its shape, length and end.
struct Raw {
    shape: Shape,
    length_m: f64,
    end_m: Vector2<f64>,
}

/// The job's pieces, in order, blends included; arcs not yet split (see `job_plan`).
pub fn build_pieces(cfg: &JobConfig) -> Result<Vec<Piece>, PlanError> {
    let mut raws = Vec::with_capacity(cfg.segments.len());
    let mut at = Vector2::from(cfg.start_xy_m);
    for (i, segment) in cfg.segments.iter().enumerate() {
        let raw = raw_segment(i + 1, segment, at)?;
        at = raw.end_m;
        raws.push(raw);
    }
    // Shortening of each segment at its start and end by the blends around it.
    let mut trims = vec![[0.0_f64; 2]; raws.len()];
    let mut blends = vec![None; raws.len()];
    for i in 0..raws.len().saturating_sub(1) {
        if cfg.segments[i].dwell_s().is_some() || cfg.blend_radius_m == 0.0 {
            continue;
        }
        let (a, b) = (&raws[i], &raws[i + 1]);
        let turn_rad = turn_angle(a, b);
        if turn_rad.abs() < TANGENT_TOLERANCE_RAD {
            continue;
        }
        let blend = fillet(
            (a.shape, a.length_m),
            (b.shape, b.length_m),
            turn_rad.signum(),
            cfg.blend_radius_m,
        )
        .ok_or_else(|| blend_too_large(cfg, &raws, i + 1))?;
        trims[i][1] = blend.tail_m;
        trims[i + 1][0] = blend.head_m;
        blends[i] = Some(Piece {
            shape: blend.shape,
            length_m: blend.length_m,
            stop_after: false,
            dwell_s: 0.0,
            origin: PieceOrigin::Blend(i + 1),
        });
    }
    assemble(cfg, &raws, &trims, &blends)
}

/// The trimmed segments and blends in order, with their stops; refuses blends that do not fit.
fn assemble(
    cfg: &JobConfig,
    raws: &[Raw],
    trims: &[[f64; 2]],
    blends: &[Option<Piece>],
) -> Result<Vec<Piece>, PlanError> {
    let mut pieces = Vec::with_capacity(2 * raws.len());
    for (i, raw) in raws.iter().enumerate() {
        let [head_m, tail_m] = trims[i];
        let length_m = raw.length_m - head_m - tail_m;
        if length_m < -MIN_PIECE_M {
            // Name the corner whose blend no longer fits: the later one if both are blended.
            let corner = if tail_m > 0.0 { i + 1 } else { i };
            return Err(blend_too_large(cfg, raws, corner));
        }
        let next_tangent = i + 1 < raws.len() && tangent_join(&raws[i], &raws[i + 1]);
        let stop_after = cfg.segments[i].dwell_s().is_some()
            || i + 1 == raws.len()
            || (blends[i].is_none() && !(cfg.blend_radius_m > 0.0 && next_tangent));
        let shape = match raw.shape {
            Shape::Line { start_m, dir } => Shape::Line {
                start_m: start_m + dir * head_m,
                dir,
            },
            Shape::Arc {
                center_m,
                radius_m,
                start_rad,
                sign,
            } => Shape::Arc {
                center_m,
                radius_m,
                start_rad: start_rad + sign * head_m / radius_m,
                sign,
            },
        };
        if length_m > MIN_PIECE_M {
            pieces.push(Piece {
                shape,
                length_m,
                stop_after,
                dwell_s: cfg.segments[i].dwell_s().unwrap_or(0.0),
                origin: PieceOrigin::Segment(i + 1),
            });
        } else if let Some(last) = pieces.last_mut() {
            last.stop_after |= stop_after;
        }
        pieces.extend(blends[i]);
    }
    Ok(pieces)
}

/// The error for a blend that does not fit at the corner after segment `corner` (1-based).
fn blend_too_large(cfg: &JobConfig, raws: &[Raw], corner: usize) -> PlanError {
    let (a, b) = (&raws[corner - 1], &raws[corner]);
    let turn_rad = turn_angle(a, b).abs();
    // Each line gives at most its length (half of it if blended at both ends).
    let share = |i: usize, raw: &Raw| {
        let both = i > 0 && i + 1 < raws.len();
        if both {
            raw.length_m / 2.0
        } else {
            raw.length_m
        }
    };
    let room_m = share(corner - 1, a).min(share(corner, b));
    PlanError::BlendTooLarge {
        corner,
        blend_radius_m: cfg.blend_radius_m,
        turn_rad,
        max_radius_m: room_m / (turn_rad / 2.0).tan(),
    }
}

/// Signed angle from the end direction of `a` to the start direction of `b`, rad.
fn turn_angle(a: &Raw, b: &Raw) -> f64 {
    let out = a.shape.at(a.length_m).tangent;
    let into = b.shape.at(0.0).tangent;
    out.perp(&into).atan2(out.dot(&into))
}

/// Whether `a` ends in the direction `b` starts.
fn tangent_join(a: &Raw, b: &Raw) -> bool {
    turn_angle(a, b).abs() < TANGENT_TOLERANCE_RAD
}

/// One segment from `from_m`, checked: nonzero length, an arc's radii agree.
fn raw_segment(
    index: usize,
    segment: &SegmentConfig,
    from_m: Vector2<f64>,
) -> Result<Raw, PlanError> {
    let refuse = |problem: String| PlanError::JobSegment {
        index,
        kind: segment.kind(),
        brief: problem.clone(),
        problem,
    };
    let to_m = Vector2::from(segment.to_m());
    match *segment {
        SegmentConfig::Line { .. } => {
            let along = to_m - from_m;
            let length_m = along.norm();
            if length_m < MIN_PIECE_M {
                return Err(refuse(format!(
                    "ends where it starts, ({:.4}, {:.4}) m: a line needs a length",
                    to_m[0], to_m[1]
                )));
            }
            let shape = Shape::Line {
                start_m: from_m,
                dir: along / length_m,
            };
            Ok(Raw {
                shape,
                length_m,
                end_m: to_m,
            })
        }
        SegmentConfig::Arc {
            center_m,
            clockwise,
            ..
        } => raw_arc(from_m, Vector2::from(center_m), to_m, clockwise).map_err(refuse),
    }
}

/// An arc from `from_m` to `to_m` about `center_m`; the reason in words if it is not one.
fn raw_arc(
    from_m: Vector2<f64>,
    center_m: Vector2<f64>,
    to_m: Vector2<f64>,
    clockwise: bool,
) -> Result<Raw, String> {
    let (r0, r1) = ((from_m - center_m).norm(), (to_m - center_m).norm());
    if (r0 - r1).abs() > ARC_RADIUS_TOLERANCE_M {
        return Err(format!(
            "the start ({:.4}, {:.4}) m is {r0:.7} m from the centre ({:.4}, {:.4}) m but to_m \
             ({:.4}, {:.4}) m is {r1:.7} m: they must agree within {ARC_RADIUS_TOLERANCE_M} m",
            from_m[0], from_m[1], center_m[0], center_m[1], to_m[0], to_m[1]
        ));
    }
    if r0 < 1e-6 {
        return Err("starts at its centre: an arc needs a radius".to_owned());
    }
    use std::f64::consts::TAU;
    let (a0, a1) = (polar(from_m - center_m), polar(to_m - center_m));
    let sign = if clockwise { -1.0 } else { 1.0 };
    let mut sweep_rad = (sign * (a1 - a0)).rem_euclid(TAU);
    if sweep_rad * r0 < MIN_PIECE_M {
        sweep_rad = TAU; // to_m at the start: a full circle
    }
    let shape = Shape::Arc {
        center_m,
        radius_m: r0,
        start_rad: a0,
        sign,
    };
    let length_m = sweep_rad * r0;
    Ok(Raw {
        shape,
        length_m,
        end_m: shape.at(length_m).xy_m,
    })
}

/// Polar angle of `v`, rad.
fn polar(v: Vector2<f64>) -> f64 {
    v[1].atan2(v[0])
}
