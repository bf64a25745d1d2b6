//! Tests of the figures along an axis on small made-up grids.

use super::{axes, figures, tables};
use geokeep_experiments::grid::merge::{Measure, Row, MEASURED};
use geokeep_experiments::grid::spec::Factor;

/// A finished row with every measured column 1 except the wall time.
fn row(index: usize, values: Vec<toml::Value>, wall_s: f64) -> Row {
    let measured = MEASURED
        .iter()
        .map(|(n, _)| Measure::Real(if *n == "wall_time_s" { wall_s } else { 1.0 }))
        .collect();
    Row {
        index,
        id: format!("{index:03}"),
        values,
        label: String::new(),
        measured: Ok(measured),
        warnings: Vec::new(),
    }
}

fn zip(levels: &[(f64, i64)]) -> Factor {
    Factor {
        paths: vec!["controller.dt_s".into(), "controller.qp_mpc.horizon".into()],
        levels: levels
            .iter()
            .map(|&(d, n)| vec![toml::Value::Float(d), toml::Value::Integer(n)])
            .collect(),
        zipped: true,
    }
}

/// The cells of `kind` × `periods`, the wall time `w0 (3600 / Δt)^p` for kind `a` and
/// twice that for `b`.
fn cells(periods: &Factor, p: f64) -> (Vec<Factor>, Vec<Row>) {
    let kind = Factor {
        paths: vec!["quantizer.kind".into()],
        levels: vec![vec!["a".into()], vec!["b".into()]],
        zipped: false,
    };
    let mut rows = Vec::new();
    for (k, kl) in kind.levels.iter().enumerate() {
        for pl in &periods.levels {
            let dt = pl[0].as_float().unwrap();
            let wall = (1.0 + k as f64) * 20.0 * (3600.0 / dt).powf(p);
            let values = kl.iter().chain(pl).cloned().collect();
            rows.push(row(rows.len(), values, wall));
        }
    }
    (vec![kind, periods.clone()], rows)
}

#[test]
fn a_zipped_axis_carries_its_partners_along_its_lines() {
    let (factors, rows) = cells(&zip(&[(3600.0, 15), (1800.0, 30), (900.0, 60)]), 1.4);
    let ok: Vec<&Row> = rows.iter().collect();
    // Along Δt: one line per kind through all three periods (the horizon moves with it).
    let lines = axes::lines_without(&factors, 1, 0, &ok);
    assert_eq!(lines.len(), 2);
    assert!(lines.iter().all(|l| l.members.len() == 3));
    assert_eq!(lines[0].name, "kind=a");
    assert_eq!(
        axes::alongside(&factors, 1, 0).as_deref(),
        Some("`controller.qp_mpc.horizon`")
    );
    // A zip whose Δt repeats cannot be followed along Δt: the horizon stays in the key.
    let (factors, rows) = cells(&zip(&[(3600.0, 15), (3600.0, 20), (1800.0, 30)]), 1.0);
    let ok: Vec<&Row> = rows.iter().collect();
    let lines = axes::lines_without(&factors, 1, 0, &ok);
    assert_eq!(lines.len(), 6);
    assert_eq!(lines[0].name, "kind=a, horizon=15");
    assert_eq!(axes::alongside(&factors, 1, 0), None);
}

#[test]
fn the_cost_figure_states_the_power_law_of_each_line() {
    let (factors, rows) = cells(&zip(&[(3600.0, 15), (1800.0, 30), (900.0, 60)]), 1.4);
    let ok: Vec<&Row> = rows.iter().collect();
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let path = dir.path().join("cost.svg");
    let fits = figures::cost_figure(&path, &factors, 1, 0, &ok).unwrap();
    assert_eq!(fits.len(), 2);
    for (name, p) in &fits {
        // Wall time ∝ (1/Δt)^1.4 is Δt^-1.4 for either kind.
        assert!((p + 1.4).abs() < 1e-9, "{name}: {p}");
    }
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.contains("dt_s^-1.40"), "the legend states the exponent");
    assert!(axes::is_quantity(&factors[1], 0) && !axes::is_quantity(&factors[0], 0));
}

