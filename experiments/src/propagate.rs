//! Thrusters-off propagation of the truth with the attitude loop on (`geokeep propagate`).

use crate::scenario::Scenario;
use geokeep_model::truth::TruthState;
use std::io::Write;

/// Header of the propagation CSV (inertial frame of the scenario; lat/lon relative to the
/// station).
pub const PROPAGATE_HEADER: &str = "t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,lat_deg,lon_deg,att_err_1_deg,att_err_2_deg,att_err_3_deg,wheel_1_rad_s,wheel_2_rad_s,wheel_3_rad_s";

/// Writes one CSV row for the state `x` at `t`.
pub fn write_row(
    out: &mut impl Write,
    sc: &Scenario,
    t: f64,
    x: &TruthState,
) -> std::io::Result<()> {
    let o = sc.truth.observables(t, x);
    let r = x.r();
    let v = x.v();
    let w = x.wheels();
    writeln!(
        out,
        "{t},{},{},{},{},{},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
        r.x,
        r.y,
        r.z,
        v.x,
        v.y,
        v.z,
        o.lat.to_degrees(),
        o.lon.to_degrees(),
        o.att_err.x.to_degrees(),
        o.att_err.y.to_degrees(),
        o.att_err.z.to_degrees(),
        w.x,
        w.y,
        w.z
    )
}

/// Propagates `days` with no thrust, writing a row every `out_step_s` (and at t = 0).
/// `progress(fraction)` is called after each output row.
pub fn propagate_csv(
    sc: &Scenario,
    days: f64,
    out_step_s: f64,
    out: &mut impl Write,
    mut progress: impl FnMut(f64),
) -> std::io::Result<TruthState> {
    let t_end = days * geokeep_model::constants::DAY_S;
    let mut x = sc.initial_state();
    writeln!(out, "{PROPAGATE_HEADER}")?;
    write_row(out, sc, 0.0, &x)?;
    let n = (t_end / out_step_s - 1e-9).ceil().max(0.0) as usize;
    let mut t = 0.0;
    for k in 1..=n {
        let t1 = (k as f64 * out_step_s).min(t_end);
        sc.truth.propagate(&mut x, t, t1, &[], |_, _| {});
        t = t1;
        write_row(out, sc, t, &x)?;
        progress(k as f64 / n as f64);
    }
    Ok(x)
}
