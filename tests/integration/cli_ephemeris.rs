//! `geokeep ephemeris` prints the Earth's orientation of date that the truth uses; here it is
//! checked against the values of the SOFA/ERFA test suite (`t_sofa_c.c` / `t_erfa_c.c`: nut80,
//! nutm80, obl80, pmat76, pnm80, gmst82, gst94), the same references as the model's own tests
//! of these functions (`model/src/nutation.rs`), but through the binary, from a UTC epoch.
//!
//! The SOFA tests give their dates as TT (or UT1) Julian dates; the CLI takes UTC. Each
//! reference is therefore read at the UTC instant whose TT is the test's date: TT = TAI +
//! 32.184 s and TAI = UTC + ΔAT, the leap seconds of that date (30 s in February 1996, 32 s
//! until the leap second at the end of 2005, 33 s from 2006 to 2008). The TT so reached is
//! exact to the nanosecond, a few 1e-21 rad of nutation, so the TT-based values are held to
//! the SOFA tests' own tolerances. The sidereal times take UT1 = UTC, as the model does: the
//! UT1 date of gmst82 is read as the same UTC date.
// The reference values are quoted with every digit the SOFA/ERFA test suite prints.
#![allow(clippy::excessive_precision)]

use std::process::Command;

/// The `earth` object printed at a UTC epoch.
fn earth_at(epoch_utc: &str) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(["ephemeris", "--epoch", epoch_utc])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["earth"].clone()
}

fn number(earth: &serde_json::Value, key: &str) -> f64 {
    earth[key]
        .as_f64()
        .unwrap_or_else(|| panic!("earth.{key} is not a number: {earth}"))
}

fn matrix(earth: &serde_json::Value, key: &str) -> [[f64; 3]; 3] {
    serde_json::from_value(earth[key].clone())
        .unwrap_or_else(|e| panic!("earth.{key} is not three rows of three: {e}"))
}

fn close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: {got:.19e} vs {want:.19e} (|Δ| = {:.1e} > {tol:e})",
        (got - want).abs()
    );
}

/// Each element against SOFA's, `diagonal` on the diagonal and `off` elsewhere (the tolerances
/// of the SOFA test).
fn close_matrix(got: [[f64; 3]; 3], want: [[f64; 3]; 3], diagonal: f64, off: f64, what: &str) {
    for i in 0..3 {
        for j in 0..3 {
            let tol = if i == j { diagonal } else { off };
            close(got[i][j], want[i][j], tol, &format!("{what}[{i}][{j}]"));
        }
    }
}

const KEYS: [&str; 9] = [
    "gmst_rad",
    "gast_rad",
    "equation_of_equinoxes_rad",
    "nutation_dpsi_rad",
    "nutation_deps_rad",
    "mean_obliquity_rad",
    "precession_matrix",
    "nutation_matrix",
    "precession_nutation_matrix",
];

