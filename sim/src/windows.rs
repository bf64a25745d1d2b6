//! The station-keeping and pointing windows (paper §III-D) the metrics judge the truth against
//! (`[windows]`), also the controllers' state bounds.

use geokeep_model::error::{require_positive, ConfigError, Validate};
use serde::{Deserialize, Serialize};

/// The station-keeping and pointing windows (paper §III-D), used by the controllers' state
/// bounds and by the metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindowConfig {
    /// Half-width of the longitude window λ1 (deg).
    pub longitude_deg: f64,
    /// Half-width of the latitude window λ2 (deg).
    pub latitude_deg: f64,
    /// Half-width of the attitude-error window about p1, p2, p3 (deg).
    pub attitude_deg: [f64; 3],
}

impl Default for WindowConfig {
    fn default() -> Self {
        Self {
            longitude_deg: 0.01,
            latitude_deg: 0.01,
            attitude_deg: [0.02; 3],
        }
    }
}

impl Validate for WindowConfig {
    /// Checks every field.
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        require_positive(&format!("{prefix}.longitude_deg"), self.longitude_deg)?;
        require_positive(&format!("{prefix}.latitude_deg"), self.latitude_deg)?;
        for (i, a) in self.attitude_deg.iter().enumerate() {
            require_positive(&format!("{prefix}.attitude_deg[{i}]"), *a)?;
        }
        for (name, v) in [
            ("longitude_deg", self.longitude_deg),
            ("latitude_deg", self.latitude_deg),
        ] {
            if v >= 10.0 {
                return Err(ConfigError::invalid(
                    format!("{prefix}.{name}"),
                    v,
                    "must be < 10°",
                ));
            }
        }
        Ok(())
    }
}
