//! Plain statistics over a window of samples, shared by the tracking and chattering metrics.
//!
//! Empty inputs give 0 (a sum over nothing), so a metric over an empty window reads as "nothing
//! happened" and never panics; NaN in the input propagates to the result.

/// Root mean square, √(Σ x² / n), in the unit of `x`. 0 for an empty `x`.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Largest |x|, in the unit of `x`. 0 for an empty `x`; NaN if any sample is NaN.
pub fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |m, v| {
        let a = v.abs();
        if a > m || a.is_nan() { a } else { m }
    })
}

/// Arithmetic mean; `None` for an empty `x`.
pub fn mean(x: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (sum, n) = x
        .into_iter()
        .fold((0.0_f64, 0_usize), |(sum, n), v| (sum + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_of_known_vectors() {
        assert_eq!(rms(&[3.0, -4.0]), (12.5_f64).sqrt());
        assert_eq!(rms(&[2.0; 7]), 2.0);
        assert_eq!(rms(&[-2.0, 2.0, -2.0]), 2.0);
        // 1, 2, 3, 4: Σx² = 30, /4 = 7.5
        assert_eq!(rms(&[1.0, 2.0, 3.0, 4.0]), 7.5_f64.sqrt());
        assert_eq!(rms(&[]), 0.0);
        assert!(rms(&[1.0, f64::NAN]).is_nan());
    }

    #[test]
    fn max_abs_of_known_vectors() {
        assert_eq!(max_abs(&[0.5, -3.0, 2.0]), 3.0);
        assert_eq!(max_abs(&[0.5, 3.0, -2.0]), 3.0);
        assert_eq!(max_abs(&[-0.0]), 0.0);
        assert_eq!(max_abs(&[]), 0.0);
        assert!(max_abs(&[1.0, f64::NAN, 5.0]).is_nan());
        assert!(max_abs(&[f64::NAN, 1.0]).is_nan());
    }

    #[test]
    fn mean_of_known_vectors() {
        assert_eq!(mean([1.0, 2.0, 6.0]), Some(3.0));
        assert_eq!(mean(std::iter::empty()), None);
    }
}
