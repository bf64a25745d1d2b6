//! The nonlinear truth (paper eq. 1a–1d, 2–4): orbit in the inertial frame, rigid body with
//! three wheels, the inner-loop attitude controller and its observer, and a fixed-step RK4
//! integrator (multi-rate by default, see [`IntegratorConfig`]) that stops exactly at every
//! thruster switch time.
//!
//! State (22): `r_g (3), v_g (3), q_pg (4, vector part first), ω_p^{pg} (3), γ̇ (3), x̂_d (6)`.

use crate::attitude::{
    dcm_from_quat, dcm_rows_from_quat, quat_from_dcm, AttitudeLoopConfig, InnerLoop,
};
use crate::constants::{geo_radius, MU_EARTH, OMEGA_EARTH};
use crate::ephemeris::SunMoonTable;
use crate::error::{require_finite, require_positive, ConfigError};
use crate::forces::{
    BodyOffset, OrbitPerturbations, PerturbationConfig, PerturbationTimeTerms, SrpModel,
};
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
///
/// By default the integrator is multi-rate: the orbit (r, v; period one day) takes RK4 steps of
/// at most `orbit_step_s`, and within each of them the attitude, wheels and observer take an
/// even number of RK4 sub-steps of at most `step_s`. The attitude sees the position through a
/// quadratic predictor over the orbit step (SRP torque, shadow, gravity gradient); the orbit
/// sees the attitude (thrust direction) at its stage times from the sub-steps, exactly.
/// `single_rate = true` integrates the whole state with `step_s` instead.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorConfig {
    /// Maximum RK4 step of the attitude loop (s). Steps are shortened to land on every switch
    /// time.
    pub step_s: f64,
    /// Maximum RK4 step of the orbit in the multi-rate scheme (s); at least `2 step_s` is
    /// used.
    pub orbit_step_s: f64,
    /// Integrate orbit and attitude together with `step_s` (for validation).
    pub single_rate: bool,
    /// Node spacing of the interpolated Sun/Moon table (s).
    pub ephemeris_node_s: f64,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        Self {
            step_s: 5.0,
            orbit_step_s: 60.0,
            single_rate: false,
            ephemeris_node_s: 3600.0,
        }
    }
}

impl IntegratorConfig {
    /// Checks every field.
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        require_positive(&format!("{prefix}.step_s"), self.step_s)?;
        require_positive(&format!("{prefix}.orbit_step_s"), self.orbit_step_s)?;
        require_positive(&format!("{prefix}.ephemeris_node_s"), self.ephemeris_node_s)?;
        if self.step_s > 60.0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.step_s"),
                self.step_s,
                "must be ≤ 60 s (the inner attitude loop has time constants of ~5 s)",
            ));
        }
        if self.orbit_step_s > 600.0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.orbit_step_s"),
                self.orbit_step_s,
                "must be ≤ 600 s (RK4 on the one-day orbit)",
            ));
        }
        Ok(())
    }
}

/// Initial deviation from the nominal station and nadir attitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialStateConfig {
    /// Start on the J2 equilibrium radius, r̄ + Δr with Δr ≈ 0.52 km
    /// ([`crate::constants::j2_equilibrium_offset`]), where a J2-only orbit at angular rate
    /// n = ω_E does not drift in longitude; `position_offset_hill_m` is added on top. At r̄
    /// itself J2 drifts the station by 0.0067°/day, which the controller would have to cancel
    /// with radial thrust from the first hour. Ignored when J2 is off.
    pub j2_equilibrium: bool,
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

impl Default for InitialStateConfig {
    fn default() -> Self {
        Self {
            j2_equilibrium: true,
            position_offset_hill_m: [0.0; 3],
            velocity_offset_hill_m_s: [0.0; 3],
            attitude_error_deg: [0.0; 3],
            rate_error_rad_s: [0.0; 3],
            wheel_speed_rad_s: [0.0; 3],
        }
    }
}

impl InitialStateConfig {
    /// The deviation as given, from r̄ itself (no equilibrium offset).
    pub fn at_nominal_radius() -> Self {
        Self {
            j2_equilibrium: false,
            ..Self::default()
        }
    }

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
    /// Sun, Moon, their indirect terms and the Greenwich angle.
    pub terms: PerturbationTimeTerms,
    /// `(sin φ, cos φ)` of the desired attitude `C_dg(t) = C3(φ)`, `φ = θ(t) + π`.
    pub dg_sin_cos: (f64, f64),
}

