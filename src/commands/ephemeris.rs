//! `geokeep ephemeris`: the analytic Sun and Moon positions and the Earth's orientation of date
//! at one epoch, as JSON, for checks against other implementations.

use crate::values;
use anyhow::Result;
use clap::Args;
use geokeep_model::time::parse_utc;

/// The full help of `geokeep ephemeris`: every key of its output.
pub const LONG_ABOUT: &str = "\
Print the analytic Sun and Moon positions (geocentric, J2000) and the Earth's orientation of
date that the truth uses, as one JSON object on one line:

  epoch_utc   the epoch, ISO 8601 UTC, rounded to the second
  frame       \"J2000\": the mean equator and equinox of J2000, the frame of sun_m and moon_m
  sun_m       the Sun's geocentric position (m)
  moon_m      the Moon's geocentric position (m)
  earth       the Earth's orientation of date, from the functions the truth takes it from:
    gmst_rad                    Greenwich mean sidereal time, IAU 1982 (SOFA gmst82)
    gast_rad                    Greenwich apparent sidereal time, gmst_rad +
                                equation_of_equinoxes_rad, in [0, 2π) (SOFA gst94)
    equation_of_equinoxes_rad   IAU 1994 (SOFA eqeq94)
    nutation_dpsi_rad           nutation in longitude Δψ, IAU 1980 (SOFA nut80)
    nutation_deps_rad           nutation in obliquity Δε, IAU 1980 (SOFA nut80)
    mean_obliquity_rad          mean obliquity of the ecliptic ε_A, IAU 1976 (SOFA obl80)
    precession_matrix           P: J2000 to the mean equator and equinox of date, IAU 1976
                                (SOFA pmat76)
    nutation_matrix             N: mean to true equator and equinox of date (SOFA nutm80)
    precession_nutation_matrix  N P: J2000 to the true equator and equinox of date
                                (SOFA pnm80)

The matrices are three rows of three, passive: r_of_date = M r. The series take the TT of the
epoch (UTC plus the leap seconds and 32.184 s); the sidereal times take UT1 equal to UTC
(|UT1 − UTC| < 0.9 s, up to 6.6e-5 rad of Earth rotation), as the truth does.";

#[derive(Args, Debug)]
pub struct EphemerisArgs {
    /// Epoch in UTC, ISO 8601 (e.g. 2017-01-01T00:00:00Z).
    #[arg(long, value_parser = values::epoch)]
    epoch: String,
}

/// Prints the object of [`geokeep_experiments::export::ephemeris_export`] on one line.
pub fn run(args: EphemerisArgs) -> Result<()> {
    let e = parse_utc(&args.epoch).map_err(|e| anyhow::anyhow!("--epoch: {e}"))?;
    let v = geokeep_experiments::export::ephemeris_export(&e);
    println!("{}", serde_json::to_string(&v)?);
    Ok(())
}
