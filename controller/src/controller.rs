//! The controller: the laws composed per axis under the hierarchy, one [`Controller::step`] a tick.

use config_rules::{InvalidKey, positive};
use nalgebra::Vector2;

use crate::config::{AxisConfig, ControllerConfig, Law};
use crate::dead_zones::TwoDeadZones;
use crate::disturbance::psi_f_v;
use crate::estimator::{Estimate, Estimator};
use crate::fsmc::FuzzyDeadZone;
use crate::fuzzy::FuzzyEngine;
use crate::hierarchy::Hierarchy;
use crate::joint::{JointReference, JointState};
use crate::law_switch::{LawSwitch, StepHistory, SwitchRefused, Transfer};
use crate::pd::PdLaw;
use crate::region::Region;
use crate::switching_gains::SwitchingGains;
use crate::switching_line::SwitchingLine;

/// What the controller computed in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// The joint voltages, clamped to ±`u_limit_v`.
    pub u_v: Vector2<f64>,
    /// The tracking error `e = θ − θd` (Eq. 2) of the measured angle (what the sensor says,
    /// whatever the estimator: the law itself runs on the estimated angle).
    pub e_rad: Vector2<f64>,
    /// The switching line `s = c e + ė` (Eq. 3) of the state the law saw (the estimate);
    /// computed under every law, PD included.
    pub s: Vector2<f64>,
    /// The distance from the switching line `D = |s| / √(c² + 1)` (Eq. 10).
    pub d: Vector2<f64>,
    /// The part of the law each axis used this tick.
    pub region: [Region; 2],
    /// The law that ran this tick.
    pub law: Law,
    /// Whether a bumpless transfer to `law` shaped `u_v` this tick ([`crate::law_switch`]):
    /// `u_v` is then the old output walking to the law's own.
    pub transfer: bool,
}

/// The sliding-mode parameters of one axis (Eqs. 4 and 11).
#[derive(Debug, Clone, Copy, PartialEq)]
struct SlidingAxis {
    gains: SwitchingGains,
    m1_v: f64,
    m2_v_per_rad: f64,
    dead_zones: TwoDeadZones,
    fuzzy: FuzzyDeadZone,
}

impl SlidingAxis {
    fn new(cfg: &AxisConfig) -> Self {
        Self {
            gains: SwitchingGains::from_config(&cfg.sliding),
            m1_v: cfg.sliding.m1_v,
            m2_v_per_rad: cfg.sliding.m2_v_per_rad,
            dead_zones: TwoDeadZones::new(&cfg.dead_zones, cfg.sliding.m1_v),
            fuzzy: FuzzyDeadZone::new(&cfg.fuzzy, cfg.sliding.c_per_s),
        }
    }

    /// Eq. 4 with M1 reduced in the two dead zones.
    fn smc_two_dead_zones_v(&self, a: &AxisSample) -> (f64, Region) {
        let (m1_v, region) = self.dead_zones.m1_v(a.d);
        let u = self
            .gains
            .control_v(a.s, a.e_rad, a.qd_desired_rad_s, a.qdd_desired_rad_s2)
            + psi_f_v(a.s, a.e_rad, m1_v, self.m2_v_per_rad);
        (u, region)
    }

    /// Eq. 11 inside the fuzzy dead zone, Eq. 4 (full M1) outside it.
    fn fsmc_v(&self, a: &AxisSample, engine: &FuzzyEngine, delta_s: f64) -> (f64, Region) {
        let (psi, region) = if self.fuzzy.contains(a.d) {
            (self.fuzzy.psi_fuzzy_v(engine, a.s, delta_s), Region::Fuzzy)
        } else {
            (
                psi_f_v(a.s, a.e_rad, self.m1_v, self.m2_v_per_rad),
                Region::Outside,
            )
        };
        let u = self
            .gains
            .control_v(a.s, a.e_rad, a.qd_desired_rad_s, a.qdd_desired_rad_s2)
            + psi;
        (u, region)
    }
}

/// One axis' errors and desired motion at this tick.
#[derive(Debug, Clone, Copy)]
struct AxisSample {
    e_rad: f64,
    ed_rad_s: f64,
    s: f64,
    d: f64,
    qd_desired_rad_s: f64,
    qdd_desired_rad_s2: f64,
}

