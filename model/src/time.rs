//! Time scales: UTC parsing and formatting, TT/TDB centuries since J2000, and Greenwich mean
//! sidereal time.
//!
//! Scenario epochs are given in UTC (docs/architecture.md §2). The ephemerides and the precession
//! need Terrestrial Time (TT) or Barycentric Dynamical Time (TDB); the conversions, leap seconds
//! included, are hifitime's. Inside a run, elapsed time is counted in SI seconds from the epoch,
//! which is TT (and, to within 1.7 ms periodic, TDB).
//!
//! GMST follows the IAU-1982 expression (Aoki et al. 1982; Vallado, *Fundamentals of
//! Astrodynamics and Applications*, eq. 3-47) with UT1 ≈ UTC: |UT1 − UTC| < 0.9 s, i.e. an
//! Earth-rotation angle error below 6.6e-5 rad (≈ 2.8 m along the GEO arc), which is far below the
//! accuracy any consumer of this crate needs.

use std::f64::consts::TAU;

use hifitime::{Epoch, Unit};

use crate::constants::{DAYS_PER_CENTURY, DAY_S, JD_J2000};

/// A string that is not an ISO-8601 UTC date and time.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid UTC epoch {input:?}: {reason} (expected e.g. \"2017-01-01T00:00:00Z\")")]
pub struct TimeError {
    /// The string as given.
    pub input: String,
    /// What the parser objected to.
    pub reason: String,
}

/// Parse an ISO-8601 date and time; without a time-scale suffix it is read as UTC.
///
/// Accepted forms include `"2017-01-01T00:00:00Z"`, `"2017-01-01T00:00:00 UTC"`,
/// `"2017-01-01T00:00:00"`, `"2017-01-01 00:00:00"`, fractional seconds
/// (`"2017-01-01T00:00:00.5Z"`) and a numeric offset (`"2017-01-01T01:00:00+01:00"`). An explicit
/// other time scale (`"… TAI"`, `"… TT"`) is honoured by hifitime, since the result is an instant.
pub fn parse_utc(s: &str) -> Result<Epoch, TimeError> {
    let trimmed = s.trim();
    let err = |reason: String| TimeError {
        input: s.to_string(),
        reason,
    };
    // Require at least a full calendar date, so that e.g. "2017" is rejected rather than read
    // as a year.
    let b = trimmed.as_bytes();
    let has_date = b.len() >= 10
        && b[..4].iter().all(u8::is_ascii_digit)
        && b[4] == b'-'
        && b[5..7].iter().all(u8::is_ascii_digit)
        && b[7] == b'-'
        && b[8..10].iter().all(u8::is_ascii_digit);
    if !has_date {
        return Err(err("no YYYY-MM-DD date at the start".to_string()));
    }
    Epoch::from_gregorian_str(trimmed).map_err(|e| err(e.to_string()))
}

/// Julian centuries of TT elapsed since J2000.0 (2000-01-01T12:00:00 TT).
pub fn tt_centuries_j2000(e: &Epoch) -> f64 {
    e.to_tt_since_j2k().to_unit(Unit::Century)
}

/// Julian centuries of TDB elapsed since J2000.0 (the argument of the analytic ephemerides).
pub fn tdb_centuries_j2000(e: &Epoch) -> f64 {
    e.to_tdb_duration().to_unit(Unit::Century)
}

/// Julian date in TDB.
pub fn jd_tdb(e: &Epoch) -> f64 {
    JD_J2000 + e.to_tdb_duration().to_unit(Unit::Day)
}

/// Format as ISO-8601 UTC, `"YYYY-MM-DDTHH:MM:SSZ"`, rounded to the nearest second.
pub fn format_utc(e: &Epoch) -> String {
    let rounded = *e + 0.5 * Unit::Second;
    let (y, mo, d, h, mi, s, _ns) = rounded.to_gregorian_utc();
    format!("{y:04}-{mo:02}-{d:02}T{h:02}:{mi:02}:{s:02}Z")
}

