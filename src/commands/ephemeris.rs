//! `geokeep ephemeris`: the analytic Sun and Moon positions at one epoch, as JSON.

use crate::values;
use anyhow::Result;
use clap::Args;
use geokeep_model::ephemeris::sun_moon_j2000;
use geokeep_model::time::{format_utc, parse_utc};

#[derive(Args, Debug)]
pub struct EphemerisArgs {
    /// Epoch in UTC, ISO 8601 (e.g. 2017-01-01T00:00:00Z).
    #[arg(long, value_parser = values::epoch)]
    epoch: String,
}

pub fn run(args: EphemerisArgs) -> Result<()> {
    let e = parse_utc(&args.epoch).map_err(|e| anyhow::anyhow!("--epoch: {e}"))?;
    let (sun, moon) = sun_moon_j2000(&e);
    let v = serde_json::json!({
        "epoch_utc": format_utc(&e),
        "frame": "J2000",
        "sun_m": [sun.x, sun.y, sun.z],
        "moon_m": [moon.x, moon.y, moon.z],
    });
    println!("{}", serde_json::to_string(&v)?);
    Ok(())
}