/// The controller of the two-axis arm: the configured law under the hybrid hierarchy.
///
/// Built once from a validated [`ControllerConfig`]; [`step`](Controller::step) then allocates
/// nothing. Its state is the hierarchy's latch, the previous `s` (for `ṡ_f` under estimator
/// `"none"`) and the estimator's.
#[derive(Debug, Clone)]
pub struct Controller {
    law: Law,
    period_s: f64,
    estimator: Estimator,
    u_limit_v: f64,
    lines: [SwitchingLine; 2],
    sliding: [SlidingAxis; 2],
    pd: [PdLaw; 2],
    hierarchy: Hierarchy,
    fuzzy: FuzzyEngine,
    /// `s` of the previous tick; `None` right after construction or `reset`.
    s_previous: Option<Vector2<f64>>,
    /// The last outputs' changes, for the step bound of a switch ([`crate::law_switch`]).
    history: StepHistory,
    /// A switch taken since the last step: its transfer starts at the next one.
    switch_pending: bool,
    /// The bumpless transfer under way, if any.
    transfer: Option<Transfer>,
}

impl Controller {
    /// Validates `cfg` (every key, whatever the law) and builds the controller for a tick of
    /// `period_s` (positive; the key names the argument); errors name the key relative to
    /// `[controller]`.
    pub fn new(cfg: &ControllerConfig, period_s: f64) -> Result<Self, InvalidKey> {
        cfg.validate()?;
        positive("period_s", period_s)?;
        let estimator = Estimator::new(&cfg.estimator, &cfg.identified, period_s)
            .map_err(|e| e.within("estimator"))?;
        let fuzzy = FuzzyEngine::from_config(&cfg.fuzzy_rule_base)?;
        let id = &cfg.identified;
        let pd = |i: usize| {
            PdLaw::new(
                &cfg.axis(i).pd,
                id.inertia_kg_m2[i],
                id.damping_kg_m2_s[i],
                id.gain_nm_per_v[i],
            )
        };
        Ok(Self {
            law: cfg.law,
            period_s,
            estimator,
            u_limit_v: cfg.u_limit_v,
            lines: [
                SwitchingLine::new(cfg.axis1.sliding.c_per_s),
                SwitchingLine::new(cfg.axis2.sliding.c_per_s),
            ],
            sliding: [SlidingAxis::new(&cfg.axis1), SlidingAxis::new(&cfg.axis2)],
            pd: [pd(0), pd(1)],
            hierarchy: Hierarchy::new(&cfg.hierarchy),
            fuzzy,
            s_previous: None,
            history: StepHistory::default(),
            switch_pending: false,
            transfer: None,
        })
    }

    /// One tick: the voltages for reference `r` and measured state `x`.
    ///
    /// The estimator turns `x` into the state the law sees; under `"none"` that is `x` itself.
    /// Allocates nothing and never panics; a NaN in the input gives NaN in the output (the
    /// plant's side rejects it).
    pub fn step(&mut self, r: &JointReference, x: &JointState) -> ControlOutput {
        let est = self.estimator.update(x.q_rad, x.qd_rad_s);
        // Eq. 2, on the estimate
        let e_rad = est.q_rad - r.q_rad;
        let ed_rad_s = est.qd_rad_s - r.qd_rad_s;
        let sample = |i: usize| {
            let s = self.lines[i].s(e_rad[i], ed_rad_s[i]); // Eq. 3
            AxisSample {
                e_rad: e_rad[i],
                ed_rad_s: ed_rad_s[i],
                s,
                d: self.lines[i].distance(s), // Eq. 10
                qd_desired_rad_s: r.qd_rad_s[i],
                qdd_desired_rad_s2: r.qdd_rad_s2[i],
            }
        };
        let axes = [sample(0), sample(1)];
        let s = Vector2::new(axes[0].s, axes[1].s);
        let delta_s = self.delta_s(&est, r, s, ed_rad_s);
        let axis2_slides = self.law.is_sliding() && self.hierarchy.update(s[0]);

        let mut u_v = Vector2::zeros();
        let mut region = [Region::Outside; 2];
        for (i, a) in axes.iter().enumerate() {
            let (u, r_i) = match self.law {
                Law::Pd => (
                    self.pd[i].control_v(
                        a.e_rad,
                        a.ed_rad_s,
                        a.qd_desired_rad_s,
                        a.qdd_desired_rad_s2,
                    ),
                    Region::Pd,
                ),
                _ if i == 1 && !axis2_slides => (
                    self.hierarchy.axis2_proportional_v(a.e_rad),
                    Region::Proportional,
                ),
                Law::SmcTwoDeadZones => self.sliding[i].smc_two_dead_zones_v(a), // Eq. 4
                Law::Fsmc => self.sliding[i].fsmc_v(a, &self.fuzzy, delta_s[i]), // Eq. 11
            };
            u_v[i] = u.clamp(-self.u_limit_v, self.u_limit_v);
            region[i] = r_i;
        }
        let u_v = self.hand_over(u_v);
        // s_(k−1) follows every tick, in or out of the fuzzy dead zone.
        self.s_previous = Some(s);
        self.estimator.record_command(u_v);
        ControlOutput {
            u_v,
            e_rad: x.q_rad - r.q_rad,
            s,
            d: Vector2::new(axes[0].d, axes[1].d),
            region,
            law: self.law,
            transfer: self.transfer.is_some(),
        }
    }