/// Greenwich mean sidereal angle (rad, in [0, 2π)), IAU-1982, with UT1 taken equal to UTC.
///
/// θ = 67 310.548 41 s + (876 600 h + 8 640 184.812 866 s) T + 0.093 104 s T² − 6.2e-6 s T³,
/// with T the Julian centuries of UT1 since J2000.0, and 1 s of time = 2π/86 400 rad.
pub fn gmst_rad(e: &Epoch) -> f64 {
    // Days of UTC since 2000-01-01T12:00:00 UTC, from the exact Duration (no large-JD rounding).
    let d = (e.to_jde_utc_duration() - JD_J2000 * Unit::Day).to_unit(Unit::Day);
    let t = d / DAYS_PER_CENTURY;
    // Split the linear term: 876 600 h × T = 86 400 s × d, i.e. one full turn per day, which
    // is dropped modulo 2π via the fractional day.
    let secs =
        67_310.548_41 + DAY_S * d.fract() + (8_640_184.812_866 + (0.093_104 - 6.2e-6 * t) * t) * t;
    (secs * TAU / DAY_S).rem_euclid(TAU)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_usual_forms_as_utc() {
        let a = parse_utc("2017-01-01T00:00:00Z").unwrap();
        let b = parse_utc("2017-01-01T00:00:00 UTC").unwrap();
        let c = parse_utc("2017-01-01T00:00:00").unwrap();
        let d = parse_utc(" 2017-01-01 00:00:00 ").unwrap();
        let reference = Epoch::from_gregorian_utc_hms(2017, 1, 1, 0, 0, 0);
        for e in [a, b, c, d] {
            assert_eq!(e, reference);
        }
        let f = parse_utc("2017-01-01T00:00:00.5Z").unwrap();
        assert!(((f - reference).to_seconds() - 0.5).abs() < 1e-9);
    }

    #[test]
    fn bad_strings_are_errors_that_carry_the_input() {
        for bad in [
            "",
            "2017",
            "yesterday",
            "2017-13-45T00:00:00Z",
            "2017-01-01Tnoon",
        ] {
            let e = parse_utc(bad);
            assert!(e.is_err(), "{bad:?} parsed as {e:?}");
            let e = e.unwrap_err();
            assert_eq!(e.input, bad);
            assert!(e.to_string().contains(&format!("{bad:?}")), "{e}");
        }
    }

    #[test]
    fn tt_is_utc_plus_leap_seconds_plus_32_184() {
        // 2017-01-01: TAI − UTC = 37 s (the leap second of 2016-12-31 included).
        let e = parse_utc("2017-01-01T00:00:00Z").unwrap();
        let days_tt = (2_457_754.5 - JD_J2000) + (37.0 + 32.184) / DAY_S;
        let expected = days_tt / DAYS_PER_CENTURY;
        assert!((tt_centuries_j2000(&e) - expected).abs() * DAYS_PER_CENTURY * DAY_S < 1e-6);
        // TDB − TT is periodic with a 1.66 ms amplitude.
        let dt = (tdb_centuries_j2000(&e) - tt_centuries_j2000(&e)) * DAYS_PER_CENTURY * DAY_S;
        assert!(dt.abs() < 1.7e-3, "TDB − TT = {dt} s");
        // (a JD near 2.46e6 carries only ≈ 40 µs of resolution in f64)
        let dj = (jd_tdb(&e) - JD_J2000 - days_tt) * DAY_S;
        assert!(dj.abs() < 1.8e-3, "JD_TDB − JD_TT = {dj} s");
        // J2000.0 itself.
        let j2000 = parse_utc("2000-01-01T11:58:55.816 UTC").unwrap();
        assert!(tt_centuries_j2000(&j2000).abs() * DAYS_PER_CENTURY * DAY_S < 1e-6);
    }

    #[test]
    fn formats_round_trip() {
        let s = "2017-03-04T05:06:07Z";
        assert_eq!(format_utc(&parse_utc(s).unwrap()), s);
        let e = parse_utc("2017-03-04T05:06:07.6Z").unwrap();
        assert_eq!(format_utc(&e), "2017-03-04T05:06:08Z");
        let e = parse_utc("2017-12-31T23:59:59.4Z").unwrap();
        assert_eq!(format_utc(&e), "2017-12-31T23:59:59Z");
    }

    #[test]
    fn gmst_matches_vallado_and_j2000() {
        // At J2000.0 UT1 the IAU-1982 GMST is 280.460 618 37°.
        let e = parse_utc("2000-01-01T12:00:00Z").unwrap();
        assert!((gmst_rad(&e).to_degrees() - 280.460_618_37).abs() < 1e-7);
        // Vallado, Example 3-5: 1992-08-20 12:14:00 UT1 → GMST = 152.578 787 886°.
        let e = parse_utc("1992-08-20T12:14:00Z").unwrap();
        assert!(
            (gmst_rad(&e).to_degrees() - 152.578_787_886).abs() < 1e-6,
            "{}",
            gmst_rad(&e).to_degrees()
        );
        // One solar day advances GMST by 360.985 647°.
        let e2 = e + 1.0 * Unit::Day;
        let adv = (gmst_rad(&e2) - gmst_rad(&e)).rem_euclid(TAU).to_degrees();
        assert!((adv - 0.985_647_366).abs() < 1e-6, "{adv}");
        assert!((0.0..TAU).contains(&gmst_rad(&e)));
    }
}
