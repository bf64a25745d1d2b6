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

/// A configuration type with one `validate` step that names the field and the bad value.
pub trait Validate {
    /// Checks every field; `prefix` is the dotted TOML path of the value (`"controller"`).
    fn validate(&self, prefix: &str) -> Result<(), ConfigError>;
}

/// A value that passed its [`Validate::validate`], in the spirit of linfa's `ParamGuard`: the
/// only ways to make one are [`Checked::new`] and [`Checked::new_ref`], so a constructor that
/// takes a `Checked` parameter never validates again, and cannot be handed an unchecked value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Checked<T>(T);

impl<T: Validate> Checked<T> {
    /// Validates `value` (its fields named under `prefix`).
    pub fn new(value: T, prefix: &str) -> Result<Self, ConfigError> {
        value.validate(prefix)?;
        Ok(Self(value))
    }
}

impl<'a, T: Validate> Checked<&'a T> {
    /// Validates a borrowed value.
    pub fn new_ref(value: &'a T, prefix: &str) -> Result<Self, ConfigError> {
        value.validate(prefix)?;
        Ok(Self(value))
    }
}

impl<T> Checked<T> {
    /// A borrowed view of the checked value.
    pub fn as_ref(&self) -> Checked<&T> {
        Checked(&self.0)
    }

    /// The value, unchecked from now on.
    pub fn into_inner(self) -> T {
        self.0
    }
}

impl<'a, T> Checked<&'a T> {
    /// A checked part of a checked value: validating a value validates its parts, so a field
    /// of a checked configuration is checked too. `part` must return a part of its argument
    /// (for example `|c| &c.weights`).
    pub fn map<U>(self, part: impl FnOnce(&'a T) -> &'a U) -> Checked<&'a U> {
        Checked(part(self.0))
    }

    /// An owned copy of the checked value.
    pub fn cloned(self) -> Checked<T>
    where
        T: Clone,
    {
        Checked(self.0.clone())
    }
}

impl<T> std::ops::Deref for Checked<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

/// A file or directory that could not be read or written: the one I/O error of every geokeep
/// reader and writer, naming the path.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", .path.display())]
pub struct FileError {
    /// The file or directory.
    pub path: std::path::PathBuf,
    /// The cause.
    #[source]
    pub source: std::io::Error,
}

impl FileError {
    /// The error of `source` on `path`.
    pub fn new(path: impl Into<std::path::PathBuf>, source: std::io::Error) -> Self {
        Self {
            path: path.into(),
            source,
        }
    }
}
