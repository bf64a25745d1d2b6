//! The accumulators of the scored control periods: the controller's outcomes, the
//! quantizer's, the firings, the wheels' trend and the linear model's prediction error.

use crate::metrics::record::PeriodRecord;
use geokeep_controllers::controller::SolveStatus;
use geokeep_model::linear::StateVector;
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_quantizers::Quantized;
use nalgebra::Vector3;
use std::time::Duration;

/// The controller's outcomes, and the samples outside the windows, per scored period.
#[derive(Debug, Clone, Default)]
pub(crate) struct SolverTally {
    pub periods: u64,
    pub samples_outside_sk: u64,
    pub samples_outside_att: u64,
    pub solve_us: Vec<f64>,
    pub iterations: Vec<usize>,
    pub nodes: Vec<f64>,
    pub failures: u64,
    pub fallbacks: u64,
    pub inaccurate: u64,
    pub time_limit_hits: u64,
    pub numerical_failures: u64,
    /// Impulse of the controller's own schedules the rules did not deliver (N s).
    pub dropped: f64,
}

impl SolverTally {
    pub fn record(
        &mut self,
        status: SolveStatus,
        solve_time: Duration,
        iterations: usize,
        nodes: usize,
    ) {
        self.solve_us.push(solve_time.as_secs_f64() * 1e6);
        self.iterations.push(iterations);
        match status {
            SolveStatus::Optimal => {}
            SolveStatus::Inaccurate => self.inaccurate += 1,
            SolveStatus::Fallback => self.fallbacks += 1,
            SolveStatus::Infeasible => self.failures += 1,
            SolveStatus::TimeLimit => {
                self.failures += 1;
                self.time_limit_hits += 1;
            }
            SolveStatus::Failed => {
                self.failures += 1;
                self.numerical_failures += 1;
            }
        }
        self.nodes.push(nodes as f64);
    }
}

/// The quantizer's outcomes per scored period.
#[derive(Debug, Clone, Default)]
pub(crate) struct QuantizerTally {
    pub overflow: u64,
    pub clipped: u64,
    pub magnitude_limited: u64,
    pub below_min: u64,
    pub fallbacks: u64,
    pub time_us: Vec<f64>,
    /// Impulse of the quantizer's schedules the rules did not deliver (N s).
    pub dropped: f64,
}

impl QuantizerTally {
    pub fn record(&mut self, q: &Quantized) {
        let st = &q.stats;
        self.overflow += u64::from(st.overflowed);
        self.clipped += u64::from(st.magnitude_limited > 0);
        self.magnitude_limited += u64::from(st.magnitude_limited);
        self.below_min += u64::from(st.below_min_on_time);
        self.fallbacks += u64::from(st.fallback);
        self.time_us.push(st.solve_time.as_secs_f64() * 1e6);
    }
}

/// Δv, on-time and pulses per thruster, and the net Δv per Hill axis.
#[derive(Debug, Clone, Default)]
pub(crate) struct FiringTotals {
    pub dv_thruster: [f64; N_THRUSTERS],
    pub dv_hill: [f64; 3],
    pub on_time: [f64; N_THRUSTERS],
    pub pulses: [u64; N_THRUSTERS],
}

impl FiringTotals {
    pub fn record(&mut self, rec: &PeriodRecord, q: &Quantized) {
        for f in &q.schedule.firings {
            self.on_time[f.thruster] += f.t_off - f.t_on;
            self.pulses[f.thruster] += 1;
        }
        for i in 0..N_THRUSTERS {
            self.dv_thruster[i] += rec.dv_thruster_m_s[i];
        }
        for j in 0..3 {
            self.dv_hill[j] += rec.dv_hill_m_s[j];
        }
    }
}

/// ‖γ̇‖ at each scored period's start, for its trend, and the final wheel speed.
#[derive(Debug, Clone, Default)]
pub(crate) struct WheelTrend {
    pub hourly: Vec<(f64, f64)>,
    pub final_speed: f64,
}

impl WheelTrend {
    pub fn record(&mut self, rec: &PeriodRecord) {
        self.hourly
            .push((rec.t_s, Vector3::from(rec.wheel_rad_s).norm()));
    }
}

/// The one-step prediction error of the linear model: δr_h (m) and δθ (rad).
#[derive(Debug, Clone, Default)]
pub(crate) struct PredictionStats {
    pub n: u64,
    pub sumsq: [f64; 6],
    pub max: [f64; 6],
}

impl PredictionStats {
    pub fn record(&mut self, err: &StateVector) {
        self.n += 1;
        for j in 0..6 {
            // δr_h (m) is x[0..3], δθ (rad) is x[6..9].
            let v = if j < 3 { err[j] } else { err[j + 3] };
            self.sumsq[j] += v * v;
            self.max[j] = self.max[j].max(v.abs());
        }
    }
}
