//! Analytic Sun and Moon against JPL DE421, and the interpolating table against the series.
//!
//! `tests/data/de421_sun_moon_geocentric.csv`: geocentric ICRF positions (km) of the Sun and the
//! Moon from DE421 every 3.411 days over 2016–2029.

use geokeep_model::constants::{DAYS_PER_CENTURY, DAY_S, JD_J2000};
use geokeep_model::ephemeris::{
    moon_position_j2000, sun_moon_j2000, sun_moon_position_j2000, sun_position_j2000, SunMoonTable,
    DEFAULT_NODE_STEP_S,
};
use geokeep_model::precession::j2000_to_mean_of_epoch;
use geokeep_model::time::{jd_tdb, parse_utc, tdb_centuries_j2000};
use nalgebra::{Matrix3, Vector3};

const CENTURY_S: f64 = DAYS_PER_CENTURY * DAY_S;

struct Row {
    jd_tdb: f64,
    sun: Vector3<f64>,
    moon: Vector3<f64>,
}

fn de421() -> Vec<Row> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/de421_sun_moon_geocentric.csv"
    );
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("jd_tdb") && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|x| x.trim().parse().unwrap_or_else(|e| panic!("{l}: {e}")))
                .collect();
            assert_eq!(v.len(), 7, "{l}");
            Row {
                jd_tdb: v[0],
                sun: Vector3::new(v[1], v[2], v[3]) * 1e3,
                moon: Vector3::new(v[4], v[5], v[6]) * 1e3,
            }
        })
        .collect()
}

/// Angle between two vectors (rad), robust for small angles.
fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

#[derive(Default)]
struct Worst {
    angle_deg: f64,
    angle_jd: f64,
    dist_rel: f64,
    dist_jd: f64,
}

impl Worst {
    fn update(&mut self, jd: f64, model: &Vector3<f64>, truth: &Vector3<f64>) {
        let a = angle(model, truth).to_degrees();
        let d = (model.norm() - truth.norm()).abs() / truth.norm();
        if a > self.angle_deg {
            self.angle_deg = a;
            self.angle_jd = jd;
        }
        if d > self.dist_rel {
            self.dist_rel = d;
            self.dist_jd = jd;
        }
    }
}

#[test]
fn analytic_sun_and_moon_match_de421_at_every_epoch() {
    let rows = de421();
    assert_eq!(rows.len(), 1704, "reference file truncated?");
    let (mut sun, mut moon) = (Worst::default(), Worst::default());
    for r in &rows {
        let t = (r.jd_tdb - JD_J2000) / DAYS_PER_CENTURY;
        let (s, m) = sun_moon_position_j2000(t);
        sun.update(r.jd_tdb, &s, &r.sun);
        moon.update(r.jd_tdb, &m, &r.moon);
        // the single-body functions agree with the pair
        assert!((sun_position_j2000(t) - s).norm() < 1e-3);
        assert!((moon_position_j2000(t) - m).norm() < 1e-6);
    }
    eprintln!(
        "Sun  vs DE421: worst direction {:.5}° ({:.1}″) at JD {:.3}, worst distance {:.5} % at JD {:.3}",
        sun.angle_deg,
        sun.angle_deg * 3600.0,
        sun.angle_jd,
        sun.dist_rel * 100.0,
        sun.dist_jd
    );
    eprintln!(
        "Moon vs DE421: worst direction {:.5}° ({:.1}″) at JD {:.3}, worst distance {:.5} % at JD {:.3}",
        moon.angle_deg,
        moon.angle_deg * 3600.0,
        moon.angle_jd,
        moon.dist_rel * 100.0,
        moon.dist_jd
    );
    assert!(
        sun.angle_deg < 0.02,
        "Sun direction error {}°",
        sun.angle_deg
    );
    assert!(
        moon.angle_deg < 0.3,
        "Moon direction error {}°",
        moon.angle_deg
    );
    assert!(sun.dist_rel < 5e-3, "Sun distance error {}", sun.dist_rel);
    assert!(
        moon.dist_rel < 5e-3,
        "Moon distance error {}",
        moon.dist_rel
    );
}

