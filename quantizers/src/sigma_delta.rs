//! Sigma-delta quantization: error feedback in the impulse domain.
//!
//! Each thruster carries a residual `r_i` (2-vector in command coordinates, N s): the impulse
//! it was asked for and has not yet delivered. In a period of length `Δt` it wants
//! `I_i = u_i Δt + r_i` (`u_i` limited to `‖u_i‖ ≤ f_max`, counted in `magnitude_limited`)
//! and is given the on-time
//!
//! ```text
//! τ_i = q ⌊‖I_i‖ / (f_max q)⌋        (q = min_on_time_s, the minimum impulse bit f_max q)
//! ```
//!
//! at the angle of `I_i`. **Rounding is floor**: the delivered impulse `τ_i f_max I_i/‖I_i‖`
//! never exceeds the wanted one, so the new residual `r_i ← I_i − delivered` is a
//! non-negative multiple of `I_i`. By induction every `I_i` stays in the cone spanned by the
//! commands (for the QP's box, `γ ∈ [0, π/2]`): the feedback never asks for a gimbal angle the
//! controller could not have asked for. Commands below the minimum impulse bit accumulate until
//! `‖I_i‖ ≥ f_max q` and then fire one bit. A thruster whose on-time was shortened by the
//! rounding is counted in `below_min_on_time`.
//!
//! The thrusters fire one after another from the start of the period, in the order 1..4 (at
//! most one on at any instant). When `Σ τ_i > Δt` (`overflowed`) the on-times are scaled by
//! `Δt / Σ τ_j` and re-quantized to whole bits: each thruster first gets the floor of its
//! scaled bit count, then the bits left of `⌊Δt/q⌋` go to the largest remainders (ties to the
//! lower thruster index), never beyond a thruster's unscaled count.
//!
//! **Residual bound**: after each period `‖r_i‖ ≤ ρ f_max Δt` with
//! `ρ = residual_limit_periods` (default 1: one period of full thrust). The excess is discarded
//! (it can only arise from overflow, when the four thrusters together are asked for more than
//! the period holds); [`SigmaDelta::residual_clamps`] counts the clamps and
//! [`SigmaDelta::discarded`] sums what was thrown away, so that exactly
//! `Σ u Δt = delivered + r + discarded` per thruster. Without clamping, the cumulative
//! delivered impulse therefore tracks the cumulative command within the bound. With `ρ ≥ q/Δt`
//! (the default with `Δt ≥ q`) the bound never blocks a command below the bit from firing.

use crate::registered::Registered;
use crate::{
    check_input, idle_angle, limit_magnitude, FiringSchedule, Quantized, Quantizer, QuantizerError,
    QuantizerStats,
};
use geokeep_model::error::{
    require_non_negative, require_positive, Checked, ConfigError, Validate,
};
use geokeep_model::linear::InputVector;
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use geokeep_model::truth::Firing;
use serde::{Deserialize, Serialize};

/// The `[quantizer.sigma_delta]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SigmaDeltaConfig {
    /// Minimum on-time `q` (s): on-times are whole multiples of it (the minimum impulse bit is
    /// `f_max q`). 0 disables the rounding.
    pub min_on_time_s: f64,
    /// Residual bound `ρ`: `‖r_i‖ ≤ ρ f_max Δt` (periods of full thrust).
    pub residual_limit_periods: f64,
}

impl Default for SigmaDeltaConfig {
    fn default() -> Self {
        Self {
            min_on_time_s: 60.0,
            residual_limit_periods: 1.0,
        }
    }
}

impl Validate for SigmaDeltaConfig {
    /// Checks every field; `prefix` is the TOML path of this table.
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        require_non_negative(&format!("{prefix}.min_on_time_s"), self.min_on_time_s)?;
        require_positive(
            &format!("{prefix}.residual_limit_periods"),
            self.residual_limit_periods,
        )
    }
}

/// The sigma-delta quantizer and its state (residuals and bookkeeping).
#[derive(Debug, Clone)]
pub struct SigmaDelta {
    cfg: SigmaDeltaConfig,
    f_max: f64,
    idle: [f64; N_THRUSTERS],
    residual: [[f64; 2]; N_THRUSTERS],
    discarded: InputVector,
    clamps: u64,
}

/// Relative tolerance of the floor: an on-time within this fraction of a bit below a whole
/// number of bits is rounded up to it (the excess is bookkept as discarded).
const BIT_TOL: f64 = 1e-9;

impl SigmaDelta {
    /// A sigma-delta quantizer for `geometry`'s thrusters, with zero residuals.
    pub fn new(cfg: Checked<SigmaDeltaConfig>, geometry: &Geometry) -> Self {
        Self {
            cfg: cfg.into_inner(),
            f_max: geometry.f_max,
            idle: std::array::from_fn(|i| idle_angle(geometry, i)),
            residual: [[0.0; 2]; N_THRUSTERS],
            discarded: InputVector::zeros(),
            clamps: 0,
        }
    }

    /// Clears the residuals and the bookkeeping.
    pub fn reset(&mut self) {
        self.residual = [[0.0; 2]; N_THRUSTERS];
        self.discarded = InputVector::zeros();
        self.clamps = 0;
    }

    /// The current residual `r_i` of each thruster (N s, command coordinates).
    pub fn residual(&self) -> [[f64; 2]; N_THRUSTERS] {
        self.residual
    }

    /// The residual bound `ρ f_max Δt` (N s) for a period `dt`.
    pub fn residual_bound(&self, dt: f64) -> f64 {
        self.cfg.residual_limit_periods * self.f_max * dt
    }

