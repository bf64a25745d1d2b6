//! Navigation in the loop (docs/navigation.md): the measurements of the truth, the attitude
//! filter the inner loop runs on, and the estimator between them and the controller.
//!
//! Within a control period `[t, t + Δt]` the truth is integrated in segments that end at every
//! event: each step of the estimator (`h = Δt`, or the fix interval when fixes come faster),
//! each attitude sample. At an attitude sample the attitude filter takes the star tracker and
//! the gyro and hands the inner loop its new knowledge; at the end of a step the estimator
//! predicts over it with the commanded firings and the forecast forcing, then takes the fix
//! when one is due. At the start of the next period the estimator hands the controller its
//! estimate, with the attitude filter's knowledge of the attitude.
//!
//! With `navigation.estimator = "perfect"` none of this runs ([`Navigation::new`] gives
//! `None`) and the simulator is exactly as without navigation.

use crate::setup::LoopSetup;
use crate::uncertainty::sensor_streams;
use geokeep_estimators::attitude::{AttitudeFilter, AttitudeSensors};
use geokeep_estimators::nees::{interval_of, nees};
use geokeep_estimators::process::ProcessNoise;
use geokeep_estimators::{BuildContext, Estimate, Estimator, EstimatorError, FixOutcome, Onboard};
use geokeep_model::constants::{geo_radius, AU, J2, MU_EARTH, MU_MOON, MU_SUN, R_EARTH};
use geokeep_model::linear::{idx, InputVector, LinearModel, StateVector};
use geokeep_model::rng::SplitMix64;
use geokeep_model::truth::{AttitudeKnowledge, Firing, TruthModel, TruthState};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The Moon's mean distance (m), for the size of its tidal gradient.
const MOON_DISTANCE_M: f64 = 3.844e8;

/// Longest sub-step over which the estimator averages the commanded input (s).
const MAX_SUBSTEP_S: f64 = 60.0;

/// One control period as [`Navigation::propagate`] flies it.
#[derive(Debug, Clone, Copy)]
pub struct PeriodFlight<'a> {
    /// The truth integrated.
    pub plant: &'a TruthModel,
    /// The truth as the estimator knows it (its linear model's).
    pub truth: &'a TruthModel,
    /// Start of the period (s).
    pub t: f64,
    /// Its length (s).
    pub dt: f64,
    /// The forecast forcing of the whole period.
    pub forcing: &'a StateVector,
    /// The firings the truth is integrated with.
    pub delivered: &'a [Firing],
    /// The firings the inner loop's feed-forward and the estimator know.
    pub commanded: &'a [Firing],
}

/// The navigation of one run.
pub struct Navigation {
    estimator: Box<dyn Estimator>,
    /// The linear model over one estimator step.
    step: Arc<LinearModel>,
    substeps: usize,
    steps_per_period: usize,
    steps_per_fix: usize,
    /// Steps taken since t = 0.
    steps_done: usize,
    sensors: Option<AttitudeSensors>,
    attitude: Option<AttitudeFilter>,
    knowledge: AttitudeKnowledge,
    /// The truth's attitude at the last attitude sample, and its time.
    q_prev: [f64; 4],
    t_prev_sample: f64,
    fix_rng: SplitMix64,
    attitude_rng: SplitMix64,
    position_sigma: [f64; 3],
    bias: [f64; 3],
    star_tracker_sigma: [f64; 3],
    counter: NavigationCounter,
}

/// The figures of a run's navigation (`summary.json`'s `navigation`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NavigationSummary {
    /// The estimator (`navigation.estimator`).
    pub estimator: String,
    /// RMS of the estimate's position error on the truth per Hill axis (radial, along-track,
    /// cross-track; m), at the control steps of the scored span.
    pub position_error_rms_m: [f64; 3],
    /// Largest |position error| per Hill axis (m).
    pub position_error_max_m: [f64; 3],
    /// RMS of the estimate's attitude error per body axis (deg).
    pub attitude_error_rms_deg: [f64; 3],
    /// Mean NEES of the orbit block (δr_h, δṙ_h; 6 degrees of freedom) over the scored control
    /// steps; `null` for an estimator without an orbit covariance.
    pub nees_mean: Option<f64>,
    /// Its 95 % χ² interval for a consistent filter, with the series' effective number of
    /// independent samples (`null` with `nees_mean`).
    pub nees_interval: Option<[f64; 2]>,
    /// Position fixes rejected by the outlier gate (the whole run).
    pub outliers_rejected: u64,
    /// Position fixes taken (the whole run).
    pub fixes: u64,
}