#[test]
fn epoch_entry_point_uses_tdb() {
    // The first reference row, 2016-01-01T00:00:00 TDB, reached through hifitime.
    let rows = de421();
    let e = parse_utc("2016-01-01T00:00:00 TDB").unwrap();
    assert!((jd_tdb(&e) - rows[0].jd_tdb).abs() * DAY_S < 1e-3);
    let (s, m) = sun_moon_j2000(&e);
    assert!(angle(&s, &rows[0].sun).to_degrees() < 0.02);
    assert!(angle(&m, &rows[0].moon).to_degrees() < 0.3);
    let direct = sun_moon_position_j2000((rows[0].jd_tdb - JD_J2000) / DAYS_PER_CENTURY);
    assert!((direct.1 - m).norm() < 1.0, "{}", (direct.1 - m).norm());
}

/// Largest interpolation errors (m) of `table` against `frame × series` over its span, sampled
/// off the nodes.
fn interpolation_error(table: &SunMoonTable, frame: &Matrix3<f64>, span_s: f64) -> (f64, f64) {
    let t0 = tdb_centuries_j2000(&table.epoch());
    let (mut es, mut em) = (0.0_f64, 0.0_f64);
    let n = 40_000;
    for k in 0..=n {
        // an irrational-ish stride, so samples fall everywhere within the segments
        let t = (k as f64 * 0.618_033_988_75 * span_s / n as f64) % span_s;
        let (s, m) = sun_moon_position_j2000(t0 + t / CENTURY_S);
        let (ts, tm) = table.sun_moon(t);
        assert_eq!(ts, table.sun(t));
        assert_eq!(tm, table.moon(t));
        es = es.max((ts - frame * s).norm());
        em = em.max((tm - frame * m).norm());
    }
    (es, em)
}

#[test]
fn table_interpolation_error_over_a_year() {
    let epoch = parse_utc("2017-01-01T00:00:00Z").unwrap();
    let year = 365.25 * DAY_S;
    let identity = Matrix3::identity();
    let table = SunMoonTable::new(epoch, year, DEFAULT_NODE_STEP_S, identity);
    assert!(table.covers(year) && table.end_s() >= year);
    let (es, em) = interpolation_error(&table, &identity, year);
    eprintln!("SunMoonTable, 3600 s nodes, one year: max error Sun {es:.3e} m, Moon {em:.3e} m");
    assert!(es < 1e3, "Sun interpolation error {es} m");
    assert!(em < 10.0, "Moon interpolation error {em} m");
    // At the nodes the table reproduces the series (to rounding).
    let (s, m) = sun_moon_j2000(&epoch);
    assert!((table.sun(0.0) - s).norm() < 1e-3 && (table.moon(0.0) - m).norm() < 1e-6);

    // Coarser nodes, for the record: the error grows as h⁴.
    for h in [7_200.0, 21_600.0] {
        let coarse = SunMoonTable::new(epoch, 30.0 * DAY_S, h, identity);
        let (es, em) = interpolation_error(&coarse, &identity, 30.0 * DAY_S);
        eprintln!("SunMoonTable, {h} s nodes, 30 days: max error Sun {es:.3e} m, Moon {em:.3e} m");
    }
}

#[test]
fn table_in_the_mean_of_epoch_frame_is_the_rotated_series() {
    let epoch = parse_utc("2027-06-15T06:30:00Z").unwrap();
    let frame = j2000_to_mean_of_epoch(&epoch);
    let span = 60.0 * DAY_S;
    let table = SunMoonTable::new(epoch, span, DEFAULT_NODE_STEP_S, frame);
    assert_eq!(*table.frame(), frame);
    let (es, em) = interpolation_error(&table, &frame, span);
    eprintln!("SunMoonTable in the mean-of-epoch frame: max error Sun {es:.3e} m, Moon {em:.3e} m");
    assert!(es < 1e3 && em < 10.0);
    // The rotation is not the identity: 27 years of precession is ≈ 0.38°.
    let (s, _) = sun_moon_j2000(&epoch);
    let rot = angle(&table.sun(0.0), &s).to_degrees();
    assert!(rot > 0.3 && rot < 0.45, "{rot}°");
}
