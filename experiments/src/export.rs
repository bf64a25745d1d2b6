//! `geokeep model export`: every matrix of the linear model (paper eq. 7), the MPC weights
//! (eq. 10) and the DARE solution as one JSON object, so that others can check them
//! (docs/architecture.md §5). SI units; matrices as arrays of rows. And `geokeep ephemeris`:
//! the analytic Sun and Moon positions and the Earth's orientation of date at one epoch.

use crate::scenario::Scenario;
use geokeep_controllers::controller::ControllerError;
use geokeep_controllers::riccati::dare_fixed;
use geokeep_controllers::weights::MpcWeights;
use geokeep_model::error::Validate;
use geokeep_model::linear::{input_names, state_names, LinearModel};
use geokeep_model::spacecraft::N_THRUSTERS;
use nalgebra::{Dim, Matrix, RawStorage};
use serde_json::{json, Value};

/// A matrix as an array of rows.
fn rows<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::from((0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>()))
            .collect(),
    )
}

/// The export of [`model_export`], or the error that prevented it (a bad `dt`, invalid
/// weights, or a DARE without a stabilising solution).
pub fn try_model_export(
    scenario: &Scenario,
    weights: &MpcWeights,
    dt: f64,
) -> Result<Value, ControllerError> {
    weights.validate("weights")?;
    let truth = &scenario.truth;
    let lin = LinearModel::new(truth, dt)?;
    let q = weights.q_matrix();
    let r = weights.r_matrix(&lin.geometry);
    let (p, k) = dare_fixed(&lin.a_d, &lin.b_d, &q, &r)?;
    let mut out = base(scenario, weights, &lin, &q, &r);
    out["P"] = rows(&p);
    out["K_lqr"] = rows(&k);
    Ok(out)
}

/// One JSON object with keys `dt_s, n_rad_s, r_bar_m, state_names, input_names, A_c, B_c,
/// Bw_c, A_d, B_d, Bw_d, Q, R, P, K_lqr, thruster_points_m, thruster_force_dirs_nominal,
/// gamma_nominal_deg, cant_deg` (plus `mass_kg`, `inertia_kg_m2`, `wheel_inertia_kg_m2`,
/// `f_max_n`, `weights`, `quadrature_offsets_s`). Thruster points are relative to the centre of
/// mass in `F_p`; force directions are unit vectors in `F_p` at the nominal gimbal angle; `P`
/// solves the DARE of `(A_d, B_d, Q, R)` and `K_lqr` is its gain (`u = −K x`). If the DARE has
/// no stabilising solution, `P` and `K_lqr` are `null` and `dare_error` says why.
///
/// # Panics
/// If `dt` is not a positive finite number or `weights` fail validation (use
/// [`try_model_export`] to get these as errors).
pub fn model_export(scenario: &Scenario, weights: &MpcWeights, dt: f64) -> Value {
    if let Err(e) = weights.validate("weights") {
        panic!("model export: {e}");
    }
    let lin = match LinearModel::new(&scenario.truth, dt) {
        Ok(l) => l,
        Err(e) => panic!("model export: {e}"),
    };
    let q = weights.q_matrix();
    let r = weights.r_matrix(&lin.geometry);
    let mut out = base(scenario, weights, &lin, &q, &r);
    match dare_fixed(&lin.a_d, &lin.b_d, &q, &r) {
        Ok((p, k)) => {
            out["P"] = rows(&p);
            out["K_lqr"] = rows(&k);
        }
        Err(e) => {
            out["P"] = Value::Null;
            out["K_lqr"] = Value::Null;
            out["dare_error"] = Value::from(e.to_string());
        }
    }
    out
}

fn base(
    scenario: &Scenario,
    weights: &MpcWeights,
    lin: &LinearModel,
    q: &nalgebra::SMatrix<f64, 21, 21>,
    r: &nalgebra::SMatrix<f64, 8, 8>,
) -> Value {
    let g = &lin.geometry;
    let points: Vec<Vec<f64>> = g
        .points
        .iter()
        .map(|p| p.iter().copied().collect())
        .collect();
    let dirs: Vec<Vec<f64>> = (0..N_THRUSTERS)
        .map(|i| {
            g.force(i, 1.0, g.gamma_nominal[i])
                .iter()
                .copied()
                .collect()
        })
        .collect();
    json!({
        "scenario": scenario.config.scenario.name,
        "epoch_utc": scenario.config.scenario.epoch_utc,
        "dt_s": lin.dt,
        "n_rad_s": lin.n,
        "r_bar_m": lin.r_bar,
        "mass_kg": lin.mass,
        "inertia_kg_m2": rows(&lin.inertia),
        "wheel_inertia_kg_m2": lin.js,
        "f_max_n": g.f_max,
        "state_names": state_names().to_vec(),
        "input_names": input_names().to_vec(),
        "A_c": rows(&lin.a_c),
        "B_c": rows(&lin.b_c),
        "Bw_c": rows(&lin.bw_c),
        "A_d": rows(&lin.a_d),
        "B_d": rows(&lin.b_d),
        "Bw_d": rows(&lin.bw_d),
        "Q": rows(q),
        "R": rows(r),
        "weights": serde_json::to_value(weights).expect("weights serialise"),
        "quadrature_offsets_s": lin.quadrature_offsets(),
        "thruster_points_m": points,
        "thruster_force_dirs_nominal": dirs,
        "gamma_nominal_deg": g.gamma_nominal.iter().map(|v| v.to_degrees()).collect::<Vec<_>>(),
        "cant_deg": g.cant.iter().map(|v| v.to_degrees()).collect::<Vec<_>>(),
    })
}

