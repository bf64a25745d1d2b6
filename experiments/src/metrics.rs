//! Metrics of a closed-loop run (docs/architecture.md §8), measured on the truth at every
//! integration step of the scored window, and the per-period record behind the hourly time series.

use crate::scenario::Scenario;
use geokeep_controllers::controller::{Command, SolveStatus};
use geokeep_model::linear::StateVector;
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use geokeep_model::truth::{NominalOrbit, TruthState};
use geokeep_quantizers::Quantized;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// One control period: the state at its start, the command and what the quantizer made of it.
#[derive(Debug, Clone, Serialize)]
pub struct PeriodRecord {
    /// Start of the period (s).
    pub t_s: f64,
    /// Latitude (deg) at the start.
    pub lat_deg: f64,
    /// Station-relative longitude (deg) at the start.
    pub lon_deg: f64,
    /// Position error in the nominal Hill frame (m).
    pub dr_h_m: [f64; 3],
    /// Attitude error about p1, p2, p3 (deg).
    pub att_err_deg: [f64; 3],
    /// Wheel speeds (rad/s).
    pub wheel_rad_s: [f64; 3],
    /// Commanded u (N).
    pub u: [f64; 8],
    /// Commanded magnitude per thruster ‖u_i‖ (N).
    pub thrust_cmd_n: [f64; N_THRUSTERS],
    /// Commanded gimbal angle per thruster (deg); the nominal angle when idle (below 0.1 % of
    /// f_max).
    pub gamma_cmd_deg: [f64; N_THRUSTERS],
    /// On-time per thruster in the period (s).
    pub on_time_s: [f64; N_THRUSTERS],
    /// Δv delivered since the start of the run, at the start of the period (m/s).
    pub dv_cum_m_s: f64,
    /// Controller status.
    pub status: SolveStatus,
    /// Extremes over every integration step of the period (its start included).
    pub envelope: PeriodEnvelope,
    /// Δv delivered by each thruster in the period (m/s).
    pub dv_thruster_m_s: [f64; N_THRUSTERS],
    /// ∫ |f_net,h_j| / m dt over the period per Hill axis (m/s), the net thrust resolved at
    /// the nominal attitude ([`delta_v_split`]).
    pub dv_hill_m_s: [f64; 3],
    /// The controller's estimate at the start: its error on the truth and its σ (zero with
    /// exact knowledge).
    pub estimate: crate::navigation::EstimateRecord,
}

/// The minimum and maximum over every integration step of one control period of the
/// quantities judged against a window (deg): what a figure must draw so that an excursion
/// between control samples is not hidden.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PeriodEnvelope {
    /// `[min, max]` of the latitude.
    pub lat_deg: [f64; 2],
    /// `[min, max]` of the station-relative longitude.
    pub lon_deg: [f64; 2],
    /// `[min, max]` of the attitude error about p1, p2, p3.
    pub att_err_deg: [[f64; 2]; 3],
}

impl PeriodEnvelope {
    /// The envelope of a single sample.
    pub fn at(lat_deg: f64, lon_deg: f64, att_err_deg: [f64; 3]) -> Self {
        Self {
            lat_deg: [lat_deg; 2],
            lon_deg: [lon_deg; 2],
            att_err_deg: att_err_deg.map(|a| [a; 2]),
        }
    }

    /// Widens the envelope to include a sample.
    #[inline]
    fn include(&mut self, lat_deg: f64, lon_deg: f64, att_err_deg: [f64; 3]) {
        let widen = |e: &mut [f64; 2], v: f64| {
            e[0] = e[0].min(v);
            e[1] = e[1].max(v);
        };
        widen(&mut self.lat_deg, lat_deg);
        widen(&mut self.lon_deg, lon_deg);
        for (e, v) in self.att_err_deg.iter_mut().zip(att_err_deg) {
            widen(e, v);
        }
    }
}

