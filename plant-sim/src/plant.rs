//! The stateful simulated arm: one [`ScaraPlant::advance`] per tick.

use config_rules::{InvalidKey, each, finite, positive};
use nalgebra::Vector2;

use crate::actuator_lag::ActuatorLag;
use crate::delay_line::DelayLine;
use crate::encoder::Encoder;
use crate::integrator::rk4_step;
use crate::noise::MeasurementNoise;
use crate::{DynamicParameters, JointMeasurement, SimConfig};

/// Largest accepted h · (B + Fc/v_s) / λmin(M) per substep: below RK4's real-axis stability limit
/// (≈ 2.785) with margin, so friction cannot make the integration blow up.
const MAX_STIFFNESS_PER_SUBSTEP: f64 = 2.0;

/// The simulated SCARA arm (`docs/model.md`, "The plant"), advanced one tick at a time.
///
/// Per tick, [`ScaraPlant::advance`] takes the command through the extra delay line, saturates
/// it at ±u_max, passes it through the actuator lag and integrates the equation of motion by RK4
/// substeps with the voltage held over each substep; then the encoders (and noise) take the new
/// measurement. With `payload_step` configured, the parameters switch to the loaded arm's at the
/// step's tick (both sets built at construction). Nothing in it allocates, reads a clock or
/// panics.
#[derive(Debug, Clone)]
pub struct ScaraPlant {
    params: DynamicParameters,
    payload_step: Option<PendingPayload>,
    period_s: f64,
    substeps: u32,
    substep_s: f64,
    q_rad: Vector2<f64>,
    qd_rad_s: Vector2<f64>,
    tick: u64,
    applied_u_v: Vector2<f64>,
    measurement: JointMeasurement,
    delay: DelayLine,
    lag: ActuatorLag,
    encoder: Encoder,
    noise: MeasurementNoise,
}

/// A payload not yet picked up: from `tick` on the plant integrates with `params`.
#[derive(Debug, Clone)]
struct PendingPayload {
    tick: u64,
    params: DynamicParameters,
}

impl ScaraPlant {
    /// The configured arm with links of `link_lengths_m` (from `[arm]`), at rest at
    /// `initial_q_rad + cfg.initial_offset_rad` (the caller passes the plan's start; the offset,
    /// [0, 0] by default, puts the arm off the path), advanced every `period_s`, at tick 0 with
    /// its first measurement taken (the encoders primed at rest there: no velocity at tick 0).
    ///
    /// Validates `cfg` (keys relative to `[plant.sim]`) and the arguments: `link_lengths_m[i]`
    /// and `period_s` must be positive, `initial_q_rad[i]` finite (these keys name the argument),
    /// and `substeps` must be enough for the stiffest friction mode, h · (B + Fc/v_s) / λmin(M)
    /// ≤ 2 with h = period_s / substeps, so that RK4 stays stable — for the arm with and, when
    /// `payload_step` is set, without the picked-up payload.
    pub fn new(
        cfg: &SimConfig,
        link_lengths_m: [f64; 2],
        initial_q_rad: Vector2<f64>,
        period_s: f64,
    ) -> Result<Self, InvalidKey> {
        cfg.validate()?;
        each("link_lengths_m", &link_lengths_m, positive)?;
        positive("period_s", period_s)?;
        finite("initial_q_rad[0]", initial_q_rad.x)?;
        finite("initial_q_rad[1]", initial_q_rad.y)?;
        let substep_s = period_s / f64::from(cfg.substeps);
        let params = DynamicParameters::from_config(cfg, link_lengths_m);
        check_integrable(&params, cfg.substeps, period_s, "")?;
        let payload_step = match cfg.payload_step {
            None => None,
            Some(step) => {
                let total_kg = cfg.payload_kg + step.kg;
                let loaded = DynamicParameters::with_payload(cfg, link_lengths_m, total_kg);
                let context = format!(" (with payload_step: {total_kg} kg at the tip)");
                check_integrable(&loaded, cfg.substeps, period_s, &context)?;
                Some(PendingPayload {
                    tick: step.tick(period_s),
                    params: loaded,
                })
            }
        };

        let start_q_rad = initial_q_rad + Vector2::from(cfg.initial_offset_rad);
        let non_ideal = &cfg.non_ideal;
        let mut plant = Self {
            params,
            payload_step,
            period_s,
            substeps: cfg.substeps,
            substep_s,
            q_rad: start_q_rad,
            qd_rad_s: Vector2::zeros(),
            tick: 0,
            applied_u_v: Vector2::zeros(),
            measurement: JointMeasurement {
                q_rad: start_q_rad,
                qd_rad_s: Vector2::zeros(),
            },
            delay: DelayLine::new(non_ideal.extra_delay_ticks),
            lag: ActuatorLag::new(non_ideal.actuator_lag_s),
            encoder: Encoder::new(non_ideal.encoder_counts_per_rev, period_s, start_q_rad),
            noise: MeasurementNoise::new(
                non_ideal.noise_q_rad,
                non_ideal.noise_qd_rad_s,
                non_ideal.noise_seed,
            ),
        };
        plant.pick_up_payload_if_due();
        plant.measurement = plant.sense();
        Ok(plant)
    }

