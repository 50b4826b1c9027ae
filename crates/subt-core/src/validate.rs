//! Validation helpers for settings: the error that names a key, and range checks.
//!
//! A leaf module: every component's settings use it, and it uses none of them
//! ([`crate::config`] only aggregates the sections).

/// A bad setting: names the key (dotted path) and says why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A value that parsed but is out of its allowed range.
    #[error("bad value for `{field}`: {reason}")]
    BadFieldValue {
        /// Dotted path of the key, e.g. `ocp.horizon`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The TOML text did not parse (syntax, wrong type or unknown key); the message names it.
    #[error("config parse error: {0}")]
    Parse(String),
}

impl ConfigError {
    /// Shorthand for [`ConfigError::BadFieldValue`].
    pub fn bad(field: &str, reason: impl Into<String>) -> Self {
        ConfigError::BadFieldValue {
            field: field.to_string(),
            reason: reason.into(),
        }
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn check_positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::bad(
            field,
            format!("must be finite and > 0, got {value}"),
        ))
    }
}

/// Checks that `value` is finite and >= 0.
pub fn check_non_negative(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::bad(
            field,
            format!("must be finite and >= 0, got {value}"),
        ))
    }
}

/// Checks `lower <= upper`, both finite.
pub fn check_bounds(field_lo: &str, lo: f64, field_hi: &str, hi: f64) -> Result<(), ConfigError> {
    if !lo.is_finite() {
        return Err(ConfigError::bad(field_lo, format!("must be finite, got {lo}")));
    }
    if !hi.is_finite() {
        return Err(ConfigError::bad(field_hi, format!("must be finite, got {hi}")));
    }
    if hi < lo {
        return Err(ConfigError::bad(
            field_hi,
            format!("upper bound {hi} is below the lower bound `{field_lo}` = {lo}"),
        ));
    }
    Ok(())
}

/// Checks that `value` is finite.
pub fn check_finite(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::bad(field, format!("must be finite, got {value}")))
    }
}

/// Checks `0 <= value <= 1` (a probability or a fraction).
pub fn check_probability(field: &str, value: f64) -> Result<(), ConfigError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::bad(field, format!("must be in [0, 1], got {value}")))
    }
}