    /// The output for the law's own `u_v`: `u_v` itself, unless a switch's bumpless transfer
    /// shapes it (T1 of [`crate::law_switch`]); the history takes what goes out.
    fn hand_over(&mut self, u_v: Vector2<f64>) -> Vector2<f64> {
        let out = if std::mem::take(&mut self.switch_pending)
            && let Some(u_previous_v) = self.history.last_u_v()
        {
            let (transfer, out) = Transfer::start(
                self.law,
                u_previous_v,
                u_v,
                self.history.largest_step_v(),
                self.u_limit_v,
            );
            self.transfer = transfer;
            out
        } else if let Some(t) = self.transfer.as_mut() {
            let out = t.apply(u_v, self.u_limit_v);
            if !t.active() {
                self.transfer = None;
            }
            out
        } else {
            u_v
        };
        self.history.push(out);
        out
    }

    /// Switches to `to` from the next [`step`](Self::step) on, bumpless: that step's output
    /// moves from the last output towards the new law's by at most the largest change of the
    /// last 100 outputs, and so on until it has caught up ([`crate::law_switch`]). A switch
    /// while a transfer is under way starts a new one from the output as it is. Refused, with
    /// nothing changed, when `to` is the law running. Allocates nothing.
    pub fn switch_law(&mut self, to: Law) -> Result<LawSwitch, SwitchRefused> {
        if to == self.law {
            return Err(SwitchRefused::AlreadyRunning(to));
        }
        let from = std::mem::replace(&mut self.law, to);
        self.switch_pending = true;
        Ok(LawSwitch { from, to })
    }

    /// New gains from `tuned` (a controller built from the new `[controller]`), from the next
    /// [`step`](Self::step) on, bumpless as a law switch is ([`crate::law_switch`]): the
    /// switching lines, the sliding and PD gains, the dead zones, the fuzzy rule base and the
    /// hierarchy's gains are swapped in. What runs stays: the law, the output limit, the
    /// estimator and its state, the hierarchy's latch, the output history. `tuned` is left
    /// holding the old gains, to be dropped where the loop is not. Allocates and frees nothing.
    pub fn retune(&mut self, tuned: &mut Controller) {
        core::mem::swap(&mut self.lines, &mut tuned.lines);
        core::mem::swap(&mut self.sliding, &mut tuned.sliding);
        core::mem::swap(&mut self.pd, &mut tuned.pd);
        core::mem::swap(&mut self.fuzzy, &mut tuned.fuzzy);
        let latched = self.hierarchy.axis2_sliding();
        core::mem::swap(&mut self.hierarchy, &mut tuned.hierarchy);
        self.hierarchy.keep_latch(latched);
        // `s` is measured from the new line: the fuzzy input's Δs starts afresh, as after a
        // reset, rather than across the two lines.
        self.s_previous = None;
        self.switch_pending = true;
    }

    /// The bumpless transfer under way, if any (as of the last step).
    pub fn transfer(&self) -> Option<&Transfer> {
        self.transfer.as_ref()
    }

