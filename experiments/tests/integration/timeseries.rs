//! `timeseries.csv`: the exact text the writer produces, and what the reader accepts.

use geokeep_controllers::controller::SolveStatus;
use geokeep_sim::metrics::{PeriodEnvelope, PeriodRecord};
use geokeep_sim::timeseries::{self, TimeSeries, TimeSeriesError};
use std::path::{Path, PathBuf};

/// A period whose every value tells its column apart.
fn record(t_s: f64, status: SolveStatus) -> PeriodRecord {
    let mut envelope = PeriodEnvelope::at(0.05, -0.02, [0.01, 0.02, 0.03]);
    envelope.lat_deg = [0.04, 0.06];
    PeriodRecord {
        t_s,
        lat_deg: 0.05,
        lon_deg: -0.02,
        dr_h_m: [1.0, -2.5, 3.25],
        att_err_deg: [0.01, 0.02, 0.03],
        wheel_rad_s: [10.0, 20.0, 30.0],
        u: [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3, 7e-3, 8e-3],
        thrust_cmd_n: [0.1, 0.2, 0.3, 0.4],
        gamma_cmd_deg: [45.0, 135.0, 225.0, 315.0],
        on_time_s: [0.0, 60.0, 120.0, 1e-9],
        dv_cum_m_s: 1.0 / 3.0,
        status,
        envelope,
        dv_thruster_m_s: [1e-4, 2e-4, 3e-4, 4e-4],
        dv_hill_m_s: [5e-5, 6e-5, f64::NAN],
        estimate: Default::default(),
    }
}

fn written(periods: &[PeriodRecord]) -> String {
    let mut out = Vec::new();
    timeseries::write(&mut out, periods).unwrap();
    String::from_utf8(out).unwrap()
}

