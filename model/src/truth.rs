//! The nonlinear truth (paper eq. 1a–1d, 2–4): orbit in the inertial frame, rigid body with
//! three wheels, the inner-loop attitude controller and its observer, and a fixed-step RK4
//! integrator that stops exactly at every thruster switch time.
//!
//! State (22): `r_g (3), v_g (3), q_pg (4, vector part first), ω_p^{pg} (3), γ̇ (3), x̂_d (6)`.

use crate::attitude::{dcm_from_quat, quat_from_dcm, quat_rate, AttitudeLoopConfig, InnerLoop};
use crate::constants::{geo_radius, MU_EARTH, OMEGA_EARTH};
use crate::ephemeris::SunMoonTable;
use crate::error::{require_finite, require_positive, ConfigError};
use crate::forces::{two_body, OrbitPerturbations, PerturbationConfig, SrpModel};
use crate::rotation::{c1, c2, c3, small_angles_321};
use crate::spacecraft::{Geometry, SpacecraftConfig, N_THRUSTERS};
use nalgebra::{Matrix3, SVector, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::Arc;

/// Dimension of the truth state.
pub const TRUTH_DIM: usize = 22;
/// The truth state vector.
pub type StateVec = SVector<f64, TRUTH_DIM>;

/// Integration settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorConfig {
    /// Maximum RK4 step (s). Steps are shortened to land on every switch time.
    pub step_s: f64,
    /// Node spacing of the interpolated Sun/Moon table (s).
    pub ephemeris_node_s: f64,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        Self {
            step_s: 5.0,
            ephemeris_node_s: 3600.0,
        }
    }
}

impl IntegratorConfig {
    /// Checks every field.
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        require_positive(&format!("{prefix}.step_s"), self.step_s)?;
        require_positive(&format!("{prefix}.ephemeris_node_s"), self.ephemeris_node_s)?;
        if self.step_s > 60.0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.step_s"),
                self.step_s,
                "must be ≤ 60 s (the inner attitude loop has time constants of ~5 s)",
            ));
        }
        Ok(())
    }
}

/// Initial deviation from the nominal station and nadir attitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct InitialStateConfig {
    /// Position offset from the nominal station in the Hill frame (m).
    pub position_offset_hill_m: [f64; 3],
    /// Velocity offset from the nominal circular velocity in the Hill frame (m/s).
    pub velocity_offset_hill_m_s: [f64; 3],
    /// Initial attitude error about p1, p2, p3 (deg), applied as `C_pd = C1 C2 C3`.
    pub attitude_error_deg: [f64; 3],
    /// Initial angular-rate error `δω` (rad/s).
    pub rate_error_rad_s: [f64; 3],
    /// Initial wheel speeds (rad/s).
    pub wheel_speed_rad_s: [f64; 3],
}

impl InitialStateConfig {
    /// Checks every field.
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        require_finite(
            &format!("{prefix}.position_offset_hill_m"),
            &self.position_offset_hill_m,
        )?;
        require_finite(
            &format!("{prefix}.velocity_offset_hill_m_s"),
            &self.velocity_offset_hill_m_s,
        )?;
        require_finite(
            &format!("{prefix}.attitude_error_deg"),
            &self.attitude_error_deg,
        )?;
        require_finite(
            &format!("{prefix}.rate_error_rad_s"),
            &self.rate_error_rad_s,
        )?;
        require_finite(
            &format!("{prefix}.wheel_speed_rad_s"),
            &self.wheel_speed_rad_s,
        )?;
        Ok(())
    }
}

/// The nominal circular equatorial orbit at r̄ with n = ω_E, and its Hill and desired frames.
#[derive(Debug, Clone, Copy)]
pub struct NominalOrbit {
    /// r̄ (m).
    pub radius: f64,
    /// n (rad/s).
    pub rate: f64,
    /// Right ascension of the station at t = 0 (rad): GMST(epoch) + station longitude.
    pub theta0: f64,
}