    /// The per-sample change of `s` the fuzzy input takes (`ṡ_f = K2 Δs`): under estimator
    /// `"none"` the difference `s_k − s_(k−1)` (0 on the first tick after a reset, which has no
    /// previous `s`); under an estimator its rate over one tick, `(c ė̂ + ë̂) T` (Eq. 3
    /// differentiated), so no raw difference of a quantised signal reaches the fuzzy engine.
    fn delta_s(
        &self,
        est: &Estimate,
        r: &JointReference,
        s: Vector2<f64>,
        ed_rad_s: Vector2<f64>,
    ) -> Vector2<f64> {
        match est.qdd_rad_s2 {
            None => s - self.s_previous.unwrap_or(s),
            Some(qdd_rad_s2) => {
                let edd = qdd_rad_s2 - r.qdd_rad_s2;
                Vector2::new(
                    self.lines[0].s(ed_rad_s[0], edd[0]),
                    self.lines[1].s(ed_rad_s[1], edd[1]),
                ) * self.period_s
            }
        }
    }

    /// Back to the state right after construction (the law as last switched): axis 2
    /// proportional, no previous `s`, the estimator unstarted, no output history or transfer.
    pub fn reset(&mut self) {
        self.hierarchy.reset();
        self.s_previous = None;
        self.estimator.reset();
        // No last output to be bumpless from: the law runs alone from the next step.
        self.history.clear();
        self.switch_pending = false;
        self.transfer = None;
    }

    /// The estimator this controller runs.
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// The law this controller runs.
    pub fn law(&self) -> Law {
        self.law
    }

    /// Whether the hierarchy has let axis 2 slide (always `false` under the PD law).
    pub fn axis2_sliding(&self) -> bool {
        self.hierarchy.axis2_sliding()
    }

    /// The output limit ±`u_limit_v`.
    pub fn u_limit_v(&self) -> f64 {
        self.u_limit_v
    }

