//! A job as a pure function of time: the tip's position, velocity and acceleration along the
//! blended path, and the joint reference θd, θ̇d, θ̈d they give through the inverse kinematics.
//!
//! ẋ = ṡ T, ẍ = s̈ T + ṡ² κ N on each piece; θd = IK(x) with q1 unwrapped along the path,
//! θ̇d = J⁻¹ ẋ, θ̈d = J⁻¹ (ẍ − J̇ θ̇d). Everything is checked when the plan is built.

use nalgebra::Vector2;

use crate::job_geometry::{Piece, PieceOrigin, Shape, build_pieces};
use crate::job_timing::{PieceProfile, boundary_speeds_m_s, speed_limit_m_s};
use crate::workspace::check_points;
use crate::{Elbow, JobConfig, JointReference, MIN_ABS_SIN_Q2, PlanError, ScaraKinematics};

/// Joint limits are checked at points this far apart along the path at most, metres.
pub const JOINT_LIMIT_STEP_M: f64 = 5e-4;

/// The tip's state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipState {
    /// x, y in metres.
    pub xy_m: Vector2<f64>,
    /// ẋ, ẏ in m/s.
    pub velocity_m_s: Vector2<f64>,
    /// ẍ, ÿ in m/s².
    pub accel_m_s2: Vector2<f64>,
}

/// The tip's state and the joint reference at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JobState {
    /// The tip.
    pub tip: TipState,
    /// θd, θ̇d, θ̈d (and the tip position, as in [`TipState::xy_m`]).
    pub reference: JointReference,
}

/// One timed piece: the path of constant curvature, its profile and the dwell after it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Timed {
    piece: Piece,
    profile: PieceProfile,
    /// Job time at which the piece starts, seconds.
    start_s: f64,
    /// Unwrapped polar angle (about the base) of the piece's start, rad.
    start_polar_rad: f64,
}

/// A validated job, evaluated at any time without precomputation.
#[derive(Debug, Clone, PartialEq)]
pub struct JobPlan {
    kin: ScaraKinematics,
    elbow: Elbow,
    timed: Vec<Timed>,
    duration_s: f64,
    start: JobState,
    end: JobState,
}

impl JobPlan {
    /// Checks the job's numbers, its geometry (arcs, blends), that every point is reachable
    /// and clear of the singularity, and inside the joint limits if given; then times it.
    /// After that, [`Self::state_at`] cannot fail.
    pub fn new(cfg: &JobConfig, kin: &ScaraKinematics) -> Result<Self, PlanError> {
        cfg.validate()?;
        let pieces = build_pieces(cfg)?;
        for piece in &pieces {
            check_piece(kin, piece)?;
        }
        let pieces = split_arcs(&pieces, unwrap_safe_sagitta_m(kin));
        let timed = time_pieces(cfg, &pieces);
        let mut plan = Self {
            kin: *kin,
            elbow: cfg.elbow,
            duration_s: timed.last().map_or(0.0, |t| {
                t.start_s + t.profile.duration_s() + t.piece.dwell_s
            }),
            timed,
            start: held_at_start(kin, cfg)?,
            end: held_at_start(kin, cfg)?,
        };
        plan.anchor_polar_angles();
        if let Some(last) = plan.timed.last() {
            plan.end = plan.state_on(last, last.profile.duration_s());
        }
        if let Some(limits) = &cfg.joint_limits_rad {
            plan.check_joint_limits(limits)?;
        }
        Ok(plan)
    }

    /// Duration of the whole job, dwells included, seconds.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// θd at `t = 0`.
    pub fn start_q_rad(&self) -> Vector2<f64> {
        self.start.reference.q_rad
    }

    /// The arm's kinematics.
    pub fn kinematics(&self) -> &ScaraKinematics {
        &self.kin
    }

    /// Times at which the tip is at rest between moves (the stops, dwells included), with
    /// how long it stays; the start and end of the job excluded.
    pub fn stops_s(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let n = self.timed.len();
        self.timed[..n.saturating_sub(1)]
            .iter()
            .filter(|t| t.piece.stop_after)
            .map(|t| (t.start_s + t.profile.duration_s(), t.piece.dwell_s))
    }

    /// The tip's state and the joint reference at `t_s` from the start. Before 0 it holds the
    /// start, from [`Self::duration_s`] on the end, at rest. Allocates nothing.
    pub fn state_at(&self, t_s: f64) -> JobState {
        // NaN and times before the start hold the start.
        if t_s.is_nan() || t_s <= 0.0 || self.timed.is_empty() {
            return self.start;
        }
        if t_s >= self.duration_s {
            return self.end;
        }
        let k = self.timed.partition_point(|t| t.start_s <= t_s).max(1) - 1;
        self.state_on(&self.timed[k], t_s - self.timed[k].start_s)
    }

