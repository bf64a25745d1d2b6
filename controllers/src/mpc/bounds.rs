//! The soft state bounds of eq. 10: the station and attitude windows as half-widths in SI.

use geokeep_model::linear::idx;

/// Half-widths of the soft state bounds (SI): `|δr_{h,2}| ≤ along_track_m`,
/// `|δr_{h,3}| ≤ cross_track_m`, `|δθ_i| ≤ attitude_rad[i]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateBounds {
    /// `r̄ tan λ1` (m).
    pub along_track_m: f64,
    /// `r̄ tan λ2` (m).
    pub cross_track_m: f64,
    /// Attitude half-widths (rad).
    pub attitude_rad: [f64; 3],
}

impl StateBounds {
    /// From the longitude/latitude windows λ1, λ2 and the attitude windows (deg).
    pub fn from_windows(r_bar: f64, lon_deg: f64, lat_deg: f64, attitude_deg: [f64; 3]) -> Self {
        Self {
            along_track_m: r_bar * lon_deg.to_radians().tan(),
            cross_track_m: r_bar * lat_deg.to_radians().tan(),
            attitude_rad: attitude_deg.map(f64::to_radians),
        }
    }

    /// The paper's windows: ±0.01° latitude/longitude, ±0.02° attitude.
    pub fn paper(r_bar: f64) -> Self {
        Self::from_windows(r_bar, 0.01, 0.01, [0.02; 3])
    }

    /// The five half-widths in the order of [`Self::outputs`] before filtering.
    fn half_widths(&self) -> [f64; NY] {
        [
            self.along_track_m,
            self.cross_track_m,
            self.attitude_rad[0],
            self.attitude_rad[1],
            self.attitude_rad[2],
        ]
    }

    /// Checks that every half-width is positive (+∞ allowed: the output is then unbounded
    /// and left out of the QP); the error names `windows[i]` and the value.
    pub(crate) fn validate(&self) -> Result<(), geokeep_model::error::ConfigError> {
        for (i, w) in self.half_widths().iter().enumerate() {
            if w.is_nan() || *w <= 0.0 {
                return Err(geokeep_model::error::ConfigError::invalid(
                    format!("windows[{i}]"),
                    w,
                    "must be > 0 (or +inf for no bound)",
                ));
            }
        }
        Ok(())
    }

    /// `(state index, half-width)` of the bounded outputs: of the five, those with a finite
    /// half-width (an infinite one leaves its output, its slack and its rows out of the QP).
    pub(crate) fn outputs(&self) -> Vec<(usize, f64)> {
        [
            idx::DR + 1,
            idx::DR + 2,
            idx::DTHETA,
            idx::DTHETA + 1,
            idx::DTHETA + 2,
        ]
        .into_iter()
        .zip(self.half_widths())
        .filter(|(_, w)| w.is_finite())
        .collect()
    }
}

/// Number of bounded outputs per step with every window finite (the paper's).
pub(crate) const NY: usize = 5;
