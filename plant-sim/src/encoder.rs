//! Incremental encoders: angles rounded to the count grid, velocity by backward difference of the
//! rounded angles over one period, as a real drive reports it.

use nalgebra::Vector2;

/// The two joint encoders.
///
/// With 0 counts per revolution the encoder is ideal: it reports the exact angle and the true
/// velocity. Otherwise it keeps the previous rounded angle to difference against.
#[derive(Debug, Clone)]
pub struct Encoder {
    /// 2π / counts, or 0 when ideal.
    step_rad: f64,
    period_s: f64,
    previous_q_rad: Vector2<f64>,
}

impl Encoder {
    /// Encoders of `counts_per_rev` (0: ideal), read once every `period_s` (> 0), with the arm at
    /// rest at `q_rad`.
    pub fn new(counts_per_rev: u32, period_s: f64, q_rad: Vector2<f64>) -> Self {
        let step_rad = if counts_per_rev == 0 {
            0.0
        } else {
            std::f64::consts::TAU / f64::from(counts_per_rev)
        };
        let mut encoder = Self {
            step_rad,
            period_s,
            previous_q_rad: Vector2::zeros(),
        };
        encoder.prime(q_rad, Vector2::zeros());
        encoder
    }

    /// The angle resolution 2π / counts (0 when ideal).
    pub fn step_rad(&self) -> f64 {
        self.step_rad
    }

    /// `q_rad` on the count grid (unchanged when ideal).
    pub fn quantise(&self, q_rad: Vector2<f64>) -> Vector2<f64> {
        if self.step_rad == 0.0 {
            q_rad
        } else {
            q_rad.map(|q| (q / self.step_rad).round() * self.step_rad)
        }
    }

    /// Sets the history as if the arm had been moving at `qd_rad_s` for the last period, so the
    /// next [`Encoder::read`] after a jump of the state does not report a spurious velocity.
    pub fn prime(&mut self, q_rad: Vector2<f64>, qd_rad_s: Vector2<f64>) {
        self.previous_q_rad = self.quantise(q_rad - qd_rad_s * self.period_s);
    }

    /// Reads the encoders at the true state: (measured angle, measured velocity). Call once per
    /// tick: it moves the difference history on.
    pub fn read(
        &mut self,
        q_rad: Vector2<f64>,
        qd_rad_s: Vector2<f64>,
    ) -> (Vector2<f64>, Vector2<f64>) {
        if self.step_rad == 0.0 {
            return (q_rad, qd_rad_s);
        }
        let q_counts = self.quantise(q_rad);
        let qd = (q_counts - self.previous_q_rad) / self.period_s;
        self.previous_q_rad = q_counts;
        (q_counts, qd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD_S: f64 = 0.001;

    /// `value` is an integer multiple of `step` (to rounding of the product).
    fn on_grid(value: f64, step: f64) -> bool {
        let n = value / step;
        (n - n.round()).abs() < 1e-9
    }

    #[test]
    fn quantised_angles_lie_on_the_count_grid() {
        let mut enc = Encoder::new(4096, PERIOD_S, Vector2::new(-0.41, 1.714));
        let step = std::f64::consts::TAU / 4096.0;
        assert_eq!(enc.step_rad(), step);
        for k in 0..1000 {
            let t = f64::from(k) * PERIOD_S;
            let q = Vector2::new(-0.41 - 0.3 * t, 1.714 + 0.05 * (10.0 * t).sin());
            let (qm, qdm) = enc.read(q, Vector2::zeros());
            assert!(on_grid(qm.x, step) && on_grid(qm.y, step), "{qm}");
            // Nearest grid point: never more than half a count away.
            assert!((qm - q).amax() <= 0.5 * step + 1e-15);
            // Velocity is a whole number of counts per period.
            assert!(on_grid(qdm.x * PERIOD_S, step) && on_grid(qdm.y * PERIOD_S, step));
        }
    }

    #[test]
    fn velocity_is_the_backward_difference_of_quantised_angles() {
        let mut enc = Encoder::new(1000, PERIOD_S, Vector2::zeros());
        let step = std::f64::consts::TAU / 1000.0;
        let (q0, qd0) = enc.read(Vector2::zeros(), Vector2::zeros());
        assert_eq!((q0, qd0), (Vector2::zeros(), Vector2::zeros()));
        // 2.4 counts ahead rounds to 2; true velocity passed in is ignored.
        let (q1, qd1) = enc.read(
            Vector2::new(2.4 * step, -0.6 * step),
            Vector2::new(99.0, 99.0),
        );
        assert!((q1 - Vector2::new(2.0 * step, -step)).norm() < 1e-15);
        assert!((qd1 - Vector2::new(2.0 * step, -step) / PERIOD_S).norm() < 1e-9);
        // Within the same count: zero velocity, as a real drive reports at low speed.
        let (_, qd2) = enc.read(Vector2::new(2.2 * step, -1.4 * step), Vector2::zeros());
        assert_eq!(qd2, Vector2::zeros());
    }

    #[test]
    fn priming_reports_the_primed_velocity() {
        let mut enc = Encoder::new(100_000, PERIOD_S, Vector2::zeros());
        let qd = Vector2::new(1.0, -1.5);
        enc.prime(Vector2::new(0.3, 0.2), qd);
        let (_, qdm) = enc.read(Vector2::new(0.3, 0.2), qd);
        // Within one count per period of the truth (2π/1e5/1e-3 = 0.063 rad/s).
        assert!(
            (qdm - qd).amax() <= enc.step_rad() / PERIOD_S + 1e-9,
            "{qdm}"
        );
    }

    #[test]
    fn zero_counts_is_ideal() {
        let mut enc = Encoder::new(0, PERIOD_S, Vector2::new(0.1, 0.2));
        let q = Vector2::new(0.123456789, -1.987654321);
        let qd = Vector2::new(0.5, -0.25);
        assert_eq!(enc.read(q, qd), (q, qd));
        assert_eq!(enc.quantise(q), q);
    }
}
