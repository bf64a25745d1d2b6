//! The spacecraft of the paper (§II, §III-D) and its boom-thruster geometry (eq. 2–4).
//!
//! Four thrusters on two gimbaled boom assemblies on the anti-nadir face: thrusters 1, 2 on the
//! north assembly `n`, 3, 4 on the south assembly `s`. Assembly frames `C_np = C3(π)`,
//! `C_sp = C1(π) C3(π)`; thruster frames `C_ip = C1(δ_i) C2(β_a) C3(α_a) C_ap`. In its own frame
//! thruster `i` pushes the spacecraft with `f_i^i = −f [sin γ_a, 0, cos γ_a]` (eq. 2). The cant
//! angles δ_i and the nominal gimbal angle γ̄ are *derived* here so that, at nominal angles,
//! every thrust line passes through the centre of mass (zero torque).

use crate::error::{require_finite, require_non_negative, require_positive, ConfigError};
use crate::rotation::{c1, c2, c3, skew};
use nalgebra::{Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Solar-radiation-pressure properties (docs/architecture.md §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SrpConfig {
    /// Solar radiation pressure constant at 1 AU, `C_srp` (N/m²).
    pub c_srp_n_m2: f64,
    /// Surface reflectance `c_refl` (force factor `1 + c_refl`).
    pub reflectance: f64,
    /// Sun-facing area `S_facing` (m²).
    pub facing_area_m2: f64,
    /// Centre of pressure relative to the centre of mass, body frame (m). **Assumption**: the
    /// paper cites a textbook formula without giving the offset.
    pub centre_of_pressure_m: [f64; 3],
    /// Area behind the SRP *torque* (m²): the torque is `r_cp × F` with `F` the SRP force of
    /// this area (same pressure, reflectance and Sun direction as the orbit's force). Absent:
    /// `facing_area_m2`, one force for orbit and attitude (geokeep's default). The paper
    /// computes its torque from the textbook formula of de Ruiter, Damaren and Forbes (2013,
    /// p. 229) "assuming a mean surface area of 200 m²" while its force uses the facing area:
    /// `torque_area_m2 = 200` is that reading.
    pub torque_area_m2: Option<f64>,
}

impl Default for SrpConfig {
    fn default() -> Self {
        Self {
            c_srp_n_m2: 4.5e-6,
            reflectance: 0.6,
            facing_area_m2: 37.5,
            centre_of_pressure_m: [0.1, 0.1, 0.5],
            torque_area_m2: None,
        }
    }
}

/// Mass properties and thruster layout. `Default` is the paper's satellite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpacecraftConfig {
    /// Spacecraft mass `m` (kg).
    pub mass_kg: f64,
    /// Principal moments of inertia of the spacecraft about its centre of mass in `F_p`
    /// (kg m²). **Assumption** (the paper gives none): a 3880 kg, 2.5 m cube bus and two 60 kg
    /// 2.5 × 7.5 m wings along ±p3.
    pub inertia_kg_m2: [f64; 3],
    /// Reaction-wheel mass (kg); three wheels with axes along p1, p2, p3.
    pub wheel_mass_kg: f64,
    /// Reaction-wheel radius (m).
    pub wheel_radius_m: f64,
    /// Reaction-wheel height (m); enters only the transverse inertia, reported for completeness.
    pub wheel_height_m: f64,
    /// Speed limit of each wheel (rad/s), against which a run's wheel speeds and their trend
    /// are judged. **Assumption** (the paper gives none): 6000 rpm, the top speed of common
    /// GEO-class wheels (e.g. Honeywell HR16, Rockwell Collins RSI 68).
    pub wheel_max_speed_rad_s: f64,
    /// Largest torque of each wheel `J_s |η|` (N m); absent: unlimited, as in the paper. The
    /// inner loop saturates its command there (the linear model does not know the limit).
    /// A GEO-class wheel gives 0.1–0.2 N m (Honeywell HR16 data sheet: 0.1 N m, 0.2 N m in
    /// its high-torque option).
    pub wheel_max_torque_nm: Option<f64>,
    /// On-off thrust of each thruster `f_max` (N).
    pub f_max_n: f64,
    /// Attachment point of the north assembly relative to the centre of mass, `r_p^{a_n c}` (m).
    pub assembly_base_north_m: [f64; 3],
    /// Attachment point of the south assembly relative to the centre of mass, `r_p^{a_s c}` (m).
    pub assembly_base_south_m: [f64; 3],
    /// Thruster points relative to their assembly base, resolved in the assembly frame:
    /// `r_n^{q1 a_n}`, `r_n^{q2 a_n}`, `r_s^{q3 a_s}`, `r_s^{q4 a_s}` (m). (The paper's
    /// "r_s^{q2 a_s}" is a typo for q3.)
    pub thruster_offsets_m: [[f64; 3]; 4],
    /// Fixed assembly gimbal angles α_a for (north, south) (deg); the paper uses 0.
    pub alpha_deg: [f64; 2],
    /// Fixed assembly gimbal angles β_a for (north, south) (deg); the paper uses 0.
    pub beta_deg: [f64; 2],
    /// Solar radiation pressure model parameters.
    pub srp: SrpConfig,
}

impl Default for SpacecraftConfig {
    fn default() -> Self {
        Self {
            mass_kg: 4000.0,
            inertia_kg_m2: [7700.0, 7700.0, 4100.0],
            wheel_mass_kg: 20.0,
            wheel_radius_m: 0.75,
            wheel_height_m: 0.2,
            wheel_max_speed_rad_s: 6000.0 * std::f64::consts::TAU / 60.0,
            wheel_max_torque_nm: None,
            f_max_n: 0.1,
            assembly_base_north_m: [-2.0, 0.0, 0.75],
            assembly_base_south_m: [-2.0, 0.0, -0.75],
            thruster_offsets_m: [
                [0.0, 0.75, 1.5],
                [0.0, -0.75, 1.5],
                [0.0, 0.75, 1.5],
                [0.0, -0.75, 1.5],
            ],
            alpha_deg: [0.0, 0.0],
            beta_deg: [0.0, 0.0],
            srp: SrpConfig::default(),
        }
    }
}

impl SpacecraftConfig {
    /// Checks every field; `prefix` is the TOML path of this table (e.g. `"spacecraft"`).
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let f = |name: &str| format!("{prefix}.{name}");
        require_positive(&f("mass_kg"), self.mass_kg)?;
        for (i, j) in self.inertia_kg_m2.iter().enumerate() {
            require_positive(&format!("{prefix}.inertia_kg_m2[{i}]"), *j)?;
        }
        let [a, b, c] = self.inertia_kg_m2;
        if a + b < c || b + c < a || a + c < b {
            return Err(ConfigError::invalid(
                f("inertia_kg_m2"),
                format!("{:?}", self.inertia_kg_m2),
                "violates the triangle inequality of principal moments",
            ));
        }
        require_positive(&f("wheel_mass_kg"), self.wheel_mass_kg)?;
        require_positive(&f("wheel_radius_m"), self.wheel_radius_m)?;
        require_positive(&f("wheel_height_m"), self.wheel_height_m)?;
        require_positive(&f("wheel_max_speed_rad_s"), self.wheel_max_speed_rad_s)?;
        if let Some(t) = self.wheel_max_torque_nm {
            require_positive(&f("wheel_max_torque_nm"), t)?;
        }
        require_positive(&f("f_max_n"), self.f_max_n)?;
        require_finite(&f("assembly_base_north_m"), &self.assembly_base_north_m)?;
        require_finite(&f("assembly_base_south_m"), &self.assembly_base_south_m)?;
        for (i, o) in self.thruster_offsets_m.iter().enumerate() {
            require_finite(&format!("{prefix}.thruster_offsets_m[{i}]"), o)?;
        }
        require_finite(&f("alpha_deg"), &self.alpha_deg)?;
        require_finite(&f("beta_deg"), &self.beta_deg)?;
        let s = format!("{prefix}.srp");
        require_non_negative(&format!("{s}.c_srp_n_m2"), self.srp.c_srp_n_m2)?;
        require_non_negative(&format!("{s}.reflectance"), self.srp.reflectance)?;
        if self.srp.reflectance > 1.0 {
            return Err(ConfigError::invalid(
                format!("{s}.reflectance"),
                self.srp.reflectance,
                "must be in [0, 1]",
            ));
        }
        require_non_negative(&format!("{s}.facing_area_m2"), self.srp.facing_area_m2)?;
        require_finite(
            &format!("{s}.centre_of_pressure_m"),
            &self.srp.centre_of_pressure_m,
        )?;
        if let Some(a) = self.srp.torque_area_m2 {
            require_positive(&format!("{s}.torque_area_m2"), a)?;
            // The torque's force is the orbit's force scaled by the ratio of the areas.
            require_positive(&format!("{s}.facing_area_m2"), self.srp.facing_area_m2)?;
        }
        // The geometry must admit a torque-free nominal angle for every thruster.
        Geometry::try_new(self, prefix).map(|_| ())
    }

    /// Axial inertia of one wheel, ½ m r² (kg m²).
    pub fn wheel_axial_inertia(&self) -> f64 {
        0.5 * self.wheel_mass_kg * self.wheel_radius_m * self.wheel_radius_m
    }
}