    /// The state `local_s` seconds into a timed piece (past its profile: its dwell, at rest).
    fn state_on(&self, timed: &Timed, local_s: f64) -> JobState {
        let mut progress = timed.profile.at(local_s);
        if local_s >= timed.profile.duration_s() {
            progress.sdd_m_s2 = 0.0; // the dwell after a stop (or the end), at rest
        }
        let point = timed.piece.shape.at(progress.s_m);
        let (sd, sdd) = (progress.sd_m_s, progress.sdd_m_s2);
        let tip = TipState {
            xy_m: point.xy_m,
            velocity_m_s: point.tangent * sd,
            accel_m_s2: point.tangent * sdd + point.curvature_per_m * (sd * sd),
        };
        let q_rad = self.q_at(timed, point.xy_m);
        let qd_rad_s = self.kin.solve_jacobian(q_rad, tip.velocity_m_s);
        let qdd_rad_s2 = self
            .kin
            .acceleration_unchecked(q_rad, qd_rad_s, tip.accel_m_s2);
        JobState {
            tip,
            reference: JointReference {
                q_rad,
                qd_rad_s,
                qdd_rad_s2,
                xy_m: point.xy_m,
            },
        }
    }

    /// θd at `xy_m` on `timed`: q2 on the elbow branch, q1 from the polar angle unwrapped from
    /// the piece start (each piece sees the base within less than π, see [`split_arcs`]).
    fn q_at(&self, timed: &Timed, xy_m: Vector2<f64>) -> Vector2<f64> {
        let start = timed.piece.shape.at(0.0).xy_m;
        let swept_rad = start.perp(&xy_m).atan2(start.dot(&xy_m));
        let q2 = self
            .kin
            .elbow_q2(self.kin.cos_q2_at_radius(xy_m.norm()), self.elbow);
        let q1 = timed.start_polar_rad + swept_rad - self.kin.link1_offset_rad(q2);
        Vector2::new(q1, q2)
    }

    /// Chains the unwrapped polar angle from the job's start through every piece.
    fn anchor_polar_angles(&mut self) {
        // From the start pose (q1 wrapped by the kinematics), so that t = 0 and just after agree.
        let q_rad = self.start.reference.q_rad;
        let mut polar_rad = q_rad[0] + self.kin.link1_offset_rad(q_rad[1]);
        for t in &mut self.timed {
            t.start_polar_rad = polar_rad;
            let (a, b) = (
                t.piece.shape.at(0.0).xy_m,
                t.piece.shape.at(t.piece.length_m).xy_m,
            );
            polar_rad += a.perp(&b).atan2(a.dot(&b));
        }
    }

    /// Refuses the first piece that leaves `limits` at any of its points
    /// [`JOINT_LIMIT_STEP_M`] apart (ends included).
    fn check_joint_limits(&self, limits: &[[f64; 2]; 2]) -> Result<(), PlanError> {
        for t in &self.timed {
            let steps = (t.piece.length_m / JOINT_LIMIT_STEP_M).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let s_m = t.piece.length_m * k as f64 / steps as f64;
                let xy_m = t.piece.shape.at(s_m).xy_m;
                let q_rad = self.q_at(t, xy_m);
                if let Some(problem) = joint_limit_problem(q_rad, xy_m, limits) {
                    return Err(piece_error(&t.piece, problem));
                }
            }
        }
        Ok(())
    }
}

/// The words for a pose outside `limits`, if it is.
pub(crate) fn joint_limit_problem(
    q_rad: Vector2<f64>,
    xy_m: Vector2<f64>,
    limits: &[[f64; 2]; 2],
) -> Option<String> {
    (0..2).find_map(|axis| {
        let [min, max] = limits[axis];
        let q = q_rad[axis];
        (!(min..=max).contains(&q)).then(|| {
            format!(
                "point ({:.4}, {:.4}) m needs θ{} = {q:.4} rad, outside its limits [{min}, {max}] rad",
                xy_m[0],
                xy_m[1],
                axis + 1
            )
        })
    })
}

/// The error naming the segment (or blend) a piece belongs to.
pub(crate) fn piece_error(piece: &Piece, problem: String) -> PlanError {
    piece_error_brief(piece, problem.clone(), problem)
}

/// [`piece_error`] with a shorter text for an operator's answer.
fn piece_error_brief(piece: &Piece, problem: String, brief: String) -> PlanError {
    let (index, kind) = match (piece.origin, piece.shape) {
        (PieceOrigin::Segment(i), Shape::Line { .. }) => (i, "line"),
        (PieceOrigin::Segment(i), Shape::Arc { .. }) => (i, "arc"),
        (PieceOrigin::Blend(i), _) => (i, "blend at its end"),
    };
    PlanError::JobSegment {
        index,
        kind,
        problem,
        brief,
    }
}