/// `text` as `timeseries.csv` in a fresh directory; the directory is returned to keep it alive.
fn file(text: &str) -> (geokeep_experiments::scratch::ScratchDir, PathBuf) {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let path = dir.path().join("timeseries.csv");
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

fn read(text: &str) -> Result<TimeSeries, TimeSeriesError> {
    let (_dir, path) = file(text);
    TimeSeries::read(Path::new(&path))
}

#[test]
fn the_writer_keeps_the_header_and_number_formats() {
    let text = written(&[
        record(0.0, SolveStatus::Optimal),
        record(3600.5, SolveStatus::TimeLimit),
    ]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[0], timeseries::columns().join(","));
    assert!(
        lines[0].starts_with("t_s,lat_deg,lon_deg,dr_h1_m,"),
        "{}",
        lines[0]
    );
    assert!(
        lines[0].ends_with(
            ",dv_hill_3_m_s,est_err_dr_h1_m,est_err_dr_h2_m,est_err_dr_h3_m,\
             est_err_dtheta1_deg,est_err_dtheta2_deg,est_err_dtheta3_deg,est_sigma_dr_h1_m,\
             est_sigma_dr_h2_m,est_sigma_dr_h3_m,est_sigma_dtheta1_deg,est_sigma_dtheta2_deg,\
             est_sigma_dtheta3_deg,status"
        ),
        "{}",
        lines[0]
    );
    // The time in its shortest form, every other number as {:.9e}, the status by name.
    assert!(
        lines[2].starts_with("3600.5,5.000000000e-2,-2.000000000e-2,1.000000000e0,-2.500000000e0,"),
        "{}",
        lines[2]
    );
    assert!(lines[1].starts_with("0,"), "{}", lines[1]);
    // Exact knowledge: the estimate's twelve columns are zero.
    let zeros = "0.000000000e0,".repeat(12);
    assert!(
        lines[2].ends_with(&format!(",6.000000000e-5,NaN,{zeros}time_limit")),
        "{}",
        lines[2]
    );
    assert!(text.ends_with("time_limit\n") && !text.contains('\r'));
    // No period: the header alone.
    assert_eq!(
        written(&[]),
        format!("{}\n", timeseries::columns().join(","))
    );
}

#[test]
fn a_written_series_reads_back_in_si_units() {
    let periods = [
        record(0.0, SolveStatus::Optimal),
        record(3600.0, SolveStatus::Fallback),
    ];
    let s = read(&written(&periods)).unwrap();
    assert_eq!(s.len(), 2);
    assert_eq!(s.t_s, [0.0, 3600.0]);
    assert_eq!(s.period_s(), 3600.0);
    assert!((s.lat_rad[0] - 0.05f64.to_radians()).abs() < 1e-15);
    assert_eq!(s.dr_h_m[1], [-2.5, -2.5]);
    assert!((s.gamma_rad[3][1] - 315f64.to_radians()).abs() < 1e-12);
    assert_eq!(s.on_time_s[2], [120.0, 120.0]);
    assert!((s.lat_env_rad[1][0] - 0.06f64.to_radians()).abs() < 1e-15);
    assert!((s.att_env_rad[2][0][1] - 0.03f64.to_radians()).abs() < 1e-15);
    assert!((s.dv_cum_m_s[0] - 1.0 / 3.0).abs() < 1e-9);
    assert!(s.dv_hill_m_s[2][0].is_nan());
    assert_eq!(s.status, [SolveStatus::Optimal, SolveStatus::Fallback]);
}

#[test]
fn columns_are_found_by_name_in_any_order() {
    let text = written(&[record(60.0, SolveStatus::Inaccurate)]);
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    let swapped: String = rows
        .iter()
        .map(|r| {
            let mut r = r.clone();
            r.swap(0, 50);
            format!("{}\n", r.join(","))
        })
        .collect();
    let s = read(&swapped).unwrap();
    assert_eq!(s.t_s, [60.0]);
    assert_eq!(s.status, [SolveStatus::Inaccurate]);
}

/// The written text with column `name` removed from the header and every row.
fn without(text: &str, name: &str) -> String {
    let at = timeseries::columns()
        .iter()
        .position(|c| *c == name)
        .unwrap();
    text.lines()
        .map(|l| {
            let mut fields: Vec<&str> = l.split(',').collect();
            fields.remove(at);
            format!("{}\n", fields.join(","))
        })
        .collect()
}

#[test]
fn a_missing_column_is_an_error_naming_it() {
    let text = without(
        &written(&[record(0.0, SolveStatus::Optimal)]),
        "gamma_3_deg",
    );
    let e = read(&text).unwrap_err();
    assert!(matches!(e, TimeSeriesError::MissingColumn { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains("timeseries.csv: missing column `gamma_3_deg`"),
        "{msg}"
    );
    assert!(!msg.contains("which is not a column"), "{msg}");
}

#[test]
fn an_unknown_column_is_an_error_naming_it() {
    let text: String = written(&[record(0.0, SolveStatus::Optimal)])
        .lines()
        .enumerate()
        .map(|(i, l)| format!("{l},{}\n", if i == 0 { "wheel_4_rad_s" } else { "0" }))
        .collect();
    let e = read(&text).unwrap_err();
    assert!(matches!(e, TimeSeriesError::UnknownColumn { .. }), "{e:?}");
    assert!(
        e.to_string().contains("unknown column `wheel_4_rad_s`"),
        "{e}"
    );
}

#[test]
fn a_misspelt_column_is_an_error_naming_both_spellings() {
    let text =
        written(&[record(0.0, SolveStatus::Optimal)]).replacen("on_time_2_s", "ontime_2_s", 1);
    let msg = read(&text).unwrap_err().to_string();
    assert!(msg.contains("missing column `on_time_2_s`"), "{msg}");
    assert!(msg.contains("`ontime_2_s`, which is not a column"), "{msg}");
}

#[test]
fn a_repeated_column_or_a_bad_status_is_an_error() {
    let text = written(&[record(0.0, SolveStatus::Optimal)]);
    let twice: String = text
        .lines()
        .map(|l| format!("{l},{}\n", l.split(',').next().unwrap()))
        .collect();
    let msg = read(&twice).unwrap_err().to_string();
    assert!(msg.contains("line 1: column `t_s` appears twice"), "{msg}");
    let bad = text.replace(",optimal", ",solved");
    let msg = read(&bad).unwrap_err().to_string();
    assert!(msg.contains("line 2: column `status`: \"solved\""), "{msg}");
    let short = format!("{}0,1\n", text);
    let msg = read(&short).unwrap_err().to_string();
    assert!(msg.contains("line 3: expected 63 fields, found 2"), "{msg}");
    let msg = read("").unwrap_err().to_string();
    assert!(msg.contains("line 1: empty file"), "{msg}");
}