impl PeriodRecord {
    /// Builds the record of the period starting at `t` in truth state `x`.
    pub fn new(
        sc: &Scenario,
        t: f64,
        x: &TruthState,
        x_lin: &StateVector,
        cmd: &Command,
        q: &Quantized,
    ) -> Self {
        let o = sc.truth.observables(t, x);
        let w = x.wheels();
        let mut thrust = [0.0; N_THRUSTERS];
        let mut gamma = [0.0; N_THRUSTERS];
        for i in 0..N_THRUSTERS {
            let (m, g) = geokeep_quantizers::magnitude_and_angle(&cmd.u, i);
            thrust[i] = m;
            // Below 0.1 % of f_max the angle of u_i is round-off, not a command.
            gamma[i] = if m > 1e-3 * sc.config.spacecraft.f_max_n {
                g.to_degrees()
            } else {
                sc.truth.geometry.gamma_nominal[i].to_degrees()
            };
        }
        let (dv_thruster, dv_hill) =
            delta_v_split(&q.schedule.firings, &sc.truth.geometry, sc.truth.mass);
        let att_err_deg = [
            o.att_err.x.to_degrees(),
            o.att_err.y.to_degrees(),
            o.att_err.z.to_degrees(),
        ];
        Self {
            t_s: t,
            lat_deg: o.lat.to_degrees(),
            lon_deg: o.lon.to_degrees(),
            dr_h_m: [x_lin[0], x_lin[1], x_lin[2]],
            att_err_deg,
            wheel_rad_s: [w.x, w.y, w.z],
            u: cmd.u.as_slice().try_into().expect("8 inputs"),
            thrust_cmd_n: thrust,
            gamma_cmd_deg: gamma,
            on_time_s: q.schedule.on_time(),
            dv_cum_m_s: 0.0,
            status: cmd.status,
            envelope: PeriodEnvelope::at(o.lat.to_degrees(), o.lon.to_degrees(), att_err_deg),
            dv_thruster_m_s: dv_thruster,
            dv_hill_m_s: dv_hill,
            estimate: Default::default(),
        }
    }
}

/// Scored metrics (see [`crate::run::Summary`] for their serialised form).
#[derive(Debug, Clone)]
pub struct Metrics {
    t_score: f64,
    t_end: f64,
    lon_w: f64,
    lat_w: f64,
    att_w: [f64; 3],
    nominal: NominalOrbit,
    last_t: f64,
    scored_time: f64,
    max_lat: f64,
    max_lon: f64,
    sumsq_lat: f64,
    sumsq_lon: f64,
    outside_sk: f64,
    max_att: [f64; 3],
    /// The last two (t, δθ_i) samples per axis, for the peak between steps.
    att_hist: [[(f64, f64); 2]; 3],
    sumsq_att: [f64; 3],
    outside_att: f64,
    max_wheel: f64,
    final_wheel: f64,
    wheel_hourly: Vec<(f64, f64)>,
    dv_thruster: [f64; N_THRUSTERS],
    dv_hill: [f64; 3],
    on_time: [f64; N_THRUSTERS],
    pulses: [u64; N_THRUSTERS],
    solve_us: Vec<f64>,
    iterations: Vec<usize>,
    failures: u64,
    fallbacks: u64,
    inaccurate: u64,
    q_overflow: u64,
    q_magnitude_limited: u64,
    q_below_min: u64,
    q_fallbacks: u64,
    q_time_us: Vec<f64>,
    periods: u64,
    samples_outside_sk: u64,
    samples_outside_att: u64,
    pred_n: u64,
    pred_sumsq: [f64; 6],
    pred_max: [f64; 6],
    q_clipped: u64,
    time_limit_hits: u64,
    numerical_failures: u64,
    nodes: Vec<f64>,
    dropped_by_controller: f64,
    dropped_by_quantizer: f64,
    /// Extremes of the current period (all periods, scored or not).
    envelope: PeriodEnvelope,
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let i = ((p / 100.0) * (v.len() - 1) as f64).round() as usize;
    v[i.min(v.len() - 1)]
}

