//! The cases of a comparison (`reproduce`'s and a report's): a run directory each, and what
//! the paper says of it.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `value / reference`, or `None` when either is not a finite number or the reference is 0.
pub fn ratio(value: f64, reference: f64) -> Option<f64> {
    (value.is_finite() && reference.is_finite() && reference != 0.0).then(|| value / reference)
}

/// One case of a report: a run directory and what the paper says of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportCase {
    /// Name of the case, e.g. `"continuous"`; its run directory is `<report dir>/<name>/`
    /// unless `path` says otherwise.
    pub name: String,
    /// One line for the tables, e.g. `"QP MPC, ideal throttle"`.
    pub description: String,
    /// The paper's figure this case is compared with, if any.
    pub paper: Option<PaperFigure>,
    /// `Some(reason)` when the run did not finish: the case is listed, not read or plotted.
    pub failed: Option<String>,
    /// The run directory relative to the report directory, when it is not `name`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
}

impl ReportCase {
    /// The run directory of the case inside the report directory `dir`.
    pub fn run_dir(&self, dir: &Path) -> PathBuf {
        match &self.path {
            Some(p) => dir.join(p),
            None => dir.join(&self.name),
        }
    }
}

/// A figure the paper reports, and how close geokeep must come to it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperFigure {
    /// What the figure is, e.g. `"annual Δv"` or `"out-of-plane Δv"`.
    pub label: String,
    /// Which geokeep number it is compared with.
    pub metric: PaperMetric,
    /// The paper's value (m/s per year), e.g. 84.3.
    pub value_m_s_per_year: f64,
    /// Relative half-width of the acceptance band, e.g. `Some(0.20)` for "within ±20 %".
    pub band_fraction: Option<f64>,
}

impl PaperFigure {
    /// Whether `value_m_s_per_year` lies within the band around the paper's value
    /// (`|value / paper − 1| ≤ band`); `None` without a band or when either value is not a
    /// finite number or the paper's value is zero.
    pub fn within_band(&self, value_m_s_per_year: f64) -> Option<bool> {
        let band = self.band_fraction?;
        let ratio = ratio(value_m_s_per_year, self.value_m_s_per_year)?;
        Some((ratio - 1.0).abs() <= band)
    }
}

/// The geokeep number a [`PaperFigure`] is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PaperMetric {
    /// Total Δv of all thrusters per Julian year over the scored window
    /// (`delta_v_m_s.total_per_year`).
    TotalDeltaV,
    /// Net cross-track (out-of-plane) Δv, `delta_v_m_s.hill_net[2]`, scaled to a Julian year
    /// by the scored days.
    OutOfPlaneDeltaV,
}

impl PaperMetric {
    /// A short description for the tables.
    pub fn description(self) -> &'static str {
        match self {
            PaperMetric::TotalDeltaV => "total Δv per year",
            PaperMetric::OutOfPlaneDeltaV => "out-of-plane Δv per year",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_metric_names_are_kebab_case() {
        let json = serde_json::to_string(&PaperMetric::OutOfPlaneDeltaV).unwrap();
        assert_eq!(json, "\"out-of-plane-delta-v\"");
        let m: PaperMetric = serde_json::from_str("\"total-delta-v\"").unwrap();
        assert_eq!(m, PaperMetric::TotalDeltaV);
    }

    #[test]
    fn band_is_relative_to_the_paper_value() {
        let f = PaperFigure {
            label: "annual Δv".into(),
            metric: PaperMetric::TotalDeltaV,
            value_m_s_per_year: 100.0,
            band_fraction: Some(0.2),
        };
        assert_eq!(f.within_band(119.0), Some(true));
        assert_eq!(f.within_band(81.0), Some(true));
        assert_eq!(f.within_band(121.0), Some(false));
        assert_eq!(f.within_band(f64::NAN), None);
    }
}
