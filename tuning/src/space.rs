//! The parameter space: what the optimisers move, its bounds, and the decoding of a point of the
//! unit cube `[0, 1]ⁿ` into a gains layer (`[controller.axisN.fuzzy]`, `[controller.axisN.sliding]`
//! and, optionally, the membership functions of `[controller.fuzzy_rule_base]`).
//!
//! Every optimiser works in the unit cube; each coordinate maps onto its physical bound linearly
//! or, for the scale factors and gains that span decades, logarithmically. The sliding gains are
//! parameterised *around* their existence limits (Eqs. 6, 8, 9): a pair is `(L − a, L + b)` with
//! `a, b > 0`, so every decoded pair keeps `α1 < L < α2` (and the same for β, γ) by construction,
//! and `c` stays below `B/J` (Eq. 5, first term) by its bound. The validation of every candidate
//! (`system_config::with_gains`) still checks them and rejects a candidate that breaks one.
//!
//! The two dead zones of `[controller.axisN.dead_zones]` (`eps1`, `eps2`, `m1_eps1_v`,
//! `m1_eps2_v`) are not in the space: they act only under the reference SMC (Eq. 4); the
//! fuzzy-SMC (Eq. 11) has one dead zone, the fuzzy zone `zone_d`, and that one is tuned.

use controller::ControllerConfig;
use controller::existence;
use toml::{Table, Value};

/// The bound of one coordinate: `[lo, hi]`, crossed linearly or logarithmically.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// Lower end (physical units).
    pub lo: f64,
    /// Upper end (physical units), above `lo`.
    pub hi: f64,
    /// Whether the unit coordinate maps onto `ln(value)` (scale factors spanning decades).
    pub log: bool,
}

impl Bound {
    const fn linear(lo: f64, hi: f64) -> Self {
        Self { lo, hi, log: false }
    }

    const fn log(lo: f64, hi: f64) -> Self {
        Self { lo, hi, log: true }
    }

    /// The physical value of the unit coordinate `u` (clamped to [0, 1]; the ends exactly).
    pub fn value(&self, u: f64) -> f64 {
        if u.is_nan() || u <= 0.0 {
            return self.lo;
        }
        if u >= 1.0 {
            return self.hi;
        }
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }

    /// The unit coordinate of the physical value `v`, clamped to [0, 1].
    pub fn unit(&self, v: f64) -> f64 {
        let u = if self.log {
            (v.max(f64::MIN_POSITIVE).ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        if u.is_finite() {
            u.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

/// The coordinates of one axis, in order (the names are the suffixes of [`Dimension::name`]).
pub const AXIS_KNOBS: [&str; 13] = [
    "k1",
    "k2",
    "k3_v",
    "zone_factor",
    "c_per_s",
    "alpha_below_v_per_rad",
    "alpha_above_v_per_rad",
    "beta_below_rel",
    "beta_above_rel",
    "gamma_below_rel",
    "gamma_above_rel",
    "m1_v",
    "m2_v_per_rad",
];

/// Fixed bounds of the axis coordinates that do not depend on the input configuration.
const K1: Bound = Bound::log(10.0, 500.0);
const K2: Bound = Bound::log(0.5, 300.0);
const K3_V: Bound = Bound::log(0.02, 3.0);
/// `zone_d = factor / (K1 √(c² + 1))`: 1 is the default zone, where `s_f` leaves its universe.
const ZONE_FACTOR: Bound = Bound::log(0.25, 4.0);
/// Lowest switching-line slope (1/s); the highest is [`C_SHARE_OF_LIMIT`] of `B/J`.
const C_LO_PER_S: f64 = 1.0;
/// `c` stays this share of its existence limit `B/J` (Eq. 5, first term) at most.
pub const C_SHARE_OF_LIMIT: f64 = 0.95;
/// Margins of α below and above its limit (Eq. 6), V/rad.
const ALPHA_MARGIN: Bound = Bound::log(0.01, 5.0);
/// Margins of β and γ below and above their limits (Eqs. 8, 9), as a share of the limit.
const REL_MARGIN: Bound = Bound::log(0.002, 0.5);
const M1_HI_V: f64 = 2.0;
const M2: Bound = Bound::log(0.1, 100.0);
/// The peak of the NM/PM triangles of each input (the paper: 0.5).
const PEAK: Bound = Bound::linear(0.15, 0.85);

/// One coordinate of the space.
#[derive(Debug, Clone, PartialEq)]
pub struct Dimension {
    /// `axis1.k1`, …, `membership.s_f`.
    pub name: String,
    /// Its bound.
    pub bound: Bound,
}

/// The tuned gains of one axis, in physical units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisGains {
    /// K1 (Eq. 11).
    pub k1: f64,
    /// K2 (Eq. 11).
    pub k2: f64,
    /// K3, V (Eq. 11).
    pub k3_v: f64,
    /// The fuzzy dead zone on D (Eq. 10).
    pub zone_d: f64,
    /// c, 1/s (Eq. 3).
    pub c_per_s: f64,
    /// (α1, α2), V/rad (Eq. 4).
    pub alpha_v_per_rad: [f64; 2],
    /// (β1, β2), V·s/rad (Eq. 4).
    pub beta_v_s_per_rad: [f64; 2],
    /// (γ1, γ2), V·s²/rad (Eq. 4).
    pub gamma_v_s2_per_rad: [f64; 2],
    /// M1 outside the fuzzy zone, V (Eq. 4).
    pub m1_v: f64,
    /// M2, V/rad (Eq. 4).
    pub m2_v_per_rad: f64,
}

/// A decoded point: both axes and, when tuned, the NM/PM peaks of the two inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Axis 1, axis 2.
    pub axes: [AxisGains; 2],
    /// The peaks of the `s_f` and `ṡ_f` triangles, when the membership functions are tuned.
    pub peaks: Option<[f64; 2]>,
}

/// The identified model of one axis (J, B, k of `[controller.identified]`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Model {
    j: f64,
    b: f64,
    k: f64,
}

/// The space over an input configuration's controller.
#[derive(Debug, Clone)]
pub struct Space {
    dims: Vec<Dimension>,
    models: [Model; 2],
    inputs: Vec<controller::fuzzy::InputVariableConfig>,
}

/// Why a space cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpaceError {
    /// The membership functions are tuned only in the paper's shape.
    #[error(
        "the membership functions are tuned in the paper's shape only (five triangles per input, \
         NB NM ZO PM PB): input `{0}` has another"
    )]
    MembershipShape(String),
}