impl NominalOrbit {
    /// The geostationary orbit over the given right ascension at t = 0.
    pub fn geostationary(theta0: f64) -> Self {
        Self {
            radius: geo_radius(),
            rate: OMEGA_EARTH,
            theta0,
        }
    }
    /// Angle of the nominal position at `t`.
    #[inline]
    pub fn angle(&self, t: f64) -> f64 {
        self.theta0 + self.rate * t
    }
    /// `C_hg(t) = C3(θ(t))`: h1 radial, h2 along-track, h3 orbit normal.
    #[inline]
    pub fn c_hg(&self, t: f64) -> Matrix3<f64> {
        c3(self.angle(t))
    }
    /// `C_dh = C3(π)`: nadir pointing, p1 = −h1, p3 = h3.
    pub fn c_dh() -> Matrix3<f64> {
        c3(PI)
    }
    /// `C_dg(t) = C_dh C_hg(t)`.
    #[inline]
    pub fn c_dg(&self, t: f64) -> Matrix3<f64> {
        c3(self.angle(t) + PI)
    }
    /// `ω_d^{dg}` resolved in `F_d` (= ω̄_p of §III-B).
    pub fn omega_d(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.rate)
    }
    /// Nominal position and velocity at `t` (inertial).
    pub fn position_velocity(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (s, c) = self.angle(t).sin_cos();
        (
            Vector3::new(c, s, 0.0) * self.radius,
            Vector3::new(-s, c, 0.0) * self.radius * self.rate,
        )
    }
}

/// One thruster on-interval: thruster `thruster` (0-based) delivers `thrust` N at gimbal angle
/// `gamma` (rad) over `[t_on, t_off)` (s since the epoch).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Firing {
    /// Thruster index 0..4.
    pub thruster: usize,
    /// Switch-on time (s).
    pub t_on: f64,
    /// Switch-off time (s).
    pub t_off: f64,
    /// Gimbal angle γ during the firing (rad).
    pub gamma: f64,
    /// Thrust magnitude (N): `f_max` for an on-off thruster.
    pub thrust: f64,
}

/// Body-frame thrust force and torque, constant over an integration segment.
#[derive(Debug, Clone, Copy, Default)]
pub struct ThrustInput {
    /// Net thrust force in `F_p` (N).
    pub force_p: Vector3<f64>,
    /// Net thrust torque about the centre of mass in `F_p` (N m).
    pub torque_p: Vector3<f64>,
}

/// Everything in the vector field that depends on time only: evaluated once per distinct stage
/// time (RK4 shares the midpoint between two stages and the end point with the next step).
#[derive(Debug, Clone, Copy)]
pub struct TimeContext {
    /// Time (s since the epoch).
    pub t: f64,
    /// Geocentric Sun (m, inertial).
    pub sun: Vector3<f64>,
    /// Geocentric Moon (m, inertial).
    pub moon: Vector3<f64>,
    /// Desired attitude `C_dg(t)`.
    pub c_dg: Matrix3<f64>,
    /// `(sin θ_g, cos θ_g)` of the Greenwich angle.
    pub greenwich: (f64, f64),
}

/// Named view of a truth state.
#[derive(Debug, Clone, Copy)]
pub struct TruthState(pub StateVec);

impl TruthState {
    /// Position in `g` (m).
    pub fn r(&self) -> Vector3<f64> {
        self.0.fixed_rows::<3>(0).into()
    }
    /// Velocity in `g` (m/s).
    pub fn v(&self) -> Vector3<f64> {
        self.0.fixed_rows::<3>(3).into()
    }
    /// Attitude quaternion of `C_pg`.
    pub fn q(&self) -> [f64; 4] {
        [self.0[6], self.0[7], self.0[8], self.0[9]]
    }
    /// `C_pg`.
    pub fn c_pg(&self) -> Matrix3<f64> {
        dcm_from_quat(&self.q())
    }
    /// `ω_p^{pg}` (rad/s).
    pub fn omega(&self) -> Vector3<f64> {
        self.0.fixed_rows::<3>(10).into()
    }
    /// Wheel speeds γ̇ (rad/s).
    pub fn wheels(&self) -> Vector3<f64> {
        self.0.fixed_rows::<3>(13).into()
    }
    /// Observer state x̂_d.
    pub fn xd(&self) -> SVector<f64, 6> {
        self.0.fixed_rows::<6>(16).into()
    }
    /// Quaternion norm.
    pub fn quat_norm(&self) -> f64 {
        self.0.fixed_rows::<4>(6).norm()
    }
}