impl Metrics {
    /// Metrics scored over `[t_score, t_end]`.
    pub fn new(sc: &Scenario, t_score: f64, t_end: f64) -> Self {
        let w = &sc.config.windows;
        Self {
            t_score,
            t_end,
            lon_w: w.longitude_deg.to_radians(),
            lat_w: w.latitude_deg.to_radians(),
            att_w: w.attitude_deg.map(f64::to_radians),
            nominal: sc.truth.nominal.clone(),
            last_t: 0.0,
            scored_time: 0.0,
            max_lat: 0.0,
            max_lon: 0.0,
            sumsq_lat: 0.0,
            sumsq_lon: 0.0,
            outside_sk: 0.0,
            max_att: [0.0; 3],
            att_hist: [[(f64::NAN, 0.0); 2]; 3],
            sumsq_att: [0.0; 3],
            outside_att: 0.0,
            max_wheel: 0.0,
            final_wheel: 0.0,
            wheel_hourly: Vec::new(),
            dv_thruster: [0.0; N_THRUSTERS],
            dv_hill: [0.0; 3],
            on_time: [0.0; N_THRUSTERS],
            pulses: [0; N_THRUSTERS],
            solve_us: Vec::new(),
            iterations: Vec::new(),
            failures: 0,
            fallbacks: 0,
            inaccurate: 0,
            q_overflow: 0,
            q_magnitude_limited: 0,
            q_below_min: 0,
            q_fallbacks: 0,
            q_time_us: Vec::new(),
            periods: 0,
            samples_outside_sk: 0,
            samples_outside_att: 0,
            pred_n: 0,
            pred_sumsq: [0.0; 6],
            pred_max: [0.0; 6],
            q_clipped: 0,
            time_limit_hits: 0,
            numerical_failures: 0,
            nodes: Vec::new(),
            dropped_by_controller: 0.0,
            dropped_by_quantizer: 0.0,
            envelope: PeriodEnvelope::at(0.0, 0.0, [0.0; 3]),
        }
    }

    /// Starts the envelope of a new control period with its first sample.
    pub fn begin_period(&mut self, start: PeriodEnvelope) {
        self.envelope = start;
    }

    /// The extremes over every integration step since [`Metrics::begin_period`].
    pub fn period_envelope(&self) -> PeriodEnvelope {
        self.envelope
    }

    /// Called after every integration step with the truth at time `t`. Each step's state is
    /// weighted by the step length for the RMS and time-outside figures.
    #[inline]
    pub fn observe_step(&mut self, t: f64, x: &TruthState) {
        let h = t - self.last_t;
        self.last_t = t;
        if h <= 0.0 {
            return;
        }
        use geokeep_model::rotation::{asin_small, atan2_small, small_angles_321};
        // With the Earth of date, position and attitude relative to E(t): latitude over the
        // true equator of date, longitude in the true-of-date Earth-fixed frame.
        let of_date = self.nominal.of_date_at(t);
        let r = match &of_date {
            None => x.r(),
            Some(e) => e * x.r(),
        };
        let rn = r.norm();
        let lat = asin_small(r.z / rn);
        let (s, c) = self.nominal.angle(t).sin_cos();
        // Longitude relative to the station: the angle of r from the nominal direction.
        let lon = atan2_small(c * r.y - s * r.x, c * r.x + s * r.y);
        // C_dg = C3(θ + π) (E), from the same sine and cosine.
        let c_gd = nalgebra::Matrix3::new(-c, s, 0.0, -s, -c, 0.0, 0.0, 0.0, 1.0);
        let att = match &of_date {
            None => small_angles_321(&(x.c_pg() * c_gd)),
            Some(e) => small_angles_321(&(x.c_pg() * e.tr_mul(&c_gd))),
        };
        let deg = 1.0_f64.to_degrees();
        self.envelope.include(
            lat * deg,
            lon * deg,
            [att[0] * deg, att[1] * deg, att[2] * deg],
        );
        if t <= self.t_score {
            return;
        }
        self.scored_time += h;
        self.max_lat = self.max_lat.max(lat.abs());
        self.max_lon = self.max_lon.max(lon.abs());
        self.sumsq_lat += h * lat * lat;
        self.sumsq_lon += h * lon * lon;
        if lat.abs() > self.lat_w || lon.abs() > self.lon_w {
            self.outside_sk += h;
        }
        let mut out = false;
        for i in 0..3 {
            let a = att[i].abs();
            let [p0, p1] = self.att_hist[i];
            if let Some(peak) = vertex_peak(p0, p1, (t, att[i])) {
                self.max_att[i] = self.max_att[i].max(peak);
            }
            self.att_hist[i] = [p1, (t, att[i])];
            self.max_att[i] = self.max_att[i].max(a);
            self.sumsq_att[i] += h * att[i] * att[i];
            out |= a > self.att_w[i];
        }
        if out {
            self.outside_att += h;
        }
        self.max_wheel = self.max_wheel.max(x.wheels().amax());
    }