impl Space {
    /// The space for `cfg`'s identified model; `membership` adds the two peaks.
    pub fn new(cfg: &ControllerConfig, membership: bool) -> Result<Self, SpaceError> {
        let id = &cfg.identified;
        let models = [0, 1].map(|i| Model {
            j: id.inertia_kg_m2[i],
            b: id.damping_kg_m2_s[i],
            k: id.gain_nm_per_v[i],
        });
        let mut dims = Vec::new();
        for (i, model) in models.iter().enumerate() {
            let m1_lo = cfg.axis(i).dead_zones.m1_eps1_v.max(0.005);
            let bounds = [
                K1,
                K2,
                K3_V.min_hi(cfg.u_limit_v),
                ZONE_FACTOR,
                Bound::linear(C_LO_PER_S, C_SHARE_OF_LIMIT * model.b / model.j),
                ALPHA_MARGIN,
                ALPHA_MARGIN,
                REL_MARGIN,
                REL_MARGIN,
                REL_MARGIN,
                REL_MARGIN,
                Bound::log(m1_lo, M1_HI_V.min(cfg.u_limit_v).max(2.0 * m1_lo)),
                M2,
            ];
            for (knob, bound) in AXIS_KNOBS.iter().zip(bounds) {
                dims.push(Dimension {
                    name: format!("axis{}.{knob}", i + 1),
                    bound,
                });
            }
        }
        let inputs = cfg.fuzzy_rule_base.inputs.clone();
        if membership {
            for input in &inputs {
                if !paper_shaped(input) {
                    return Err(SpaceError::MembershipShape(input.name.clone()));
                }
                dims.push(Dimension {
                    name: format!("membership.{}", input.name),
                    bound: PEAK,
                });
            }
        }
        Ok(Self {
            dims,
            models,
            inputs,
        })
    }

    /// The coordinates, in order.
    pub fn dimensions(&self) -> &[Dimension] {
        &self.dims
    }

    /// The number of coordinates.
    pub fn len(&self) -> usize {
        self.dims.len()
    }

    /// Whether the space has no coordinate (never: an axis has 13).
    pub fn is_empty(&self) -> bool {
        self.dims.is_empty()
    }

    /// Whether the membership peaks are coordinates.
    pub fn tunes_membership(&self) -> bool {
        self.dims.len() > 2 * AXIS_KNOBS.len()
    }

