//! The design of the sliding gains from an identified model (`scara design`): the reference
//! design (the paper's gains on Table 4's model) carried over to the new model, each switching
//! pair at a stated margin from its existence condition (Eqs. 5-9).
//!
//! Per axis, with J, B, k of the new model:
//!
//! - the slope c stays the reference's unless Eq. 5's first term (c < B/J) needs it lower: then
//!   `c = B/J · (1 − m)/(1 + m)`, which still holds when J and B are each off by the margin m;
//! - each switching pair (α, β, γ) is centred on its limit L (Eqs. 6, 8, 9) at the margin m from
//!   it, relative to the scale N of that limit: `(L − m N, L + m N)`, with
//!
//!   | gain | limit L | scale N (bounds how far L moves when J/k and B/k are off by a fraction) |
//!   |---|---|---|
//!   | α (Eq. 6) | (J c² − B c)/k | (J c² + B c)/k |
//!   | β (Eq. 8) | B/k | B/k |
//!   | γ (Eq. 9) | J/k | J/k |
//!
//!   so every condition still holds when J/k and B/k are each off by up to m (the stated margin),
//!   and no wider: when s crosses zero, ψ of Eq. 4 jumps by the pair's width, `2 m N` times e, θ̇d
//!   or θ̈d, which is the chattering of the switching terms. Table 5 keeps 6.5 % to 57 % (its
//!   model was identified by hand); an identification good to a few percent needs less;
//! - the terms in volts that act on ṡ through k/J — M1 and M2 of ψf (Eq. 4), the dead zones'
//!   M1 (Eq. 10), the fuzzy output scale K3 (Eq. 11), the PD gains and the hierarchy's axis-2
//!   gain — scale with (J/k) / (J/k of the reference), so the reaching and quasi-sliding
//!   dynamics in s are the reference's too. The terms on s itself (K1, K2, the dead zones' widths,
//!   the fuzzy rule base) do not depend on the model and are not changed.

use controller::ControllerConfig;
use controller::config::IdentifiedModel;

/// The margin `scara design` keeps by default: each condition holds for J/k and B/k each off by
/// up to 5 %, the accuracy the identification is held to through the bridge.
pub const DEFAULT_MARGIN: f64 = 0.05;
/// Largest margin: a condition cannot hold for a model off by half or more.
pub const MAX_MARGIN: f64 = 0.5;

/// Why no design can be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// The margin is out of range.
    #[error("the margin must lie in (0, {MAX_MARGIN}] (got {0})")]
    Margin(f64),
    /// A model value that is not positive and finite.
    #[error("[controller.identified].{key}[{index}] must be positive (got {value})")]
    Model {
        /// The key.
        key: &'static str,
        /// 0 or 1.
        index: usize,
        /// The value.
        value: f64,
    },
}

/// How much model error a designed gain tolerates: the condition holds while J/k and B/k are
/// each off by less than this fraction.
#[derive(Debug, Clone, PartialEq)]
pub struct Margin {
    /// The gain's key relative to `[controller]`.
    pub gain_key: String,
    /// The gain's value.
    pub value: f64,
    /// Its limit on the new model.
    pub limit: f64,
    /// The tolerated relative model error.
    pub tolerated: f64,
}

/// A design: the controller configuration with the new gains, and the margin of each condition.
#[derive(Debug, Clone)]
pub struct Design {
    /// `reference` with the identified model and the designed gains.
    pub controller: ControllerConfig,
    /// (J/k) / (J/k of the reference), per axis: the scale of the gains in volts.
    pub scale: [f64; 2],
    /// The margin of every existence condition (Eq. 5's first term, Eqs. 6, 8, 9).
    pub margins: Vec<Margin>,
}