    /// Called once per scored period with the controller's and quantizer's outcome.
    pub fn record_period(
        &mut self,
        rec: &PeriodRecord,
        status: SolveStatus,
        solve_time: Duration,
        iterations: usize,
        nodes: usize,
        q: &Quantized,
    ) {
        self.periods += 1;
        if rec.lat_deg.abs() > self.lat_w.to_degrees()
            || rec.lon_deg.abs() > self.lon_w.to_degrees()
        {
            self.samples_outside_sk += 1;
        }
        if (0..3).any(|i| rec.att_err_deg[i].abs() > self.att_w[i].to_degrees()) {
            self.samples_outside_att += 1;
        }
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
        let st = &q.stats;
        self.q_overflow += u64::from(st.overflowed);
        self.q_clipped += u64::from(st.magnitude_limited > 0);
        self.q_magnitude_limited += u64::from(st.magnitude_limited);
        self.q_below_min += u64::from(st.below_min_on_time);
        self.q_fallbacks += u64::from(st.fallback);
        self.q_time_us.push(st.solve_time.as_secs_f64() * 1e6);
        self.wheel_hourly
            .push((rec.t_s, Vector3::from(rec.wheel_rad_s).norm()));
        self.accumulate_firings(rec, q);
    }

    /// Δv, on-time and pulses per thruster, and the net Δv per Hill axis, of a period.
    fn accumulate_firings(&mut self, rec: &PeriodRecord, q: &Quantized) {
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

    /// Records the impulse the operating rules did not deliver in a scored period (N s), of
    /// a schedule the controller planned itself or of the quantizer's.
    pub fn record_dropped(&mut self, impulse_n_s: f64, planned_by_controller: bool) {
        if planned_by_controller {
            self.dropped_by_controller += impulse_n_s;
        } else {
            self.dropped_by_quantizer += impulse_n_s;
        }
    }

    /// Records the one-step prediction error of the linear model over a scored period: the
    /// measured linear state at the end of the period minus `A x + B u + forcing` from its
    /// start, with u the controller's command (so quantization error is included).
    pub fn record_prediction(&mut self, err: &StateVector) {
        self.pred_n += 1;
        for j in 0..6 {
            // δr_h (m) is x[0..3], δθ (rad) is x[6..9].
            let v = if j < 3 { err[j] } else { err[j + 3] };
            self.pred_sumsq[j] += v * v;
            self.pred_max[j] = self.pred_max[j].max(v.abs());
        }
    }

    /// Closes the run with the final state.
    pub fn finish(&mut self, x: &TruthState, t_end: f64) {
        self.final_wheel = x.wheels().amax();
        self.t_end = t_end;
    }

    /// The serialisable summary.
    pub fn summary(&self) -> MetricsSummary {
        let rms = |s: f64| (s / self.scored_time.max(1e-9)).sqrt().to_degrees();
        let years = (self.t_end - self.t_score) / geokeep_model::constants::JULIAN_YEAR_S;
        let per_year = |v: f64| if years > 0.0 { v / years } else { 0.0 };
        let mut solve = self.solve_us.clone();
        let mut qt = self.q_time_us.clone();
        let mut it: Vec<f64> = self.iterations.iter().map(|&i| i as f64).collect();
        let mut nodes = self.nodes.clone();
        let total: f64 = self.dv_thruster.iter().sum();
        MetricsSummary {
            delta_v_m_s: DeltaV {
                total,
                per_thruster: self.dv_thruster,
                hill_net: self.dv_hill,
                total_per_year: per_year(total),
            },
            station_keeping: StationKeeping {
                max_abs_lat_deg: self.max_lat.to_degrees(),
                max_abs_lon_deg: self.max_lon.to_degrees(),
                rms_lat_deg: rms(self.sumsq_lat),
                rms_lon_deg: rms(self.sumsq_lon),
                time_outside_fraction: self.outside_sk / self.scored_time.max(1e-9),
                samples_outside_fraction: self.samples_outside_sk as f64
                    / self.periods.max(1) as f64,
            },
            attitude: Attitude {
                max_abs_err_deg: self.max_att.map(f64::to_degrees),
                rms_err_deg: self.sumsq_att.map(rms),
                time_outside_fraction: self.outside_att / self.scored_time.max(1e-9),
                samples_outside_fraction: self.samples_outside_att as f64
                    / self.periods.max(1) as f64,
            },
            wheels: Wheels {
                max_abs_speed_rad_s: self.max_wheel,
                final_abs_speed_rad_s: self.final_wheel,
                trend_rad_s_per_day: trend_per_day(&self.wheel_hourly),
            },
            firings: Firings {
                pulses_per_thruster: self.pulses,
                on_time_s_per_thruster: self.on_time,
            },
            solver: Solver {
                solves: self.solve_us.len() as u64,
                median_solve_us: percentile(&mut solve, 50.0),
                p99_solve_us: percentile(&mut solve, 99.0),
                max_solve_us: solve.last().copied().unwrap_or(0.0),
                median_iterations: percentile(&mut it, 50.0),
                failures: self.failures,
                fallbacks: self.fallbacks,
                inaccurate: self.inaccurate,
                time_limit_hits: self.time_limit_hits,
                numerical_failures: self.numerical_failures,
                nodes_median: percentile(&mut nodes, 50.0),
                nodes_p99: percentile(&mut nodes, 99.0),
                dropped_impulse_n_s: self.dropped_by_controller,
            },
            quantizer_stats: QuantizerSummary {
                periods: self.periods,
                overflowed_periods: self.q_overflow,
                clipped_periods: self.q_clipped,
                magnitude_limited: self.q_magnitude_limited,
                below_min_on_time: self.q_below_min,
                fallbacks: self.q_fallbacks,
                median_time_us: percentile(&mut qt, 50.0),
                dropped_impulse_n_s: self.dropped_by_quantizer,
            },
            prediction_error: {
                let n = self.pred_n.max(1) as f64;
                let rms = |j: usize| (self.pred_sumsq[j] / n).sqrt();
                PredictionError {
                    rms_dr_h_m: [rms(0), rms(1), rms(2)],
                    max_dr_h_m: [self.pred_max[0], self.pred_max[1], self.pred_max[2]],
                    rms_att_deg: [rms(3), rms(4), rms(5)].map(f64::to_degrees),
                    max_att_deg: [self.pred_max[3], self.pred_max[4], self.pred_max[5]]
                        .map(f64::to_degrees),
                }
            },
        }
    }
}

/// Δv of one period's firings: per thruster `Σ f (t_off − t_on) / m`, and per Hill axis
/// `∫ |f_net,h_j| / m dt` with the net force of the thrusters on at each instant resolved at
/// the nominal attitude (m/s).
pub fn delta_v_split(
    firings: &[geokeep_model::truth::Firing],
    geometry: &Geometry,
    mass: f64,
) -> ([f64; N_THRUSTERS], [f64; 3]) {
    let mut thruster = [0.0; N_THRUSTERS];
    let mut hill = [0.0; 3];
    for f in firings {
        thruster[f.thruster] += f.thrust * (f.t_off - f.t_on) / mass;
    }
    // Net force per constant segment, resolved in the Hill frame at the nominal attitude.
    let mut breaks: Vec<f64> = firings.iter().flat_map(|f| [f.t_on, f.t_off]).collect();
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let c_hd = NominalOrbit::c_dh().transpose();
    for w in breaks.windows(2) {
        let mid = 0.5 * (w[0] + w[1]);
        let mut force = Vector3::zeros();
        for f in firings.iter().filter(|f| f.t_on <= mid && mid < f.t_off) {
            force += geometry.force(f.thruster, f.thrust, f.gamma);
        }
        let fh = c_hd * force;
        for j in 0..3 {
            hill[j] += fh[j].abs() * (w[1] - w[0]) / mass;
        }
    }
    (thruster, hill)
}

/// The peak of |v| between samples, when the middle of three consecutive samples `(t, v)` of
/// one sign is a local maximum of |v|: the vertex of the parabola through them, if it lies
/// within their span. A pulse transient of the attitude (PWM) peaks between the integration
/// steps; the vertex recovers that peak to O(h³) where the samples alone are O(h²) low.
fn vertex_peak(p0: (f64, f64), p1: (f64, f64), p2: (f64, f64)) -> Option<f64> {
    let ((t0, v0), (t1, v1), (t2, v2)) = (p0, p1, p2);
    if !(t0 < t1 && t1 < t2) || v0 * v1 <= 0.0 || v1 * v2 <= 0.0 {
        return None;
    }
    if v1.abs() < v0.abs() || v1.abs() < v2.abs() {
        return None;
    }
    let f01 = (v1 - v0) / (t1 - t0);
    let f12 = (v2 - v1) / (t2 - t1);
    let a = (f12 - f01) / (t2 - t0);
    if a == 0.0 {
        return None;
    }
    // p(t) = v0 + f01 (t − t0) + a (t − t0)(t − t1); p'(t*) = 0.
    let ts = 0.5 * (t0 + t1) - 0.5 * f01 / a;
    if !(t0..=t2).contains(&ts) {
        return None;
    }
    Some((v0 + f01 * (ts - t0) + a * (ts - t0) * (ts - t1)).abs())
}

/// Least-squares slope of `(t, v)` in units of v per day (0 with fewer than two points).
fn trend_per_day(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return 0.0;
    }
    let (st, sv) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mt, mv) = (st / n, sv / n);
    let (mut num, mut den) = (0.0, 0.0);
    for (t, v) in pts {
        num += (t - mt) * (v - mv);
        den += (t - mt) * (t - mt);
    }
    if den > 0.0 {
        num / den * geokeep_model::constants::DAY_S
    } else {
        0.0
    }
}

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