    /// The unit point of `cfg`'s own gains (clamped into the bounds): the optimisers' start.
    pub fn encode(&self, cfg: &ControllerConfig) -> Vec<f64> {
        let mut physical = Vec::with_capacity(self.len());
        for i in 0..2 {
            let axis = cfg.axis(i);
            let (s, f) = (&axis.sliding, &axis.fuzzy);
            let lim = existence::limits(cfg, i);
            let zone_default = 1.0 / (f.k1 * (s.c_per_s * s.c_per_s + 1.0).sqrt());
            physical.extend([
                f.k1,
                f.k2,
                f.k3_v,
                f.zone_d(s.c_per_s) / zone_default,
                s.c_per_s,
                lim.alpha_v_per_rad - s.alpha_v_per_rad[0],
                s.alpha_v_per_rad[1] - lim.alpha_v_per_rad,
                1.0 - s.beta_v_s_per_rad[0] / lim.beta_v_s_per_rad,
                s.beta_v_s_per_rad[1] / lim.beta_v_s_per_rad - 1.0,
                1.0 - s.gamma_v_s2_per_rad[0] / lim.gamma_v_s2_per_rad,
                s.gamma_v_s2_per_rad[1] / lim.gamma_v_s2_per_rad - 1.0,
                s.m1_v,
                s.m2_v_per_rad,
            ]);
        }
        if self.tunes_membership() {
            physical.extend(
                self.inputs
                    .iter()
                    .map(|input| input.sets[1].triangle[1].abs()),
            );
        }
        self.dims
            .iter()
            .zip(physical)
            .map(|(d, v)| d.bound.unit(v))
            .collect()
    }

    /// The candidate of the unit point `x` (each coordinate clamped to [0, 1]).
    ///
    /// # Panics
    /// If `x` does not have [`len`](Self::len) coordinates: the optimisers are built for this
    /// space.
    pub fn decode(&self, x: &[f64]) -> Candidate {
        assert_eq!(x.len(), self.len(), "a point of this space");
        let v: Vec<f64> = self
            .dims
            .iter()
            .zip(x)
            .map(|(d, &u)| d.bound.value(u))
            .collect();
        let n = AXIS_KNOBS.len();
        let axes = [0, 1].map(|i| decode_axis(&v[i * n..(i + 1) * n], self.models[i]));
        let peaks = self.tunes_membership().then(|| [v[2 * n], v[2 * n + 1]]);
        Candidate { axes, peaks }
    }

    /// The gains layer of the unit point `x`.
    pub fn gains_table(&self, x: &[f64]) -> Table {
        self.candidate_table(&self.decode(x))
    }

    /// The gains layer of `candidate`: `[controller.axisN.fuzzy]`, `[controller.axisN.sliding]`
    /// and, when tuned, `[[controller.fuzzy_rule_base.inputs]]`.
    pub fn candidate_table(&self, candidate: &Candidate) -> Table {
        let mut controller = Table::new();
        for (i, g) in candidate.axes.iter().enumerate() {
            controller.insert(format!("axis{}", i + 1), Value::Table(axis_table(g)));
        }
        if let Some(peaks) = candidate.peaks {
            let inputs = self
                .inputs
                .iter()
                .zip(peaks)
                .map(|(input, p)| Value::Table(input_table(input, p)))
                .collect();
            let rule_base = Table::from_iter([("inputs".to_owned(), Value::Array(inputs))]);
            controller.insert("fuzzy_rule_base".to_owned(), Value::Table(rule_base));
        }
        Table::from_iter([("controller".to_owned(), Value::Table(controller))])
    }
}

impl Bound {
    const fn min_hi(self, hi: f64) -> Self {
        Self {
            hi: if hi < self.hi { hi } else { self.hi },
            ..self
        }
    }
}

/// One axis' gains from its physical coordinates (in [`AXIS_KNOBS`] order).
fn decode_axis(v: &[f64], m: Model) -> AxisGains {
    let (k1, c) = (v[0], v[4]);
    // The limits of Table 5 at this c (Eqs. 6, 8, 9; controller::existence).
    let alpha_limit = (m.j * c * c - m.b * c) / m.k;
    let beta_limit = m.b / m.k;
    let gamma_limit = m.j / m.k;
    AxisGains {
        k1,
        k2: v[1],
        k3_v: v[2],
        zone_d: v[3] / (k1 * (c * c + 1.0).sqrt()),
        c_per_s: c,
        alpha_v_per_rad: [alpha_limit - v[5], alpha_limit + v[6]],
        beta_v_s_per_rad: [beta_limit * (1.0 - v[7]), beta_limit * (1.0 + v[8])],
        gamma_v_s2_per_rad: [gamma_limit * (1.0 - v[9]), gamma_limit * (1.0 + v[10])],
        m1_v: v[11],
        m2_v_per_rad: v[12],
    }
}