impl TimeContext {
    /// Geocentric Sun (m, inertial).
    pub fn sun(&self) -> Vector3<f64> {
        self.terms.sun
    }
    /// Geocentric Moon (m, inertial).
    pub fn moon(&self) -> Vector3<f64> {
        self.terms.moon
    }
    /// Desired attitude `C_dg(t)`.
    pub fn c_dg(&self) -> Matrix3<f64> {
        let (s, c) = self.dg_sin_cos;
        Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
    }
}

/// `C v` for a row-major 3×3 `C` (the array form of the vector field).
#[inline(always)]
fn rows_mul(c: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    [
        c[0][0] * v[0] + c[0][1] * v[1] + c[0][2] * v[2],
        c[1][0] * v[0] + c[1][1] * v[1] + c[1][2] * v[2],
        c[2][0] * v[0] + c[2][1] * v[1] + c[2][2] * v[2],
    ]
}

/// A thrust input prepared for the vector field: acceleration instead of force.
#[derive(Debug, Clone, Copy)]
struct Drive {
    /// Thrust acceleration in `F_p` (m/s²).
    accel_p: [f64; 3],
    /// Thrust torque in `F_p` (N m).
    torque_p: [f64; 3],
    /// Whether any thrust acts.
    on: bool,
}

/// What the attitude, wheel and observer rates need besides their own state: the desired
/// attitude and the position-dependent torque inputs, in `g`.
#[derive(Debug, Clone, Copy)]
struct AttitudeContext {
    /// `(sin φ, cos φ)` of `C_dg = C3(φ)`.
    dg_sin_cos: (f64, f64),
    /// SRP force in `g` (N), for the SRP torque (zero when that is off).
    srp_force: [f64; 3],
    /// Unit position vector in `g` (gravity gradient only).
    r_hat: [f64; 3],
    /// `3 μ / r³` (1/s²; zero when the gravity gradient is off).
    gg: f64,
}