    /// What the encoders report at the current tick (taken by `new`, `advance` and `set_state`:
    /// reading it does not draw noise).
    pub fn measurement(&self) -> JointMeasurement {
        self.measurement
    }

    /// Advances one tick with the command `u_cmd_v`: extra delay line → saturation at ±u_max →
    /// actuator lag → RK4 substeps with the voltage held over each → new measurement.
    ///
    /// A NaN component of the command counts as 0 V (a broken controller output must not poison
    /// the state); ±∞ saturates like any other out-of-range value.
    pub fn advance(&mut self, u_cmd_v: Vector2<f64>) {
        // `saturate_v` maps NaN to 0 V, also for a NaN that waited in the delay line.
        let u_v = self.params.saturate_v(self.delay.push(u_cmd_v));
        let params = &self.params;
        let mut sum_v = Vector2::zeros();
        for _ in 0..self.substeps {
            let v = self.lag.hold(u_v, self.substep_s);
            (self.q_rad, self.qd_rad_s) =
                rk4_step(self.q_rad, self.qd_rad_s, self.substep_s, |q, qd| {
                    params.forward_dynamics(q, qd, v)
                });
            sum_v += v;
        }
        // Without lag the applied voltage is exactly the held command (a sum of equal values
        // divided back would round).
        self.applied_u_v = if self.lag.is_instant() {
            u_v
        } else {
            sum_v / f64::from(self.substeps)
        };
        self.tick += 1;
        self.pick_up_payload_if_due();
        self.measurement = self.sense();
    }

    /// From the payload step's tick on, the loaded arm's parameters are the ones in use (a move
    /// of precomputed values: nothing allocates). The tick integrated first with them is the one
    /// starting at round(at_s / period).
    fn pick_up_payload_if_due(&mut self) {
        let tick = self.tick;
        if let Some(step) = self.payload_step.take_if(|step| tick >= step.tick) {
            self.params = step.params;
        }
    }

    /// Ticks advanced since construction.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The true joint angles.
    pub fn q_rad(&self) -> Vector2<f64> {
        self.q_rad
    }

    /// The true joint velocities.
    pub fn qd_rad_s(&self) -> Vector2<f64> {
        self.qd_rad_s
    }

    /// The voltage actually applied over the last tick (after delay, saturation and lag; with a
    /// lag, its mean over the tick). 0 V before the first `advance`.
    pub fn applied_u_v(&self) -> Vector2<f64> {
        self.applied_u_v
    }

    /// Kinetic energy ½ q̇ᵀ M(q) q̇ of the true state.
    pub fn kinetic_energy_j(&self) -> f64 {
        self.params.kinetic_energy_j(self.q_rad, self.qd_rad_s)
    }

    /// The dynamic parameters in use over the next tick (the loaded arm's once the payload step's
    /// tick is reached).
    pub fn parameters(&self) -> &DynamicParameters {
        &self.params
    }

    /// The tick period.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Puts the arm in the true state (`q_rad`, `qd_rad_s`) and takes a new measurement, for tests
    /// and open-loop identification starts. The encoders are primed as if the arm had been moving
    /// at `qd_rad_s`, so the quantised velocity does not jump. The tick, the delay line and the
    /// actuator lag are left as they are. A non-finite component keeps its current value.
    pub fn set_state(&mut self, q_rad: Vector2<f64>, qd_rad_s: Vector2<f64>) {
        let keep_finite = |new: f64, old: f64| if new.is_finite() { new } else { old };
        self.q_rad = q_rad.zip_map(&self.q_rad, keep_finite);
        self.qd_rad_s = qd_rad_s.zip_map(&self.qd_rad_s, keep_finite);
        self.encoder.prime(self.q_rad, self.qd_rad_s);
        self.measurement = self.sense();
    }

    /// Encoders, then noise, on the true state. Draws noise: call once per tick.
    fn sense(&mut self) -> JointMeasurement {
        let (q, qd) = self.encoder.read(self.q_rad, self.qd_rad_s);
        let (q_rad, qd_rad_s) = self.noise.corrupt(q, qd);
        JointMeasurement { q_rad, qd_rad_s }
    }
}

