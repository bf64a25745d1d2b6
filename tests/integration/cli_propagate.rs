//! `geokeep propagate` and `geokeep ephemeris` end to end.

use std::process::Command;

#[test]
fn propagate_writes_the_documented_csv() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("sub/paper.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args([
            "propagate",
            "--scenario",
            "paper",
            "--days",
            "0.5",
            "--out-step",
            "600",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,lat_deg,lon_deg,att_err_1_deg,att_err_2_deg,att_err_3_deg,wheel_1_rad_s,wheel_2_rad_s,wheel_3_rad_s"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 73, "t = 0 and every 600 s over 12 h");
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[72][0], 43_200.0);
    for r in &rows {
        assert_eq!(r.len(), 15);
        let radius = (r[1] * r[1] + r[2] * r[2] + r[3] * r[3]).sqrt();
        assert!((radius - 42_164_170.0).abs() < 20_000.0, "radius {radius}");
        assert!(
            r[7].abs() < 0.01 && r[8].abs() < 0.05,
            "lat/lon {} {}",
            r[7],
            r[8]
        );
        assert!(
            r[9..12].iter().all(|a| a.abs() < 0.001),
            "attitude {:?}",
            &r[9..12]
        );
    }
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(out.parent().unwrap()).unwrap().collect();
    assert_eq!(names.len(), 1);
}

#[test]
fn propagate_epoch_override_changes_the_sun() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let run = |epoch: &str| {
        let out = dir.path().join(format!("{epoch}.csv").replace(':', "-"));
        let o = Command::new(env!("CARGO_BIN_EXE_geokeep"))
            .args(["propagate", "--days", "0.1", "--epoch", epoch, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out).unwrap()
    };
    assert_ne!(run("2017-01-01T00:00:00Z"), run("2017-07-01T00:00:00Z"));
}

#[test]
fn ephemeris_prints_one_json_object() {
    let o = Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(["ephemeris", "--epoch", "2017-01-01T00:00:00Z"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["epoch_utc"], "2017-01-01T00:00:00Z");
    assert_eq!(v["frame"], "J2000");
    let sun: Vec<f64> = serde_json::from_value(v["sun_m"].clone()).unwrap();
    let moon: Vec<f64> = serde_json::from_value(v["moon_m"].clone()).unwrap();
    let d = |p: &[f64]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    assert!(
        (d(&sun) / 1.495_978_707e11 - 0.9833).abs() < 0.001,
        "perihelion season"
    );
    assert!(d(&moon) > 3.5e8 && d(&moon) < 4.1e8);
    // Early January: the Sun is at right ascension ≈ 281°, declination ≈ −23°.
    let ra = sun[1].atan2(sun[0]).to_degrees().rem_euclid(360.0);
    let dec = (sun[2] / d(&sun)).asin().to_degrees();
    assert!(
        (ra - 281.3).abs() < 0.5 && (dec + 23.0).abs() < 0.3,
        "{ra} {dec}"
    );
    let bad = Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(["ephemeris", "--epoch", "2017-02-30T00:00:00Z"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
}