    /// Impulse thrown away by the residual clamp since the last reset (N s, command
    /// coordinates).
    pub fn discarded(&self) -> InputVector {
        self.discarded
    }

    /// Number of (thruster, period) residual clamps since the last reset.
    pub fn residual_clamps(&self) -> u64 {
        self.clamps
    }

    /// `x` rounded down to whole bits of `q` (no rounding when `q = 0`).
    fn floor_bits(&self, x: f64) -> f64 {
        let q = self.cfg.min_on_time_s;
        if q > 0.0 {
            (x / q + BIT_TOL).floor() * q
        } else {
            x
        }
    }

    /// Fits on-times that add up to more than `dt` (see the module docs).
    fn fit(&self, tau: &mut [f64; N_THRUSTERS], dt: f64) {
        let total: f64 = tau.iter().sum();
        let k = dt / total;
        let q = self.cfg.min_on_time_s;
        if q <= 0.0 {
            tau.iter_mut().for_each(|t| *t *= k);
            return;
        }
        let want: [f64; N_THRUSTERS] = std::array::from_fn(|i| tau[i] * k / q);
        let cap: [f64; N_THRUSTERS] = std::array::from_fn(|i| (tau[i] / q).round());
        let mut bits: [f64; N_THRUSTERS] = std::array::from_fn(|i| want[i].floor());
        let budget = (dt / q + BIT_TOL).floor();
        let mut left = budget - bits.iter().sum::<f64>();
        let mut order: [usize; N_THRUSTERS] = std::array::from_fn(|i| i);
        // Largest remainder first; the sort is stable, so ties keep the thruster order.
        order.sort_by(|&a, &b| (want[b] - bits[b]).total_cmp(&(want[a] - bits[a])));
        for &i in &order {
            if left < 1.0 {
                break;
            }
            if bits[i] + 1.0 <= cap[i] {
                bits[i] += 1.0;
                left -= 1.0;
            }
        }
        for i in 0..N_THRUSTERS {
            tau[i] = bits[i] * q;
        }
    }
}

impl Registered for SigmaDelta {
    const NAME: &'static str = "sigma-delta";
    const HELP: &'static str = "impulse-domain error feedback, one thruster at a time";
    type Settings = SigmaDeltaConfig;

    fn build(
        settings: Checked<&SigmaDeltaConfig>,
        geometry: &Geometry,
    ) -> Result<Self, QuantizerError> {
        Ok(Self::new(settings.cloned(), geometry))
    }
}

impl Quantizer for SigmaDelta {
    fn name(&self) -> &str {
        <Self as Registered>::NAME
    }

    fn schedule(&mut self, u: &InputVector, t0: f64, dt: f64) -> Result<Quantized, QuantizerError> {
        check_input(u, dt)?;
        let mut stats = QuantizerStats::default();
        let mut wanted = [[0.0; 2]; N_THRUSTERS];
        let mut mag = [0.0; N_THRUSTERS];
        let mut tau = [0.0; N_THRUSTERS];
        for i in 0..N_THRUSTERS {
            let ([s, c], limited) = limit_magnitude(u, i, self.f_max);
            stats.magnitude_limited += u32::from(limited);
            let w = [s * dt + self.residual[i][0], c * dt + self.residual[i][1]];
            mag[i] = (w[0] * w[0] + w[1] * w[1]).sqrt();
            wanted[i] = w;
            let raw = mag[i] / self.f_max;
            tau[i] = self.floor_bits(raw);
            if raw > 0.0 && raw - tau[i] > BIT_TOL * self.cfg.min_on_time_s.max(1.0) {
                stats.below_min_on_time += 1;
            }
        }
        if tau.iter().sum::<f64>() > dt {
            stats.overflowed = true;
            self.fit(&mut tau, dt);
        }

        let bound = self.residual_bound(dt);
        let mut schedule = FiringSchedule::off(t0, dt);
        let t_end = t0 + dt;
        let mut t = t0;
        for i in 0..N_THRUSTERS {
            let w = wanted[i];
            let gamma = if mag[i] > 0.0 {
                w[0].atan2(w[1])
            } else {
                self.idle[i]
            };
            // The on-time actually scheduled (exact bookkeeping against the firing times).
            let mut on = 0.0;
            if tau[i] > 0.0 {
                let t_off = (t + tau[i]).min(t_end);
                on = t_off - t;
                schedule.firings.push(Firing {
                    thruster: i,
                    t_on: t,
                    t_off,
                    gamma,
                    thrust: self.f_max,
                });
                t = t_off;
            }
            // Delivered impulse along I_i; the residual is the rest, a multiple of I_i.
            let frac = if mag[i] > 0.0 {
                on * self.f_max / mag[i]
            } else {
                0.0
            };
            let mut keep = 1.0 - frac;
            if keep < 0.0 {
                // Only from the floor tolerance: a sliver delivered beyond the want.
                self.discarded[2 * i] += keep * w[0];
                self.discarded[2 * i + 1] += keep * w[1];
                keep = 0.0;
            }
            let r = [keep * w[0], keep * w[1]];
            let rn = keep * mag[i];
            if rn > bound {
                let k = bound / rn;
                self.discarded[2 * i] += (1.0 - k) * r[0];
                self.discarded[2 * i + 1] += (1.0 - k) * r[1];
                self.residual[i] = [k * r[0], k * r[1]];
                self.clamps += 1;
            } else {
                self.residual[i] = r;
            }
        }
        Ok(Quantized { schedule, stats })
    }
}