#[cfg(test)]
mod tests {
    use super::vertex_peak;

    #[test]
    fn vertex_peak_recovers_a_peak_between_samples() {
        // cos(t − 0.3) sampled at −1, 0, 1: the parabola's vertex is near 0.3, value ≈ 1.
        let f = |t: f64| 2.0 * (0.4 * (t - 0.3)).cos();
        let p = vertex_peak((-1.0, f(-1.0)), (0.0, f(0.0)), (1.0, f(1.0))).unwrap();
        assert!((p - 2.0).abs() < 2e-3, "{p}");
        assert!(p > f(0.0));
        // Negative lobes too, non-uniform steps.
        let g = |t: f64| -f(t);
        let p = vertex_peak((-0.5, g(-0.5)), (0.1, g(0.1)), (1.2, g(1.2))).unwrap();
        assert!((p - 2.0).abs() < 2e-3, "{p}");
        // Not a local maximum, a sign change, or too few samples: nothing.
        assert!(vertex_peak((0.0, 1.0), (1.0, 2.0), (2.0, 3.0)).is_none());
        assert!(vertex_peak((0.0, -1.0), (1.0, 2.0), (2.0, 1.0)).is_none());
        assert!(vertex_peak((f64::NAN, 0.0), (1.0, 2.0), (2.0, 1.0)).is_none());
    }
}
