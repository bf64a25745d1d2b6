//! `geokeep model export` and `geokeep qp-sample` end to end.

use geokeep_qp::QpProblem;
use std::process::Command;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(args)
        .output()
        .unwrap()
}

fn matrix(v: &serde_json::Value) -> Vec<Vec<f64>> {
    serde_json::from_value(v.clone()).unwrap()
}

/// The stage-wise form of a sampled QP, simulated from its own fields at the dense `x_opt`:
/// its objective is the dense one plus `objective_offset`, and its soft rows hold.
fn check_stagewise(v: &serde_json::Value) {
    use nalgebra::{DMatrix, DVector};
    let sw = &v["stagewise"];
    let mat = |key: &serde_json::Value| -> DMatrix<f64> {
        let rows = matrix(key);
        let (r, c) = (rows.len(), rows.first().map_or(0, Vec::len));
        DMatrix::from_fn(r, c, |i, j| rows[i][j])
    };
    let vecf =
        |key: &serde_json::Value| -> Vec<f64> { serde_json::from_value(key.clone()).unwrap() };
    let (a, b, r) = (mat(&sw["A"]), mat(&sw["B"]), mat(&sw["R"]));
    let qs: Vec<DMatrix<f64>> = sw["Q"].as_array().unwrap().iter().map(mat).collect();
    let n = qs.len();
    let (nx, nu) = (a.nrows(), b.ncols());
    assert_eq!((n, nx, nu), (15, 21, 8));
    let z = DVector::from_vec(vecf(&v["x_opt"]));
    let f = DVector::from_vec(vecf(&sw["f"]));
    let forcing: Vec<Vec<f64>> = matrix(&sw["forcing"]);
    let outputs = sw["outputs"].as_array().unwrap();
    let ny = outputs.len();
    let (bl, bu) = (vecf(&sw["bl"]), vecf(&sw["bu"]));
    let qsl = sw["slack_hessian"].as_f64().unwrap();
    let mut x = DVector::from_vec(vecf(&sw["x0"]));
    let mut obj = f.dot(&z);
    for k in 0..n {
        let u = z.rows(nu * k, nu).into_owned();
        obj += 0.5 * u.dot(&(&r * &u));
        x = &a * &x + &b * &u + DVector::from_column_slice(&forcing[k]);
        obj += 0.5 * x.dot(&(&qs[k] * &x));
        for (j, o) in outputs.iter().enumerate() {
            let (si, w) = (
                o["state"].as_u64().unwrap() as usize,
                o["half_width"].as_f64().unwrap(),
            );
            let s = z[nu * n + ny * k + j];
            let y = x[si] / w;
            let row = ny * k + j;
            assert!(y - s <= bu[2 * row] + 1e-6, "soft row {row}: {y} − {s}");
            assert!(y + s >= bl[2 * row + 1] - 1e-6, "soft row {row}: {y} + {s}");
        }
    }
    for s in z.rows(nu * n, ny * n).iter() {
        obj += 0.5 * qsl * s * s;
    }
    let want = v["objective"].as_f64().unwrap() + sw["objective_offset"].as_f64().unwrap();
    assert!(
        (obj - want).abs() <= 1e-9 * want.abs().max(1.0),
        "stage-wise objective {obj} vs {want}"
    );
}

#[test]
fn model_export_writes_every_matrix() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("model.json");
    let o = run(&[
        "model",
        "export",
        "--scenario",
        "paper",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    for (key, rows, cols) in [
        ("A_c", 21, 21),
        ("B_c", 21, 8),
        ("Bw_c", 21, 3),
        ("A_d", 21, 21),
        ("B_d", 21, 8),
        ("Bw_d", 21, 3),
        ("Q", 21, 21),
        ("R", 8, 8),
        ("P", 21, 21),
        ("K_lqr", 8, 21),
        ("thruster_points_m", 4, 3),
        ("thruster_force_dirs_nominal", 4, 3),
    ] {
        let a = matrix(&m[key]);
        assert_eq!(a.len(), rows, "{key} rows");
        assert!(a.iter().all(|r| r.len() == cols), "{key} cols");
        assert!(a.iter().flatten().all(|v| v.is_finite()), "{key} finite");
    }
    assert_eq!(m["dt_s"], 3600.0);
    assert!((m["n_rad_s"].as_f64().unwrap() - 7.2921e-5).abs() < 1e-8);
    assert!((m["r_bar_m"].as_f64().unwrap() - 42_164_170.0).abs() < 50.0);
    assert_eq!(m["state_names"].as_array().unwrap().len(), 21);
    assert_eq!(m["input_names"].as_array().unwrap().len(), 8);
    let p = matrix(&m["P"]);
    for i in 0..21 {
        for j in 0..21 {
            assert!((p[i][j] - p[j][i]).abs() <= 1e-9 * (p[i][i].abs() + p[j][j].abs()));
        }
    }
    for g in m["gamma_nominal_deg"].as_array().unwrap() {
        assert!((g.as_f64().unwrap() - 40.14).abs() < 0.01);
    }
    // The nominal thrust directions point through the centre of mass.
    let pts = matrix(&m["thruster_points_m"]);
    let dirs = matrix(&m["thruster_force_dirs_nominal"]);
    for (r, d) in pts.iter().zip(&dirs) {
        let c = [
            r[1] * d[2] - r[2] * d[1],
            r[2] * d[0] - r[0] * d[2],
            r[0] * d[1] - r[1] * d[0],
        ];
        assert!(c.iter().all(|v| v.abs() < 1e-12), "{c:?}");
    }
}

#[test]
fn qp_sample_writes_checkable_qps() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("qps");
    let o = run(&[
        "qp-sample",
        "--scenario",
        "paper",
        "--count",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in 0..4 {
        let text = std::fs::read_to_string(out.join(format!("qp_{k:04}.json"))).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        for key in [
            "H",
            "f",
            "lb",
            "ub",
            "A",
            "bl",
            "bu",
            "x_opt",
            "objective",
            "solve_us",
            "iterations",
        ] {
            assert!(v.get(key).is_some(), "qp_{k:04} lacks {key}");
        }
        let mut only_qp = v.clone();
        check_stagewise(&v);
        for extra in [
            "x_opt",
            "objective",
            "solve_us",
            "iterations",
            "status",
            "stagewise",
        ] {
            only_qp.as_object_mut().unwrap().remove(extra);
        }
        let qp: QpProblem = serde_json::from_value(only_qp).unwrap();
        qp.validate().unwrap();
        let x: Vec<f64> = serde_json::from_value(v["x_opt"].clone()).unwrap();
        let x = nalgebra::DVector::from_vec(x);
        assert_eq!(x.len(), qp.n());
        assert_eq!(qp.n(), 195, "120 inputs and 75 slacks");
        let obj = qp.objective(&x);
        let rec = v["objective"].as_f64().unwrap();
        assert!(
            (obj - rec).abs() <= 1e-9 * rec.abs().max(1.0),
            "{obj} vs {rec}"
        );
        for i in 0..qp.n() {
            assert!(x[i] >= qp.data.lb[i] - 1e-9 && x[i] <= qp.data.ub[i] + 1e-9);
        }
        let ax = &qp.a * &x;
        for i in 0..qp.m() {
            assert!(
                ax[i] >= qp.data.bl[i] - 1e-6 && ax[i] <= qp.data.bu[i] + 1e-6,
                "row {i}"
            );
        }
    }
    assert!(!out.join("qp_0004.json").exists());
    let bad = run(&[
        "qp-sample",
        "--count",
        "0",
        "--out",
        dir.path().join("none").to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(!dir.path().join("none").exists());
}
