//! Sequential pulse-width modulation (the paper's §IV).
//!
//! The period `Δt` is split into `N_p` pulse periods of `T = Δt / N_p`. Thruster `i` is on
//! for `t_c,i = min(‖u_i‖, f_max) T / f_max` in every pulse period, so that its mean thrust
//! over the period equals the (magnitude-limited) command. Within a pulse period the
//! thrusters fire one after another from its start, in the order 1, 2, 3, 4: thruster `i`
//! from `Σ_{j<i} t_c,j` to `Σ_{j≤i} t_c,j`, each at its own gimbal angle `γ_i` (the assembly
//! gimbal is slewed to the angle of whichever of its two thrusters is firing). At most one
//! thruster is on at any instant, which is what makes the independent angles of the QP
//! realisable on the shared gimbals.
//!
//! # Policy when the command does not fit
//!
//! The steps are applied in this order, every pulse period alike:
//!
//! 1. **Magnitude**: `‖u_i‖ > f_max` (the QP's box allows up to `√2 f_max`) is limited to
//!    `f_max` at the same angle; counted in `magnitude_limited`.
//! 2. **Overflow**: when `Σ t_c,i > T` ([`Overflow::Scale`], the default) every on-time is
//!    multiplied by `T / Σ t_c,j` — the delivered impulses keep the commanded ratios — or
//!    ([`Overflow::Clip`]) the sequence is cut at `T`, so the last thrusters in the order lose
//!    their on-time first. Either way `overflowed` is set.
//! 3. **On-time step**: with `on_time_step_s > 0` every on-time is floored to a multiple of it
//!    (a valve driver with a clock of that period; not in the paper).
//! 4. **Minimum on-time**: an on-time below `min_on_time_s` (after steps 2–3) is dropped, not
//!    rounded up; the thrusters after it move earlier. Each dropped thruster is counted once
//!    in `below_min_on_time`.
//!
//! # Arrangement of the pulses (`arrangement`)
//!
//! - `"sequential"` (the paper): each pulse period's sequence starts at its start, in the order
//!   1, 2, 3, 4.
//! - `"centred"`: the same sequence centred in its pulse period, so that the impulse of every
//!   pulse period is centred where the zero-order hold of the command has its centre.
//! - `"alternating"`: even pulse periods as `"sequential"`, odd ones mirrored (order 4, 3, 2, 1,
//!   ending at the pulse period's end), so that the thrust torque of one pulse period is
//!   followed by the same torques in the reverse order and the running torque impulse about
//!   each axis returns towards zero within every pair of pulse periods.
//! - `"continuing"`: burns continue across boundaries, so that fewer of them are ignitions
//!   (a thruster's firings that touch are one burn, [`geokeep_model::operations`]). When the
//!   last pulse of the previous pulse period (of this control period or the one before) ran to
//!   its end and its thruster fires again, the sequence starts at the pulse period's start with
//!   that thruster: its burn continues. Otherwise the sequence ends at the pulse period's end,
//!   in the order of increasing on-time, so that the thruster most likely to fire again is the
//!   one whose burn the next pulse period continues. With one thruster per period (the MILP MPC,
//!   `N_p = 1`) a thruster that fires in consecutive periods ignites once per two of them.

use crate::registered::Registered;
use crate::{
    check_input, limit_magnitude, FiringSchedule, Quantized, Quantizer, QuantizerError,
    QuantizerStats,
};
use geokeep_model::error::{require_non_negative, Checked, ConfigError, Validate};
use geokeep_model::linear::InputVector;
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use geokeep_model::truth::Firing;
use serde::{Deserialize, Serialize};

/// What to do when the on-times of a pulse period add up to more than `T`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Overflow {
    /// Multiply every on-time by `T / Σ t_c` (keeps the direction of the net impulse).
    #[default]
    Scale,
    /// Cut the sequence at `T` (the last thrusters lose their on-time).
    Clip,
}

