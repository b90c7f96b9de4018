//! The vocabulary every core crate uses to reject a bad configuration value.
//!
//! Each core crate owns and validates its own section of the configuration; it reports a broken
//! rule as an [`InvalidKey`]: the key (relative to the crate's section, dotted) and the rule in
//! plain words. The loader in the `scara` package adds the section prefix and the file the key
//! came from, so a user reads e.g. `configs/fsmc.toml: controller.axis1.sliding.c_per_s: must be
//! positive (got -4)`.
//!
//! Must never depend on anything but `std` and `thiserror` (for the error's `Display`): every core
//! uses it, and cores stay free of I/O. `scripts/check-deps.sh` enforces it.

use std::fmt::Display;

/// A configuration value that breaks a rule.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{key}`: {rule}")]
pub struct InvalidKey {
    /// Dotted key path, relative to whoever reports it (`axis1.sliding.c_per_s`).
    pub key: String,
    /// The rule broken, in plain words, with the offending value (`must be positive (got -4)`).
    pub rule: String,
}

impl InvalidKey {
    /// A broken rule at `key`.
    pub fn new(key: impl Into<String>, rule: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            rule: rule.into(),
        }
    }

    /// The same error seen from one level up: `prefix.key`.
    #[must_use]
    pub fn within(mut self, prefix: &str) -> Self {
        if !prefix.is_empty() {
            self.key = if self.key.is_empty() {
                prefix.to_owned()
            } else {
                format!("{prefix}.{}", self.key)
            };
        }
        self
    }
}

/// Result of one validation rule.
pub type Rule = Result<(), InvalidKey>;

/// A number as a rule shows it: plainly in the everyday range, else in exponent form
/// (`1e300`, not three hundred zeros).
pub fn show(value: f64) -> String {
    let magnitude = value.abs();
    if magnitude == 0.0 || !value.is_finite() || (1e-4..1e9).contains(&magnitude) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// `value` must be a finite number.
pub fn finite(key: &str, value: f64) -> Rule {
    if value.is_finite() {
        Ok(())
    } else {
        Err(InvalidKey::new(
            key,
            format!("must be a finite number (got {})", show(value)),
        ))
    }
}

/// `value` must be finite and strictly positive.
pub fn positive(key: &str, value: f64) -> Rule {
    finite(key, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(InvalidKey::new(
            key,
            format!("must be positive (got {})", show(value)),
        ))
    }
}

/// `value` must be finite and not negative.
pub fn non_negative(key: &str, value: f64) -> Rule {
    finite(key, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(InvalidKey::new(
            key,
            format!("must not be negative (got {})", show(value)),
        ))
    }
}

/// `value` must lie in the closed interval `[lo, hi]`.
pub fn in_range(key: &str, value: f64, lo: f64, hi: f64) -> Rule {
    finite(key, value)?;
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(InvalidKey::new(
            key,
            format!(
                "must lie in [{}, {}] (got {})",
                show(lo),
                show(hi),
                show(value)
            ),
        ))
    }
}

/// `value` must be positive and at most `hi`: the interval `(0, hi]`.
pub fn positive_at_most(key: &str, value: f64, hi: f64) -> Rule {
    positive(key, value)?;
    if value <= hi {
        Ok(())
    } else {
        Err(InvalidKey::new(
            key,
            format!("must lie in (0, {}] (got {})", show(hi), show(value)),
        ))
    }
}

/// Every element of a per-axis array must lie in `[lo, hi]`; the key names the element.
pub fn each_in_range<const N: usize>(key: &str, values: &[f64; N], lo: f64, hi: f64) -> Rule {
    for (i, v) in values.iter().enumerate() {
        in_range(&format!("{key}[{i}]"), *v, lo, hi)?;
    }
    Ok(())
}

/// Every element of a per-axis array must lie in `(0, hi]`; the key names the element.
pub fn each_positive_at_most<const N: usize>(key: &str, values: &[f64; N], hi: f64) -> Rule {
    for (i, v) in values.iter().enumerate() {
        positive_at_most(&format!("{key}[{i}]"), *v, hi)?;
    }
    Ok(())
}

/// An integer count must lie in `[lo, hi]`.
pub fn count_in_range<T: PartialOrd + Display + Copy>(key: &str, value: T, lo: T, hi: T) -> Rule {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(InvalidKey::new(
            key,
            format!("must lie in [{lo}, {hi}] (got {value})"),
        ))
    }
}

/// Every element of a per-axis array must pass `rule`; the key names the element (`key[1]`).
pub fn each<const N: usize>(key: &str, values: &[f64; N], rule: fn(&str, f64) -> Rule) -> Rule {
    for (i, v) in values.iter().enumerate() {
        rule(&format!("{key}[{i}]"), *v)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_prefixes_the_key() {
        let e = InvalidKey::new("axis1.c_per_s", "must be positive (got -4)").within("controller");
        assert_eq!(e.key, "controller.axis1.c_per_s");
        assert_eq!(
            e.to_string(),
            "`controller.axis1.c_per_s`: must be positive (got -4)"
        );
    }

    #[test]
    fn rules_accept_and_reject() {
        assert!(positive("k", 1.0).is_ok());
        assert_eq!(positive("k", 0.0).unwrap_err().key, "k");
        assert!(positive("k", f64::NAN).is_err());
        assert!(non_negative("k", 0.0).is_ok());
        assert!(non_negative("k", -1e-9).is_err());
        assert!(in_range("k", 0.5, 0.0, 1.0).is_ok());
        assert!(in_range("k", 1.5, 0.0, 1.0).is_err());
        assert!(count_in_range("n", 3u32, 1, 10).is_ok());
        assert!(count_in_range("n", 0u32, 1, 10).is_err());
        let e = each("gain", &[1.0, -1.0], positive).unwrap_err();
        assert_eq!(e.key, "gain[1]");
        assert!(positive_at_most("k", 1.0, 1.0).is_ok());
        assert_eq!(
            positive_at_most("k", -1.0, 1.0).unwrap_err().rule,
            "must be positive (got -1)"
        );
        let e = positive_at_most("k", 1e300, 100.0).unwrap_err();
        assert_eq!(e.rule, "must lie in (0, 100] (got 1e300)");
        assert_eq!(
            each_in_range("q", &[0.0, 3.0], 0.0, 2.0).unwrap_err().key,
            "q[1]"
        );
        assert_eq!(
            each_positive_at_most("m", &[0.0, 1.0], 2.0)
                .unwrap_err()
                .key,
            "m[0]"
        );
    }

    #[test]
    fn values_are_shown_compactly() {
        assert_eq!(show(0.5), "0.5");
        assert_eq!(show(-4.0), "-4");
        assert_eq!(show(1e300), "1e300");
        assert_eq!(show(-2.5e-9), "-2.5e-9");
        assert_eq!(show(f64::NAN), "NaN");
    }
}
