//! The estimators against signals whose derivatives are known: a ramp, a sine, white noise, and
//! the observer's model itself; the observer's gain against an independent Riccati solver.

use nalgebra::{Matrix3, Vector3};

use super::differentiator::Differentiator;
use super::filtered_difference::{FilteredDifference, delay_s, velocity_noise_gain};
use super::kalman;
use super::observer::{AxisModel, AxisObserver, process_noise};

const T: f64 = 0.001;
/// 2^20 counts per revolution.
const STEP_2_20: f64 = std::f64::consts::TAU / 1_048_576.0;

fn quantise(q: f64, step: f64) -> f64 {
    (q / step).round() * step
}

/// A reproducible standard normal sequence (xorshift64* and Box-Muller), for noise tests.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn sample(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

fn rms(values: &[f64]) -> f64 {
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

/// Axis 1 of the paper's identified model (Table 4 and 5).
fn axis1() -> AxisModel {
    AxisModel {
        inertia_kg_m2: 0.20438,
        damping_kg_m2_s: 1.2703,
        gain_nm_per_v: 4.776,
    }
}

#[test]
fn filtered_difference_follows_a_ramp_exactly_and_a_sine_with_its_documented_delay() {
    let cutoff_hz = 100.0;
    let mut f = FilteredDifference::new(cutoff_hz, T);
    // A ramp of 0.3 rad/s on a 2^20 grid: after the filter settles the mean velocity is exact
    // and every sample is within the noise of one count per tick filtered.
    let mut errors = Vec::new();
    for k in 0..2000 {
        let q = quantise(0.1 + 0.3 * k as f64 * T, STEP_2_20);
        let (_, v, a) = f.update(q, 0.3);
        if k > 200 {
            errors.push(v - 0.3);
            assert!(a.abs() < 5.0, "tick {k}: acceleration {a} of a ramp");
        }
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean.abs() < 1e-4, "mean error {mean}");
    // Quantisation noise (σ = q/√12, not white but bounded) through the documented gain.
    let bound = 2.0 * velocity_noise_gain(cutoff_hz, T) * STEP_2_20;
    assert!(rms(&errors) < bound, "{} ≥ {bound}", rms(&errors));

    // A 1 Hz sine: the estimate is the true velocity delayed by the documented delay.
    let delay_s = delay_s(cutoff_hz, T);
    let w = std::f64::consts::TAU;
    let mut f = FilteredDifference::new(cutoff_hz, T);
    let (mut at_delay, mut undelayed) = (Vec::new(), Vec::new());
    for k in 0..3000 {
        let t = k as f64 * T;
        let (_, v, _) = f.update((w * t).sin() * 0.2, 0.2 * w);
        if k > 500 {
            at_delay.push(v - 0.2 * w * (w * (t - delay_s)).cos());
            undelayed.push(v - 0.2 * w * (w * t).cos());
        }
    }
    // With the documented delay the residual is second order in ωτ: far below the undelayed.
    assert!(rms(&at_delay) < 1e-4, "delayed residual {}", rms(&at_delay));
    assert!(rms(&undelayed) > 10.0 * rms(&at_delay));
}

#[test]
fn filtered_difference_noise_gain_is_the_documented_one() {
    for cutoff_hz in [30.0, 100.0, 300.0] {
        let mut f = FilteredDifference::new(cutoff_hz, T);
        let mut n = Normal(0x9E37_79B9_7F4A_7C15);
        let sigma = 1e-5;
        let v: Vec<f64> = (0..200_000)
            .map(|_| f.update(sigma * n.sample(), 0.0).1)
            .skip(1000)
            .collect();
        let expected = velocity_noise_gain(cutoff_hz, T) * sigma;
        let measured = rms(&v);
        assert!(
            (measured / expected - 1.0).abs() < 0.02,
            "{cutoff_hz} Hz: {measured} vs {expected}"
        );
    }
}

#[test]
fn differentiator_is_exact_on_a_ramp_and_follows_a_sine_within_its_bound() {
    // A clean ramp: after convergence z1 is the slope and z2 is 0.
    let mut d = Differentiator::new(20.0, T);
    let mut last = (0.0, 0.0, 0.0);
    for k in 0..3000 {
        last = d.update(0.5 - 0.4 * k as f64 * T, 0.0);
    }
    assert!((last.1 + 0.4).abs() < 1e-3, "velocity {}", last.1);
    assert!(last.2.abs() < 0.1, "acceleration {}", last.2);

    // A sine with |θ⃛| = A ω³ = 0.2 · (2π)³ = 49.6 ≤ L = 100, on a 2^20 and a 2^17 grid: the
    // velocity error stays below the documented 4 (L^(1/3) ε^(2/3) + L T²), ε half a count.
    let (amplitude, w, l) = (0.2, std::f64::consts::TAU, 100.0);
    for step in [STEP_2_20, 8.0 * STEP_2_20] {
        let mut d = Differentiator::new(l, T);
        let mut errors = Vec::new();
        for k in 0..5000 {
            let t = k as f64 * T;
            let y = quantise(amplitude * (w * t).sin(), step);
            let (_, v, _) = d.update(y, amplitude * w);
            if k > 1000 {
                errors.push(v - amplitude * w * (w * t).cos());
            }
        }
        let eps = step / 2.0;
        let bound = 4.0 * (l.cbrt() * (eps * eps).cbrt() + l * T * T);
        let worst = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        assert!(
            worst < bound,
            "step {step}: worst velocity error {worst} ≥ {bound}"
        );
    }
}

/// The filter's Riccati equation solved by the structured doubling algorithm (Chu, Fan, Lin
/// 2005): a different method from the fixed-point iteration of `kalman::steady_state`.
fn doubling_solution(a: &Matrix3<f64>, q: &Matrix3<f64>, r: f64) -> Matrix3<f64> {
    // The filter DARE is the control DARE of (Aᵀ, cᵀ): X = Â X (I + G X)⁻¹ Âᵀ... with
    // Â = Aᵀ, G = cᵀ r⁻¹ c, H = Q.
    let mut ak = a.transpose();
    let mut g = Matrix3::zeros();
    g[(0, 0)] = 1.0 / r;
    let mut h = *q;
    for _ in 0..100 {
        let w = (Matrix3::identity() + g * h)
            .try_inverse()
            .expect("I + GH is invertible for G, H ⪰ 0");
        let a_next = ak * w * ak;
        let g_next = g + ak * w * g * ak.transpose();
        let h_next = h + ak.transpose() * h * w * ak;
        let moved = (h_next - h).amax();
        (ak, g, h) = (a_next, g_next, h_next);
        if moved <= 1e-16 * h.amax() {
            break;
        }
    }
    h
}

#[test]
fn observer_gain_is_the_riccati_solution_of_an_independent_solver() {
    for (walk, counts) in [(0.01, 1_048_576.0), (0.01, 131_072.0), (1.0, 4096.0)] {
        let (a, _) = axis1().discretise(T);
        let q = process_noise(walk, T);
        let step: f64 = std::f64::consts::TAU / counts;
        let r = step * step / 12.0;
        let steady = kalman::steady_state(&a, &q, r).expect("converges");
        let p = doubling_solution(&a, &q, r);
        let independent = kalman::gain(&p, r);
        for i in 0..3 {
            let rel = (steady.gain[i] - independent[i]).abs() / independent[i].abs();
            assert!(
                rel < 1e-9,
                "walk {walk}, {counts} counts: L[{i}] {} vs {}",
                steady.gain[i],
                independent[i]
            );
        }
        // And it is a fixed point of the Riccati equation.
        let pc: Vector3<f64> = p.column(0).into();
        let residual = a * (p - pc * pc.transpose() / (p[(0, 0)] + r)) * a.transpose() + q - p;
        assert!(residual.amax() < 1e-9 * p.amax());
    }
}

#[test]
fn observer_discretisation_is_the_exact_solution_of_the_axis_model() {
    // A voltage held over one tick from rest: θ̇(T) = k u (1 − e^(−aT)) / B, and θ(T) integrates it.
    let m = axis1();
    let (a_m, b) = m.discretise(T);
    let a = m.damping_kg_m2_s / m.inertia_kg_m2;
    let qd = m.gain_nm_per_v / m.damping_kg_m2_s * (1.0 - (-a * T).exp());
    let q = m.gain_nm_per_v / m.damping_kg_m2_s * (T - (1.0 - (-a * T).exp()) / a);
    assert!((b[1] - qd).abs() < 1e-15 && (b[0] - q).abs() < 1e-15, "{b}");
    // A disturbance torque enters like k u.
    assert!((a_m[(1, 2)] * m.gain_nm_per_v - b[1]).abs() < 1e-15);
    assert_eq!(a_m[(2, 2)], 1.0);
}

/// Runs the observer on its own model driven by `u(t)`, with a disturbance `d(t)`, measured on a
/// 2^20 grid; returns the velocity errors and the last disturbance error after `skip` ticks.
fn observe(u: impl Fn(f64) -> f64, d: impl Fn(f64) -> f64, skip: usize) -> (Vec<f64>, f64) {
    let m = axis1();
    let (a, b) = m.discretise(T);
    let mut obs = observer();
    let mut x = Vector3::new(0.2, 0.0, d(0.0));
    let (mut errors, mut d_error) = (Vec::new(), 0.0);
    let mut u_last = 0.0;
    for k in 0..6000 {
        let t = k as f64 * T;
        let (_, qd, _) = obs.update(quantise(x.x, STEP_2_20), 0.0, u_last, u(t));
        if k > skip {
            errors.push(qd - x.y);
            d_error = obs.disturbance_nm() - x.z;
        }
        // The true axis over the coming tick: the voltage u(t), the disturbance d(t).
        x = a * x + b * u(t);
        x.z = d(t + T);
        u_last = u(t);
    }
    (errors, d_error)
}

fn observer() -> AxisObserver {
    AxisObserver::new(axis1(), 0.01, STEP_2_20 * STEP_2_20 / 12.0, T).expect("valid")
}

#[test]
fn observer_follows_a_ramp_and_a_sine_and_learns_a_constant_disturbance() {
    let m = axis1();
    // A ramp: the voltage that holds 0.3 rad/s against the damping and a 0.2 N·m disturbance.
    let hold_v = (m.damping_kg_m2_s * 0.3 - 0.2) / m.gain_nm_per_v;
    let u_ramp = |t: f64| if t < 0.5 { 2.0 } else { hold_v };
    let (errors, d_error) = observe(u_ramp, |_| 0.2, 4000);
    // Once d̂ has converged the velocity error is the filter's documented noise: its own
    // steady-state standard deviation, to within the quantisation not being white noise.
    let (_, sigma_v, _) = observer().expected_error_std();
    assert!(d_error.abs() < 2e-3, "disturbance error {d_error} N·m");
    let ratio = rms(&errors) / sigma_v;
    assert!(
        (0.5..1.2).contains(&ratio),
        "ramp: {} vs σ {sigma_v}",
        rms(&errors)
    );

    // A sine of voltage (the model explains it: no lag beyond the disturbance's).
    let (errors, d_error) = observe(|t| 0.5 * (std::f64::consts::TAU * t).sin(), |_| 0.2, 4000);
    assert!(d_error.abs() < 2e-3, "disturbance error {d_error} N·m");
    let ratio = rms(&errors) / sigma_v;
    assert!(
        (0.5..1.2).contains(&ratio),
        "sine: {} vs σ {sigma_v}",
        rms(&errors)
    );
}

#[test]
fn observer_poles_are_stable_and_scale_with_the_sixth_root_of_the_noise_ratio() {
    // With a random-walk disturbance the filter's bandwidth goes as (σ_w² / r)^(1/6): 64 times
    // the angle noise variance (2^20 → 2^17 counts) halves it.
    let step_2_17 = 8.0 * STEP_2_20;
    let fine = observer();
    let coarse = AxisObserver::new(axis1(), 0.01, step_2_17 * step_2_17 / 12.0, T).expect("valid");
    let (fine_hz, coarse_hz) = (fine.poles_hz(), coarse.poles_hz());
    for hz in fine_hz.iter().chain(&coarse_hz) {
        assert!(*hz > 1.0 && *hz < 500.0, "{fine_hz:?} {coarse_hz:?}");
    }
    let ratio = fine_hz[0] / coarse_hz[0];
    assert!((ratio - 2.0).abs() < 0.05, "{fine_hz:?} vs {coarse_hz:?}");
}

#[test]
fn law_and_estimator_names_are_their_config_spellings_and_all_lists_every_variant() {
    use super::EstimatorKind;
    use crate::config::Law;
    use strum::IntoEnumIterator;
    #[derive(serde::Deserialize)]
    struct Row<T> {
        v: T,
    }
    assert_eq!(Law::iter().collect::<Vec<_>>(), Law::ALL.to_vec());
    assert_eq!(
        EstimatorKind::iter().collect::<Vec<_>>(),
        EstimatorKind::ALL.to_vec()
    );
    for law in Law::ALL {
        let row: Row<Law> = toml::from_str(&format!("v = {:?}", law.name())).expect("parses");
        assert_eq!(row.v, law);
    }
    for kind in EstimatorKind::ALL {
        let row: Row<EstimatorKind> =
            toml::from_str(&format!("v = {:?}", kind.name())).expect("parses");
        assert_eq!(row.v, kind);
    }
    assert_eq!(Law::SmcTwoDeadZones.name(), "smc-two-dead-zones");
    assert_eq!(
        EstimatorKind::FilteredDifference.name(),
        "filtered-difference"
    );
}