/// Where the pulses of one pulse period are placed (module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Arrangement {
    /// From the start of the pulse period, thrusters 1 to 4 (the paper).
    #[default]
    Sequential,
    /// The sequence centred in its pulse period.
    Centred,
    /// Odd pulse periods mirrored: thrusters 4 to 1, ending at the pulse period's end.
    Alternating,
    /// Burns continued across pulse-period and period boundaries (module docs): a pulse
    /// period that follows one whose last pulse ran to its end starts with that thruster;
    /// otherwise its sequence ends at its end, the longest pulse last.
    Continuing,
}

/// The `[quantizer.pwm]` table. `Default` is the paper's `N_p = 5`, no minimum on-time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PwmConfig {
    /// Pulses per control period `N_p` (≥ 1).
    pub pulses_per_period: usize,
    /// Minimum on-time of a pulse (s); shorter pulses are dropped.
    pub min_on_time_s: f64,
    /// Overflow policy: `"scale"` or `"clip"`.
    pub overflow: Overflow,
    /// On-times are floored to a multiple of this (s); 0: not at all (the paper).
    pub on_time_step_s: f64,
    /// Placement of the pulses: `"sequential"` (the paper), `"centred"` or `"alternating"`.
    pub arrangement: Arrangement,
}

impl Default for PwmConfig {
    fn default() -> Self {
        Self {
            pulses_per_period: 5,
            min_on_time_s: 0.0,
            overflow: Overflow::Scale,
            on_time_step_s: 0.0,
            arrangement: Arrangement::Sequential,
        }
    }
}

impl Validate for PwmConfig {
    /// Checks every field; `prefix` is the TOML path of this table.
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        if self.pulses_per_period == 0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.pulses_per_period"),
                self.pulses_per_period,
                "must be ≥ 1",
            ));
        }
        require_non_negative(&format!("{prefix}.min_on_time_s"), self.min_on_time_s)?;
        require_non_negative(&format!("{prefix}.on_time_step_s"), self.on_time_step_s)
    }
}

/// The sequential PWM quantizer (no state across periods, except the thruster whose pulse ran
/// to the end of the last pulse period with `arrangement = "continuing"`).
#[derive(Debug, Clone)]
pub struct SequentialPwm {
    cfg: PwmConfig,
    f_max: f64,
    on_at_end: Option<usize>,
}

