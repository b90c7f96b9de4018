//! The circular blend (fillet) of a given radius at a corner between two pieces, lines or arcs.
//!
//! The fillet's centre lies at distance r from both pieces on the side the path turns to: on the
//! intersection of the two pieces' offset curves (a line shifted by r, or a concentric circle of
//! radius R ∓ r), the intersection nearest the corner. The fillet touches each piece at the foot
//! of the centre on it, where their tangents agree (checked).

use std::f64::consts::TAU;

use nalgebra::Vector2;

use crate::job_geometry::Shape;

/// The tangents of a fillet and a piece where they touch must agree this well.
const TOUCH_TOLERANCE: f64 = 1e-7;

/// A fillet and how much it takes off the pieces around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fillet {
    /// The blend, an arc of the given radius.
    pub shape: Shape,
    /// Its arc length, metres.
    pub length_m: f64,
    /// Arc length taken off the end of the first piece, metres.
    pub tail_m: f64,
    /// Arc length taken off the start of the second piece, metres.
    pub head_m: f64,
}

/// A piece's supporting curve shifted sideways.
#[derive(Debug, Clone, Copy)]
enum Offset {
    Line {
        point: Vector2<f64>,
        dir: Vector2<f64>,
    },
    Circle {
        center: Vector2<f64>,
        radius: f64,
    },
}

/// The fillet of `radius_m` between `a` (of length `a_len_m`, ending at the corner) and `b`
/// (of length `b_len_m`, starting there), turning `side` (+1 left, −1 right); None where it
/// does not fit (no centre, or a touch point beyond either piece).
pub fn fillet(
    (a, a_len_m): (Shape, f64),
    (b, b_len_m): (Shape, f64),
    side: f64,
    radius_m: f64,
) -> Option<Fillet> {
    let corner = a.at(a_len_m).xy_m;
    let center = nearest(
        intersections(offset(a, side, radius_m)?, offset(b, side, radius_m)?),
        corner,
    )?;
    let (t1, t2) = (foot(a, center), foot(b, center));
    let tail_m = along(a, t1, corner);
    let head_m = along(b, corner, t2);
    if !(tail_m <= a_len_m && head_m <= b_len_m) {
        return None;
    }
    let (p1, p2) = (t1 - center, t2 - center);
    let sweep_rad = (side * (polar(p2) - polar(p1))).rem_euclid(TAU);
    let shape = Shape::Arc {
        center_m: center,
        radius_m,
        start_rad: polar(p1),
        sign: side,
    };
    let length_m = sweep_rad * radius_m;
    let touches = (shape.at(0.0).tangent - a.at(a_len_m - tail_m).tangent).norm() < TOUCH_TOLERANCE
        && (shape.at(length_m).tangent - b.at(head_m).tangent).norm() < TOUCH_TOLERANCE;
    touches.then_some(Fillet {
        shape,
        length_m,
        tail_m,
        head_m,
    })
}

/// The curve at distance `r` on `side` of the travel direction.
fn offset(shape: Shape, side: f64, r: f64) -> Option<Offset> {
    match shape {
        Shape::Line { start_m, dir } => Some(Offset::Line {
            point: start_m + Vector2::new(-dir[1], dir[0]) * (side * r),
            dir,
        }),
        Shape::Arc {
            center_m,
            radius_m,
            sign,
            ..
        } => {
            // Left of a counter-clockwise arc is its centre's side.
            let radius = radius_m - side * sign * r;
            (radius > 0.0).then_some(Offset::Circle {
                center: center_m,
                radius,
            })
        }
    }
}