/// The truth model: everything needed to evaluate eq. 1 with the inner loop closed.
#[derive(Debug, Clone)]
pub struct TruthModel {
    /// Thruster geometry.
    pub geometry: Geometry,
    /// J_p (kg m²).
    pub inertia: Matrix3<f64>,
    /// J_p⁻¹.
    pub inertia_inv: Matrix3<f64>,
    /// Wheel axial inertia (kg m²); `J_s = js I`.
    pub js: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Orbital perturbations.
    pub perturbations: OrbitPerturbations,
    /// Interpolated Sun and Moon in `g`.
    pub ephemeris: Arc<SunMoonTable>,
    /// Inner-loop attitude controller and observer.
    pub inner: InnerLoop,
    /// Nominal orbit and desired attitude.
    pub nominal: NominalOrbit,
    /// SRP centre of pressure relative to the CoM (m, body).
    pub centre_of_pressure: Vector3<f64>,
    /// Maximum integration step (s).
    pub step: f64,
}

/// Derived quantities of a state at a time, for outputs and metrics.
#[derive(Debug, Clone, Copy)]
pub struct Observables {
    /// Geocentric latitude (rad).
    pub lat: f64,
    /// Longitude relative to the station (rad), in (−π, π].
    pub lon: f64,
    /// Attitude error δθ about p1, p2, p3 (rad), 3-2-1 extraction of `C_pd`.
    pub att_err: Vector3<f64>,
}

impl TruthModel {
    /// Assembles a truth model. `theta0` is the station's right ascension at t = 0.
    pub fn new(
        sc: &SpacecraftConfig,
        pert: &PerturbationConfig,
        att: &AttitudeLoopConfig,
        integ: &IntegratorConfig,
        ephemeris: Arc<SunMoonTable>,
        gmst0: f64,
        station_longitude: f64,
    ) -> Self {
        let inertia = Matrix3::from_diagonal(&Vector3::from(sc.inertia_kg_m2));
        let srp = SrpModel {
            force_at_1au: sc.srp.c_srp_n_m2 * sc.srp.facing_area_m2 * (1.0 + sc.srp.reflectance),
            shadow: pert.shadow,
        };
        Self {
            geometry: Geometry::new(sc),
            inertia,
            inertia_inv: inertia.try_inverse().expect("positive inertia"),
            js: sc.wheel_axial_inertia(),
            mass: sc.mass_kg,
            perturbations: OrbitPerturbations {
                config: pert.clone(),
                srp,
                mass: sc.mass_kg,
                gmst0,
            },
            ephemeris,
            inner: InnerLoop::new(att),
            nominal: NominalOrbit::geostationary(gmst0 + station_longitude),
            centre_of_pressure: Vector3::from(sc.srp.centre_of_pressure_m),
            step: integ.step_s,
        }
    }

    /// The initial truth state at t = 0 from the configured deviations.
    pub fn initial_state(&self, init: &InitialStateConfig) -> TruthState {
        let (r0, v0) = self.nominal.position_velocity(0.0);
        let c_gh = self.nominal.c_hg(0.0).transpose();
        // Hill-frame velocity offset is relative to the rotating frame's nominal motion.
        let r = r0 + c_gh * Vector3::from(init.position_offset_hill_m);
        let dr_h = Vector3::from(init.position_offset_hill_m);
        let w_h = Vector3::new(0.0, 0.0, self.nominal.rate);
        let v = v0 + c_gh * (Vector3::from(init.velocity_offset_hill_m_s) + w_h.cross(&dr_h));
        let e = init.attitude_error_deg.map(f64::to_radians);
        let c_pd = c1(e[0]) * c2(e[1]) * c3(e[2]);
        let c_pg = c_pd * self.nominal.c_dg(0.0);
        let omega = c_pd * self.nominal.omega_d() + Vector3::from(init.rate_error_rad_s);
        self.pack(r, v, &c_pg, omega, Vector3::from(init.wheel_speed_rad_s))
    }

