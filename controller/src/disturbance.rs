//! ψf, the switching term of Eq. 4 that compensates the disturbance F of Eq. 1.

/// `ψf = −sgn(s) (M1 + M2 |e|)`, with `sgn(0) = 0` (Eq. 4).
///
/// The term opposes `s`. The paper prints the opposite sign in Eq. 4, but its own existence
/// condition (Eq. 7: `ψf < F/k` when `s > 0`) and the derivation of Eq. 5 need this one: with the
/// printed sign `s ṡ` grows and the state leaves the line.
pub fn psi_f_v(s: f64, e_rad: f64, m1_v: f64, m2_v_per_rad: f64) -> f64 {
    let magnitude = m1_v + m2_v_per_rad * e_rad.abs();
    if s > 0.0 {
        -magnitude
    } else if s < 0.0 {
        magnitude
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn psi_f_opposes_s() {
        assert_eq!(psi_f_v(0.3, -0.01, 0.08, 5.0), -(0.08 + 0.05));
        assert_eq!(psi_f_v(-0.3, 0.01, 0.08, 5.0), 0.08 + 0.05);
        for s in [-1.0, -1e-9, 1e-9, 1.0] {
            assert!(s * psi_f_v(s, 0.02, 0.08, 5.0) < 0.0, "s = {s}");
        }
        assert_eq!(psi_f_v(0.0, 0.01, 0.08, 5.0), 0.0);
    }
}
