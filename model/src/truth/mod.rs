//! The nonlinear truth (paper eq. 1a–1d, 2–4): orbit in the inertial frame, rigid body with
//! three wheels, the inner-loop attitude controller and its observer, and a fixed-step RK4
//! integrator (multi-rate by default, see [`IntegratorConfig`]) that stops exactly at every
//! thruster switch time.
//!
//! State (22): `r_g (3), v_g (3), q_pg (4, vector part first), ω_p^{pg} (3), γ̇ (3), x̂_d (6)`
//! ([`StateLayout::TRUTH`]).
//!
//! The parts: `config` (integration settings, initial deviation), `nominal` (the nominal orbit
//! and desired attitude), `state` (the state and its layout), `knowledge` (the inner loop's
//! attitude knowledge when it is not exact), `field` (the vector field), `integrator` (RK4
//! through the switch times) and `exponential` (the exponential integrator of the attitude
//! part); this module assembles the model and exports the public items of
//! all of them.

mod config;
mod exponential;
mod field;
mod integrator;
pub use integrator::hermite;
mod knowledge;
mod nominal;
mod state;

pub use self::config::{AttitudeMethod, InitialStateConfig, IntegratorConfig};
pub use self::field::{ThrustInput, TimeContext};
pub use self::knowledge::AttitudeKnowledge;
pub use self::nominal::NominalOrbit;
pub use self::state::{
    idx, orbital_angular_momentum, orbital_energy, StateLayout, StateVec, TruthState, TRUTH_DIM,
};
pub use crate::firing::Firing;