impl NavigationSummary {
    /// The summary of a run with exact knowledge (`perfect`).
    pub fn perfect() -> Self {
        Self {
            estimator: "perfect".into(),
            position_error_rms_m: [0.0; 3],
            position_error_max_m: [0.0; 3],
            attitude_error_rms_deg: [0.0; 3],
            nees_mean: None,
            nees_interval: None,
            outliers_rejected: 0,
            fixes: 0,
        }
    }
}

/// One control step's estimation error and standard deviation (the time series' columns).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct EstimateRecord {
    /// Estimate minus truth of δr_h (m).
    pub position_error_m: [f64; 3],
    /// Estimate minus truth of δθ (deg).
    pub attitude_error_deg: [f64; 3],
    /// The estimate's standard deviation of δr_h (m; 0 without a covariance).
    pub position_sigma_m: [f64; 3],
    /// The estimate's standard deviation of δθ (deg).
    pub attitude_sigma_deg: [f64; 3],
}

/// Accumulates the summary over the scored control steps.
#[derive(Debug, Clone, Default)]
struct NavigationCounter {
    n: usize,
    pos_sumsq: [f64; 3],
    pos_max: [f64; 3],
    att_sumsq: [f64; 3],
    nees: Vec<f64>,
    outliers: u64,
    fixes: u64,
}

impl Navigation {
    /// The navigation of `setup.navigation` on the loop's control model (`None` for
    /// `perfect`).
    pub fn new(setup: &LoopSetup) -> Result<Option<Self>, EstimatorError> {
        let nav = setup.navigation.as_ref();
        if !nav.is_on() {
            return Ok(None);
        }
        let linear = &setup.linear;
        let dt = linear.dt;
        let (fixes_per_period, periods_per_fix) = nav
            .fix_cadence("navigation", dt)
            .map_err(|e| build_error(e.to_string()))?;
        let steps_per_period = fixes_per_period;
        let h = dt / steps_per_period as f64;
        let step = if steps_per_period == 1 {
            Arc::clone(linear)
        } else {
            Arc::new(
                LinearModel::new(&setup.truth, h)
                    .map_err(|e| build_error(e.to_string()))?
                    .with_torque_forecast(linear.torque_forecast),
            )
        };
        let substeps = (h / MAX_SUBSTEP_S).ceil().max(1.0) as usize;
        let ctx = BuildContext {
            step: &step,
            substeps,
            steps_per_period,
            steps_per_fix: periods_per_fix,
            nav,
            process: process_noise(setup),
        };
        let estimator = geokeep_estimators::build(&ctx)?;
        let (fix_rng, attitude_rng) = sensor_streams(setup.uncertainty.seed);
        let sensors = AttitudeSensors {
            star_tracker_sigma_rad: nav.attitude_sigma_deg.map(f64::to_radians),
            period_s: nav.attitude_period_s,
            gyro_arw_rad_per_sqrt_s: nav.gyro_noise_deg_per_sqrt_h.to_radians() / 60.0,
            gyro_bias_sigma_rad_per_s: nav.gyro_bias_sigma_deg_per_h.to_radians() / 3600.0,
        };
        Ok(Some(Self {
            estimator,
            step,
            substeps,
            steps_per_period,
            steps_per_fix: periods_per_fix,
            steps_done: 0,
            sensors: nav.filters_attitude().then_some(sensors),
            attitude: None,
            knowledge: AttitudeKnowledge::default(),
            q_prev: [0.0, 0.0, 0.0, 1.0],
            t_prev_sample: 0.0,
            fix_rng,
            attitude_rng,
            position_sigma: nav.position_sigma_m,
            bias: nav.bias_m,
            star_tracker_sigma: nav.attitude_sigma_deg.map(f64::to_radians),
            counter: NavigationCounter::default(),
        }))
    }