#[test]
fn lines_of_two_kind_axes_name_each_kind_by_its_table() {
    let kind = |path: &str, values: [&str; 2]| Factor {
        paths: vec![path.into()],
        levels: values.iter().map(|v| vec![toml::Value::from(*v)]).collect(),
        zipped: false,
    };
    let factors = vec![
        kind("controller.kind", ["qp-mpc", "lqr"]),
        kind("quantizer.kind", ["continuous", "pwm"]),
        zip(&[(3600.0, 15), (1800.0, 30)]),
    ];
    let mut rows = Vec::new();
    for c in &factors[0].levels {
        for q in &factors[1].levels {
            for z in &factors[2].levels {
                let values = c.iter().chain(q).chain(z).cloned().collect();
                rows.push(row(rows.len(), values, 1.0));
            }
        }
    }
    let ok: Vec<&Row> = rows.iter().collect();
    let names: Vec<String> = axes::lines_without(&factors, 2, 0, &ok)
        .into_iter()
        .map(|l| l.name)
        .collect();
    assert_eq!(
        names,
        [
            "controller.kind=qp-mpc, quantizer.kind=continuous",
            "controller.kind=qp-mpc, quantizer.kind=pwm",
            "controller.kind=lqr, quantizer.kind=continuous",
            "controller.kind=lqr, quantizer.kind=pwm",
        ]
    );
}

/// `row` with the fleet's columns set from `fleet` (`(column, value)`), the others NaN: a
/// finished cell that is not a fleet when `fleet` is empty.
fn fleet_row(index: usize, values: Vec<toml::Value>, fleet: &[(&str, f64)]) -> Row {
    let mut r = row(index, values, 10.0);
    if let Ok(m) = &mut r.measured {
        for (i, (name, _)) in MEASURED.iter().enumerate() {
            if name.starts_with("fleet_") {
                m[i] = Measure::Real(
                    fleet
                        .iter()
                        .find(|(n, _)| n == name)
                        .map_or(f64::NAN, |(_, v)| *v),
                );
            }
        }
    }
    r
}

#[test]
fn a_grid_of_fleets_reports_the_fleets_figures_in_its_table_and_axis_figure() {
    let count = Factor {
        paths: vec!["fleet.count".into()],
        levels: vec![vec![toml::Value::Integer(2)], vec![toml::Value::Integer(8)]],
        zipped: false,
    };
    let fleet = |n: f64, closest: f64| {
        vec![
            ("fleet_satellites", n),
            ("fleet_closest_approach_km", closest),
            ("fleet_time_below_min_separation_s", 0.0),
            ("fleet_dv_mean_m_s_per_yr", 63.5),
            ("fleet_dv_max_m_s_per_yr", 65.25),
            ("fleet_station_outside_time_fraction_max", 0.0),
            ("fleet_attitude_outside_time_fraction_max", 1e-5),
            ("fleet_ignitions_total", 17_000.0),
        ]
    };
    let rows = [
        fleet_row(0, vec![toml::Value::Integer(2)], &fleet(2.0, 32.75)),
        fleet_row(1, vec![toml::Value::Integer(8)], &fleet(8.0, 6.895)),
    ];
    let ok: Vec<&Row> = rows.iter().collect();
    assert!(tables::has_fleets(&ok));
    let md = tables::fleets_section(&["fleet.count".into()], &ok);
    assert!(md.contains("## Fleets"), "{md}");
    assert!(
        md.contains("| 1 | `001` | 8 | 8 | 6.895 | 0 | 63.50 | 65.25 |"),
        "{md}"
    );
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let path = dir.path().join("axis.svg");
    figures::axis_figure(&path, std::slice::from_ref(&count), 0, 0, &ok).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.contains("Closest approach of any two satellites"));
    assert!(svg.contains("Largest Δv per year of the fleet"));
    // Cells that are no fleet (or a fleet of one: no pair) leave both out.
    let rows = [
        fleet_row(0, vec![toml::Value::Integer(2)], &[]),
        fleet_row(
            1,
            vec![toml::Value::Integer(8)],
            &[("fleet_satellites", 1.0)],
        ),
    ];
    let ok: Vec<&Row> = rows.iter().collect();
    assert!(!tables::has_fleets(&ok));
    figures::axis_figure(&path, &[count], 0, 0, &ok).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(!svg.contains("Closest approach of any two satellites"));
}
