//! The `[ground]` table (docs/ground.md): who plans, how often the ground uploads, how long
//! a plan lasts, which contacts fail, and the tracking and orbit determination behind it.

use geokeep_estimators::od::{OdKind, TrackingConfig};
use geokeep_model::constants::DAY_S;
use geokeep_model::error::{require_finite, require_positive, ConfigError};
use serde::{Deserialize, Serialize};

/// Who plans the thrusters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Planning {
    /// The satellite replans every control period from its own estimate (the paper).
    #[default]
    Onboard,
    /// The ground determines the orbit from ranging, plans over `plan_days` and uploads a
    /// firing table at each contact; the satellite executes it open loop.
    Ground,
}

/// The `[ground]` table. Without it, or with `planning = "onboard"`, the loop is the on-board
/// one and nothing here is read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroundConfig {
    /// `"onboard"` or `"ground"`.
    pub planning: Planning,
    /// Hours between two contacts (uploads).
    pub upload_period_h: f64,
    /// Hour of the first contact.
    pub first_upload_h: f64,
    /// Days each uploaded plan covers; at least the upload period, so that the satellite
    /// survives one failed contact on the previous plan.
    pub plan_days: f64,
    /// 0-based indices of the contacts that fail: the satellite flies on with the last plan it
    /// received, and past its end with the thrusters off.
    pub missed_uploads: Vec<usize>,
    /// The orbit determination (`"batch"`).
    pub od: OdKind,
    /// The stations, their measurements and the arc.
    pub tracking: TrackingConfig,
}

impl Default for GroundConfig {
    fn default() -> Self {
        Self {
            planning: Planning::Onboard,
            upload_period_h: 168.0,
            first_upload_h: 0.0,
            plan_days: 14.0,
            missed_uploads: Vec::new(),
            od: OdKind::default(),
            tracking: TrackingConfig::default(),
        }
    }
}

impl GroundConfig {
    /// Whether the ground plans.
    pub fn is_ground(&self) -> bool {
        self.planning == Planning::Ground
    }

    /// Checks every field for a loop of control period `dt_s` at the station longitude
    /// `station_longitude_deg` (the stations must see it). With `planning = "onboard"` only
    /// the table's own numbers are checked, not the stations.
    pub fn validate(
        &self,
        prefix: &str,
        dt_s: f64,
        station_longitude_deg: f64,
    ) -> Result<(), ConfigError> {
        let field = |name: &str| format!("{prefix}.{name}");
        require_positive(&field("upload_period_h"), self.upload_period_h)?;
        require_finite(&field("first_upload_h"), &[self.first_upload_h])?;
        if self.first_upload_h < 0.0 {
            return Err(ConfigError::invalid(
                field("first_upload_h"),
                self.first_upload_h,
                "must not be negative",
            ));
        }
        require_positive(&field("plan_days"), self.plan_days)?;
        let whole = |hours: f64| {
            let n = hours * 3600.0 / dt_s;
            (n - n.round()).abs() < 1e-9
        };
        for (name, hours) in [
            ("upload_period_h", self.upload_period_h),
            ("first_upload_h", self.first_upload_h),
            ("plan_days", self.plan_days * 24.0),
        ] {
            if !whole(hours) {
                return Err(ConfigError::invalid(
                    field(name),
                    if name == "plan_days" {
                        self.plan_days
                    } else {
                        hours
                    },
                    format!("must be a whole number of control periods ({} s)", dt_s),
                ));
            }
        }
        if self.plan_days * DAY_S < self.upload_period_h * 3600.0 - 1e-6 {
            return Err(ConfigError::invalid(
                field("plan_days"),
                self.plan_days,
                format!(
                    "must be at least the upload period ({} h = {} days), so that a plan lasts \
                     until the next contact",
                    self.upload_period_h,
                    self.upload_period_h / 24.0
                ),
            ));
        }
        if self.is_ground() {
            self.tracking
                .validate(&field("tracking"), station_longitude_deg)?;
        }
        Ok(())
    }

    /// The control periods from one contact to the next.
    pub fn upload_periods(&self, dt_s: f64) -> usize {
        (self.upload_period_h * 3600.0 / dt_s).round() as usize
    }

    /// The control period of the first contact.
    pub fn first_period(&self, dt_s: f64) -> usize {
        (self.first_upload_h * 3600.0 / dt_s).round() as usize
    }

    /// The control periods a plan covers.
    pub fn plan_periods(&self, dt_s: f64) -> usize {
        (self.plan_days * DAY_S / dt_s).round() as usize
    }

    /// Whether contact `index` (0-based) fails.
    pub fn is_missed(&self, index: usize) -> bool {
        self.missed_uploads.contains(&index)
    }
}