    /// The estimator's steady-state standard deviation of δr_h at control steps (m), for the
    /// MPC's tightened bounds.
    pub fn steady_position_sigma(&self) -> Option<[f64; 3]> {
        let p = self.estimator.steady_covariance()?;
        Some(std::array::from_fn(|j| {
            p[(idx::DR + j, idx::DR + j)].max(0.0).sqrt()
        }))
    }

    /// Starts at t = 0 from the truth state `x` (its linear state `x_lin`): the estimator's
    /// initial state, the attitude filter's first sample and the first fix.
    pub fn begin(&mut self, x: &TruthState, x_lin: &StateVector) {
        self.estimator.init(x_lin);
        self.q_prev = x.q();
        self.t_prev_sample = 0.0;
        if let Some(sensors) = &self.sensors {
            let filter = AttitudeFilter::new(sensors, &self.q_prev, &mut self.attitude_rng);
            self.knowledge = filter.knowledge();
            self.attitude = Some(filter);
        }
        self.take_fix(x_lin);
    }

    /// What the controller plans from at a control step: the estimate, and its error on the
    /// truth's linear state `x_lin` (recorded in the summary when `scored`).
    pub fn control_step(
        &mut self,
        x_lin: &StateVector,
        scored: bool,
    ) -> (Estimate, EstimateRecord) {
        let mut onboard_x = *x_lin;
        for j in 0..3 {
            onboard_x[idx::DTHETA + j] += self.knowledge.angle_error[j];
            onboard_x[idx::DOMEGA + j] += self.knowledge.rate_error[j];
        }
        let (attitude_covariance, rate_covariance) = match &self.attitude {
            Some(f) => (f.attitude_covariance(), f.rate_covariance()),
            None => (Matrix3::zeros(), Matrix3::zeros()),
        };
        let star_tracker = Vector3::from_fn(|j, _| {
            x_lin[idx::DTHETA + j] + self.star_tracker_sigma[j] * self.attitude_rng.normal()
        });
        let onboard = Onboard {
            x: onboard_x,
            attitude_covariance,
            rate_covariance,
            star_tracker,
        };
        let est = self.estimator.control_step(&onboard, x_lin);
        let e = est.x - x_lin;
        let sigma = |i: usize| {
            est.covariance
                .as_ref()
                .map_or(0.0, |p| p[(i, i)].max(0.0).sqrt())
        };
        let record = EstimateRecord {
            position_error_m: std::array::from_fn(|j| e[idx::DR + j]),
            attitude_error_deg: std::array::from_fn(|j| e[idx::DTHETA + j].to_degrees()),
            position_sigma_m: std::array::from_fn(|j| sigma(idx::DR + j)),
            attitude_sigma_deg: std::array::from_fn(|j| sigma(idx::DTHETA + j).to_degrees()),
        };
        if scored {
            let c = &mut self.counter;
            c.n += 1;
            for j in 0..3 {
                let (pe, ae) = (e[idx::DR + j], e[idx::DTHETA + j]);
                c.pos_sumsq[j] += pe * pe;
                c.pos_max[j] = c.pos_max[j].max(pe.abs());
                c.att_sumsq[j] += ae * ae;
            }
            if let Some(v) = est.covariance.as_ref().and_then(|p| nees(&est.x, x_lin, p)) {
                c.nees.push(v);
            }
        }
        (est, record)
    }