/// Checks that `params` can be integrated: the mass matrix positive definite, and `substeps` RK4
/// substeps per `period_s` enough for the stiffest friction mode (h · (B + Fc/v_s) / λmin(M) ≤
/// [`MAX_STIFFNESS_PER_SUBSTEP`]). `context` ends the rule (which parameter set it was).
fn check_integrable(
    params: &DynamicParameters,
    substeps: u32,
    period_s: f64,
    context: &str,
) -> Result<(), InvalidKey> {
    let lambda_min = params.min_mass_eigenvalue_kg_m2();
    // Positive for any validated config (see `mass_matrix`); this guards the extremes where
    // floating point underflows or overflows.
    if !(lambda_min.is_finite() && lambda_min > 0.0) {
        return Err(InvalidKey::new(
            "link_masses_kg",
            format!(
                "with these masses, lengths and inertias the mass matrix is not positive \
                 definite (smallest eigenvalue {lambda_min} kg·m²){context}"
            ),
        ));
    }
    let substep_s = period_s / f64::from(substeps);
    let rate_per_s = (params.damping_kg_m2_s + params.coulomb_nm / params.coulomb_smoothing_rad_s)
        .max()
        / lambda_min;
    let stiffness = substep_s * rate_per_s;
    if stiffness.is_nan() || stiffness > MAX_STIFFNESS_PER_SUBSTEP {
        let needed = (period_s * rate_per_s / MAX_STIFFNESS_PER_SUBSTEP).ceil();
        return Err(InvalidKey::new(
            "substeps",
            format!(
                "too few for the friction time scale: h·(B + Fc/v_s)/λmin(M) = {stiffness:.3} \
                 > {MAX_STIFFNESS_PER_SUBSTEP}; need at least {needed} (got {substeps}), or a \
                 larger coulomb_smoothing_rad_s{context}"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{PAPER_LINK_LENGTHS_M, nominal_q2_rad, paper_config};
    use crate::{MAX_EXTRA_DELAY_TICKS, MAX_SUBSTEPS, NonIdealConfig, PayloadStep};

    const PERIOD_S: f64 = 0.001;

    fn start_q() -> Vector2<f64> {
        // The start of the paper's path.
        Vector2::new(-0.410, 1.714)
    }

    fn plant(cfg: &SimConfig) -> ScaraPlant {
        ScaraPlant::new(cfg, PAPER_LINK_LENGTHS_M, start_q(), PERIOD_S).unwrap()
    }

    /// A smooth, sign-changing open-loop command that excites both axes and saturates briefly.
    fn command(tick: u64) -> Vector2<f64> {
        let t = tick as f64 * PERIOD_S;
        Vector2::new(12.0 * (3.0 * t).sin(), -4.0 * (5.0 * t).cos())
    }

    fn run(cfg: &SimConfig, ticks: u64) -> Vec<JointMeasurement> {
        let mut p = plant(cfg);
        let mut out = vec![p.measurement()];
        for k in 0..ticks {
            p.advance(command(k));
            out.push(p.measurement());
        }
        out
    }

    #[test]
    fn starts_at_rest_at_tick_zero() {
        let p = plant(&paper_config());
        assert_eq!(p.tick(), 0);
        assert_eq!(p.q_rad(), start_q());
        assert_eq!(p.qd_rad_s(), Vector2::zeros());
        assert_eq!(p.applied_u_v(), Vector2::zeros());
        assert_eq!(p.kinetic_energy_j(), 0.0);
        assert_eq!(
            p.measurement(),
            JointMeasurement {
                q_rad: start_q(),
                qd_rad_s: Vector2::zeros()
            }
        );
        assert_eq!(p.period_s(), PERIOD_S);
    }

    #[test]
    fn measurement_is_taken_once_per_tick() {
        let mut cfg = paper_config();
        cfg.non_ideal.noise_q_rad = 1e-3;
        cfg.non_ideal.noise_qd_rad_s = 1e-2;
        let mut p = plant(&cfg);
        assert_eq!(p.measurement(), p.measurement());
        let before = p.measurement();
        p.advance(Vector2::new(1.0, 1.0));
        assert_eq!(p.measurement(), p.measurement());
        assert_ne!(p.measurement(), before);
        assert_eq!(p.tick(), 1);
    }

    #[test]
    fn kinetic_energy_is_conserved_without_friction_or_input() {
        let mut cfg = paper_config();
        cfg.damping_kg_m2_s = [0.0, 0.0];
        cfg.coulomb_nm = [0.0, 0.0];
        let mut p = plant(&cfg);
        p.set_state(start_q(), Vector2::new(1.0, -1.5));
        let e0 = p.kinetic_energy_j();
        let mut max_drift: f64 = 0.0;
        let (mut min_qd2, mut max_qd2) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..10_000 {
            p.advance(Vector2::zeros());
            max_drift = max_drift.max((p.kinetic_energy_j() / e0 - 1.0).abs());
            min_qd2 = min_qd2.min(p.qd_rad_s().y);
            max_qd2 = max_qd2.max(p.qd_rad_s().y);
        }
        assert!(max_drift < 1e-6, "relative drift {max_drift}");
        // The test means something only if the Coriolis coupling moved energy between the axes
        // (q̇2 swings between about −2.2 and −0.5 rad/s) and the elbow swept many turns.
        assert!(
            max_qd2 - min_qd2 > 1.0,
            "q̇2 stayed in [{min_qd2}, {max_qd2}]"
        );
        assert!((p.q_rad().y - start_q().y).abs() > 10.0);
        assert_eq!(p.tick(), 10_000);
    }

    #[test]
    fn kinetic_energy_decreases_monotonically_with_damping() {
        let mut p = plant(&paper_config());
        p.set_state(start_q(), Vector2::new(1.0, -1.5));
        let e0 = p.kinetic_energy_j();
        let mut previous = e0;
        for k in 0..1000 {
            p.advance(Vector2::zeros());
            let e = p.kinetic_energy_j();
            assert!(e < previous, "tick {k}: {e} ≥ {previous}");
            previous = e;
        }
        // B/J ≈ 6 and 13 per second: after 1 s little is left.
        assert!(previous < 1e-3 * e0, "{previous} of {e0}");
    }

    #[test]
    fn saturation_clamps_the_applied_voltage_at_u_max() {
        let mut over = plant(&paper_config());
        let mut at = plant(&paper_config());
        for _ in 0..50 {
            over.advance(Vector2::new(100.0, -1e9));
            at.advance(Vector2::new(10.0, -10.0));
            assert_eq!(over.applied_u_v(), Vector2::new(10.0, -10.0));
            assert_eq!(over.q_rad(), at.q_rad());
            assert_eq!(over.qd_rad_s(), at.qd_rad_s());
        }
        over.advance(Vector2::new(f64::INFINITY, f64::NEG_INFINITY));
        assert_eq!(over.applied_u_v(), Vector2::new(10.0, -10.0));
        over.advance(Vector2::new(3.25, -0.5));
        assert_eq!(over.applied_u_v(), Vector2::new(3.25, -0.5));
    }

    #[test]
    fn nan_command_counts_as_zero_volts() {
        let mut nan = plant(&paper_config());
        let mut zero = plant(&paper_config());
        for p in [&mut nan, &mut zero] {
            p.set_state(start_q(), Vector2::new(0.5, -0.2));
        }
        for _ in 0..20 {
            nan.advance(Vector2::new(f64::NAN, 2.0));
            zero.advance(Vector2::new(0.0, 2.0));
        }
        assert_eq!(nan.applied_u_v(), Vector2::new(0.0, 2.0));
        assert_eq!(nan.q_rad(), zero.q_rad());
        assert_eq!(nan.qd_rad_s(), zero.qd_rad_s());
        assert!(
            nan.q_rad()
                .iter()
                .chain(nan.qd_rad_s().iter())
                .all(|v| v.is_finite())
        );
    }

    #[test]
    fn extra_delay_holds_the_command_back_exactly_n_ticks() {
        for n in [0u32, 1, 3, MAX_EXTRA_DELAY_TICKS] {
            let mut cfg = paper_config();
            cfg.non_ideal.extra_delay_ticks = n;
            let mut delayed = plant(&cfg);
            let mut direct = plant(&paper_config());
            for k in 0..u64::from(n) {
                delayed.advance(command(k));
                assert_eq!(
                    delayed.applied_u_v(),
                    Vector2::zeros(),
                    "delay {n}, tick {k}"
                );
                assert_eq!(delayed.q_rad(), start_q());
            }
            for k in 0..200 {
                delayed.advance(command(k + u64::from(n)));
                direct.advance(command(k));
                assert_eq!(delayed.applied_u_v(), direct.applied_u_v());
                assert_eq!(delayed.q_rad(), direct.q_rad());
            }
        }
    }

    #[test]
    fn actuator_lag_filters_the_applied_voltage() {
        let tau = 0.005;
        let mut cfg = paper_config();
        cfg.non_ideal.actuator_lag_s = tau;
        let mut p = plant(&cfg);
        p.advance(Vector2::new(2.0, -2.0));
        // Mean over the first tick of 2 (1 − e^(−t/τ)).
        let mean = 2.0 * (1.0 - tau / PERIOD_S * (1.0 - (-PERIOD_S / tau).exp()));
        assert!(
            (p.applied_u_v().x - mean).abs() < 1e-12,
            "{}",
            p.applied_u_v()
        );
        assert!((p.applied_u_v().y + mean).abs() < 1e-12);
        // Four more ticks: at t = τ the voltage has reached 63 %; the mean of the fifth tick lies
        // just below that.
        for _ in 0..4 {
            p.advance(Vector2::new(2.0, -2.0));
        }
        let at_tau = 2.0 * (1.0 - (-1.0f64).exp());
        assert!(p.applied_u_v().x < at_tau && p.applied_u_v().x > 0.9 * at_tau);
        for _ in 0..100 {
            p.advance(Vector2::new(2.0, -2.0));
        }
        assert!((p.applied_u_v().x - 2.0).abs() < 1e-8);
        // And the lag acts on the saturated command (40 τ: the 8 V gap is down to 3e-17 V).
        for _ in 0..200 {
            p.advance(Vector2::new(50.0, -50.0));
        }
        assert!((p.applied_u_v().x - 10.0).abs() < 1e-8);
        assert!(p.applied_u_v().x <= 10.0);
    }

    #[test]
    fn quantised_measurement_lies_on_the_count_grid() {
        let mut cfg = paper_config();
        cfg.non_ideal.encoder_counts_per_rev = 4096;
        let step = std::f64::consts::TAU / 4096.0;
        let on_grid = |v: f64| ((v / step) - (v / step).round()).abs() < 1e-9;
        let trace = run(&cfg, 500);
        let mut p = plant(&cfg);
        for (k, pair) in trace.windows(2).enumerate() {
            let (prev, m) = (pair[0], pair[1]);
            assert!(
                on_grid(m.q_rad.x) && on_grid(m.q_rad.y),
                "tick {k}: {}",
                m.q_rad
            );
            let backward = (m.q_rad - prev.q_rad) / PERIOD_S;
            assert!((m.qd_rad_s - backward).norm() < 1e-9, "tick {k}");
            p.advance(command(k as u64));
            assert!((m.q_rad - p.q_rad()).amax() <= 0.5 * step + 1e-15);
        }
        // The arm moved many counts, so the grid test saw more than one value.
        assert!((trace[500].q_rad - trace[0].q_rad).amax() > 20.0 * step);
    }

    #[test]
    fn ideal_sensors_report_the_true_state() {
        let mut p = plant(&paper_config());
        for k in 0..100 {
            p.advance(command(k));
            assert_eq!(p.measurement().q_rad, p.q_rad());
            assert_eq!(p.measurement().qd_rad_s, p.qd_rad_s());
        }
    }

    fn noisy(seed: u64) -> SimConfig {
        let mut cfg = paper_config();
        cfg.non_ideal.noise_q_rad = 1e-4;
        cfg.non_ideal.noise_qd_rad_s = 1e-2;
        cfg.non_ideal.noise_seed = seed;
        cfg
    }

    #[test]
    fn same_seed_gives_the_same_noisy_run() {
        assert_eq!(run(&noisy(11), 300), run(&noisy(11), 300));
    }

    #[test]
    fn different_seed_gives_a_different_noisy_run() {
        let a = run(&noisy(11), 300);
        let b = run(&noisy(12), 300);
        assert!(
            a.iter()
                .zip(&b)
                .all(|(x, y)| x.q_rad != y.q_rad && x.qd_rad_s != y.qd_rad_s)
        );
    }

    #[test]
    fn noise_moves_the_measurement_not_the_arm() {
        let mut clean = plant(&paper_config());
        let mut loud = plant(&noisy(5));
        for k in 0..100 {
            clean.advance(command(k));
            loud.advance(command(k));
        }
        assert_eq!(clean.q_rad(), loud.q_rad());
        assert_ne!(clean.measurement(), loud.measurement());
        assert!((clean.measurement().q_rad - loud.measurement().q_rad).amax() < 1e-3);
    }

    #[test]
    fn noise_off_runs_are_bit_identical_for_any_seed() {
        let mut a = paper_config();
        a.non_ideal.noise_seed = 1;
        let mut b = paper_config();
        b.non_ideal.noise_seed = 0xDEAD_BEEF;
        // Quantisation on as well: the seed must not leak into any deterministic effect.
        a.non_ideal.encoder_counts_per_rev = 8192;
        b.non_ideal.encoder_counts_per_rev = 8192;
        let (ta, tb) = (run(&a, 300), run(&b, 300));
        for (x, y) in ta.iter().zip(&tb) {
            assert_eq!(x.q_rad.map(f64::to_bits), y.q_rad.map(f64::to_bits));
            assert_eq!(x.qd_rad_s.map(f64::to_bits), y.qd_rad_s.map(f64::to_bits));
        }
    }

    #[test]
    fn rk4_substeps_converge_at_the_paper_step() {
        // 10 substeps per 1 ms must agree with 40 to far below any metric's resolution (µrad).
        let mut fine_cfg = paper_config();
        fine_cfg.substeps = 40;
        let mut coarse = plant(&paper_config());
        let mut fine = plant(&fine_cfg);
        for k in 0..1000 {
            coarse.advance(command(k));
            fine.advance(command(k));
        }
        assert!((coarse.q_rad() - fine.q_rad()).amax() < 1e-9);
        assert!((coarse.qd_rad_s() - fine.qd_rad_s()).amax() < 1e-8);
        assert!(
            (coarse.q_rad() - start_q()).amax() > 0.1,
            "the arm must have moved"
        );
    }

    #[test]
    fn first_tick_from_rest_follows_the_inverse_mass_matrix() {
        // From rest, over one short tick, q̇ ≈ M⁻¹ k u T (friction and Coriolis start at 0 and
        // grow with q̇, a relative effect of order (B + Fc/v_s) T / M ≈ 10 % on axis 1).
        let mut p = plant(&paper_config());
        let q = Vector2::new(0.0, nominal_q2_rad());
        p.set_state(q, Vector2::zeros());
        let u = Vector2::new(1.0, 0.0);
        p.advance(u);
        let params = p.parameters();
        let expected =
            params.mass_matrix(q).try_inverse().unwrap() * params.input_torque_nm(u) * PERIOD_S;
        // Axis 1 driven, axis 2 pushed back through the coupling M12 > 0.
        assert!(p.qd_rad_s().x > 0.0 && p.qd_rad_s().y < 0.0);
        assert!(
            (p.qd_rad_s().x / expected.x - 1.0).abs() < 0.2,
            "{} vs {expected}",
            p.qd_rad_s()
        );
        assert!((p.qd_rad_s().y / expected.y - 1.0).abs() < 0.2);
    }

    #[test]
    fn set_state_moves_the_arm_and_the_measurement() {
        let mut cfg = paper_config();
        cfg.non_ideal.encoder_counts_per_rev = 1 << 20;
        let mut p = plant(&cfg);
        let (q, qd) = (Vector2::new(0.2, 1.0), Vector2::new(1.0, -1.5));
        p.set_state(q, qd);
        assert_eq!((p.q_rad(), p.qd_rad_s()), (q, qd));
        let expected_e = 0.5 * qd.dot(&(p.parameters().mass_matrix(q) * qd));
        assert_eq!(p.kinetic_energy_j(), expected_e);
        // Primed encoder: within one count per period of the true velocity.
        let count_rate = std::f64::consts::TAU / f64::from(1u32 << 20) / PERIOD_S;
        assert!((p.measurement().qd_rad_s - qd).amax() <= count_rate + 1e-9);
        // Non-finite components keep the current state.
        p.set_state(
            Vector2::new(f64::NAN, 0.5),
            Vector2::new(0.0, f64::INFINITY),
        );
        assert_eq!(p.q_rad(), Vector2::new(0.2, 0.5));
        assert_eq!(p.qd_rad_s(), Vector2::new(0.0, -1.5));
    }

    #[test]
    fn construction_validates_config_and_arguments() {
        let key = |cfg: &SimConfig, lengths: [f64; 2], q0: Vector2<f64>, period: f64| {
            ScaraPlant::new(cfg, lengths, q0, period).unwrap_err().key
        };
        let good = paper_config();
        let mut bad = paper_config();
        bad.link_masses_kg[0] = -1.0;
        assert_eq!(
            key(&bad, PAPER_LINK_LENGTHS_M, start_q(), PERIOD_S),
            "link_masses_kg[0]"
        );
        bad = paper_config();
        bad.non_ideal = NonIdealConfig {
            extra_delay_ticks: MAX_EXTRA_DELAY_TICKS + 1,
            ..NonIdealConfig::default()
        };
        assert_eq!(
            key(&bad, PAPER_LINK_LENGTHS_M, start_q(), PERIOD_S),
            "non_ideal.extra_delay_ticks"
        );
        assert_eq!(
            key(&good, [0.35, 0.0], start_q(), PERIOD_S),
            "link_lengths_m[1]"
        );
        assert_eq!(key(&good, PAPER_LINK_LENGTHS_M, start_q(), 0.0), "period_s");
        assert_eq!(
            key(&good, PAPER_LINK_LENGTHS_M, start_q(), f64::NAN),
            "period_s"
        );
        assert_eq!(
            key(
                &good,
                PAPER_LINK_LENGTHS_M,
                Vector2::new(0.0, f64::NAN),
                PERIOD_S
            ),
            "initial_q_rad[1]"
        );
    }

    #[test]
    fn too_few_substeps_for_stiff_friction_are_rejected() {
        // v_s = 1e-5 rad/s makes Coulomb friction a 2e4 N·m·s/rad damper on axis 1: with
        // λmin(M) ≈ 0.037 kg·m², h must be below ~4e-6 s, i.e. over 250 substeps per ms.
        let mut cfg = paper_config();
        cfg.coulomb_smoothing_rad_s = 1e-5;
        let err = ScaraPlant::new(&cfg, PAPER_LINK_LENGTHS_M, start_q(), PERIOD_S).unwrap_err();
        assert_eq!(err.key, "substeps");
        assert!(err.rule.contains("got 10"), "{err}");
        cfg.substeps = MAX_SUBSTEPS;
        assert!(ScaraPlant::new(&cfg, PAPER_LINK_LENGTHS_M, start_q(), PERIOD_S).is_ok());
        // The paper values are far from the limit.
        assert!(plant(&paper_config()).tick() == 0);
    }

    // ---- disturbances: initial_offset_rad and payload_step ----

    /// The bits of a measurement trace, for bit-for-bit comparisons.
    fn bits(trace: &[JointMeasurement]) -> Vec<[u64; 4]> {
        trace
            .iter()
            .map(|m| [m.q_rad.x, m.q_rad.y, m.qd_rad_s.x, m.qd_rad_s.y].map(f64::to_bits))
            .collect()
    }

    #[test]
    fn an_offset_start_is_at_rest_at_start_plus_offset() {
        let offset = Vector2::new(0.02, -0.0371);
        let mut cfg = paper_config();
        cfg.initial_offset_rad = offset.into();
        let mut p = plant(&cfg);
        assert_eq!(p.q_rad(), start_q() + offset);
        assert_eq!(p.qd_rad_s(), Vector2::zeros());
        assert_eq!(p.measurement().q_rad, start_q() + offset);
        assert_eq!(p.measurement().qd_rad_s, Vector2::zeros());
        // At rest with no input the arm stays where it started (no friction from rest).
        p.advance(Vector2::zeros());
        assert_eq!(p.q_rad(), start_q() + offset);
        // Against a plant handed start + offset directly: the same run, bit for bit.
        let direct = ScaraPlant::new(
            &paper_config(),
            PAPER_LINK_LENGTHS_M,
            start_q() + offset,
            PERIOD_S,
        )
        .unwrap();
        let mut offset_run = plant(&cfg);
        let mut direct_run = direct;
        for k in 0..300 {
            offset_run.advance(command(k));
            direct_run.advance(command(k));
            assert_eq!(
                offset_run.measurement(),
                direct_run.measurement(),
                "tick {k}"
            );
        }
    }

    #[test]
    fn an_offset_start_primes_the_encoders_at_the_offset_position() {
        // A coarse grid, so that 0.02 rad is 13 counts: a history primed at the path's start
        // instead would report 13 counts per period (about 20 rad/s) at tick 0.
        let counts = 4096u32;
        let step = std::f64::consts::TAU / f64::from(counts);
        let offset = Vector2::new(0.02, 0.02);
        let mut cfg = paper_config();
        cfg.non_ideal.encoder_counts_per_rev = counts;
        cfg.initial_offset_rad = offset.into();
        let mut p = plant(&cfg);
        let on_grid = (start_q() + offset).map(|q| (q / step).round() * step);
        assert_eq!(p.measurement().q_rad, on_grid);
        assert_ne!(
            on_grid,
            start_q().map(|q| (q / step).round() * step),
            "the offset must move the arm by counts"
        );
        assert_eq!(p.measurement().qd_rad_s, Vector2::zeros());
        p.advance(Vector2::zeros());
        assert_eq!(p.measurement().q_rad, on_grid);
        assert_eq!(p.measurement().qd_rad_s, Vector2::zeros());
    }

    #[test]
    fn a_zero_offset_is_the_path_start() {
        let mut cfg = paper_config();
        cfg.initial_offset_rad = [0.0, 0.0];
        assert_eq!(bits(&run(&cfg, 200)), bits(&run(&paper_config(), 200)));
        assert_eq!(plant(&cfg).q_rad(), start_q());
    }

    fn with_payload_step(at_s: f64, kg: f64) -> SimConfig {
        let mut cfg = paper_config();
        cfg.payload_step = Some(PayloadStep { at_s, kg });
        cfg
    }

    fn with_payload(kg: f64) -> SimConfig {
        let mut cfg = paper_config();
        cfg.payload_kg = kg;
        cfg
    }

    #[test]
    fn before_the_step_tick_the_run_is_the_bare_arm_bit_for_bit() {
        // round(at_s / T) = 50 from either side of 50 ms: the interval from tick 50 to 51 is the
        // first with the payload, so measurements 0..=50 are the bare arm's and 51 differs.
        let bare = bits(&run(&paper_config(), 120));
        for at_s in [0.0496, 0.05, 0.0504] {
            let stepped = bits(&run(&with_payload_step(at_s, 4.0), 120));
            assert_eq!(stepped[..=50], bare[..=50], "at_s {at_s}");
            for k in 51..=120 {
                assert_ne!(stepped[k], bare[k], "at_s {at_s}, tick {k}");
            }
        }
    }

    #[test]
    fn a_step_at_zero_is_the_loaded_arm_from_the_start() {
        let stepped = run(&with_payload_step(0.0, 4.0), 300);
        assert_eq!(bits(&stepped), bits(&run(&with_payload(4.0), 300)));
        // And the step adds to payload_kg: 1 kg + a 3 kg step is the 4 kg arm.
        let mut on_top = with_payload_step(0.0, 3.0);
        on_top.payload_kg = 1.0;
        assert_eq!(
            plant(&on_top).parameters(),
            plant(&with_payload(4.0)).parameters()
        );
    }

    #[test]
    fn after_the_step_tick_the_arm_is_the_loaded_arm() {
        let step_tick = 80u64;
        let cfg = with_payload_step(step_tick as f64 * PERIOD_S, 4.0);
        let mut stepped = plant(&cfg);
        let bare_params = plant(&paper_config()).parameters().clone();
        let loaded_params = plant(&with_payload(4.0)).parameters().clone();
        for k in 0..step_tick {
            assert_eq!(stepped.parameters(), &bare_params, "tick {k}");
            stepped.advance(command(k));
        }
        assert_eq!(stepped.tick(), step_tick);
        assert_eq!(stepped.parameters(), &loaded_params);
        // From here on it is the 4 kg arm put in the same state, bit for bit.
        let mut loaded = plant(&with_payload(4.0));
        loaded.set_state(stepped.q_rad(), stepped.qd_rad_s());
        for k in step_tick..step_tick + 300 {
            stepped.advance(command(k));
            loaded.advance(command(k));
            assert_eq!(stepped.q_rad(), loaded.q_rad(), "tick {k}");
            assert_eq!(stepped.qd_rad_s(), loaded.qd_rad_s(), "tick {k}");
        }
        assert_eq!(stepped.parameters(), &loaded_params);
    }

    #[test]
    fn the_loaded_arm_accelerates_less_by_the_inertia_ratio() {
        // From rest at mid-path under 10 V on axis 1, one tick: q̇ ≈ M⁻¹ k u T. The friction
        // (0.2 N·m of 47.8) and the velocity terms perturb each arm by under 1 %, so the ratio of
        // the two arms' velocities matches the ratio of their M⁻¹ within 2 %.
        let step_tick = 10u64;
        let q = Vector2::new(0.0, nominal_q2_rad());
        let u = Vector2::new(10.0, 0.0);
        let mut arms = [
            plant(&paper_config()),
            plant(&with_payload_step(step_tick as f64 * PERIOD_S, 4.0)),
        ];
        for p in &mut arms {
            for _ in 0..step_tick {
                p.advance(Vector2::zeros());
            }
            p.set_state(q, Vector2::zeros());
            p.advance(u);
        }
        let [bare, loaded] = &arms;
        let response = |kg: f64| {
            let p = DynamicParameters::from_config(&with_payload(kg), PAPER_LINK_LENGTHS_M);
            (p.mass_matrix(q).try_inverse().unwrap() * p.input_torque_nm(u)).x
        };
        let expected = response(4.0) / response(0.0);
        let measured = loaded.qd_rad_s().x / bare.qd_rad_s().x;
        assert!(
            expected < 0.8,
            "4 kg at the tip must matter: ratio {expected}"
        );
        assert!(
            (measured / expected - 1.0).abs() < 0.02,
            "velocity ratio {measured} vs inertia ratio {expected}"
        );
    }

    #[test]
    fn added_mass_only_eases_the_stiffness_check() {
        // The loaded arm's check in `new` holds whenever the bare arm's does: a point mass adds a
        // positive semi-definite term to M, so λmin(M) can only grow.
        let bare = plant(&paper_config())
            .parameters()
            .min_mass_eigenvalue_kg_m2();
        for kg in [1e-3, 4.0, 50.0, 100.0] {
            let loaded = plant(&with_payload(kg))
                .parameters()
                .min_mass_eigenvalue_kg_m2();
            assert!(loaded > bare, "{kg} kg: {loaded} vs {bare}");
        }
        let mut stiff = with_payload_step(1.0, 100.0);
        stiff.coulomb_smoothing_rad_s = 1e-5;
        let err = ScaraPlant::new(&stiff, PAPER_LINK_LENGTHS_M, start_q(), PERIOD_S).unwrap_err();
        assert_eq!(err.key, "substeps");
        assert!(
            !err.rule.contains("payload_step"),
            "the bare arm fails first: {err}"
        );
    }

    #[test]
    fn a_step_beyond_the_run_never_acts() {
        let cfg = with_payload_step(10.0, 4.0);
        assert_eq!(bits(&run(&cfg, 500)), bits(&run(&paper_config(), 500)));
    }
}