use crate::attitude::{quat_from_dcm, AttitudeLoopConfig, InnerLoop};
use crate::earth_of_date::EarthOfDate;
use crate::ephemeris::SunMoonTable;
use crate::forces::{OrbitPerturbations, PerturbationConfig, SrpModel};
use crate::rotation::{c1, c2, c3, small_angles_321};
use crate::spacecraft::{Geometry, SpacecraftConfig};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;
use std::sync::Arc;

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
    /// SRP centre of pressure relative to the CoM (m, body), scaled by
    /// `torque_area_m2 / facing_area_m2` when the torque has an area of its own (the torque
    /// `r_cp × F` is linear in both, so the lever carries the ratio).
    pub centre_of_pressure: Vector3<f64>,
    /// Maximum integration step of the attitude loop (s).
    pub step: f64,
    /// Maximum orbit step of the multi-rate scheme (s).
    pub orbit_step: f64,
    /// Integrate everything with `step` instead of the multi-rate scheme.
    pub single_rate: bool,
    /// How the multi-rate scheme steps the attitude part.
    pub attitude_method: AttitudeMethod,
    /// The inner loop's linear part for [`AttitudeMethod::Exponential`] (`None` when its
    /// eigenvalues are repeated; that method then steps by RK4 at 5 s).
    loop_modes: Option<Arc<exponential::LoopExponential>>,
    /// The continuous extension's points within an exponential step (every
    /// `integrator.observe_step_s`).
    dense_steps: Arc<Vec<exponential::DenseStep>>,
    /// A fixed rotation (body frame) of each thruster's force direction that the truth
    /// applies and the controller's geometry does not know (absent: none). The torque is
    /// `r_p^{q_i c ×}` of the rotated force.
    pub thruster_misalignment: Option<[Matrix3<f64>; crate::spacecraft::N_THRUSTERS]>,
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
        // The Earth of date over the ephemeris table's span, epoch, frame and node spacing.
        let of_date = pert.earth_of_date.then(|| {
            Arc::new(EarthOfDate::new(
                ephemeris.epoch(),
                ephemeris.end_s(),
                ephemeris.node_step_s(),
                ephemeris.frame(),
                gmst0,
            ))
        });
        let mut nominal = NominalOrbit::geostationary(gmst0 + station_longitude);
        nominal.of_date = of_date.clone();
        let inner = InnerLoop::new(att)
            .with_wheel_max_torque(sc.wheel_max_torque_nm.unwrap_or(f64::INFINITY));
        let loop_modes =
            exponential::LoopExponential::new(&inner, sc.inertia_kg_m2, sc.wheel_axial_inertia())
                .map(Arc::new);
        let dense_steps = Arc::new(loop_modes.as_ref().map_or_else(Vec::new, |m| {
            // Up to the longest exponential step the configuration allows, so that a model
            // whose step is changed after construction keeps its continuous extension.
            m.dense_steps(integ.observe_step_s, integ.step_s.max(300.0), nominal.rate)
        }));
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
                of_date,
            },
            ephemeris,
            inner,
            nominal,
            centre_of_pressure: Vector3::from(sc.srp.centre_of_pressure_m)
                * sc.srp
                    .torque_area_m2
                    .map_or(1.0, |a| a / sc.srp.facing_area_m2),
            step: integ.step_s,
            orbit_step: integ.orbit_step_s,
            single_rate: integ.single_rate,
            attitude_method: integ.attitude_method,
            loop_modes,
            dense_steps,
            thruster_misalignment: None,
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
        x.fixed_rows_mut::<3>(idx::R).copy_from(&r);
        x.fixed_rows_mut::<3>(idx::V).copy_from(&v);
        for i in 0..4 {
            x[idx::Q + i] = q[i];
        }
        x.fixed_rows_mut::<3>(idx::OMEGA).copy_from(&omega);
        x.fixed_rows_mut::<3>(idx::WHEEL).copy_from(&wheels);
        TruthState(x)
    }

    /// Net thrust of the given firings that are on at time `t`, through the misalignment
    /// when there is one ([`TruthModel::thruster_misalignment`]).
    pub fn thrust_at(&self, firings: &[Firing], t: f64) -> ThrustInput {
        let mut out = ThrustInput::default();
        for f in firings {
            if f.t_on <= t && t < f.t_off {
                match &self.thruster_misalignment {
                    None => {
                        out.force_p += self.geometry.force(f.thruster, f.thrust, f.gamma);
                        out.torque_p += self.geometry.torque(f.thruster, f.thrust, f.gamma);
                    }
                    Some(rot) => {
                        let force =
                            rot[f.thruster] * self.geometry.force(f.thruster, f.thrust, f.gamma);
                        out.force_p += force;
                        out.torque_p += self.geometry.points[f.thruster].cross(&force);
                    }
                }
            }
        }
        out
    }

    /// The thrust torque of the given firings at `t` on the nominal geometry (no
    /// misalignment): what the inner loop's feed-forward knows of them.
    pub fn known_thrust_torque(&self, firings: &[Firing], t: f64) -> Vector3<f64> {
        let mut out = Vector3::zeros();
        for f in firings {
            if f.t_on <= t && t < f.t_off {
                out += self.geometry.torque(f.thruster, f.thrust, f.gamma);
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

    /// The disturbance torque in `F_p` at the nominal state at `t`: SRP at the nominal
    /// position with the body on the desired attitude (`C_pg = C_dg`). Gravity gradient
    /// vanishes there (nadir pointing with principal axes); its first-order term in the
    /// attitude error is not modelled.
    pub fn nominal_disturbance_torque(&self, t: f64) -> Vector3<f64> {
        let (rn, _) = self.nominal.position_velocity(t);
        let (sun, moon) = self.ephemeris.sun_moon(t);
        let p = self.perturbations.eval(t, &rn, &sun, &moon);
        self.nominal_srp_torque(t, &p.srp_force)
    }

    /// [`TruthModel::nominal_disturbance_torque`] from the SRP force (`g`) already evaluated at
    /// the nominal position.
    pub fn nominal_srp_torque(&self, t: f64, srp_force_g: &Vector3<f64>) -> Vector3<f64> {
        if !self.perturbations.config.srp_torque {
            return Vector3::zeros();
        }
        self.centre_of_pressure
            .cross(&(self.nominal.c_dg(t) * srp_force_g))
    }

    /// Latitude, station-relative longitude and attitude error at `t`. With the Earth of date
    /// the latitude is over the true equator of date and the longitude in the true-of-date
    /// Earth-fixed frame.
    pub fn observables(&self, t: f64, x: &TruthState) -> Observables {
        let r = match self.nominal.of_date_at(t) {
            None => x.r(),
            Some(e) => e * x.r(),
        };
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

#[cfg(test)]
mod testing {
    use super::*;
    use crate::precession::j2000_to_mean_of_epoch;
    use crate::time::{gmst_rad, parse_utc};

    /// The default spacecraft over three days from 2017-03-20 (eclipse season), station at
    /// longitude 0.3 rad, default integrator.
    pub(super) fn model(pert: PerturbationConfig, att: AttitudeLoopConfig) -> TruthModel {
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
}
