//! What the controller's tests and benches share: the paper's gains from the shipped config.

use controller::{ControllerConfig, JointReference, Law};
use nalgebra::Vector2;

/// The `[controller]` section of `configs/paper-common.toml` with `law` set.
pub fn paper_config(law: Law) -> ControllerConfig {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper-common.toml");
    let text = std::fs::read_to_string(path).expect("configs/paper-common.toml is readable");
    let mut doc: toml::Table = text.parse().expect("valid TOML");
    let mut controller = doc.remove("controller").expect("a [controller] section");
    controller
        .as_table_mut()
        .expect("[controller] is a table")
        .insert("law".into(), law.name().into());
    controller
        .try_into()
        .expect("the [controller] tree deserializes")
}

/// The identified linear model of Eq. 1 per axis, `J θ̈ + B θ̇ + Fc tanh(θ̇ / v_s) = k u`, with the
/// loop's one tick of transport delay: what a controller test closes its loop on (not the
/// nonlinear arm of `plant-sim`).
#[allow(dead_code)] // not every test binary closes a loop
pub struct LinearArm {
    id: controller::IdentifiedModel,
    /// The state the controller samples.
    pub x: controller::JointState,
    applied_u_v: nalgebra::Vector2<f64>,
}

#[allow(dead_code)]
impl LinearArm {
    /// Coulomb friction (`[plant.sim] coulomb_nm`) and its smoothing velocity.
    const COULOMB_NM: [f64; 2] = [0.20, 0.05];
    const COULOMB_SMOOTHING_RAD_S: f64 = 0.01;
    const SUBSTEPS: usize = 10;

    /// At rest at `q_rad`.
    pub fn new(cfg: &ControllerConfig, q_rad: nalgebra::Vector2<f64>) -> Self {
        Self {
            id: cfg.identified.clone(),
            x: controller::JointState {
                q_rad,
                qd_rad_s: nalgebra::Vector2::zeros(),
            },
            applied_u_v: nalgebra::Vector2::zeros(),
        }
    }

    /// One tick of `period_s` under the previous command; `u_v` is applied from the next tick.
    pub fn advance(&mut self, u_v: nalgebra::Vector2<f64>, period_s: f64) {
        let h = period_s / Self::SUBSTEPS as f64;
        let (id, x) = (&self.id, &mut self.x);
        for _ in 0..Self::SUBSTEPS {
            for i in 0..2 {
                let friction =
                    Self::COULOMB_NM[i] * (x.qd_rad_s[i] / Self::COULOMB_SMOOTHING_RAD_S).tanh();
                let qdd = (id.gain_nm_per_v[i] * self.applied_u_v[i]
                    - id.damping_kg_m2_s[i] * x.qd_rad_s[i]
                    - friction)
                    / id.inertia_kg_m2[i];
                x.qd_rad_s[i] += h * qdd;
                x.q_rad[i] += h * x.qd_rad_s[i];
            }
        }
        self.applied_u_v = u_v;
    }
}

/// Both joints on a sine of 0.3 rad at 2 rad/s about a pose of the paper's path, at tick `k` of
/// `period_s`: the moving arm the law switch and the retune tests hand over on.
#[allow(dead_code)] // not every test binary hands over
pub fn sine_reference(k: usize, period_s: f64) -> JointReference {
    let t = k as f64 * period_s;
    let (a, w) = (0.3, 2.0);
    let q0 = Vector2::new(-0.8, 1.75);
    JointReference {
        q_rad: q0 + Vector2::repeat(a * (w * t).sin()),
        qd_rad_s: Vector2::repeat(a * w * (w * t).cos()),
        qdd_rad_s2: Vector2::repeat(-a * w * w * (w * t).sin()),
    }
}
