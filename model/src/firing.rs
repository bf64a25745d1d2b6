//! Thruster firings: the on-intervals the truth integrates (eq. 2–4 with the gimbal angle of
//! each firing) and the schedule of one control period, which quantizers and controllers
//! return.

use crate::linear::InputVector;
use crate::spacecraft::N_THRUSTERS;
use serde::{Deserialize, Serialize};

/// One thruster on-interval: thruster `thruster` (0-based) delivers `thrust` N at gimbal angle
/// `gamma` (rad) over `[t_on, t_off)` (s since the epoch).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Firing {
    /// Thruster index 0..4.
    pub thruster: usize,
    /// Switch-on time (s).
    pub t_on: f64,
    /// Switch-off time (s).
    pub t_off: f64,
    /// Gimbal angle γ during the firing (rad).
    pub gamma: f64,
    /// Thrust magnitude (N): `f_max` for an on-off thruster.
    pub thrust: f64,
}

/// The on-intervals of one control period, in absolute time (s since the epoch).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FiringSchedule {
    /// Start of the period (s).
    pub t0: f64,
    /// Length of the period (s).
    pub dt: f64,
    /// On-intervals, each within `[t0, t0 + dt]`, ordered by switch-on time.
    pub firings: Vec<Firing>,
}

impl FiringSchedule {
    /// An empty schedule (all thrusters off) for the period `[t0, t0 + dt]`.
    pub fn off(t0: f64, dt: f64) -> Self {
        Self {
            t0,
            dt,
            firings: Vec::new(),
        }
    }

    /// Total on-time of each thruster (s).
    pub fn on_time(&self) -> [f64; N_THRUSTERS] {
        let mut t = [0.0; N_THRUSTERS];
        for f in &self.firings {
            t[f.thruster] += f.t_off - f.t_on;
        }
        t
    }

    /// Number of pulses (on-intervals) of each thruster.
    pub fn pulses(&self) -> [usize; N_THRUSTERS] {
        let mut n = [0; N_THRUSTERS];
        for f in &self.firings {
            n[f.thruster] += 1;
        }
        n
    }

    /// The delivered impulse in command coordinates: `Σ thrust·(t_off − t_on)·[sin γ, cos γ]`
    /// per thruster (N s), comparable with `u · dt`.
    pub fn impulse(&self) -> InputVector {
        let mut out = InputVector::zeros();
        for f in &self.firings {
            let d = f.thrust * (f.t_off - f.t_on);
            out[2 * f.thruster] += d * f.gamma.sin();
            out[2 * f.thruster + 1] += d * f.gamma.cos();
        }
        out
    }

    /// Largest number of thrusters on at the same instant.
    pub fn max_simultaneous(&self) -> usize {
        let mut events: Vec<(f64, i32)> = Vec::with_capacity(2 * self.firings.len());
        for f in &self.firings {
            if f.t_off > f.t_on {
                events.push((f.t_on, 1));
                events.push((f.t_off, -1));
            }
        }
        // Offs before ons at the same instant: back-to-back firings do not overlap.
        events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let (mut cur, mut max) = (0i32, 0i32);
        for (_, d) in events {
            cur += d;
            max = max.max(cur);
        }
        max as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn firing(thruster: usize, t_on: f64, t_off: f64) -> Firing {
        Firing {
            thruster,
            t_on,
            t_off,
            gamma: 0.7,
            thrust: 0.1,
        }
    }

    #[test]
    fn schedule_accounting() {
        let s = FiringSchedule {
            t0: 0.0,
            dt: 100.0,
            firings: vec![
                firing(0, 0.0, 10.0),
                firing(1, 10.0, 30.0),
                firing(0, 50.0, 55.0),
            ],
        };
        assert_eq!(s.on_time(), [15.0, 20.0, 0.0, 0.0]);
        assert_eq!(s.pulses(), [2, 1, 0, 0]);
        assert_eq!(s.max_simultaneous(), 1);
        let imp = s.impulse();
        assert!((imp[0] - 1.5 * 0.7f64.sin()).abs() < 1e-15);
        let mut s2 = s.clone();
        s2.firings.push(firing(2, 5.0, 12.0));
        assert_eq!(s2.max_simultaneous(), 2);
    }
}
