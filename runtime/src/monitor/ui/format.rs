//! Numbers as the monitor's screen writes them: a few significant digits, the unit left to the
//! caller; durations in µs, ms or s.

/// `v` with `digits` significant digits: plain notation from 1e-3 to 1e5, scientific beyond; `–`
/// for a value that is not finite.
pub(super) fn sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return "–".to_owned();
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let digits = digits.max(1);
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{:.*e}", digits - 1, v);
    }
    let magnitude = a.log10().floor() as i64;
    let decimals = (digits as i64 - 1 - magnitude).max(0) as usize;
    format!("{v:.decimals$}")
}

/// `v` with up to three significant digits and no trailing zeros: `1`, `0.006`, `0.00606`, `5`.
pub(super) fn short(v: f64) -> String {
    let s = sig(v, 3);
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

/// A duration given in µs: `37.0 µs`, `2.29 ms`, `1.50 s`.
pub(super) fn duration_us(us: f64) -> String {
    if !us.is_finite() {
        "–".to_owned()
    } else if us < 1e3 {
        format!("{us:.1} µs")
    } else if us < 1e6 {
        format!("{:.2} ms", us / 1e3)
    } else {
        format!("{:.2} s", us / 1e6)
    }
}

/// A share in [0, 1] as a percentage: one decimal below 10 %, none above.
pub(super) fn percent(share: f64) -> String {
    let p = share * 100.0;
    if !p.is_finite() {
        "–".to_owned()
    } else if p < 10.0 {
        format!("{p:.1} %")
    } else {
        format!("{p:.0} %")
    }
}

/// A heartbeat age given in ms: `12 ms`, `3.2 s`; `–` when there is none.
pub(super) fn age_ms(ms: f64) -> String {
    if !ms.is_finite() || ms < 0.0 {
        "–".to_owned()
    } else if ms < 1e3 {
        format!("{ms:.0} ms")
    } else {
        format!("{:.1} s", ms / 1e3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_across_magnitudes() {
        assert_eq!(sig(0.018_61, 3), "0.0186");
        assert_eq!(sig(24.73, 3), "24.7");
        assert_eq!(sig(-1.373, 3), "-1.37");
        assert_eq!(sig(122.6, 3), "123");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(sig(7.9e-4, 3), "7.90e-4");
        assert_eq!(sig(f64::NAN, 3), "–");
        assert_eq!(short(1.0), "1");
        assert_eq!(short(0.006), "0.006");
        assert_eq!(short(0.00606), "0.00606");
        assert_eq!(short(120.0), "120");
        assert_eq!(duration_us(37.0), "37.0 µs");
        assert_eq!(duration_us(2290.0), "2.29 ms");
        assert_eq!(percent(0.963), "96 %");
        assert_eq!(percent(0.04), "4.0 %");
        assert_eq!(age_ms(12.4), "12 ms");
        assert_eq!(age_ms(3200.0), "3.2 s");
    }
}
