//! The MILP MPC end to end: closed loop on the truth, the limit path, and the exported MIQPs
//! checked by an outside enumeration (Clarabel on every assignment).

use geokeep_qp::{ClarabelSettings, ClarabelSolver, QpProblem, QpSolver};
use std::process::Command;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(args)
        .output()
        .unwrap()
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `(thruster, t_on, t_off)` of every firing the truth received.
fn firings(dir: &std::path::Path) -> Vec<(usize, f64, f64)> {
    let text = std::fs::read_to_string(dir.join("firings.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "thruster,t_on_s,t_off_s,gamma_deg,thrust_N"
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn on_the_truth_one_thruster_fires_at_a_time_and_the_limit_path_is_counted() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("milp");
    let o = run(&[
        "run",
        "--controller",
        "milp-mpc",
        "--quantizer",
        "pwm",
        "--days",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut f = firings(&out);
    assert!(f.len() > 50, "{} firings", f.len());
    f.sort_by(|a, b| a.1.total_cmp(&b.1));
    for w in f.windows(2) {
        assert!(
            w[1].1 >= w[0].2 - 1e-9,
            "thruster {} on at {} s while thruster {} is on until {} s",
            w[1].0,
            w[1].1,
            w[0].0,
            w[0].2
        );
    }
    let s = summary(&out);
    assert_eq!(s["controller"], "milp-mpc");
    // The windows: the station window at the samples and nearly always between them, the
    // attitude window at the samples (between samples the single-thruster pulses twist it).
    let sk = &s["station_keeping"];
    assert!(
        sk["samples_outside_fraction"].as_f64().unwrap() <= 0.02,
        "{sk}"
    );
    assert!(
        sk["time_outside_fraction"].as_f64().unwrap() <= 0.02,
        "{sk}"
    );
    assert!(s["attitude"]["samples_outside_fraction"].as_f64().unwrap() <= 0.01);
    let solver = &s["solver"];
    assert!(solver["nodes_median"].as_f64().unwrap() >= 1.0, "{solver}");

    // The limit path on purpose: one node per search.
    let cfg = dir.path().join("tight.toml");
    std::fs::write(
        &cfg,
        "[controller]\nkind = \"milp-mpc\"\n[controller.milp_mpc]\nnode_limit = 1\n",
    )
    .unwrap();
    let tight = dir.path().join("tight");
    let o = run(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--quantizer",
        "pwm",
        "--days",
        "2",
        "--out",
        tight.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&tight);
    let solver = &s["solver"];
    let hits = solver["time_limit_hits"].as_u64().unwrap();
    let solves = solver["solves"].as_u64().unwrap();
    assert!(hits > solves / 4, "{solver}");
    assert_eq!(solver["nodes_p99"].as_f64().unwrap(), 1.0, "{solver}");
    let mut f = firings(&tight);
    f.sort_by(|a, b| a.1.total_cmp(&b.1));
    assert!(f.windows(2).all(|w| w[1].1 >= w[0].2 - 1e-9));
}

#[test]
fn exported_miqps_match_an_outside_enumeration() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let cfg = dir.path().join("nb2.toml");
    // A proof of optimality (gap 0), so that the exported optimum is the enumeration's.
    std::fs::write(
        &cfg,
        "[controller.milp_mpc]\nbinary_horizon = 2\nmip_rel_gap = 0.0\nnode_limit = 100000\n",
    )
    .unwrap();
    let out = dir.path().join("miqps");
    let o = run(&[
        "qp-sample",
        "--config",
        cfg.to_str().unwrap(),
        "--controller",
        "milp-mpc",
        "--count",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("miqp_0003.json").exists());
    for k in 0..3 {
        let text = std::fs::read_to_string(out.join(format!("miqp_{k:04}.json"))).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let mut only_qp = v.clone();
        for extra in [
            "sos1_groups",
            "x_opt",
            "objective",
            "objective_offset",
            "bound",
            "gap",
            "mip_rel_gap",
            "status",
            "nodes",
            "solve_us",
        ] {
            assert!(v.get(extra).is_some(), "miqp_{k:04} lacks {extra}");
            only_qp.as_object_mut().unwrap().remove(extra);
        }
        let qp: QpProblem = serde_json::from_value(only_qp).unwrap();
        qp.validate().unwrap();
        let groups: Vec<[[usize; 2]; 4]> =
            serde_json::from_value(v["sos1_groups"].clone()).unwrap();
        assert_eq!(groups.len(), 2);
        let x = nalgebra::DVector::from_vec(
            serde_json::from_value::<Vec<f64>>(v["x_opt"].clone()).unwrap(),
        );
        let rec = v["objective"].as_f64().unwrap();
        assert!((qp.objective(&x) - rec).abs() <= 1e-9 * rec.abs().max(1.0));
        // x_opt is feasible: bounds, rows, at most one thruster per group.
        for i in 0..qp.n() {
            assert!(x[i] >= qp.data.lb[i] - 1e-9 && x[i] <= qp.data.ub[i] + 1e-9);
        }
        let ax = &qp.a * &x;
        for i in 0..qp.m() {
            assert!(ax[i] >= qp.data.bl[i] - 1e-6 && ax[i] <= qp.data.bu[i] + 1e-6);
        }
        for g in &groups {
            let on = g.iter().filter(|t| t.iter().any(|&j| x[j] > 1e-9)).count();
            assert!(on <= 1, "{on} thrusters in one group");
        }
        // Enumeration: each of the 5² assignments (off, thruster 1…4) by Clarabel.
        let mut ipm = ClarabelSolver::new(&qp, ClarabelSettings::default()).unwrap();
        let mut best = f64::INFINITY;
        for code in 0..25 {
            let mut data = qp.data.clone();
            for (s, g) in groups.iter().enumerate() {
                let choice = (code / 5usize.pow(s as u32)) % 5;
                for (t, cols) in g.iter().enumerate() {
                    if t + 1 != choice {
                        for &j in cols {
                            data.lb[j] = 0.0;
                            data.ub[j] = 0.0;
                        }
                    }
                }
            }
            let sol = ipm.solve(&data).unwrap();
            assert!(sol.status.is_solved(), "{:?}", sol.status);
            best = best.min(sol.objective);
        }
        assert_eq!(v["status"], "optimal");
        assert!(
            (rec - best).abs() <= 1e-7 * best.abs().max(1.0),
            "miqp_{k:04}: exported {rec}, enumeration {best}"
        );
    }
}
