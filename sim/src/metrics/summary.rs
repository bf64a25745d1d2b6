//! The serialisable form of a run's scored metrics (`summary.json`'s `metrics`).

use geokeep_model::spacecraft::N_THRUSTERS;
use serde::{Deserialize, Serialize};

/// Δv figures (m/s) over the scored window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeltaV {
    /// Σ over thrusters of ∫ f/m dt.
    pub total: f64,
    /// Per thruster.
    pub per_thruster: [f64; N_THRUSTERS],
    /// ∫ |f_net,h,j| / m dt per Hill axis (radial, along-track, cross-track), the net thrust
    /// resolved at the nominal attitude.
    pub hill_net: [f64; 3],
    /// `total` scaled to one Julian year.
    pub total_per_year: f64,
}

/// Station-keeping figures over the scored window, on the truth at every integration step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StationKeeping {
    /// max |latitude| (deg).
    pub max_abs_lat_deg: f64,
    /// max |station-relative longitude| (deg).
    pub max_abs_lon_deg: f64,
    /// RMS latitude (deg).
    pub rms_lat_deg: f64,
    /// RMS longitude (deg).
    pub rms_lon_deg: f64,
    /// Fraction of time with latitude or longitude outside its window.
    pub time_outside_fraction: f64,
    /// Fraction of control samples (period starts) outside the window: what a discrete-time
    /// controller, whose bounds hold at the samples, sees.
    pub samples_outside_fraction: f64,
}

/// Attitude figures over the scored window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attitude {
    /// max |δθ_i| (deg), with the peak between integration steps recovered from the
    /// parabola through the three samples around each local maximum.
    pub max_abs_err_deg: [f64; 3],
    /// RMS δθ_i (deg).
    pub rms_err_deg: [f64; 3],
    /// Fraction of time with any axis outside its window.
    pub time_outside_fraction: f64,
    /// Fraction of control samples with any axis outside its window.
    pub samples_outside_fraction: f64,
}

/// Wheel figures over the scored window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Wheels {
    /// max over axes and time of |γ̇_i| (rad/s).
    pub max_abs_speed_rad_s: f64,
    /// max over axes of |γ̇_i| at the end (rad/s).
    pub final_abs_speed_rad_s: f64,
    /// Least-squares slope of ‖γ̇‖ (rad/s per day); ≈ 0 when momentum is managed.
    pub trend_rad_s_per_day: f64,
}

/// Firing counts over the scored window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Firings {
    /// On-intervals per thruster.
    pub pulses_per_thruster: [u64; N_THRUSTERS],
    /// Total on-time per thruster (s).
    pub on_time_s_per_thruster: [f64; N_THRUSTERS],
}

/// Controller statistics over the scored window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solver {
    /// Steps.
    pub solves: u64,
    /// Median wall time per step (µs).
    pub median_solve_us: f64,
    /// 99th percentile (µs).
    pub p99_solve_us: f64,
    /// Maximum (µs).
    pub max_solve_us: f64,
    /// Median iterations.
    pub median_iterations: f64,
    /// Infeasible, time-limited or failed steps.
    pub failures: u64,
    /// Steps that fell back to the previous plan.
    pub fallbacks: u64,
    /// Steps solved to reduced accuracy.
    pub inaccurate: u64,
    /// Steps that ended on the solver's time limit (counted in `failures` too).
    pub time_limit_hits: u64,
    /// Steps whose solver failed numerically (or whose back-end reported an error) with no
    /// plan to fall back on, so that the command was zero input (counted in `failures` too).
    pub numerical_failures: u64,
    /// Median branch-and-bound nodes per step (0 for controllers without branching).
    pub nodes_median: f64,
    /// 99th percentile of the nodes per step.
    pub nodes_p99: f64,
    /// Impulse of the controller's own firing schedules that the operating rules did not
    /// deliver (outages, forbidden shadow; N s; [`crate::operations`]).
    pub dropped_impulse_n_s: f64,
}

/// Quantizer statistics over the scored window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuantizerSummary {
    /// Periods.
    pub periods: u64,
    /// Periods whose on-times overflowed and were scaled or clipped.
    pub overflowed_periods: u64,
    /// Periods in which at least one thruster command was limited to f_max.
    pub clipped_periods: u64,
    /// Thruster commands limited to f_max.
    pub magnitude_limited: u64,
    /// On-times dropped or rounded for the minimum on-time.
    pub below_min_on_time: u64,
    /// Optimising quantizer fallbacks.
    pub fallbacks: u64,
    /// Median time per period (µs).
    pub median_time_us: f64,
    /// Impulse of the quantizer's schedules that the operating rules did not deliver
    /// (outages, forbidden shadow; N s; [`crate::operations`]).
    pub dropped_impulse_n_s: f64,
}

/// One-step prediction error of the linear model over the scored periods (measured minus
/// predicted at the end of each period, with the commanded u): model mismatch plus, for the
/// on-off quantizers, quantization error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictionError {
    /// RMS of the δr_h error (m).
    pub rms_dr_h_m: [f64; 3],
    /// Max |δr_h error| (m).
    pub max_dr_h_m: [f64; 3],
    /// RMS of the δθ error (deg).
    pub rms_att_deg: [f64; 3],
    /// Max |δθ error| (deg).
    pub max_att_deg: [f64; 3],
}

/// All scored metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsSummary {
    /// Δv.
    pub delta_v_m_s: DeltaV,
    /// Station keeping.
    pub station_keeping: StationKeeping,
    /// Attitude.
    pub attitude: Attitude,
    /// Wheels.
    pub wheels: Wheels,
    /// Firings.
    pub firings: Firings,
    /// Controller.
    pub solver: Solver,
    /// Quantizer statistics (`quantizer` itself is the quantizer's name in the summary).
    pub quantizer_stats: QuantizerSummary,
    /// Linear-model prediction error.
    pub prediction_error: PredictionError,
}
