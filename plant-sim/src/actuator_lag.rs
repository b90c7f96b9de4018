//! First-order actuator lag between the saturated command and the voltage the motor sees:
//! τ v̇ = u − v, integrated exactly for a command held over each interval.

use nalgebra::Vector2;

/// A first-order low-pass on each axis' applied voltage, time constant `time_constant_s`
/// (0: none, the output follows the input at once).
///
/// For a command u held over an interval h the exact solution is
/// `v(h) = u + (v0 − u) e^(−h/τ)`, and its mean over the interval is
/// `u + (v0 − u) (τ/h)(1 − e^(−h/τ))`. [`ActuatorLag::hold`] returns that mean, so a dynamics
/// that is linear in v (torque k v) receives the exact impulse whatever the substep count.
#[derive(Debug, Clone)]
pub struct ActuatorLag {
    time_constant_s: f64,
    output_v: Vector2<f64>,
}

impl ActuatorLag {
    /// A lag of `time_constant_s` (not negative, validated by the config), starting at 0 V.
    pub fn new(time_constant_s: f64) -> Self {
        Self {
            time_constant_s,
            output_v: Vector2::zeros(),
        }
    }

    /// True when there is no lag (time constant 0): the output is the input.
    pub fn is_instant(&self) -> bool {
        self.time_constant_s == 0.0
    }

    /// The voltage at the end of the last interval.
    pub fn output_v(&self) -> Vector2<f64> {
        self.output_v
    }

    /// Holds `u_v` for `h_s` (> 0): advances the output exactly and returns its mean over the
    /// interval.
    pub fn hold(&mut self, u_v: Vector2<f64>, h_s: f64) -> Vector2<f64> {
        if self.is_instant() {
            self.output_v = u_v;
            return u_v;
        }
        let x = h_s / self.time_constant_s;
        let decay = (-x).exp();
        // (1 − e^(−x)) / x via exp_m1: exact to the last bit even when h ≪ τ.
        let mean_weight = -(-x).exp_m1() / x;
        let gap = self.output_v - u_v;
        self.output_v = u_v + gap * decay;
        u_v + gap * mean_weight
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_reaches_63_percent_at_one_time_constant() {
        let tau = 0.01;
        let mut lag = ActuatorLag::new(tau);
        // Ten 1 ms ticks make one time constant.
        for _ in 0..10 {
            lag.hold(Vector2::new(1.0, -2.0), 0.001);
        }
        let expected = 1.0 - (-1.0f64).exp(); // 0.632...
        assert!(
            (lag.output_v().x - expected).abs() < 1e-12,
            "{}",
            lag.output_v()
        );
        assert!((lag.output_v().y + 2.0 * expected).abs() < 1e-12);
        assert!((0.63..0.64).contains(&lag.output_v().x));
    }

    #[test]
    fn result_does_not_depend_on_the_interval_split() {
        // Exact integration: ten substeps of 0.1 ms land where one tick of 1 ms does, and the
        // means average to the tick's mean.
        let u = Vector2::new(3.0, -1.0);
        let mut coarse = ActuatorLag::new(0.002);
        let mut fine = ActuatorLag::new(0.002);
        for _ in 0..5 {
            let mean_coarse = coarse.hold(u, 0.001);
            let mean_fine = (0..10).map(|_| fine.hold(u, 0.0001)).sum::<Vector2<f64>>() / 10.0;
            assert!((coarse.output_v() - fine.output_v()).norm() < 1e-14);
            assert!((mean_coarse - mean_fine).norm() < 1e-14);
        }
    }

    #[test]
    fn mean_lies_between_start_and_end() {
        let mut lag = ActuatorLag::new(0.005);
        let mean = lag.hold(Vector2::new(1.0, 1.0), 0.001);
        assert!(mean.x > 0.0 && mean.x < lag.output_v().x);
        // The exact mean of 1 − e^(−t/τ) over [0, h].
        let expected = 1.0 - 0.005 / 0.001 * (1.0 - (-0.2f64).exp());
        assert!((mean.x - expected).abs() < 1e-15);
    }

    #[test]
    fn zero_time_constant_passes_through() {
        let mut lag = ActuatorLag::new(0.0);
        assert_eq!(
            lag.hold(Vector2::new(4.0, -7.0), 0.001),
            Vector2::new(4.0, -7.0)
        );
        assert_eq!(lag.output_v(), Vector2::new(4.0, -7.0));
    }
}