    /// Packs a state from its parts (observer at zero).
    pub fn pack(
        &self,
        r: Vector3<f64>,
        v: Vector3<f64>,
        c_pg: &Matrix3<f64>,
        omega: Vector3<f64>,
        wheels: Vector3<f64>,
    ) -> TruthState {
        let q = quat_from_dcm(c_pg);
        let mut x = StateVec::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&r);
        x.fixed_rows_mut::<3>(3).copy_from(&v);
        for i in 0..4 {
            x[6 + i] = q[i];
        }
        x.fixed_rows_mut::<3>(10).copy_from(&omega);
        x.fixed_rows_mut::<3>(13).copy_from(&wheels);
        TruthState(x)
    }

    /// Net thrust of the given firings that are on at time `t`.
    pub fn thrust_at(&self, firings: &[Firing], t: f64) -> ThrustInput {
        let mut out = ThrustInput::default();
        for f in firings {
            if f.t_on <= t && t < f.t_off {
                out.force_p += self.geometry.force(f.thruster, f.thrust, f.gamma);
                out.torque_p += self.geometry.torque(f.thruster, f.thrust, f.gamma);
            }
        }
        out
    }

    /// Disturbance torque on the body (SRP at the centre of pressure, optional gravity gradient).
    #[inline]
    fn disturbance_torque(
        &self,
        r: &Vector3<f64>,
        c_pg: &Matrix3<f64>,
        srp_force_g: &Vector3<f64>,
    ) -> Vector3<f64> {
        let c = &self.perturbations.config;
        let mut tau = Vector3::zeros();
        if c.srp_torque {
            tau += self.centre_of_pressure.cross(&(c_pg * srp_force_g));
        }
        if c.gravity_gradient {
            let rn = r.norm();
            let rp = c_pg * (r / rn);
            tau += 3.0 * MU_EARTH / (rn * rn * rn) * rp.cross(&(self.inertia * rp));
        }
        tau
    }

    /// The truth SRP torque in `F_p` at state `x`, time `t` (for observer checks and outputs).
    pub fn srp_torque(&self, t: f64, x: &TruthState) -> Vector3<f64> {
        let r = x.r();
        let sun = self.ephemeris.sun(t);
        let moon = self.ephemeris.moon(t);
        let p = self.perturbations.eval(t, &r, &sun, &moon);
        if self.perturbations.config.srp_torque {
            self.centre_of_pressure.cross(&(x.c_pg() * p.srp_force))
        } else {
            Vector3::zeros()
        }
    }

    /// The time-only part of the vector field at `t`.
    #[inline]
    pub fn time_context(&self, t: f64) -> TimeContext {
        let (sun, moon) = self.ephemeris.sun_moon(t);
        let greenwich = if self.perturbations.config.j22 {
            self.perturbations.greenwich_angle(t).sin_cos()
        } else {
            (0.0, 1.0)
        };
        TimeContext {
            t,
            sun,
            moon,
            c_dg: self.nominal.c_dg(t),
            greenwich,
        }
    }

    /// The closed-loop vector field ẋ = F(t, x) for a constant thrust input.
    #[inline]
    pub fn derivative(&self, t: f64, x: &StateVec, u: &ThrustInput) -> StateVec {
        self.derivative_at(&self.time_context(t), x, u)
    }

    /// [`TruthModel::derivative`] with the time-only quantities precomputed.
    #[inline]
    pub fn derivative_at(&self, tc: &TimeContext, x: &StateVec, u: &ThrustInput) -> StateVec {
        let r: Vector3<f64> = x.fixed_rows::<3>(0).into();
        let v: Vector3<f64> = x.fixed_rows::<3>(3).into();
        let q = [x[6], x[7], x[8], x[9]];
        let w: Vector3<f64> = x.fixed_rows::<3>(10).into();
        let wheels: Vector3<f64> = x.fixed_rows::<3>(13).into();
        let xd: SVector<f64, 6> = x.fixed_rows::<6>(16).into();
        let c_pg = dcm_from_quat(&q);

        let pert = self
            .perturbations
            .eval_with(tc.greenwich, &r, &tc.sun, &tc.moon);
        let acc = two_body(&r) + pert.accel + c_pg.transpose() * u.force_p / self.mass;

        let tau = self.disturbance_torque(&r, &c_pg, &pert.srp_force) + u.torque_p;
        let il = self.inner.eval(
            &c_pg,
            &w,
            &wheels,
            &xd,
            &tc.c_dg,
            &self.nominal.omega_d(),
            &self.inertia,
            self.js,
        );
        let h = self.inertia * w + self.js * wheels;
        let wdot = self.inertia_inv * (-w.cross(&h) - self.js * il.eta + tau);
        let qd = quat_rate(&q, &w);

        let mut d = StateVec::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&v);
        d.fixed_rows_mut::<3>(3).copy_from(&acc);
        for i in 0..4 {
            d[6 + i] = qd[i];
        }
        d.fixed_rows_mut::<3>(10).copy_from(&wdot);
        d.fixed_rows_mut::<3>(13).copy_from(&il.eta);
        d.fixed_rows_mut::<6>(16).copy_from(&il.xd_dot);
        d
    }

    /// One classical RK4 step of length `h` from `t`, with the quaternion renormalised.
    #[inline]
    pub fn rk4_step(&self, t: f64, x: &mut StateVec, h: f64, u: &ThrustInput) {
        let tc0 = self.time_context(t);
        self.rk4_step_from(&tc0, x, h, u);
    }

    /// [`TruthModel::rk4_step`] from a precomputed start context; returns the end context so
    /// that the next step can reuse it.
    #[inline]
    fn rk4_step_from(
        &self,
        tc0: &TimeContext,
        x: &mut StateVec,
        h: f64,
        u: &ThrustInput,
    ) -> TimeContext {
        let tch = self.time_context(tc0.t + 0.5 * h);
        let tc1 = self.time_context(tc0.t + h);
        let k1 = self.derivative_at(tc0, x, u);
        let k2 = self.derivative_at(&tch, &(*x + 0.5 * h * k1), u);
        let k3 = self.derivative_at(&tch, &(*x + 0.5 * h * k2), u);
        let k4 = self.derivative_at(&tc1, &(*x + h * k3), u);
        *x += (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4);
        let n = x.fixed_rows::<4>(6).norm();
        x.fixed_rows_mut::<4>(6).unscale_mut(n);
        tc1
    }

    /// Integrates from `t0` to `t1` with the given firings (absolute times; intervals outside
    /// `[t0, t1]` are ignored). Steps never straddle a switch time. `observe(t, x)` is called
    /// after every step (not at `t0`).
    pub fn propagate(
        &self,
        x: &mut TruthState,
        t0: f64,
        t1: f64,
        firings: &[Firing],
        mut observe: impl FnMut(f64, &TruthState),
    ) {
        debug_assert!(t1 >= t0);
        let mut breaks: Vec<f64> = Vec::with_capacity(2 * firings.len() + 2);
        breaks.push(t0);
        for f in firings {
            debug_assert!(f.thruster < N_THRUSTERS);
            for tb in [f.t_on, f.t_off] {
                if tb > t0 && tb < t1 {
                    breaks.push(tb);
                }
            }
        }
        breaks.push(t1);
        breaks.sort_by(|a, b| a.partial_cmp(b).expect("finite switch times"));
        breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        for seg in breaks.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let len = b - a;
            if len <= 0.0 {
                continue;
            }
            let u = self.thrust_at(firings, 0.5 * (a + b));
            let n = (len / self.step - 1e-9).ceil().max(1.0) as usize;
            let h = len / n as f64;
            let mut tc = self.time_context(a);
            for k in 0..n {
                let t_end = if k + 1 == n {
                    b
                } else {
                    a + (k + 1) as f64 * h
                };
                // Steps of equal length; the end context carries over to the next step.
                tc = self.rk4_step_from(&tc, &mut x.0, t_end - tc.t, &u);
                observe(t_end, x);
            }
        }
    }

    /// Latitude, station-relative longitude and attitude error at `t`.
    pub fn observables(&self, t: f64, x: &TruthState) -> Observables {
        let r = x.r();
        let lat = (r.z / r.norm()).asin();
        let mut lon = r.y.atan2(r.x) - self.nominal.angle(t);
        lon = (lon + PI).rem_euclid(2.0 * PI) - PI;
        let c_pd = x.c_pg() * self.nominal.c_dg(t).transpose();
        Observables {
            lat,
            lon,
            att_err: small_angles_321(&c_pd),
        }
    }

    /// Position error in the nominal Hill frame, `δr_h = C_hg (r − r̄)`.
    pub fn hill_position_error(&self, t: f64, x: &TruthState) -> Vector3<f64> {
        let (rn, _) = self.nominal.position_velocity(t);
        self.nominal.c_hg(t) * (x.r() - rn)
    }
}

/// Specific orbital energy `v²/2 − μ/r` (J/kg).
pub fn orbital_energy(x: &TruthState) -> f64 {
    0.5 * x.v().norm_squared() - MU_EARTH / x.r().norm()
}

/// Specific orbital angular momentum `r × v` (m²/s).
pub fn orbital_angular_momentum(x: &TruthState) -> Vector3<f64> {
    x.r().cross(&x.v())
}