/// Number of thrusters.
pub const N_THRUSTERS: usize = 4;

/// Which boom assembly thruster `i` (0-based) is mounted on: 0 = north (thrusters 1, 2),
/// 1 = south (thrusters 3, 4).
pub const fn assembly_of(i: usize) -> usize {
    i / 2
}

/// The derived thruster geometry: frames, points, cant and nominal gimbal angles, and the
/// constant input matrices `B_i^f`, `B_i^τ` of §III-B.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// `C_ip` for each thruster (thruster frame from body frame).
    pub c_ip: [Matrix3<f64>; N_THRUSTERS],
    /// Thruster points relative to the centre of mass, body frame, `r_p^{q_i c}` (m).
    pub points: [Vector3<f64>; N_THRUSTERS],
    /// Cant angles δ_i (rad), derived.
    pub cant: [f64; N_THRUSTERS],
    /// Nominal (torque-free) gimbal angle γ̄ of each thruster (rad), derived.
    pub gamma_nominal: [f64; N_THRUSTERS],
    /// `B_i^f = C_ipᵀ [−e1, −e3]` (3×2): `f_p^i = B_i^f u_i`, `u_i = [sin γ f, cos γ f]`.
    pub b_force: [SMatrix<f64, 3, 2>; N_THRUSTERS],
    /// `B_i^τ = r_p^{q_i c ×} B_i^f` (3×2).
    pub b_torque: [SMatrix<f64, 3, 2>; N_THRUSTERS],
    /// `f_max` (N).
    pub f_max: f64,
}