    /// Integrates the truth `x` over the period `[t, t + dt]` with the `delivered` firings
    /// (the inner loop's feed-forward knowing the `commanded` ones), stopping at every
    /// navigation event: the attitude filter's samples, the estimator's steps and the fixes.
    /// `forcing` is the forecast forcing of the whole period (the step's when the estimator
    /// steps once a period).
    pub fn propagate(
        &mut self,
        period: &PeriodFlight<'_>,
        x: &mut TruthState,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        let PeriodFlight {
            plant,
            truth,
            t,
            dt,
            forcing,
            delivered,
            commanded,
        } = *period;
        let n = self.steps_per_period;
        let h = dt / n as f64;
        // The steps' ends (the last one exactly t + dt), then the attitude samples that do not
        // fall on one (within a nanosecond): (time, whether a step ends there).
        let mut events: Vec<(f64, bool)> = (1..=n)
            .map(|j| (if j == n { t + dt } else { t + j as f64 * h }, true))
            .collect();
        let sample_period = self
            .attitude
            .as_ref()
            .and(self.sensors.as_ref())
            .map(|s| s.period_s);
        if let Some(period) = sample_period {
            let mut k = (t / period + 1e-9).floor() + 1.0;
            while k * period <= t + dt + 1e-9 {
                let ts = k * period;
                if events.iter().all(|e| (e.0 - ts).abs() >= 1e-9) {
                    events.push((ts, false));
                }
                k += 1.0;
            }
            events.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let mut a = t;
        for (e, step_end) in events {
            plant.propagate_with_knowledge(
                x,
                (a, e),
                delivered,
                commanded,
                &self.knowledge,
                &mut *observe,
            );
            a = e;
            // Every step's end is on the sampling grid when the sample period divides the
            // step; either way an event is a sample when the grid says so.
            let on_grid =
                sample_period.is_some_and(|p| ((e / p) - (e / p).round()).abs() * p < 1e-9);
            if on_grid {
                if let Some(filter) = &mut self.attitude {
                    let q = x.q();
                    self.knowledge = filter.sample(
                        &self.q_prev,
                        &q,
                        e - self.t_prev_sample,
                        &mut self.attitude_rng,
                    );
                    self.q_prev = q;
                    self.t_prev_sample = e;
                }
            }
            if step_end {
                let t0 = e - h;
                let step_forcing = if n == 1 {
                    *forcing
                } else {
                    self.step.forcing(truth, t0)
                };
                let inputs = substep_inputs(commanded, t0, h, self.substeps);
                self.estimator.predict(&step_forcing, &inputs);
                self.steps_done += 1;
                if self.steps_done % self.steps_per_fix == 0 {
                    let x_lin = self.step.linear_state(truth, e, x);
                    self.take_fix(&x_lin);
                }
            }
        }
    }

    /// A fix of the truth's δr_h (from its linear state `x_lin`) with the bias and the noise.
    fn take_fix(&mut self, x_lin: &StateVector) {
        let y = Vector3::from_fn(|j, _| {
            x_lin[idx::DR + j] + self.bias[j] + self.position_sigma[j] * self.fix_rng.normal()
        });
        self.counter.fixes += 1;
        if let FixOutcome::Rejected(_) = self.estimator.fix(&y) {
            self.counter.outliers += 1;
        }
    }

    /// Hands the estimator a fix `y` (δr_h measured, m) as if it came from the sensor, and
    /// counts it (for tests of the outlier gate).
    pub fn inject_fix(&mut self, y: &Vector3<f64>) -> FixOutcome {
        self.counter.fixes += 1;
        let outcome = self.estimator.fix(y);
        if let FixOutcome::Rejected(_) = outcome {
            self.counter.outliers += 1;
        }
        outcome
    }

    /// The run's navigation figures.
    pub fn summary(&self) -> NavigationSummary {
        let c = &self.counter;
        let n = c.n.max(1) as f64;
        let nees_mean =
            (!c.nees.is_empty()).then(|| c.nees.iter().sum::<f64>() / c.nees.len() as f64);
        NavigationSummary {
            estimator: self.estimator.name().into(),
            position_error_rms_m: c.pos_sumsq.map(|s| (s / n).sqrt()),
            position_error_max_m: c.pos_max,
            attitude_error_rms_deg: c.att_sumsq.map(|s| (s / n).sqrt().to_degrees()),
            nees_mean,
            nees_interval: nees_mean
                .map(|_| interval_of(&c.nees, geokeep_estimators::nees::NEES_DIM)),
            outliers_rejected: c.outliers,
            fixes: c.fixes,
        }
    }
}

/// The mean commanded input over each of `m` equal sub-steps of `[t0, t0 + h]`:
/// `u_i = [sin γ f, cos γ f]` of each firing (eq. 8) times its overlap with the sub-step over
/// the sub-step's length.
pub fn substep_inputs(firings: &[Firing], t0: f64, h: f64, m: usize) -> Vec<InputVector> {
    let delta = h / m as f64;
    let mut u = vec![InputVector::zeros(); m];
    for f in firings {
        let (a, b) = (f.t_on.max(t0), f.t_off.min(t0 + h));
        if b <= a {
            continue;
        }
        let (s, c) = f.gamma.sin_cos();
        let first = (((a - t0) / delta).floor() as usize).min(m - 1);
        let last = ((((b - t0) / delta).ceil() as usize).max(1) - 1).min(m - 1);
        for (j, uj) in u.iter_mut().enumerate().take(last + 1).skip(first) {
            let (sa, sb) = (t0 + j as f64 * delta, t0 + (j + 1) as f64 * delta);
            let overlap = b.min(sb) - a.max(sa);
            if overlap > 0.0 {
                let w = f.thrust * overlap / delta;
                uj[2 * f.thruster] += s * w;
                uj[2 * f.thruster + 1] += c * w;
            }
        }
    }
    u
}

/// The process noise the filter is told, from `[uncertainty]`'s thruster and SRP budget and
/// the station box ([`geokeep_estimators::process`]).
pub fn process_noise(setup: &LoopSetup) -> ProcessNoise {
    let (u, linear) = (&setup.uncertainty, &setup.linear);
    let rad = f64::to_radians;
    let r = geo_radius();
    let n = linear.n;
    let srp =
        u.srp_coefficient_sigma * setup.truth.perturbations.srp.force_at_1au / setup.truth.mass;
    // The RMS offset within the box (uniform over ± the half-widths), and there: the central
    // field's second-order term, and the perturbations' gradients the forecast (evaluated on
    // the nominal orbit) leaves out, each at its largest eigenvalue: J2's 6 J2 μ R²/r⁵ (for
    // |∇a| of the zonal term at the equator), and the Moon's and the Sun's tides 2 μ/d³.
    let along = r * setup.windows.longitude_deg.to_radians().tan();
    let cross = r * setup.windows.latitude_deg.to_radians().tan();
    let dr = ((along * along + cross * cross) / 3.0).sqrt();
    let nonlinear = 3.0 * n * n * dr * dr / r;
    let p = &setup.truth.perturbations.config;
    let mut gradient = 0.0;
    if p.j2 {
        gradient += 6.0 * J2 * MU_EARTH * R_EARTH * R_EARTH / r.powi(5);
    }
    if p.moon {
        gradient += 2.0 * MU_MOON / MOON_DISTANCE_M.powi(3);
    }
    if p.sun {
        gradient += 2.0 * MU_SUN / AU.powi(3);
    }
    ProcessNoise {
        thrust_bias_sigma: u.thrust_bias_sigma,
        thrust_angle_bias_sigma_rad: rad(u.gimbal_bias_sigma_deg)
            .hypot(rad(u.misalignment_sigma_deg)),
        thrust_noise_sigma: u.thrust_noise_sigma,
        thrust_angle_noise_sigma_rad: rad(u.gimbal_noise_sigma_deg),
        out_of_plane_sigma_rad: rad(u.misalignment_sigma_deg),
        accel_sigma_m_s2: srp.hypot(gradient * dr),
        linearisation_sigma_m_s2: nonlinear,
        correlation_time_s: 1.0 / n,
        accel_psd_m2_s3: [0.0; 3],
    }
}

fn build_error(why: String) -> EstimatorError {
    EstimatorError::Build {
        estimator: "navigation",
        why,
    }
}
