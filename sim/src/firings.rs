//! `firings.csv`, the firing log: one row per delivered on-interval, in the order fired.
//!
//! Columns: `thruster` (1-based), `t_on_s`, `t_off_s` (s from the epoch), `gamma_deg` (the
//! gimbal angle during the firing) and `thrust_N`.

use geokeep_model::truth::Firing;
use std::io::Write;

/// The header line of `firings.csv`.
pub const HEADER: &str = "thruster,t_on_s,t_off_s,gamma_deg,thrust_N";

/// Writes the firing log.
pub fn write(w: &mut impl Write, firings: &[Firing]) -> std::io::Result<()> {
    writeln!(w, "{HEADER}")?;
    for f in firings {
        writeln!(
            w,
            "{},{},{},{:.9e},{}",
            f.thruster + 1,
            f.t_on,
            f.t_off,
            f.gamma.to_degrees(),
            f.thrust
        )?;
    }
    Ok(())
}