impl Geometry {
    /// Derives the geometry from a spacecraft description (see the module docs).
    ///
    /// # Panics
    /// If the configuration has no torque-free nominal angle; [`SpacecraftConfig::validate`]
    /// reports that case as an error first.
    pub fn new(sc: &SpacecraftConfig) -> Self {
        Self::try_new(sc, "spacecraft").expect("spacecraft geometry was validated")
    }

    fn try_new(sc: &SpacecraftConfig, prefix: &str) -> Result<Self, ConfigError> {
        let c_ap = [c3(PI), c1(PI) * c3(PI)];
        let bases = [
            Vector3::from(sc.assembly_base_north_m),
            Vector3::from(sc.assembly_base_south_m),
        ];
        let mut g = Geometry {
            c_ip: [Matrix3::zeros(); N_THRUSTERS],
            points: [Vector3::zeros(); N_THRUSTERS],
            cant: [0.0; N_THRUSTERS],
            gamma_nominal: [0.0; N_THRUSTERS],
            b_force: [SMatrix::zeros(); N_THRUSTERS],
            b_torque: [SMatrix::zeros(); N_THRUSTERS],
            f_max: sc.f_max_n,
        };
        for i in 0..N_THRUSTERS {
            let a = assembly_of(i);
            // Gimbal at the base rotates the whole boom: C_{a'p} = C2(β) C3(α) C_ap.
            let c_base =
                c2(sc.beta_deg[a].to_radians()) * c3(sc.alpha_deg[a].to_radians()) * c_ap[a];
            let r = bases[a] + c_base.transpose() * Vector3::from(sc.thruster_offsets_m[i]);
            let rn = r.norm();
            if rn < 1e-9 {
                return Err(ConfigError::invalid(
                    format!("{prefix}.thruster_offsets_m[{i}]"),
                    format!("{:?}", sc.thruster_offsets_m[i]),
                    "puts the thruster at the centre of mass",
                ));
            }
            // Torque-free: the thrust on the spacecraft points from the thruster to the CoM.
            let dir = c_base * (-r / rn);
            // C1(δ) dir must equal −[sin γ, 0, cos γ] with cos γ > 0.
            if dir.z >= 0.0 {
                return Err(ConfigError::invalid(
                    format!("{prefix}.thruster_offsets_m[{i}]"),
                    format!("{:?}", sc.thruster_offsets_m[i]),
                    "no torque-free nominal gimbal angle (thrust would point into the bus)",
                ));
            }
            let delta = (-dir.y / dir.z).atan();
            let gamma = (-dir.x).atan2((dir.y * dir.y + dir.z * dir.z).sqrt());
            let c_ip = c1(delta) * c_base;
            let mut bf = SMatrix::<f64, 3, 2>::zeros();
            bf.set_column(0, &(-(c_ip.transpose() * Vector3::x())));
            bf.set_column(1, &(-(c_ip.transpose() * Vector3::z())));
            g.c_ip[i] = c_ip;
            g.points[i] = r;
            g.cant[i] = delta;
            g.gamma_nominal[i] = gamma;
            g.b_force[i] = bf;
            g.b_torque[i] = skew(&r) * bf;
        }
        Ok(g)
    }

    /// Force on the spacecraft in `F_p` of thruster `i` firing at `thrust` N with gimbal angle
    /// `gamma` (eq. 2–3): `f_p^i = C_ipᵀ f_i^i`.
    pub fn force(&self, i: usize, thrust: f64, gamma: f64) -> Vector3<f64> {
        let (s, c) = gamma.sin_cos();
        self.b_force[i] * nalgebra::Vector2::new(s * thrust, c * thrust)
    }

    /// Torque about the centre of mass in `F_p` of the same firing (eq. 4): `r_p^{q_i c ×} f_p^i`.
    pub fn torque(&self, i: usize, thrust: f64, gamma: f64) -> Vector3<f64> {
        self.points[i].cross(&self.force(i, thrust, gamma))
    }

    /// The paper's NSSK factor `1 / (cos δ_i cos γ̄)` (§III-D), for thruster `i`.
    pub fn nssk_factor(&self, i: usize) -> f64 {
        1.0 / (self.cant[i].cos() * self.gamma_nominal[i].cos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_validate() {
        SpacecraftConfig::default().validate("spacecraft").unwrap();
        assert!((SpacecraftConfig::default().wheel_axial_inertia() - 5.625).abs() < 1e-12);
    }
}