fn pair(p: [f64; 2]) -> Value {
    Value::Array(vec![Value::Float(p[0]), Value::Float(p[1])])
}

fn axis_table(g: &AxisGains) -> Table {
    let fuzzy = Table::from_iter([
        ("k1".to_owned(), Value::Float(g.k1)),
        ("k2".to_owned(), Value::Float(g.k2)),
        ("k3_v".to_owned(), Value::Float(g.k3_v)),
        ("zone_d".to_owned(), Value::Float(g.zone_d)),
    ]);
    let sliding = Table::from_iter([
        ("c_per_s".to_owned(), Value::Float(g.c_per_s)),
        ("alpha_v_per_rad".to_owned(), pair(g.alpha_v_per_rad)),
        ("beta_v_s_per_rad".to_owned(), pair(g.beta_v_s_per_rad)),
        ("gamma_v_s2_per_rad".to_owned(), pair(g.gamma_v_s2_per_rad)),
        ("m1_v".to_owned(), Value::Float(g.m1_v)),
        ("m2_v_per_rad".to_owned(), Value::Float(g.m2_v_per_rad)),
    ]);
    Table::from_iter([
        ("fuzzy".to_owned(), Value::Table(fuzzy)),
        ("sliding".to_owned(), Value::Table(sliding)),
    ])
}

/// Five triangles NB NM ZO PM PB over [−1, 1], as Fig. 9 draws them.
fn paper_shaped(input: &controller::fuzzy::InputVariableConfig) -> bool {
    input.sets.len() == 5
}

/// The input's five sets with the NM/PM peaks at ∓p (a partition of unity over [−1, 1], as the
/// paper's Fig. 9 with p = 0.5): NB `[−1.5, −1, −p]`, NM `[−1, −p, 0]`, ZO `[−p, 0, p]`,
/// PM `[0, p, 1]`, PB `[p, 1, 1.5]`.
fn input_table(input: &controller::fuzzy::InputVariableConfig, p: f64) -> Table {
    let triangles = [
        [-1.5, -1.0, -p],
        [-1.0, -p, 0.0],
        [-p, 0.0, p],
        [0.0, p, 1.0],
        [p, 1.0, 1.5],
    ];
    let sets = input
        .sets
        .iter()
        .zip(triangles)
        .map(|(set, t)| {
            Value::Table(Table::from_iter([
                ("label".to_owned(), Value::String(set.label.clone())),
                (
                    "triangle".to_owned(),
                    Value::Array(t.iter().map(|&x| Value::Float(x)).collect()),
                ),
            ]))
        })
        .collect();
    Table::from_iter([
        ("name".to_owned(), Value::String(input.name.clone())),
        ("sets".to_owned(), Value::Array(sets)),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_round_trip_and_clamp() {
        for b in [K1, ZONE_FACTOR, PEAK, Bound::linear(1.0, 6.0)] {
            for u in [0.0, 0.25, 0.5, 1.0] {
                assert!((b.unit(b.value(u)) - u).abs() < 1e-12, "{b:?} {u}");
            }
            assert_eq!(b.value(-1.0), b.lo);
            assert_eq!(b.value(2.0), b.hi);
        }
        // Log scale: the middle of [10, 500] is their geometric mean.
        assert!((K1.value(0.5) - (10.0f64 * 500.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn decoded_pairs_straddle_their_existence_limits() {
        let m = Model {
            j: 0.20438,
            b: 1.2703,
            k: 4.776,
        };
        let v = [
            40.0, 30.0, 0.2, 1.0, 4.0, 1.0, 1.0, 0.1, 0.1, 0.1, 0.1, 0.08, 5.0,
        ];
        let g = decode_axis(&v, m);
        // Table 5, axis 1: α limit (J c² − B c)/k = −0.379, β B/k = 0.266, γ J/k = 0.0428.
        let alpha = (0.20438 * 16.0 - 1.2703 * 4.0) / 4.776;
        assert!((g.alpha_v_per_rad[0] - (alpha - 1.0)).abs() < 1e-12);
        assert!(g.alpha_v_per_rad[0] < alpha && alpha < g.alpha_v_per_rad[1]);
        assert!(g.beta_v_s_per_rad[0] < m.b / m.k && m.b / m.k < g.beta_v_s_per_rad[1]);
        assert!(g.gamma_v_s2_per_rad[0] < m.j / m.k && m.j / m.k < g.gamma_v_s2_per_rad[1]);
        // zone_d factor 1 is the default zone 1/(K1 √(c² + 1)).
        assert!((g.zone_d - 1.0 / (40.0 * 17f64.sqrt())).abs() < 1e-15);
    }
}