/// Dimension of the attitude part of the state, `q, ω, γ̇, x̂_d` (from index 6).
const ATT_DIM: usize = TRUTH_DIM - 6;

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
    /// `1 / js`.
    inv_js: f64,
    /// Mass (kg).
    pub mass: f64,
    /// `1 / mass`.
    inv_mass: f64,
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
    /// Maximum integration step of the attitude loop (s).
    pub step: f64,
    /// Maximum orbit step of the multi-rate scheme (s).
    pub orbit_step: f64,
    /// Integrate everything with `step` instead of the multi-rate scheme.
    pub single_rate: bool,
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
            inv_js: 1.0 / sc.wheel_axial_inertia(),
            mass: sc.mass_kg,
            inv_mass: 1.0 / sc.mass_kg,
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
            orbit_step: integ.orbit_step_s,
            single_rate: integ.single_rate,
        }
    }

    /// The default spacecraft at `epoch_utc`, station at longitude 0, with an hourly Sun/Moon
    /// table over `span_s` seconds in the mean-of-epoch frame: the wiring a scenario does, for
    /// tests and benches that need no whole configuration.
    pub fn at_epoch(
        epoch_utc: &str,
        span_s: f64,
        pert: &PerturbationConfig,
        att: &AttitudeLoopConfig,
        integ: &IntegratorConfig,
    ) -> Result<Self, crate::time::TimeError> {
        let e = crate::time::parse_utc(epoch_utc)?;
        let table = SunMoonTable::new(
            e,
            span_s,
            3600.0,
            crate::precession::j2000_to_mean_of_epoch(&e),
        );
        Ok(Self::new(
            &SpacecraftConfig::default(),
            pert,
            att,
            integ,
            Arc::new(table),
            crate::time::gmst_rad(&e),
            0.0,
        ))
    }

    /// The initial truth state at t = 0 from the configured deviations.
    pub fn initial_state(&self, init: &InitialStateConfig) -> TruthState {
        let (r0, v0) = self.nominal.position_velocity(0.0);
        let c_gh = self.nominal.c_hg(0.0).transpose();
        let mut dr_h = Vector3::from(init.position_offset_hill_m);
        if init.j2_equilibrium && self.perturbations.config.j2 {
            dr_h.x += crate::constants::j2_equilibrium_offset(self.nominal.radius);
        }
        // Hill-frame velocity offset is relative to the rotating frame's nominal motion.
        let r = r0 + c_gh * dr_h;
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
        self.time_context_with(t, self.nominal.angle(t).sin_cos())
    }

    /// [`TruthModel::time_context`] with `(sin θ(t), cos θ(t))` of the nominal angle given.
    #[inline]
    fn time_context_with(&self, t: f64, theta_sin_cos: (f64, f64)) -> TimeContext {
        let (sun, moon) = self.ephemeris.sun_moon(t);
        let greenwich = if self.perturbations.config.j22 {
            self.perturbations.greenwich_angle(t).sin_cos()
        } else {
            (0.0, 1.0)
        };
        // C3(θ + π): both sine and cosine change sign.
        let (s, c) = theta_sin_cos;
        TimeContext {
            t,
            terms: self.perturbations.time_terms(greenwich, &sun, &moon),
            dg_sin_cos: (-s, -c),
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
        StateVec::from(self.field(tc, as_array(x), &self.drive(u)))
    }

    /// The thrust input as the vector field uses it.
    fn drive(&self, u: &ThrustInput) -> Drive {
        let (f, t) = (&u.force_p, &u.torque_p);
        let k = self.inv_mass;
        Drive {
            accel_p: [f.x * k, f.y * k, f.z * k],
            torque_p: [t.x, t.y, t.z],
            on: (f.x != 0.0)
                | (f.y != 0.0)
                | (f.z != 0.0)
                | (t.x != 0.0)
                | (t.y != 0.0)
                | (t.z != 0.0),
        }
    }

    /// The vector field on plain arrays (eq. 1a–1d with the inner loop closed).
    #[inline(always)]
    fn field(&self, tc: &TimeContext, x: &[f64; TRUTH_DIM], u: &Drive) -> [f64; TRUTH_DIM] {
        let r = Vector3::new(x[0], x[1], x[2]);
        let c = dcm_rows_from_quat(&[x[6], x[7], x[8], x[9]]);
        let (acc, srp_force) = self.orbit_accel(&tc.terms, &r, &c, u);
        let ac = self.attitude_context(tc.dg_sin_cos, &r, &srp_force);
        let y: &[f64; ATT_DIM] = x[6..].try_into().expect("attitude part");
        let ya = self.attitude_rates(&ac, &c, y, u);
        let mut d = [0.0; TRUTH_DIM];
        d[..3].copy_from_slice(&x[3..6]);
        d[3] = acc.x;
        d[4] = acc.y;
        d[5] = acc.z;
        d[6..].copy_from_slice(&ya);
        d
    }

    /// Orbital acceleration (eq. 1a: gravity, perturbations and the thrust rotated by the
    /// actual attitude, `C_pgᵀ a_p`) and the SRP force in `g`.
    #[inline(always)]
    fn orbit_accel(
        &self,
        terms: &PerturbationTimeTerms,
        r: &Vector3<f64>,
        c: &[[f64; 3]; 3],
        u: &Drive,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (mut acc, srp_force) = self.perturbations.gravity_and_srp(terms, r);
        if u.on {
            let a = &u.accel_p;
            for i in 0..3 {
                acc[i] += c[0][i] * a[0] + c[1][i] * a[1] + c[2][i] * a[2];
            }
        }
        (acc, srp_force)
    }

    /// The attitude context at position `r` with SRP force `srp_force` (both in `g`).
    #[inline(always)]
    fn attitude_context(
        &self,
        dg_sin_cos: (f64, f64),
        r: &Vector3<f64>,
        srp_force: &Vector3<f64>,
    ) -> AttitudeContext {
        let cfg = &self.perturbations.config;
        let mut ac = AttitudeContext {
            dg_sin_cos,
            srp_force: [0.0; 3],
            r_hat: [0.0; 3],
            gg: 0.0,
        };
        if cfg.srp_torque {
            ac.srp_force = [srp_force.x, srp_force.y, srp_force.z];
        }
        if cfg.gravity_gradient {
            let rn = r.norm();
            let rh = r / rn;
            ac.r_hat = [rh.x, rh.y, rh.z];
            ac.gg = 3.0 * MU_EARTH / (rn * rn * rn);
        }
        ac
    }

    /// The attitude context of the multi-rate scheme at time `t`, position `r`: the SRP force
    /// is evaluated here (once per distinct time) instead of in the orbit's vector field.
    #[inline(always)]
    fn attitude_context_at(
        &self,
        t: f64,
        dg_sin_cos: (f64, f64),
        r: &Vector3<f64>,
    ) -> AttitudeContext {
        let f = if self.perturbations.config.srp_torque {
            let sun = self.ephemeris.sun(t);
            let sg = BodyOffset::new(r, &sun);
            self.perturbations.srp_force_at(r, &sun, &sg)
        } else {
            Vector3::zeros()
        };
        self.attitude_context(dg_sin_cos, r, &f)
    }

    /// Rates of the attitude part `q, ω, γ̇, x̂_d` (eq. 1b–1d with the inner loop closed) with
    /// `C_pg = c` (from `y`'s quaternion).
    #[inline(always)]
    fn attitude_rates(
        &self,
        ac: &AttitudeContext,
        c: &[[f64; 3]; 3],
        y: &[f64; ATT_DIM],
        u: &Drive,
    ) -> [f64; ATT_DIM] {
        let mut tau = if u.on { u.torque_p } else { [0.0; 3] };
        if self.perturbations.config.srp_torque {
            // SRP at the centre of pressure: r_cp × C_pg f_g.
            let f = rows_mul(c, &ac.srp_force);
            let p = &self.centre_of_pressure;
            tau[0] += p.y * f[2] - p.z * f[1];
            tau[1] += p.z * f[0] - p.x * f[2];
            tau[2] += p.x * f[1] - p.y * f[0];
        }
        let jd = [
            self.inertia[(0, 0)],
            self.inertia[(1, 1)],
            self.inertia[(2, 2)],
        ];
        if self.perturbations.config.gravity_gradient {
            // 3 μ / r³ r_p × J r_p with r_p = C_pg r̂ and diagonal J.
            let rp = rows_mul(c, &ac.r_hat);
            let k = ac.gg;
            tau[0] += k * (jd[2] - jd[1]) * rp[1] * rp[2];
            tau[1] += k * (jd[0] - jd[2]) * rp[2] * rp[0];
            tau[2] += k * (jd[1] - jd[0]) * rp[0] * rp[1];
        }
        let jinv = [
            self.inertia_inv[(0, 0)],
            self.inertia_inv[(1, 1)],
            self.inertia_inv[(2, 2)],
        ];
        let w = [y[4], y[5], y[6]];
        let att = self.inner.closed_loop_rates(
            c,
            ac.dg_sin_cos,
            self.nominal.rate,
            &w,
            &[y[7], y[8], y[9]],
            &[y[10], y[11], y[12], y[13], y[14], y[15]],
            &jd,
            &jinv,
            self.js,
            self.inv_js,
            &tau,
        );
        // Quaternion rate for Ċ = −ω^× C: ε̇ = ½ (η ω + ε × ω), η̇ = −½ εᵀ ω.
        let (e, n) = ([y[0], y[1], y[2]], y[3]);
        [
            0.5 * (n * w[0] + e[1] * w[2] - e[2] * w[1]),
            0.5 * (n * w[1] + e[2] * w[0] - e[0] * w[2]),
            0.5 * (n * w[2] + e[0] * w[1] - e[1] * w[0]),
            -0.5 * (e[0] * w[0] + e[1] * w[1] + e[2] * w[2]),
            att.omega_dot[0],
            att.omega_dot[1],
            att.omega_dot[2],
            att.eta[0],
            att.eta[1],
            att.eta[2],
            att.xd_dot[0],
            att.xd_dot[1],
            att.xd_dot[2],
            att.xd_dot[3],
            att.xd_dot[4],
            att.xd_dot[5],
        ]
    }

    /// [`TruthModel::attitude_rates`] from the quaternion in `y`.
    #[inline(always)]
    fn attitude_field(
        &self,
        ac: &AttitudeContext,
        y: &[f64; ATT_DIM],
        u: &Drive,
    ) -> [f64; ATT_DIM] {
        let c = dcm_rows_from_quat(&[y[0], y[1], y[2], y[3]]);
        self.attitude_rates(ac, &c, y, u)
    }

    /// One classical RK4 step of length `h` from `t`, with the quaternion renormalised.
    #[inline]
    pub fn rk4_step(&self, t: f64, x: &mut StateVec, h: f64, u: &ThrustInput) {
        let tc0 = self.time_context(t);
        let tch = self.time_context(t + 0.5 * h);
        let tc1 = self.time_context(t + h);
        self.rk4_core(&tc0, &tch, &tc1, as_array_mut(x), h, &self.drive(u));
    }

    /// One RK4 step over `[tc0.t, tc1.t]` with midpoint context `tch`; the quaternion is
    /// renormalised.
    #[inline(always)]
    fn rk4_core(
        &self,
        tc0: &TimeContext,
        tch: &TimeContext,
        tc1: &TimeContext,
        x: &mut [f64; TRUTH_DIM],
        h: f64,
        u: &Drive,
    ) {
        let hh = 0.5 * h;
        let mut y = [0.0; TRUTH_DIM];
        let mut acc = [0.0; TRUTH_DIM];
        let k1 = self.field(tc0, x, u);
        for i in 0..TRUTH_DIM {
            y[i] = x[i] + hh * k1[i];
        }
        let k2 = self.field(tch, &y, u);
        for i in 0..TRUTH_DIM {
            y[i] = x[i] + hh * k2[i];
            acc[i] = k1[i] + 2.0 * k2[i];
        }
        let k3 = self.field(tch, &y, u);
        for i in 0..TRUTH_DIM {
            y[i] = x[i] + h * k3[i];
            acc[i] += 2.0 * k3[i];
        }
        let k4 = self.field(tc1, &y, u);
        let h6 = h / 6.0;
        for i in 0..TRUTH_DIM {
            x[i] += h6 * (acc[i] + k4[i]);
        }
        let n = (x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt();
        let inv = 1.0 / n;
        for v in &mut x[6..10] {
            *v *= inv;
        }
    }

    /// One RK4 step of the attitude part over `h` with the attitude contexts at its start,
    /// midpoint and end; the quaternion is renormalised.
    #[inline(always)]
    fn attitude_rk4(&self, ac: [&AttitudeContext; 3], y: &mut [f64; ATT_DIM], h: f64, u: &Drive) {
        let hh = 0.5 * h;
        let mut z = [0.0; ATT_DIM];
        let mut acc = [0.0; ATT_DIM];
        let k1 = self.attitude_field(ac[0], y, u);
        for i in 0..ATT_DIM {
            z[i] = y[i] + hh * k1[i];
        }
        let k2 = self.attitude_field(ac[1], &z, u);
        for i in 0..ATT_DIM {
            z[i] = y[i] + hh * k2[i];
            acc[i] = k1[i] + 2.0 * k2[i];
        }
        let k3 = self.attitude_field(ac[1], &z, u);
        for i in 0..ATT_DIM {
            z[i] = y[i] + h * k3[i];
            acc[i] += 2.0 * k3[i];
        }
        let k4 = self.attitude_field(ac[2], &z, u);
        let h6 = h / 6.0;
        for i in 0..ATT_DIM {
            y[i] += h6 * (acc[i] + k4[i]);
        }
        let n = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3]).sqrt();
        let inv = 1.0 / n;
        for v in &mut y[..4] {
            *v *= inv;
        }
    }

    /// Integrates from `t0` to `t1` with the given firings (absolute times; intervals outside
    /// `[t0, t1]` are ignored). Steps never straddle a switch time. `observe(t, x)` is called
    /// after every (attitude) step, not at `t0`; within a multi-rate orbit step the position
    /// and velocity it sees are the cubic Hermite interpolant of the step's end points.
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
        let mut buffer = Vec::new();
        for seg in breaks.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            if b - a <= 0.0 {
                continue;
            }
            let u = self.drive(&self.thrust_at(firings, 0.5 * (a + b)));
            self.segment(x, a, b, &u, &mut buffer, &mut observe);
        }
    }

    /// One segment between switch times, compiled for AVX where the CPU has it. AVX only
    /// changes the instruction encoding (three-operand forms, wider registers), never the
    /// arithmetic: no fused multiply-add, no reassociation, so results are bit-identical.
    fn segment(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        buffer: &mut Vec<[f64; ATT_DIM]>,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU supports AVX (detected at run time just above).
            return unsafe { self.segment_avx(x, a, b, u, buffer, observe) };
        }
        self.segment_body(x, a, b, u, buffer, observe)
    }

    /// [`TruthModel::segment_body`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn segment_avx(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        buffer: &mut Vec<[f64; ATT_DIM]>,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        self.segment_body(x, a, b, u, buffer, observe)
    }

    #[inline(always)]
    fn segment_body(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        buffer: &mut Vec<[f64; ATT_DIM]>,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        if self.single_rate {
            self.single_rate_segment(x, a, b, u, observe);
        } else {
            self.multirate_segment(x, a, b, u, buffer, observe);
        }
    }

    /// Single-rate RK4 over `[a, b]` (no switch inside).
    #[inline(always)]
    fn single_rate_segment(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        let n = ((b - a) / self.step - 1e-9).ceil().max(1.0) as usize;
        let h = (b - a) / n as f64;
        // The midpoint's nominal angle by one exact rotation from the step's start; the end
        // point's from the sine and cosine of its own angle (no accumulation).
        let half = (0.5 * h * self.nominal.rate).sin_cos();
        let mut th = self.nominal.angle(a).sin_cos();
        let mut tc = self.time_context_with(a, th);
        for k in 0..n {
            let t_end = if k + 1 == n {
                b
            } else {
                a + (k + 1) as f64 * h
            };
            let hk = t_end - tc.t;
            let th_mid = if k + 1 == n {
                self.nominal.angle(tc.t + 0.5 * hk).sin_cos()
            } else {
                rotate(th, half)
            };
            let tch = self.time_context_with(tc.t + 0.5 * hk, th_mid);
            th = self.nominal.angle(t_end).sin_cos();
            let tc1 = self.time_context_with(t_end, th);
            // Steps of equal length; the end context carries over to the next step.
            self.rk4_core(&tc, &tch, &tc1, as_array_mut(&mut x.0), hk, u);
            tc = tc1;
            observe(t_end, x);
        }
    }

    /// Multi-rate RK4 over `[a, b]` (no switch inside): orbit steps of at most `orbit_step`,
    /// each split into an even number of attitude sub-steps of at most `step`.
    #[inline(always)]
    fn multirate_segment(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        buffer: &mut Vec<[f64; ATT_DIM]>,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        let len = b - a;
        // At least two attitude steps of `step` per orbit step.
        let orbit_step = self.orbit_step.max(2.0 * self.step);
        let n_orbit = (len / orbit_step - 1e-9).ceil().max(1.0) as usize;
        let big = len / n_orbit as f64;
        let mut m = (big / self.step - 1e-9).ceil().max(1.0) as usize;
        m += m % 2;
        let h = big / m as f64;
        // Nominal-angle rotations by j h / 2 (j = 0..=2m) from the start of an orbit step.
        let rot: Vec<(f64, f64)> = (0..=2 * m)
            .map(|j| (0.5 * j as f64 * h * self.nominal.rate).sin_cos())
            .collect();
        buffer.resize(m, [0.0; ATT_DIM]);
        let mut tc0 = self.time_context(a);
        for k in 0..n_orbit {
            let t0 = tc0.t;
            let t1 = if k + 1 == n_orbit {
                b
            } else {
                a + (k + 1) as f64 * big
            };
            let hb = t1 - t0;
            let hs = hb / m as f64;
            let xs = as_array_mut(&mut x.0);
            let r0 = Vector3::new(xs[0], xs[1], xs[2]);
            let v0 = Vector3::new(xs[3], xs[4], xs[5]);
            let mut y: [f64; ATT_DIM] = xs[6..].try_into().expect("attitude part");

            // Orbit stage 1 (also the predictor's acceleration).
            let c0 = dcm_rows_from_quat(&[y[0], y[1], y[2], y[3]]);
            let (a0, f0) = self.orbit_accel(&tc0.terms, &r0, &c0, u);
            let predict = |tau: f64| r0 + v0 * tau + a0 * (0.5 * tau * tau);

            // Attitude sub-steps; the quaternion at the orbit step's midpoint and end.
            let mut ac0 = self.attitude_context(tc0.dg_sin_cos, &r0, &f0);
            let mut q_mid = [0.0; 4];
            for (j, slot) in buffer.iter_mut().enumerate() {
                let tm = (j as f64 + 0.5) * hs;
                let te = if j + 1 == m { hb } else { (j + 1) as f64 * hs };
                let dg_m = rotate(tc0.dg_sin_cos, rot[2 * j + 1]);
                let dg_e = rotate(tc0.dg_sin_cos, rot[2 * j + 2]);
                let acm = self.attitude_context_at(t0 + tm, dg_m, &predict(tm));
                let ace = self.attitude_context_at(t0 + te, dg_e, &predict(te));
                self.attitude_rk4([&ac0, &acm, &ace], &mut y, hs, u);
                *slot = y;
                if 2 * (j + 1) == m {
                    q_mid = [y[0], y[1], y[2], y[3]];
                }
                ac0 = ace;
            }

            // Orbit stages 2–4 with the attitude at their times.
            let tch = self.time_context(t0 + 0.5 * hb);
            let tc1 = self.time_context(t1);
            let c_mid = dcm_rows_from_quat(&q_mid);
            let c_end = dcm_rows_from_quat(&[y[0], y[1], y[2], y[3]]);
            let hh = 0.5 * hb;
            let (r2, v2) = (r0 + v0 * hh, v0 + a0 * hh);
            let (a2, _) = self.orbit_accel(&tch.terms, &r2, &c_mid, u);
            let (r3, v3) = (r0 + v2 * hh, v0 + a2 * hh);
            let (a3, _) = self.orbit_accel(&tch.terms, &r3, &c_mid, u);
            let (r4, v4) = (r0 + v3 * hb, v0 + a3 * hb);
            let (a4, _) = self.orbit_accel(&tc1.terms, &r4, &c_end, u);
            let h6 = hb / 6.0;
            let r1 = r0 + (v0 + (v2 + v3) * 2.0 + v4) * h6;
            let v1 = v0 + (a0 + (a2 + a3) * 2.0 + a4) * h6;

            // Observe every sub-step: position and velocity from the cubic Hermite
            // interpolant of the orbit step's end points, exact at its end.
            for (j, slot) in buffer.iter().enumerate() {
                let (t, r, v) = if j + 1 == m {
                    (t1, r1, v1)
                } else {
                    let s = (j + 1) as f64 / m as f64;
                    let (r, v) = hermite(&r0, &v0, &r1, &v1, hb, s);
                    (t0 + (j + 1) as f64 * hs, r, v)
                };
                let xs = as_array_mut(&mut x.0);
                xs[..3].copy_from_slice(r.as_slice());
                xs[3..6].copy_from_slice(v.as_slice());
                xs[6..].copy_from_slice(slot);
                observe(t, x);
            }
            tc0 = tc1;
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

/// `(sin(α + β), cos(α + β))` from `(sin α, cos α)` and `(sin β, cos β)`.
#[inline(always)]
fn rotate(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.1 + a.1 * b.0, a.1 * b.1 - a.0 * b.0)
}

/// Cubic Hermite interpolation over a step of length `h` with end points `(r0, v0)` and
/// `(r1, v1)`: position and velocity at the fraction `s` of the step.
#[inline]
fn hermite(
    r0: &Vector3<f64>,
    v0: &Vector3<f64>,
    r1: &Vector3<f64>,
    v1: &Vector3<f64>,
    h: f64,
    s: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let (s2, s3) = (s * s, s * s * s);
    let r = r0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + v0 * (h * (s3 - 2.0 * s2 + s))
        + r1 * (3.0 * s2 - 2.0 * s3)
        + v1 * (h * (s3 - s2));
    let v = (r1 - r0) * ((6.0 * s - 6.0 * s2) / h)
        + v0 * (3.0 * s2 - 4.0 * s + 1.0)
        + v1 * (3.0 * s2 - 2.0 * s);
    (r, v)
}

/// The state's components as an array.
#[inline(always)]
fn as_array(x: &StateVec) -> &[f64; TRUTH_DIM] {
    &x.data.0[0]
}

/// The state's components as a mutable array.
#[inline(always)]
fn as_array_mut(x: &mut StateVec) -> &mut [f64; TRUTH_DIM] {
    &mut x.data.0[0]
}

/// Specific orbital energy `v²/2 − μ/r` (J/kg).
pub fn orbital_energy(x: &TruthState) -> f64 {
    0.5 * x.v().norm_squared() - MU_EARTH / x.r().norm()
}

/// Specific orbital angular momentum `r × v` (m²/s).
pub fn orbital_angular_momentum(x: &TruthState) -> Vector3<f64> {
    x.r().cross(&x.v())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::quat_rate;
    use crate::forces::two_body;
    use crate::precession::j2000_to_mean_of_epoch;
    use crate::time::{gmst_rad, parse_utc};

    fn model(pert: PerturbationConfig, att: AttitudeLoopConfig) -> TruthModel {
        let e = parse_utc("2017-03-20T00:00:00Z").unwrap();
        let table = SunMoonTable::new(e, 3.0 * 86_400.0, 3600.0, j2000_to_mean_of_epoch(&e));
        TruthModel::new(
            &SpacecraftConfig::default(),
            &pert,
            &att,
            &IntegratorConfig::default(),
            Arc::new(table),
            gmst_rad(&e),
            0.3,
        )
    }

    /// The vector field written with generic matrix algebra, straight from eq. 1 and the
    /// public inner-loop evaluation.
    fn reference(m: &TruthModel, t: f64, x: &StateVec, u: &ThrustInput) -> StateVec {
        let xs = TruthState(*x);
        let (r, v, q, w, wheels, xd) = (xs.r(), xs.v(), xs.q(), xs.omega(), xs.wheels(), xs.xd());
        let c_pg = dcm_from_quat(&q);
        let sun = m.ephemeris.sun(t);
        let moon = m.ephemeris.moon(t);
        let pert = m.perturbations.eval(t, &r, &sun, &moon);
        let acc = two_body(&r) + pert.accel + c_pg.transpose() * u.force_p / m.mass;
        let c = &m.perturbations.config;
        let mut tau = u.torque_p;
        if c.srp_torque {
            tau += m.centre_of_pressure.cross(&(c_pg * pert.srp_force));
        }
        if c.gravity_gradient {
            let rn = r.norm();
            let rp = c_pg * (r / rn);
            tau += 3.0 * MU_EARTH / (rn * rn * rn) * rp.cross(&(m.inertia * rp));
        }
        let il = m.inner.eval(
            &c_pg,
            &w,
            &wheels,
            &xd,
            &m.nominal.c_dg(t),
            &m.nominal.omega_d(),
            &m.inertia,
            m.js,
        );
        let h = m.inertia * w + m.js * wheels;
        let wdot = m.inertia_inv * (-w.cross(&h) - m.js * il.eta + tau);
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

    /// A deterministic pseudo-random number in [−1, 1).
    fn noise(k: &mut u64) -> f64 {
        *k = k
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((*k >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn vector_field_equals_the_generic_formulation() {
        let all = PerturbationConfig {
            j22: true,
            gravity_gradient: true,
            ..PerturbationConfig::default()
        };
        let off = AttitudeLoopConfig {
            enabled: false,
            ..AttitudeLoopConfig::default()
        };
        let cases = [
            (PerturbationConfig::default(), AttitudeLoopConfig::default()),
            (all.clone(), AttitudeLoopConfig::default()),
            (all, off),
            (PerturbationConfig::none(), AttitudeLoopConfig::default()),
        ];
        let mut seed = 7;
        for (pert, att) in cases {
            let m = model(pert, att);
            for k in 0..200 {
                let t = 1000.0 + 1234.5 * k as f64;
                let init = InitialStateConfig {
                    j2_equilibrium: false,
                    position_offset_hill_m: [1e4 * noise(&mut seed), 2e4 * noise(&mut seed), 0.0],
                    velocity_offset_hill_m_s: [noise(&mut seed), noise(&mut seed), 0.0],
                    attitude_error_deg: [
                        noise(&mut seed),
                        noise(&mut seed),
                        5.0 * noise(&mut seed),
                    ],
                    rate_error_rad_s: [1e-3 * noise(&mut seed), 1e-3 * noise(&mut seed), 0.0],
                    wheel_speed_rad_s: [10.0 * noise(&mut seed), noise(&mut seed), 0.0],
                };
                let mut x = m.initial_state(&init).0;
                // Put every other sample at the nominal station at time t, which in this eclipse
                // season passes the umbra and penumbra near local midnight.
                if k % 2 == 0 {
                    let sun = m.ephemeris.sun(t);
                    let r = -sun.normalize() * geo_radius()
                        + Vector3::new(0.0, 0.0, 6.4e6 * noise(&mut seed));
                    x.fixed_rows_mut::<3>(0).copy_from(&r);
                }
                for i in 0..6 {
                    x[16 + i] = 1e-5 * noise(&mut seed);
                }
                let u = if k % 3 == 0 {
                    ThrustInput::default()
                } else {
                    ThrustInput {
                        force_p: Vector3::new(0.01, -0.1, 0.05),
                        torque_p: Vector3::new(1e-3, 2e-4, -5e-4),
                    }
                };
                let fast = m.derivative(t, &x, &u);
                let slow = reference(&m, t, &x, &u);
                for (lo, len) in [(0, 3), (3, 3), (6, 4), (10, 3), (13, 3), (16, 6)] {
                    let a = fast.rows(lo, len);
                    let b = slow.rows(lo, len);
                    let err = (a - b).norm();
                    assert!(
                        err <= 1e-12 * b.norm() + 1e-300,
                        "rows {lo}..{}: {a} vs {b} (k = {k})",
                        lo + len
                    );
                }
            }
        }
    }

    #[test]
    fn avx_and_generic_segments_are_bit_identical() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            for single_rate in [false, true] {
                let mut m = model(PerturbationConfig::default(), AttitudeLoopConfig::default());
                m.single_rate = single_rate;
                let init = InitialStateConfig {
                    j2_equilibrium: false,
                    attitude_error_deg: [0.1, -0.1, 0.2],
                    ..Default::default()
                };
                let u = m.drive(&ThrustInput {
                    force_p: Vector3::new(0.01, -0.1, 0.05),
                    torque_p: Vector3::new(1e-3, 2e-4, -5e-4),
                });
                let (mut x, mut y) = (m.initial_state(&init), m.initial_state(&init));
                let (mut bx, mut by) = (Vec::new(), Vec::new());
                let (mut ox, mut oy) = (Vec::new(), Vec::new());
                m.segment_body(
                    &mut x,
                    0.0,
                    7_000.3,
                    &u,
                    &mut bx,
                    &mut |_, s: &TruthState| ox.push(s.0),
                );
                // SAFETY: AVX was detected above.
                unsafe {
                    m.segment_avx(
                        &mut y,
                        0.0,
                        7_000.3,
                        &u,
                        &mut by,
                        &mut |_, s: &TruthState| oy.push(s.0),
                    )
                };
                assert_eq!(ox, oy);
                assert_eq!(x.0, y.0);
            }
        }
    }
}