impl SequentialPwm {
    /// A PWM for thrusters of `geometry.f_max` newtons.
    pub fn new(cfg: Checked<PwmConfig>, geometry: &Geometry) -> Self {
        Self {
            cfg: cfg.into_inner(),
            f_max: geometry.f_max,
            on_at_end: None,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &PwmConfig {
        &self.cfg
    }

    /// The on-times `t_c,i` of one pulse period of length `t_pulse` and the angles, after the
    /// magnitude, overflow and minimum-on-time steps of the module docs.
    pub fn on_times(
        &self,
        u: &InputVector,
        t_pulse: f64,
    ) -> ([f64; N_THRUSTERS], [f64; N_THRUSTERS], QuantizerStats) {
        let mut stats = QuantizerStats::default();
        let mut tc = [0.0; N_THRUSTERS];
        let mut gamma = [0.0; N_THRUSTERS];
        for i in 0..N_THRUSTERS {
            let ([s, c], limited) = limit_magnitude(u, i, self.f_max);
            stats.magnitude_limited += u32::from(limited);
            tc[i] = (s * s + c * c).sqrt().min(self.f_max) * t_pulse / self.f_max;
            gamma[i] = s.atan2(c);
        }
        let total: f64 = tc.iter().sum();
        if total > t_pulse {
            stats.overflowed = true;
            match self.cfg.overflow {
                Overflow::Scale => {
                    let k = t_pulse / total;
                    tc.iter_mut().for_each(|t| *t *= k);
                }
                Overflow::Clip => {
                    let mut used = 0.0;
                    for t in tc.iter_mut() {
                        *t = t.min(t_pulse - used).max(0.0);
                        used += *t;
                    }
                }
            }
        }
        let step = self.cfg.on_time_step_s;
        if step > 0.0 {
            tc.iter_mut().for_each(|t| *t = (*t / step).floor() * step);
        }
        for t in tc.iter_mut() {
            if *t > 0.0 && *t < self.cfg.min_on_time_s {
                *t = 0.0;
                stats.below_min_on_time += 1;
            }
        }
        (tc, gamma, stats)
    }
}

impl Registered for SequentialPwm {
    const NAME: &'static str = "pwm";
    const HELP: &'static str = "sequential PWM of the paper's §IV: N_p pulses per period, \
                                thrusters one after another";
    type Settings = PwmConfig;

    fn build(settings: Checked<&PwmConfig>, geometry: &Geometry) -> Result<Self, QuantizerError> {
        Ok(Self::new(settings.cloned(), geometry))
    }
}

impl Quantizer for SequentialPwm {
    fn name(&self) -> &str {
        <Self as Registered>::NAME
    }

    fn schedule(&mut self, u: &InputVector, t0: f64, dt: f64) -> Result<Quantized, QuantizerError> {
        check_input(u, dt)?;
        let n_p = self.cfg.pulses_per_period;
        let t_pulse = dt / n_p as f64;
        let (tc, gamma, stats) = self.on_times(u, t_pulse);
        let t_end = t0 + dt;
        let mut firings = Vec::with_capacity(n_p * N_THRUSTERS);
        let busy: f64 = tc.iter().sum();
        for k in 0..n_p {
            let start = t0 + k as f64 * t_pulse;
            // Rounding must not let a pulse run into the next pulse period.
            let pulse_end = if k + 1 == n_p {
                t_end
            } else {
                t0 + (k + 1) as f64 * t_pulse
            };
            let mirrored = self.cfg.arrangement == Arrangement::Alternating && k % 2 == 1;
            let continued = self.on_at_end.filter(|&c| tc[c] > 0.0);
            let mut t = match self.cfg.arrangement {
                Arrangement::Sequential => start,
                Arrangement::Centred => start + 0.5 * (t_pulse - busy).max(0.0),
                Arrangement::Alternating if mirrored => start + (t_pulse - busy).max(0.0),
                Arrangement::Alternating => start,
                Arrangement::Continuing if continued.is_some() => start,
                Arrangement::Continuing => start + (t_pulse - busy).max(0.0),
            };
            let order = match (self.cfg.arrangement, continued) {
                (Arrangement::Continuing, Some(c)) => {
                    let mut o = [c; N_THRUSTERS];
                    for (j, i) in (1..).zip((0..N_THRUSTERS).filter(|&i| i != c)) {
                        o[j] = i;
                    }
                    o
                }
                (Arrangement::Continuing, None) => {
                    let mut o: [usize; N_THRUSTERS] = std::array::from_fn(|i| i);
                    o.sort_by(|&a, &b| tc[a].total_cmp(&tc[b]));
                    o
                }
                _ => std::array::from_fn(|n| if mirrored { N_THRUSTERS - 1 - n } else { n }),
            };
            let mut last_to_end = None;
            for i in order {
                if tc[i] <= 0.0 {
                    continue;
                }
                let t_off = (t + tc[i]).min(pulse_end);
                if t_off > t {
                    firings.push(Firing {
                        thruster: i,
                        t_on: t,
                        t_off,
                        gamma: gamma[i],
                        thrust: self.f_max,
                    });
                    last_to_end = (t_off >= pulse_end - 1e-9).then_some(i);
                }
                t = t_off;
            }
            self.on_at_end = last_to_end;
        }
        Ok(Quantized {
            schedule: FiringSchedule { t0, dt, firings },
            stats,
        })
    }
}