#[test]
fn ephemeris_prints_the_earth_orientation_under_exactly_the_documented_keys() {
    let earth = earth_at("2017-01-01T00:00:00Z");
    let mut keys: Vec<&str> = earth
        .as_object()
        .expect("an earth object")
        .keys()
        .map(String::as_str)
        .collect();
    keys.sort_unstable();
    let mut want = KEYS.to_vec();
    want.sort_unstable();
    assert_eq!(keys, want);
    for key in &KEYS[6..] {
        let m = matrix(&earth, key);
        // Rotations: orthonormal rows.
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
                close(dot, if i == j { 1.0 } else { 0.0 }, 1e-15, key);
            }
        }
    }
    // The parts compose as documented: N P, and GAST = GMST + the equation of the equinoxes.
    let (p, n, np) = (
        matrix(&earth, "precession_matrix"),
        matrix(&earth, "nutation_matrix"),
        matrix(&earth, "precession_nutation_matrix"),
    );
    for i in 0..3 {
        for j in 0..3 {
            let nij: f64 = (0..3).map(|k| n[i][k] * p[k][j]).sum();
            close(np[i][j], nij, 1e-16, "N P");
        }
    }
    let eq = (number(&earth, "gast_rad") - number(&earth, "gmst_rad") + std::f64::consts::PI)
        .rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    close(
        eq,
        number(&earth, "equation_of_equinoxes_rad"),
        1e-15,
        "GAST − GMST",
    );
    // Every key is documented in the command's help.
    let o = Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(["ephemeris", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    for key in KEYS {
        assert!(
            help.contains(key),
            "`ephemeris --help` misses {key}:\n{help}"
        );
    }
}

#[test]
fn the_nutation_matches_sofa_nut80_and_nutm80_at_their_tt_date() {
    // TT 2400000.5 + 53736.0 = 2006-01-01T00:00:00 TT = TAI 2005-12-31T23:59:27.816, before
    // the leap second that ended 2005: UTC = TAI − 32 s.
    let earth = earth_at("2005-12-31T23:58:55.816Z");
    // t_nut80, tolerance 1e-13.
    close(
        number(&earth, "nutation_dpsi_rad"),
        -0.9643658353226563966e-5,
        1e-13,
        "Δψ",
    );
    close(
        number(&earth, "nutation_deps_rad"),
        0.4060051006879713322e-4,
        1e-13,
        "Δε",
    );
    // t_nutm80, tolerance 1e-12 on every element.
    let nutm80 = [
        [
            0.9999999999534999268,
            0.8847935789636432161e-5,
            0.3835906502164019142e-5,
        ],
        [
            -0.8847780042583435924e-5,
            0.9999999991366569963,
            -0.4060052702727130809e-4,
        ],
        [
            -0.3836265729708478796e-5,
            0.4060049308612638555e-4,
            0.9999999991684415129,
        ],
    ];
    close_matrix(matrix(&earth, "nutation_matrix"), nutm80, 1e-12, 1e-12, "N");
    // t_gmst82 and t_gst94 at the date 53736.0: gst94 adds eqeq94 evaluated at that date
    // taken as TT, so their difference is SOFA's equation of the equinoxes at this TT. Each is
    // quoted to 1e-18; the difference of two angles near 1.75 rad carries their round-off
    // (≈ 2e-16), hence 1e-15.
    let eqeq94 = 1.754166136020645203 - 1.754174981860675096;
    close(
        number(&earth, "equation_of_equinoxes_rad"),
        eqeq94,
        1e-15,
        "E_eq",
    );
}

#[test]
fn the_precession_matches_sofa_pmat76_and_pnm80_at_their_tt_date() {
    // TT 2400000.5 + 50123.9999 = 1996-02-10T23:59:51.36 TT; TAI − UTC = 30 s in 1996, so
    // UTC = TT − 62.184 s.
    let earth = earth_at("1996-02-10T23:58:49.176Z");
    // t_pmat76: 1e-12 on the diagonal, 1e-14 off it.
    let pmat76 = [
        [
            0.9999995504328350733,
            0.8696632209480960785e-3,
            0.3779153474959888345e-3,
        ],
        [
            -0.8696632209485112192e-3,
            0.9999996218428560614,
            -0.1643284776111886407e-6,
        ],
        [
            -0.3779153474950335077e-3,
            -0.1643306746147366896e-6,
            0.9999999285899790119,
        ],
    ];
    close_matrix(
        matrix(&earth, "precession_matrix"),
        pmat76,
        1e-12,
        1e-14,
        "P",
    );
    // t_pnm80: 1e-12 on the diagonal, 1e-14 off it.
    let pnm80 = [
        [
            0.9999995831934611169,
            0.8373654045728124011e-3,
            0.3639121916933106191e-3,
        ],
        [
            -0.8373804896118301316e-3,
            0.9999996485439674092,
            0.4130202510421549752e-4,
        ],
        [
            -0.3638774789072144473e-3,
            -0.4160674085851722359e-4,
            0.9999999329310274805,
        ],
    ];
    close_matrix(
        matrix(&earth, "precession_nutation_matrix"),
        pnm80,
        1e-12,
        1e-14,
        "N P",
    );
}

#[test]
fn the_mean_obliquity_matches_sofa_obl80_at_its_tt_date() {
    // TT 2400000.5 + 54388.0 = 2007-10-15T00:00:00 TT; TAI − UTC = 33 s, UTC = TT − 65.184 s.
    let earth = earth_at("2007-10-14T23:58:54.816Z");
    // t_obl80, tolerance 1e-14.
    close(
        number(&earth, "mean_obliquity_rad"),
        0.4090751347643816218,
        1e-14,
        "ε_A",
    );
}

#[test]
fn the_sidereal_times_match_sofa_gmst82_and_gst94_with_ut1_taken_as_utc() {
    // t_gmst82 and t_gst94 at UT1 2400000.5 + 53736.0, read as UTC 2006-01-01T00:00:00 (the
    // model's UT1 = UTC): GMST to SOFA's 1e-12.
    let earth = earth_at("2006-01-01T00:00:00Z");
    close(
        number(&earth, "gmst_rad"),
        1.754174981860675096,
        1e-12,
        "GMST",
    );
    // gst94 evaluates the equation of the equinoxes at the UT1 date taken as TT; the model at
    // the TT of the instant, 65.184 s later (ΔAT = 33 s), in which the fortnightly and shorter
    // nutation terms move it by a few 1e-10 rad: 1e-9.
    close(
        number(&earth, "gast_rad"),
        1.754166136020645203,
        1e-9,
        "GAST",
    );
}