/// Up to two intersection points of two offset curves.
fn intersections(a: Offset, b: Offset) -> [Option<Vector2<f64>>; 2] {
    match (a, b) {
        (Offset::Line { point: p, dir: d }, Offset::Line { point: q, dir: e }) => {
            let cross = d.perp(&e);
            if cross.abs() < 1e-15 {
                return [None, None];
            }
            [Some(p + d * ((q - p).perp(&e) / cross)), None]
        }
        (Offset::Line { point, dir }, Offset::Circle { center, radius })
        | (Offset::Circle { center, radius }, Offset::Line { point, dir }) => {
            // |point + dir t − centre|² = radius²
            let w = point - center;
            let half_b = dir.dot(&w);
            let disc = half_b * half_b - (w.norm_squared() - radius * radius);
            if disc < 0.0 {
                return [None, None];
            }
            let root = disc.sqrt();
            [-half_b - root, -half_b + root].map(|t| Some(point + dir * t))
        }
        (
            Offset::Circle {
                center: c1,
                radius: r1,
            },
            Offset::Circle {
                center: c2,
                radius: r2,
            },
        ) => {
            let between = c2 - c1;
            let d = between.norm();
            if d < 1e-15 {
                return [None, None];
            }
            let x = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
            let h2 = r1 * r1 - x * x;
            if h2 < 0.0 {
                return [None, None];
            }
            let u = between / d;
            let base = c1 + u * x;
            let n = Vector2::new(-u[1], u[0]) * h2.sqrt();
            [Some(base + n), Some(base - n)]
        }
    }
}

/// The candidate nearest `to`.
fn nearest(candidates: [Option<Vector2<f64>>; 2], to: Vector2<f64>) -> Option<Vector2<f64>> {
    candidates
        .into_iter()
        .flatten()
        .min_by(|p, q| (p - to).norm().total_cmp(&(q - to).norm()))
}

/// The point of `shape`'s supporting curve nearest `point`.
fn foot(shape: Shape, point: Vector2<f64>) -> Vector2<f64> {
    match shape {
        Shape::Line { start_m, dir } => start_m + dir * dir.dot(&(point - start_m)),
        Shape::Arc {
            center_m, radius_m, ..
        } => center_m + (point - center_m).normalize() * radius_m,
    }
}

/// Arc length along `shape`'s direction of travel from `from` to `to` (both on it); a line gives
/// a negative length for `to` behind `from`, an arc goes round (in [0, 2π R)).
fn along(shape: Shape, from: Vector2<f64>, to: Vector2<f64>) -> f64 {
    match shape {
        Shape::Line { dir, .. } => dir.dot(&(to - from)),
        Shape::Arc {
            center_m,
            radius_m,
            sign,
            ..
        } => {
            let turn = sign * (polar(to - center_m) - polar(from - center_m));
            turn.rem_euclid(TAU) * radius_m
        }
    }
}

/// Polar angle of `v`, rad.
fn polar(v: Vector2<f64>) -> f64 {
    v[1].atan2(v[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(x: f64, y: f64, dx: f64, dy: f64) -> Shape {
        Shape::Line {
            start_m: Vector2::new(x, y),
            dir: Vector2::new(dx, dy).normalize(),
        }
    }

    #[test]
    fn a_right_angle_between_lines_takes_r_off_each() {
        let f = fillet(
            (line(0.0, 0.0, 1.0, 0.0), 1.0),
            (line(1.0, 0.0, 0.0, 1.0), 1.0),
            1.0,
            0.1,
        )
        .expect("fits");
        assert!((f.tail_m - 0.1).abs() < 1e-12 && (f.head_m - 0.1).abs() < 1e-12);
        assert!((f.length_m - 0.1 * std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(
            fillet(
                (line(0.0, 0.0, 1.0, 0.0), 0.05),
                (line(0.05, 0.0, 0.0, 1.0), 1.0),
                1.0,
                0.1
            )
            .is_none()
        );
    }

    #[test]
    fn a_line_into_an_arc_is_blended_tangent_to_both() {
        // Along +x to (1, 0), then clockwise about (1.5, 0) from (1, 0), heading +y: a 90°
        // left turn onto a circle.
        let arc = Shape::Arc {
            center_m: Vector2::new(1.5, 0.0),
            radius_m: 0.5,
            start_rad: std::f64::consts::PI,
            sign: -1.0,
        };
        let f = fillet((line(0.0, 0.0, 1.0, 0.0), 1.0), (arc, 1.0), 1.0, 0.1).expect("fits");
        let r = (f.shape.at(f.length_m).xy_m - Vector2::new(1.5, 0.0)).norm();
        assert!((r - 0.5).abs() < 1e-12, "{r}");
        assert!(f.tail_m > 0.0 && f.head_m > 0.0);
    }
}
