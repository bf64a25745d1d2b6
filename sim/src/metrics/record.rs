//! The record of one control period (the hourly time series' row) and its envelope, and the
//! Δv split of a period's firings.

use crate::navigation::EstimateRecord;
use crate::setup::LoopSetup;
use geokeep_controllers::controller::{Command, SolveStatus};
use geokeep_model::linear::StateVector;
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use geokeep_model::truth::{NominalOrbit, TruthState};
use geokeep_quantizers::Quantized;
use nalgebra::Vector3;
use serde::Serialize;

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
    pub estimate: EstimateRecord,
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
    pub(crate) fn include(&mut self, lat_deg: f64, lon_deg: f64, att_err_deg: [f64; 3]) {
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
        setup: &LoopSetup,
        t: f64,
        x: &TruthState,
        x_lin: &StateVector,
        cmd: &Command,
        q: &Quantized,
    ) -> Self {
        let o = setup.truth.observables(t, x);
        let w = x.wheels();
        let mut thrust = [0.0; N_THRUSTERS];
        let mut gamma = [0.0; N_THRUSTERS];
        for i in 0..N_THRUSTERS {
            let (m, g) = geokeep_quantizers::magnitude_and_angle(&cmd.u, i);
            thrust[i] = m;
            // Below 0.1 % of f_max the angle of u_i is round-off, not a command.
            gamma[i] = if m > 1e-3 * setup.truth.geometry.f_max {
                g.to_degrees()
            } else {
                setup.truth.geometry.gamma_nominal[i].to_degrees()
            };
        }
        let (dv_thruster, dv_hill) =
            delta_v_split(&q.schedule.firings, &setup.truth.geometry, setup.truth.mass);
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