/// The gains for `identified` from the `reference` design (gains and the model they were
/// designed on), keeping at least `margin` to every existence condition.
pub fn design(
    reference: &ControllerConfig,
    identified: &IdentifiedModel,
    margin: f64,
) -> Result<Design, DesignError> {
    if !(margin > 0.0 && margin <= MAX_MARGIN) {
        return Err(DesignError::Margin(margin));
    }
    check_model(identified)?;
    let mut out = reference.clone();
    out.identified = identified.clone();
    let mut scale = [1.0; 2];
    for (i, s) in scale.iter_mut().enumerate() {
        let old = Model::of(&reference.identified, i);
        let new = Model::of(identified, i);
        *s = (new.j / new.k) / (old.j / old.k);
        let axis = match i {
            0 => &mut out.axis1,
            _ => &mut out.axis2,
        };
        let c = axis
            .sliding
            .c_per_s
            .min(new.b / new.j * (1.0 - margin) / (1.0 + margin));
        let sl = &mut axis.sliding;
        let [alpha, beta, gamma] = new.limits(c).map(|(l, n)| [l - margin * n, l + margin * n]);
        sl.alpha_v_per_rad = alpha;
        sl.beta_v_s_per_rad = beta;
        sl.gamma_v_s2_per_rad = gamma;
        sl.c_per_s = c;
        sl.m1_v *= *s;
        sl.m2_v_per_rad *= *s;
        axis.dead_zones.m1_eps1_v *= *s;
        axis.dead_zones.m1_eps2_v *= *s;
        axis.fuzzy.k3_v *= *s;
        axis.pd.kp_v_per_rad *= *s;
        axis.pd.kd_v_s_per_rad *= *s;
    }
    out.hierarchy.axis2_proportional_gain_v_per_rad *= scale[1];
    Ok(Design {
        margins: tolerances(&out),
        controller: out,
        scale,
    })
}

fn check_model(m: &IdentifiedModel) -> Result<(), DesignError> {
    for (key, values) in [
        ("inertia_kg_m2", m.inertia_kg_m2),
        ("damping_kg_m2_s", m.damping_kg_m2_s),
        ("gain_nm_per_v", m.gain_nm_per_v),
    ] {
        for (index, value) in values.into_iter().enumerate() {
            if !(value > 0.0 && value.is_finite()) {
                return Err(DesignError::Model { key, index, value });
            }
        }
    }
    Ok(())
}

/// J, B, k of one axis.
#[derive(Debug, Clone, Copy)]
struct Model {
    j: f64,
    b: f64,
    k: f64,
}

impl Model {
    fn of(m: &IdentifiedModel, i: usize) -> Self {
        Self {
            j: m.inertia_kg_m2[i],
            b: m.damping_kg_m2_s[i],
            k: m.gain_nm_per_v[i],
        }
    }

    /// (limit L, scale N) of α, β, γ at slope `c` (the table of the module doc).
    fn limits(&self, c: f64) -> [(f64, f64); 3] {
        let Self { j, b, k } = *self;
        [
            ((j * c * c - b * c) / k, (j * c * c + b * c) / k),
            (b / k, b / k),
            (j / k, j / k),
        ]
    }
}

/// How much model error each existence condition of `controller`'s gains tolerates on its
/// `[controller.identified]` (negative where a condition fails): Eq. 5's first term, Eqs. 6, 8
/// and 9, axis 1 first.
pub fn tolerances(controller: &ControllerConfig) -> Vec<Margin> {
    (0..2)
        .flat_map(|i| {
            axis_margins(
                i,
                &controller.axis(i).sliding,
                &Model::of(&controller.identified, i),
            )
        })
        .collect()
}

/// The tolerated model error of every condition of axis `i`.
fn axis_margins(i: usize, s: &controller::config::SlidingConfig, m: &Model) -> Vec<Margin> {
    let key = |name: &str| format!("axis{}.sliding.{name}", i + 1);
    let c = s.c_per_s;
    let b_over_j = m.b / m.j;
    let mut out = vec![Margin {
        gain_key: key("c_per_s"),
        value: c,
        limit: b_over_j,
        tolerated: (b_over_j - c) / (b_over_j + c),
    }];
    let lims = m.limits(c);
    for ((name, pair), (l, n)) in [
        ("alpha_v_per_rad", s.alpha_v_per_rad),
        ("beta_v_s_per_rad", s.beta_v_s_per_rad),
        ("gamma_v_s2_per_rad", s.gamma_v_s2_per_rad),
    ]
    .into_iter()
    .zip(lims)
    {
        for (idx, v) in pair.into_iter().enumerate() {
            out.push(Margin {
                gain_key: key(&format!("{name}[{idx}]")),
                value: v,
                limit: l,
                tolerated: if idx == 0 { (l - v) / n } else { (v - l) / n },
            });
        }
    }
    out
}