/// `geokeep ephemeris`'s object at `epoch`: the analytic Sun and Moon positions (geocentric,
/// J2000, m) and the Earth's orientation of date that the truth uses (the command's help lists
/// every field).
pub fn ephemeris_export(epoch: &hifitime::Epoch) -> Value {
    use geokeep_model::earth_of_date::EarthOrientation;
    let (sun, moon) = geokeep_model::ephemeris::sun_moon_j2000(epoch);
    let earth = EarthOrientation::at(epoch);
    json!({
        "epoch_utc": geokeep_model::time::format_utc(epoch),
        "frame": "J2000",
        "sun_m": [sun.x, sun.y, sun.z],
        "moon_m": [moon.x, moon.y, moon.z],
        "earth": {
            "gmst_rad": earth.gmst_rad,
            "gast_rad": earth.gast_rad,
            "equation_of_equinoxes_rad": earth.equation_of_equinoxes_rad,
            "nutation_dpsi_rad": earth.nutation_dpsi_rad,
            "nutation_deps_rad": earth.nutation_deps_rad,
            "mean_obliquity_rad": earth.mean_obliquity_rad,
            "precession_matrix": rows(&earth.precession),
            "nutation_matrix": rows(&earth.nutation),
            "precession_nutation_matrix": rows(&earth.precession_nutation),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn export_has_every_key_and_consistent_shapes() {
        let cfg = Config::builtin("paper").unwrap().check().unwrap();
        let sc = Scenario::new(&cfg, 86_400.0);
        let v = model_export(&sc, &MpcWeights::default(), 3600.0);
        for key in [
            "dt_s",
            "n_rad_s",
            "r_bar_m",
            "state_names",
            "input_names",
            "A_c",
            "B_c",
            "Bw_c",
            "A_d",
            "B_d",
            "Bw_d",
            "Q",
            "R",
            "P",
            "K_lqr",
            "thruster_points_m",
            "thruster_force_dirs_nominal",
            "gamma_nominal_deg",
            "cant_deg",
        ] {
            assert!(!v[key].is_null(), "missing {key}");
        }
        let shape = |k: &str| {
            let a = v[k].as_array().unwrap();
            (a.len(), a[0].as_array().unwrap().len())
        };
        assert_eq!(shape("A_c"), (21, 21));
        assert_eq!(shape("B_d"), (21, 8));
        assert_eq!(shape("Bw_d"), (21, 3));
        assert_eq!(shape("P"), (21, 21));
        assert_eq!(shape("K_lqr"), (8, 21));
        assert_eq!(shape("R"), (8, 8));
        assert_eq!(v["state_names"].as_array().unwrap().len(), 21);
        assert_eq!(v["input_names"][0], "u1_sin_N");
        // Rows, not columns: A_c[0][3] = ∂(dδr_1/dt)/∂δṙ_1 = 1.
        assert_eq!(v["A_c"][0][3], 1.0);
        let g = v["gamma_nominal_deg"][0].as_f64().unwrap();
        assert!((g - 40.14).abs() < 0.01, "{g}");
        assert!(v["cant_deg"][0].as_f64().unwrap().abs() > 18.0);
        // Nominal force directions are unit vectors towards the centre of mass.
        for i in 0..4 {
            let d: Vec<f64> =
                serde_json::from_value(v["thruster_force_dirs_nominal"][i].clone()).unwrap();
            let p: Vec<f64> = serde_json::from_value(v["thruster_points_m"][i].clone()).unwrap();
            let pn = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            for c in 0..3 {
                assert!((d[c] + p[c] / pn).abs() < 1e-12);
            }
        }
        let t = try_model_export(&sc, &MpcWeights::default(), 3600.0).unwrap();
        assert_eq!(t["P"], v["P"]);
        assert!(try_model_export(&sc, &MpcWeights::default(), -1.0).is_err());
    }
}