/// The start at rest, on the configured elbow.
fn held_at_start(kin: &ScaraKinematics, cfg: &JobConfig) -> Result<JobState, PlanError> {
    let xy_m = Vector2::from(cfg.start_xy_m);
    let q_rad = kin.inverse(xy_m, cfg.elbow)?;
    Ok(JobState {
        tip: TipState {
            xy_m,
            velocity_m_s: Vector2::zeros(),
            accel_m_s2: Vector2::zeros(),
        },
        reference: JointReference {
            q_rad,
            qd_rad_s: Vector2::zeros(),
            qdd_rad_s2: Vector2::zeros(),
            xy_m,
        },
    })
}

/// Reach and singularity over the whole piece: its ends and, on an arc, its nearest and
/// farthest points from the base where they lie on it.
fn check_piece(kin: &ScaraKinematics, piece: &Piece) -> Result<(), PlanError> {
    let shape = piece.shape;
    let mut candidates = [
        shape.at(0.0).xy_m,
        shape.at(piece.length_m).xy_m,
        Vector2::zeros(),
        Vector2::zeros(),
    ];
    let mut n = 2;
    match shape {
        Shape::Line { .. } => {
            candidates[2] = crate::nearest_point_to_base(candidates[0], candidates[1]);
            n = 3;
        }
        Shape::Arc {
            center_m,
            radius_m,
            start_rad,
            sign,
        } => {
            let toward = polar(center_m);
            for target in [toward, toward + std::f64::consts::PI] {
                let along_rad = (sign * (target - start_rad)).rem_euclid(std::f64::consts::TAU);
                if along_rad * radius_m <= piece.length_m {
                    candidates[n] = shape.at(along_rad * radius_m).xy_m;
                    n += 1;
                }
            }
        }
    }
    let keyed = candidates.map(|p| ("", p));
    check_points(kin, &keyed[..n]).map_err(|e| {
        piece_error_brief(
            piece,
            e.to_string(),
            crate::live_refusal::brief_path_error(&e),
        )
    })
}

/// Largest sagitta of a sub-arc such that the base can never lie between the sub-arc and its
/// chord: half the smallest radius a checked path reaches (the singular band's inner edge).
fn unwrap_safe_sagitta_m(kin: &ScaraKinematics) -> f64 {
    let max_abs_cos = (1.0 - MIN_ABS_SIN_Q2 * MIN_ABS_SIN_Q2).sqrt();
    0.5 * kin.radius_at_cos_q2(-max_abs_cos)
}

/// Arcs cut into sub-arcs of at most a quarter turn and `max_sagitta_m`, so that the base sees
/// each piece within less than π and the polar angle unwraps from the piece's start.
fn split_arcs(pieces: &[Piece], max_sagitta_m: f64) -> Vec<Piece> {
    let mut out = Vec::with_capacity(pieces.len());
    for piece in pieces {
        let Shape::Arc {
            center_m,
            radius_m,
            start_rad,
            sign,
        } = piece.shape
        else {
            out.push(*piece);
            continue;
        };
        let half = (1.0 - (max_sagitta_m / radius_m).min(1.0)).acos();
        let max_sweep_rad = (2.0 * half).min(std::f64::consts::FRAC_PI_2);
        let sweep_rad = piece.length_m / radius_m;
        let parts = (sweep_rad / max_sweep_rad).ceil().max(1.0) as usize;
        for k in 0..parts {
            let last = k + 1 == parts;
            out.push(Piece {
                shape: Shape::Arc {
                    center_m,
                    radius_m,
                    start_rad: start_rad + sign * sweep_rad * k as f64 / parts as f64,
                    sign,
                },
                length_m: piece.length_m / parts as f64,
                stop_after: last && piece.stop_after,
                dwell_s: if last { piece.dwell_s } else { 0.0 },
                origin: piece.origin,
            });
        }
    }
    out
}

/// The speed profile of every piece, one after the other, dwells in between.
fn time_pieces(cfg: &JobConfig, pieces: &[Piece]) -> Vec<Timed> {
    let (v_max, a_max) = (cfg.max_speed_m_s, cfg.max_accel_m_s2);
    let lengths: Vec<f64> = pieces.iter().map(|p| p.length_m).collect();
    let limits: Vec<f64> = pieces
        .iter()
        .map(|p| speed_limit_m_s(v_max, a_max, p.shape.radius_m()))
        .collect();
    let stops: Vec<bool> = pieces.iter().map(|p| p.stop_after).collect();
    let v = boundary_speeds_m_s(&lengths, &limits, &stops, a_max);
    let mut start_s = 0.0;
    let mut timed = Vec::with_capacity(pieces.len());
    for (i, piece) in pieces.iter().enumerate() {
        let profile = PieceProfile::new(piece.length_m, v[i], v[i + 1], limits[i], a_max);
        timed.push(Timed {
            piece: *piece,
            profile,
            start_s,
            start_polar_rad: 0.0,
        });
        start_s += profile.duration_s() + piece.dwell_s;
    }
    timed
}

/// Polar angle of `v` about the base, rad.
fn polar(v: Vector2<f64>) -> f64 {
    v[1].atan2(v[0])
}
