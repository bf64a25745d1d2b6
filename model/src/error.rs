//! Configuration errors shared by every crate: each names the field and the bad value.

use thiserror::Error;

/// A rejected configuration value. `field` is the dotted TOML path (`spacecraft.mass_kg`).
#[derive(Debug, Clone, Error, PartialEq)]
pub enum ConfigError {
    /// NaN or ±inf where a finite number is required.
    #[error("{field} = {value}: must be a finite number")]
    NonFinite { field: String, value: String },
    /// A value outside its allowed range.
    #[error("{field} = {value}: {reason}")]
    Invalid {
        field: String,
        value: String,
        reason: String,
    },
}

impl ConfigError {
    /// Shorthand for [`ConfigError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn require_positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if !value.is_finite() {
        return Err(ConfigError::NonFinite {
            field: field.into(),
            value: value.to_string(),
        });
    }
    if value <= 0.0 {
        return Err(ConfigError::invalid(field, value, "must be > 0"));
    }
    Ok(())
}

/// Checks that `value` is finite and non-negative.
pub fn require_non_negative(field: &str, value: f64) -> Result<(), ConfigError> {
    if !value.is_finite() {
        return Err(ConfigError::NonFinite {
            field: field.into(),
            value: value.to_string(),
        });
    }
    if value < 0.0 {
        return Err(ConfigError::invalid(field, value, "must be ≥ 0"));
    }
    Ok(())
}

/// Checks that every element is finite.
pub fn require_finite(field: &str, values: &[f64]) -> Result<(), ConfigError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            let f = if values.len() == 1 {
                field.to_string()
            } else {
                format!("{field}[{i}]")
            };
            return Err(ConfigError::NonFinite {
                field: f,
                value: v.to_string(),
            });
        }
    }
    Ok(())
}
