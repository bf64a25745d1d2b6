//! A quantizer defined outside geokeep's crates, plugged into the closed loop through the
//! public API only: the [`Quantizer`] trait and [`run_with`].
//!
//! `CentredPulse` fires each thruster once per control period, a single pulse of `f_max`
//! centred in the period and as long as the commanded impulse needs
//! (`t_on = ‖u_i‖ Δt / f_max`), at the commanded gimbal angle. Centring the pulses (rather
//! than starting them at the beginning of the period, as the paper's sequential PWM does)
//! puts the impulse where a zero-order hold of the command has its centre of mass.
//!
//! ```sh
//! cargo run --release --example custom_quantizer -- [DAYS] [OUT_DIR]
//! ```
//!
//! `cargo test` runs one simulated day of it (the test at the end of this file).

use geokeep_experiments::config::Config;
use geokeep_experiments::run::{run_with, write_outputs, Parts};
use geokeep_experiments::summary::Summary;
use geokeep_model::linear::InputVector;
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use geokeep_model::truth::Firing;
use geokeep_quantizers::{
    check_input, magnitude_and_angle, FiringSchedule, Quantized, Quantizer, QuantizerError,
    QuantizerStats,
};
use geokeep_sim::Protocol;
use std::path::Path;

/// One centred pulse per thruster and period.
struct CentredPulse {
    f_max: f64,
}

impl Quantizer for CentredPulse {
    fn name(&self) -> &str {
        "centred-pulse"
    }

    fn schedule(&mut self, u: &InputVector, t0: f64, dt: f64) -> Result<Quantized, QuantizerError> {
        check_input(u, dt)?;
        let mut stats = QuantizerStats::default();
        let mut schedule = FiringSchedule::off(t0, dt);
        for i in 0..N_THRUSTERS {
            let (m, gamma) = magnitude_and_angle(u, i);
            if m > self.f_max {
                stats.magnitude_limited += 1;
            }
            let on = m.min(self.f_max) / self.f_max * dt;
            if on <= 0.0 {
                continue;
            }
            let mid = t0 + 0.5 * dt;
            schedule.firings.push(Firing {
                thruster: i,
                t_on: mid - 0.5 * on,
                t_off: mid + 0.5 * on,
                gamma,
                thrust: self.f_max,
            });
        }
        schedule.firings.sort_by(|a, b| a.t_on.total_cmp(&b.t_on));
        Ok(Quantized { schedule, stats })
    }
}

/// Runs the paper's scenario with `CentredPulse` for `days` days (the last 365/425 of them
/// scored) and writes the run's outputs into `out` when given.
fn run_centred_pulse(days: f64, out: Option<&Path>) -> Summary {
    let cfg = Config::builtin("paper")
        .and_then(|c| Ok(c.check()?))
        .expect("the built-in paper scenario is valid");
    let parts = Parts {
        quantizer: Some(Box::new(|g: &Geometry| {
            Ok(Box::new(CentredPulse { f_max: g.f_max }))
        })),
        ..Parts::default()
    };
    let protocol = Protocol::scored_by_default(days);
    let (summary, output) = run_with(&cfg, protocol, parts, |_| {}).expect("the run finishes");
    if let Some(dir) = out {
        write_outputs(dir, &cfg, &summary, &output).expect("outputs written");
    }
    summary
}

fn main() {
    let mut args = std::env::args().skip(1);
    let days: f64 = args
        .next()
        .map_or(1.0, |d| d.parse().expect("DAYS is a number"));
    let out = args.next();
    let s = run_centred_pulse(days, out.as_deref().map(Path::new));
    let m = &s.metrics;
    println!(
        "{} + {}: {:.2} m/s/yr; outside the station window {:.3} %, the attitude window {:.3} %",
        s.controller,
        s.quantizer,
        m.delta_v_m_s.total_per_year,
        100.0 * m.station_keeping.time_outside_fraction,
        100.0 * m.attitude.time_outside_fraction
    );
    for w in &s.warnings {
        println!("warning: {w}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_day_in_closed_loop() {
        let dir = std::env::temp_dir().join(format!("geokeep-centred-{}", std::process::id()));
        let s = run_centred_pulse(1.0, Some(&dir));
        assert_eq!(s.quantizer, "centred-pulse");
        assert_eq!(s.controller, "qp-mpc");
        // Its pulses are what the truth received: one per thruster and period at most.
        let pulses: u64 = s.metrics.firings.pulses_per_thruster.iter().sum();
        assert!(pulses > 0 && pulses <= 4 * 24, "{pulses}");
        assert!(s.metrics.delta_v_m_s.total > 0.0);
        assert_eq!(s.metrics.station_keeping.time_outside_fraction, 0.0);
        assert_eq!(Summary::read(&dir.join("summary.json")).unwrap(), s);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
