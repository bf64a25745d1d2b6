//! Fault injection, **a testing aid**: the `[faults]` table makes a run misbehave on purpose so
//! that the paths which handle misbehaviour (fallback counting, a failed or panicking grid
//! cell, resuming a grid) can be tested. Everything is off by default, and a configuration that
//! uses none of it runs exactly as without this module.
//!
//! - `solver_failure_rate` / `solver_failure_period`: the controller's solve of a step is
//!   discarded ([`FaultyController`]) and the step falls back to the previous period's command,
//!   with [`SolveStatus::Fallback`], so the metrics count it as a fallback. The rate is drawn
//!   per step from a SplitMix64 stream seeded by `seed`: the same configuration fails the same
//!   steps.
//! - `panic_at_hour`: the simulator panics at the start of the control period that contains
//!   that simulated hour.
//! - `error_at_hour`: the simulation stops there with [`SimulationError::InjectedFault`].

use crate::error::SimulationError;
use geokeep_controllers::controller::StepContext;
use geokeep_controllers::controller::{Command, Controller, ControllerError, SolveStatus};
use geokeep_model::error::{require_non_negative, ConfigError};
use geokeep_model::linear::InputVector;
use geokeep_model::rng::SplitMix64;
use serde::{Deserialize, Serialize};

/// The `[faults]` table (a testing aid; `Default`: no faults).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultConfig {
    /// Probability that a control step's solve is discarded (0: never).
    pub solver_failure_rate: f64,
    /// Discard the solve of every `n`-th control step (steps `n`, `2n`, … counted from 1;
    /// 0: never).
    pub solver_failure_period: u64,
    /// Seed of the stream behind `solver_failure_rate`.
    pub seed: u64,
    /// Panic at this simulated hour (absent: never).
    pub panic_at_hour: Option<f64>,
    /// Stop the simulation with an error at this simulated hour (absent: never).
    pub error_at_hour: Option<f64>,
}

impl FaultConfig {
    /// Checks every field; `prefix` is the TOML path of the table (`"faults"`).
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let rate = self.solver_failure_rate;
        require_non_negative(&format!("{prefix}.solver_failure_rate"), rate)?;
        if rate > 1.0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.solver_failure_rate"),
                rate,
                "must be a probability in [0, 1]",
            ));
        }
        if self.seed > i64::MAX as u64 {
            return Err(ConfigError::invalid(
                format!("{prefix}.seed"),
                self.seed,
                "must fit a TOML integer (≤ 2⁶³ − 1)",
            ));
        }
        for (name, h) in [
            ("panic_at_hour", self.panic_at_hour),
            ("error_at_hour", self.error_at_hour),
        ] {
            if let Some(h) = h {
                require_non_negative(&format!("{prefix}.{name}"), h)?;
            }
        }
        Ok(())
    }

    /// Whether any solver failure is injected.
    pub fn injects_solver_failures(&self) -> bool {
        self.solver_failure_rate > 0.0 || self.solver_failure_period > 0
    }

    /// Called by the simulator at the start of the control period `[t, t + dt)` (s): panics or
    /// returns the injected error when a configured hour falls inside it.
    pub fn at_period(&self, t: f64, dt: f64) -> Result<(), SimulationError> {
        let inside = |h: Option<f64>| h.is_some_and(|h| (t..t + dt).contains(&(h * 3600.0)));
        if inside(self.panic_at_hour) {
            panic!(
                "injected panic at simulated hour {} (faults.panic_at_hour)",
                self.panic_at_hour.unwrap_or_default()
            );
        }
        if inside(self.error_at_hour) {
            return Err(SimulationError::InjectedFault(
                self.error_at_hour.unwrap_or_default(),
            ));
        }
        Ok(())
    }
}

/// A controller whose solves are discarded at the configured rate or period: the step returns
/// the previous period's command held (all thrusters off before the first one) with
/// [`SolveStatus::Fallback`], as a controller does whose solver failed. The wrapped
/// controller still solves every step, so its own state is what it would have been.
pub struct FaultyController {
    inner: Box<dyn Controller + Send>,
    rate: f64,
    period: u64,
    rng: SplitMix64,
    steps: u64,
    last_u: InputVector,
    /// The last step's solve was discarded.
    discarded: bool,
}

impl FaultyController {
    /// Wraps `inner` with the solver faults of `faults`.
    pub fn new(inner: Box<dyn Controller + Send>, faults: &FaultConfig) -> Self {
        Self {
            inner,
            rate: faults.solver_failure_rate,
            period: faults.solver_failure_period,
            rng: SplitMix64::new(faults.seed),
            steps: 0,
            last_u: InputVector::zeros(),
            discarded: false,
        }
    }

    /// Whether step `k` (counted from 1) is failed by the period; the rate's draw is taken
    /// separately, once per step.
    fn period_fails(&self, k: u64) -> bool {
        self.period > 0 && k % self.period == 0
    }
}

impl Controller for FaultyController {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn horizon(&self) -> usize {
        self.inner.horizon()
    }

    fn init(&mut self, ctx: &StepContext<'_>) -> Result<(), ControllerError> {
        self.inner.init(ctx)
    }

    fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        let cmd = self.inner.step(ctx)?;
        self.steps += 1;
        // One draw per step whatever the period says, so the two settings do not interact.
        let drawn = self.rng.chance(self.rate);
        self.discarded = drawn || self.period_fails(self.steps);
        let out = if self.discarded {
            Command::new(self.last_u, SolveStatus::Fallback, cmd.stats)
        } else {
            cmd
        };
        self.last_u = out.u;
        Ok(out)
    }

    fn predicted_positions(&self) -> Option<Vec<nalgebra::Vector3<f64>>> {
        // A discarded solve has no plan of its own.
        (!self.discarded).then(|| self.inner.predicted_positions())?
    }
}

/// `controller`, wrapped in a [`FaultyController`] when `faults` injects solver failures.
pub fn wrap(
    controller: Box<dyn Controller + Send>,
    faults: &FaultConfig,
) -> Box<dyn Controller + Send> {
    if faults.injects_solver_failures() {
        Box::new(FaultyController::new(controller, faults))
    } else {
        controller
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_field() {
        let bad = FaultConfig {
            solver_failure_rate: 1.5,
            ..Default::default()
        };
        let e = bad.validate("faults").unwrap_err().to_string();
        assert!(
            e.contains("faults.solver_failure_rate") && e.contains("1.5"),
            "{e}"
        );
        let bad = FaultConfig {
            panic_at_hour: Some(-1.0),
            ..Default::default()
        };
        let e = bad.validate("faults").unwrap_err().to_string();
        assert!(e.contains("faults.panic_at_hour"), "{e}");
        FaultConfig::default().validate("faults").unwrap();
    }

    #[test]
    fn an_hour_fires_in_the_period_that_contains_it() {
        let f = FaultConfig {
            error_at_hour: Some(2.5),
            ..Default::default()
        };
        assert!(f.at_period(0.0, 3600.0).is_ok());
        assert!(f.at_period(3600.0, 3600.0).is_ok());
        assert!(matches!(
            f.at_period(7200.0, 3600.0),
            Err(SimulationError::InjectedFault(h)) if h == 2.5
        ));
        assert!(f.at_period(10800.0, 3600.0).is_ok());
        let p = FaultConfig {
            panic_at_hour: Some(1.0),
            ..Default::default()
        };
        assert!(std::panic::catch_unwind(|| p.at_period(3600.0, 3600.0)).is_err());
        assert!(p.at_period(0.0, 3600.0).is_ok());
    }
}