    /// The fuzzy engine of the fuzzy-SMC (built under every law).
    pub fn fuzzy_engine(&self) -> &FuzzyEngine {
        &self.fuzzy
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::paper_config;

    fn controller(law: Law) -> Controller {
        Controller::new(&paper_config(law), 0.001).expect("the paper config is valid")
    }

    /// A tick with θd = 0, so `e = θ` exactly, and the given desired velocity and acceleration.
    fn tick(
        e_rad: [f64; 2],
        ed_rad_s: [f64; 2],
        qd_desired_rad_s: [f64; 2],
        qdd_desired_rad_s2: [f64; 2],
    ) -> (JointReference, JointState) {
        let qd_d = Vector2::from(qd_desired_rad_s);
        (
            JointReference {
                q_rad: Vector2::zeros(),
                qd_rad_s: qd_d,
                qdd_rad_s2: Vector2::from(qdd_desired_rad_s2),
            },
            JointState {
                q_rad: Vector2::from(e_rad),
                qd_rad_s: qd_d + Vector2::from(ed_rad_s),
            },
        )
    }

    fn step(c: &mut Controller, e_rad: [f64; 2], ed_rad_s: [f64; 2]) -> ControlOutput {
        let (r, x) = tick(e_rad, ed_rad_s, [0.0; 2], [0.0; 2]);
        c.step(&r, &x)
    }

    fn close(a: f64, b: f64) -> bool {
        // Hand-written sums of a few products: rounding only.
        (a - b).abs() < 1e-12
    }

    #[test]
    fn reports_error_switching_line_and_distance() {
        let mut c = controller(Law::SmcTwoDeadZones);
        let out = step(&mut c, [0.01, -0.02], [0.02, 0.03]);
        assert_eq!(out.e_rad, Vector2::new(0.01, -0.02));
        assert!(close(out.s[0], 4.0 * 0.01 + 0.02));
        assert!(close(out.s[1], 4.0 * -0.02 + 0.03));
        assert!(close(out.d[1], 0.05 / 17f64.sqrt()));
    }

    #[test]
    fn smc_outside_the_zones_is_eq_4() {
        let mut c = controller(Law::SmcTwoDeadZones);
        // s1 = 0.06 > 0, e1 > 0: α1; D1 = 0.0146 > eps1; ψf = −(0.08 + 5 · 0.01).
        let out = step(&mut c, [0.01, 0.0], [0.02, 0.0]);
        assert_eq!(out.region[0], Region::Outside);
        assert!(close(out.u_v[0], -1.379 * 0.01 - 0.13), "{}", out.u_v[0]);
        // s1 < 0, e1 < 0: s·e > 0 again, α1; ψf = +(0.08 + 5 · 0.01).
        let out = step(&mut c, [-0.01, 0.0], [-0.02, 0.0]);
        assert!(close(out.u_v[0], -1.379 * -0.01 + 0.13), "{}", out.u_v[0]);
        // s1 > 0, e1 < 0: s·e < 0, α2.
        let out = step(&mut c, [-0.01, 0.0], [0.1, 0.0]);
        assert!(close(out.u_v[0], 0.621 * -0.01 - 0.13), "{}", out.u_v[0]);
    }

    #[test]
    fn gains_switch_on_the_desired_motion_not_the_measured() {
        let mut c = controller(Law::SmcTwoDeadZones);
        // s1 = 0.6 > 0. θ̇d = −0.5 (s·θ̇d < 0: β2) while the measured θ̇ = 0.1 > 0; θ̈d = 1 (γ1).
        let (r, x) = tick([0.0, 0.0], [0.6, 0.0], [-0.5, 0.0], [1.0, 0.0]);
        assert!(x.qd_rad_s[0] > 0.0);
        let out = c.step(&r, &x);
        assert!(
            close(out.u_v[0], 0.296 * -0.5 + 0.0378 * 1.0 - 0.08),
            "{}",
            out.u_v[0]
        );
    }

    #[test]
    fn smc_reduces_m1_in_each_dead_zone() {
        let mut c = controller(Law::SmcTwoDeadZones);
        // e1 = 0 so ψα e and M2 |e| vanish: u1 = −M1 for s1 > 0.
        for (s1, m1, region) in [
            (0.005, 0.02, Region::DeadZone2), // D = 0.00121 ≤ eps2 = 0.002
            (0.02, 0.04, Region::DeadZone1),  // D = 0.00485 ≤ eps1 = 0.006
            (0.03, 0.08, Region::Outside),    // D = 0.00728
        ] {
            let out = step(&mut c, [0.0, 0.0], [s1, 0.0]);
            assert_eq!(out.region[0], region, "s1 = {s1}");
            assert!(close(out.u_v[0], -m1), "s1 = {s1}: {}", out.u_v[0]);
        }
    }

    #[test]
    fn fsmc_uses_the_fuzzy_term_inside_its_zone_and_psi_f_outside() {
        let mut c = controller(Law::Fsmc);
        let engine = c.fuzzy_engine().clone();
        let k3_v = 0.2;
        const NS: f64 = -1.0 / 3.0;
        // Axis 1 zone: D ≤ 1/(40 √17), i.e. |s1| ≤ 0.025. e1 = 0 throughout, so u1 = ψ only.
        // Tick 1: s1 = 0.01, no previous s: ṡ_f = 0. s_f = 0.4: ZO 0.2, PM 0.8 → 0.8 · NS.
        let out = step(&mut c, [0.0, 0.0], [0.01, 0.0]);
        assert_eq!(out.region[0], Region::Fuzzy);
        assert!(close(out.u_v[0], k3_v * 0.8 * NS), "{}", out.u_v[0]);

        // Tick 2: s1 = 0.02, Δs = 0.01: ṡ_f = K2 Δs = 0.3 (not 0.3 / 0.001, clipped to 1).
        let out = step(&mut c, [0.0, 0.0], [0.02, 0.0]);
        assert_eq!(out.region[0], Region::Fuzzy);
        let per_sample = k3_v * engine.infer(&[0.8, 0.3]);
        let per_second = k3_v * engine.infer(&[0.8, 1.0]);
        assert!(close(out.u_v[0], per_sample), "{}", out.u_v[0]);
        assert!((per_sample - per_second).abs() > 0.02);

        // Tick 3: s1 = 0.1 is outside: ψf = −M1 (e1 = 0).
        let out = step(&mut c, [0.0, 0.0], [0.1, 0.0]);
        assert_eq!(out.region[0], Region::Outside);
        assert!(close(out.u_v[0], -0.08), "{}", out.u_v[0]);

        // Tick 4: back in at s1 = 0. s_(k−1) followed tick 3 (0.1), so ṡ_f = 30 · −0.1 → −1 (NB)
        // and (ZO, NB) → PM. Had it stopped at 0.02, ṡ_f would be −0.6.
        let out = step(&mut c, [0.0, 0.0], [0.0, 0.0]);
        assert_eq!(out.region[0], Region::Fuzzy);
        assert!(close(out.u_v[0], k3_v * 2.0 / 3.0), "{}", out.u_v[0]);
        assert!(!close(out.u_v[0], k3_v * engine.infer(&[0.0, -0.6])));

        // After a reset there is no previous s again.
        c.reset();
        let out = step(&mut c, [0.0, 0.0], [0.01, 0.0]);
        assert!(close(out.u_v[0], k3_v * 0.8 * NS), "{}", out.u_v[0]);
    }

    #[test]
    fn fsmc_zone_edge_follows_zone_d() {
        let mut cfg = paper_config(Law::Fsmc);
        cfg.axis1.fuzzy.zone_d = Some(0.001);
        let mut c = Controller::new(&cfg, 0.001).expect("valid");
        // s1 = 0.01: D = 0.0024, inside the default zone but outside zone_d = 0.001.
        let out = step(&mut c, [0.0, 0.0], [0.01, 0.0]);
        assert_eq!(out.region[0], Region::Outside);
        assert!(close(out.u_v[0], -0.08));
    }

    #[test]
    fn hierarchy_holds_axis2_proportional_until_s1_enters_the_band_then_latches() {
        for law in [Law::SmcTwoDeadZones, Law::Fsmc] {
            let mut c = controller(law);
            // e2 = 0.01, ė2 = 0: s2 = 0.04, D2 = 0.0097, outside every axis-2 zone, so the
            // sliding u2 = α1 · 0.01 − (0.10 + 5 · 0.01) under both laws.
            let sliding_u2 = -2.7 * 0.01 - 0.15;
            let proportional_u2 = -10.0 * 0.01;
            for (e1, axis2) in [
                (0.1, Region::Proportional),    // |s1| = 0.4
                (0.0125, Region::Proportional), // |s1| = 0.05: the band is strict
                (-0.01, Region::Outside),       // |s1| = 0.04 < 0.05: axis 2 slides
                (0.1, Region::Outside),         // |s1| = 0.4 again: latched
            ] {
                let out = step(&mut c, [e1, 0.01], [0.0, 0.0]);
                assert_eq!(out.region[1], axis2, "{law}, e1 = {e1}");
                let expected = if axis2 == Region::Proportional {
                    proportional_u2
                } else {
                    sliding_u2
                };
                assert!(
                    close(out.u_v[1], expected),
                    "{law}, e1 = {e1}: {}",
                    out.u_v[1]
                );
                assert_ne!(out.region[0], Region::Proportional, "axis 1 always slides");
            }
            assert!(c.axis2_sliding());
            c.reset();
            assert!(!c.axis2_sliding());
            let out = step(&mut c, [0.1, 0.01], [0.0, 0.0]);
            assert_eq!(out.region[1], Region::Proportional, "{law} after reset");
        }
    }

    #[test]
    fn pd_runs_both_axes_without_the_hierarchy() {
        let mut c = controller(Law::Pd);
        let (r, x) = tick([0.01, -0.02], [0.1, 0.05], [0.4, -0.2], [1.0, 2.0]);
        let out = c.step(&r, &x);
        assert_eq!(out.region, [Region::Pd, Region::Pd]);
        let u1 = 1.2703 / 4.776 * 0.4 + 0.20438 / 4.776 * 1.0 - 38.5 * 0.01 - 2.3 * 0.1;
        let u2 = 0.7864 / 1.2705 * -0.2 + 0.06162 / 1.2705 * 2.0 - 43.6 * -0.02 - 2.3 * 0.05;
        assert!(close(out.u_v[0], u1), "{}", out.u_v[0]);
        assert!(close(out.u_v[1], u2), "{}", out.u_v[1]);
        assert!(!c.axis2_sliding());
    }

    #[test]
    fn output_is_clamped_to_the_limit() {
        for law in Law::ALL {
            let mut c = controller(law);
            let out = step(&mut c, [10.0, -10.0], [0.0, 0.0]);
            assert_eq!(out.u_v, Vector2::new(-10.0, 10.0), "{law}");
            let out = step(&mut c, [-10.0, 10.0], [0.0, 0.0]);
            assert_eq!(out.u_v, Vector2::new(10.0, -10.0), "{law}");
        }
    }

    #[test]
    fn invalid_config_is_refused_at_construction() {
        let mut cfg = paper_config(Law::Fsmc);
        cfg.axis1.sliding.c_per_s = -1.0;
        let err = Controller::new(&cfg, 0.001).expect_err("negative c");
        assert_eq!(err.key, "axis1.sliding.c_per_s");
    }

    #[test]
    fn law_is_reported() {
        for law in Law::ALL {
            assert_eq!(controller(law).law(), law);
        }
    }
}
