//! Co-location: a fleet of satellites in one slot (docs/fleet.md).
//!
//! A [`Fleet`] holds one [`ClosedLoop`] per satellite, each with its own truth, navigation,
//! controller, quantizer and operating rules, and steps them in lock-step, one control period
//! at a time, the satellites of a period in parallel. Loops built on one Sun/Moon table share
//! the Sun, Moon and Earth orientation of every step (the table is read-only). After each
//! period the fleet reads every satellite's truth at the common sample times and records every
//! pair's distance ([`separation`]).
//!
//! What keeps the satellites apart is in each loop: its target in the slot
//! ([`RelativeTarget`], a relative eccentricity and inclination vector the controller tracks)
//! and, with one satellite firing at a time, its firing slot ([`FiringSlot`]). A
//! **coordinated** fleet ([`Fleet::coordinated`]) adds what each plan knows of the others:
//! after every period the satellites' predicted trajectories are exchanged, as over a ground
//! link, and each satellite's next plan keeps the linearised keep-out half-spaces of
//! [`geokeep_controllers::keep_out`] against the others' predictions along its horizon
//! ([`keep_out_bounds`]).

pub mod separation;
pub mod slot;
pub mod target;

pub use separation::{ClosestApproach, Separation, TruthSampler};
pub use slot::FiringSlot;
pub use target::RelativeTarget;

use crate::error::SimulationError;
use crate::output::RunOutput;
use crate::{ClosedLoop, PlannedPositions};
use geokeep_controllers::keep_out::KeepOut;
use nalgebra::Vector3;
use rayon::prelude::*;
use separation::SampleBuffer;
use std::sync::{Arc, Mutex};

/// One satellite of a fleet: its name and its loop.
pub struct Member<'a> {
    /// The satellite's name.
    pub name: String,
    /// Its closed loop.
    pub closed_loop: ClosedLoop<'a>,
    buffer: Arc<Mutex<SampleBuffer>>,
}

/// A fleet's loops, stepped in lock-step (module docs).
pub struct Fleet<'a> {
    members: Vec<Member<'a>>,
    separation: Separation,
    /// The separation (m) a coordinated fleet's plans keep ([`Fleet::coordinated`]).
    keep_out_m: Option<f64>,
    /// Each satellite's scored periods planned with a keep-out row bounded.
    keep_out_periods: Vec<u64>,
}

/// A pair is kept apart at a horizon step when the two predictions are closer than this many
/// times the separation there. A row binds at the predictions only when they are closer than
/// the separation ([`KeepOut::add`]); the margin keeps the rows in the QP for plans that move
/// towards each other, while the periods in which no pair is that close are solved on the QP
/// without keep-out rows, at its cost.
pub const KEEP_OUT_ACTIVATION: f64 = 2.0;

/// What a fleet run leaves: each satellite's output, in the fleet's order, and the distances.
#[derive(Debug, Clone)]
pub struct FleetOutput {
    /// The satellites' names.
    pub names: Vec<String>,
    /// Each satellite's run.
    pub members: Vec<RunOutput>,
    /// Every pair's distance on the truth.
    pub separation: Separation,
    /// Each satellite's scored periods planned with a keep-out row bounded (a coordinated
    /// fleet's; zero otherwise).
    pub keep_out_periods: Vec<u64>,
}

impl<'a> Fleet<'a> {
    /// A fleet of `loops` (name, loop), all on the same clock, sampled every `sample_s`.
    pub fn new(
        loops: Vec<(String, ClosedLoop<'a>)>,
        sample_s: f64,
    ) -> Result<Self, SimulationError> {
        let first = *loops
            .first()
            .ok_or_else(|| SimulationError::Fleet("a fleet needs one satellite".into()))?
            .1
            .clock();
        let names: Vec<String> = loops.iter().map(|(n, _)| n.clone()).collect();
        let mut members = Vec::with_capacity(loops.len());
        for (name, mut closed_loop) in loops {
            if *closed_loop.clock() != first {
                return Err(SimulationError::Fleet(format!(
                    "satellite {name} runs on another clock ({:?}) than the first ({first:?})",
                    closed_loop.clock()
                )));
            }
            let buffer = Arc::new(Mutex::new(SampleBuffer::default()));
            let sampler = TruthSampler::new(
                sample_s,
                first.t(),
                closed_loop.truth(),
                Arc::clone(&buffer),
            );
            closed_loop.observe(sampler);
            members.push(Member {
                name,
                closed_loop,
                buffer,
            });
        }
        let mut fleet = Self {
            members,
            keep_out_periods: vec![0; names.len()],
            separation: Separation::new(names, sample_s),
            keep_out_m: None,
        };
        fleet.record();
        Ok(fleet)
    }

    /// Coordinates the fleet (module docs): from the next period on, each satellite plans with
    /// keep-out bounds that keep it `separation_m` away from the others' predictions. Every
    /// controller must have been built with keep-out rows
    /// ([`geokeep_controllers::registry::build_keeping_out`]).
    pub fn coordinated(mut self, separation_m: f64) -> Self {
        self.keep_out_m = Some(separation_m);
        self
    }

    /// The satellites.
    pub fn members(&self) -> &[Member<'a>] {
        &self.members
    }

    /// Whether every period has run.
    pub fn is_done(&self) -> bool {
        self.members[0].closed_loop.is_done()
    }

    /// The distances so far.
    pub fn separation(&self) -> &Separation {
        &self.separation
    }

    /// Advances every satellite one control period, in parallel, and records the distances of
    /// the period's samples.
    pub fn step_period(&mut self) -> Result<(), SimulationError> {
        if let Some(d) = self.keep_out_m {
            let bounds = keep_out_bounds(&self.members, d);
            let clock = self.members[0].closed_loop.clock();
            let scored = clock.is_scored(clock.t());
            for ((m, b), count) in self
                .members
                .iter_mut()
                .zip(bounds)
                .zip(&mut self.keep_out_periods)
            {
                *count += u64::from(scored && !b.is_open());
                m.closed_loop.set_keep_out(Some(b));
            }
        }
        self.members
            .par_iter_mut()
            .try_for_each(|m| m.closed_loop.step_period().map(|_| ()))?;
        self.record();
        Ok(())
    }

    /// Moves the samples of every satellite into the separation record.
    fn record(&mut self) {
        let t_score = self.members[0].closed_loop.clock().t_score;
        // The samples every satellite has reached (a satellite whose last integration step
        // ends short of a sample gives it at its next step).
        let n = self
            .members
            .iter()
            .map(|m| m.buffer.lock().expect("sample buffer").samples.len())
            .min()
            .unwrap_or(0);
        let drained: Vec<Vec<_>> = self
            .members
            .iter()
            .map(|m| {
                let mut b = m.buffer.lock().expect("sample buffer");
                b.samples.drain(..n).collect()
            })
            .collect();
        for k in 0..n {
            let t = drained[0][k].0;
            let r: Vec<_> = drained.iter().map(|d| d[k].1).collect();
            self.separation.push(t, t >= t_score, &r);
        }
    }

    /// Runs every period left (`progress(fraction)` after each) and closes every loop.
    pub fn run(mut self, mut progress: impl FnMut(f64)) -> Result<FleetOutput, SimulationError> {
        while !self.is_done() {
            crate::interrupt::check(self.members[0].closed_loop.clock().t())?;
            self.step_period()?;
            let c = self.members[0].closed_loop.clock();
            progress(c.k as f64 / c.periods as f64);
        }
        Ok(self.finish())
    }

    /// Closes every loop.
    pub fn finish(self) -> FleetOutput {
        let names = self.separation.names.clone();
        let members = self
            .members
            .into_par_iter()
            .map(|m| m.closed_loop.finish())
            .collect();
        FleetOutput {
            names,
            members,
            separation: self.separation,
            keep_out_periods: self.keep_out_periods,
        }
    }
}

/// Where a satellite is predicted at `t` in the slot's Hill frame by its last plan `plan`:
/// the plan's position there (plans are made at period starts, so `t` falls on one of its
/// steps), or beyond its horizon the plan's last tracking error held on the target.
fn predicted_at(member: &ClosedLoop<'_>, plan: &PlannedPositions, t: f64, dt: f64) -> Vector3<f64> {
    let k = ((t - plan.t) / dt).round() as usize;
    match plan.positions.get(k.wrapping_sub(1)) {
        Some(r) if k >= 1 => *r,
        _ => {
            let last = plan.positions.len();
            let t_last = plan.t + last as f64 * dt;
            plan.positions[last - 1] - member.target_position(t_last) + member.target_position(t)
        }
    }
}

/// Each satellite's keep-out bounds for the period that starts now: at every step of its
/// horizon, a half-space away from each other satellite whose prediction is within
/// [`KEEP_OUT_ACTIVATION`] × `separation_m` of its own, about the midpoint of the two
/// predictions ([`KeepOut::add`]). The predictions are the last plans, exchanged after the
/// period before ([`predicted_at`]): each satellite plans on what the others said one period
/// ago. A pair of which one has no plan yet (the first period) is not bounded: a target is not
/// a prediction of where a satellite away from it goes.
pub fn keep_out_bounds(members: &[Member<'_>], separation_m: f64) -> Vec<KeepOut> {
    let clock = members[0].closed_loop.clock();
    let (t, dt) = (clock.t(), clock.dt);
    let horizons: Vec<usize> = members
        .iter()
        .map(|m| m.closed_loop.controller().horizon())
        .collect();
    let n_max = horizons.iter().copied().max().unwrap_or(0);
    // predicted[j][k]: satellite j at t + (k + 1) Δt.
    let predicted: Vec<Option<Vec<Vector3<f64>>>> = members
        .iter()
        .map(|m| {
            let plan = m
                .closed_loop
                .planned_positions()
                .filter(|p| !p.positions.is_empty())?;
            Some(
                (0..n_max)
                    .map(|k| predicted_at(&m.closed_loop, plan, t + (k + 1) as f64 * dt, dt))
                    .collect(),
            )
        })
        .collect();
    members
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let mut ko = KeepOut::open(horizons[i]);
            let Some(mine) = &predicted[i] else {
                return ko;
            };
            for k in 0..horizons[i] {
                let own = mine[k];
                let offset = m.closed_loop.target_position(t + (k + 1) as f64 * dt);
                for (j, other) in predicted.iter().enumerate() {
                    let Some(other) = other.as_ref().filter(|_| j != i) else {
                        continue;
                    };
                    let gap = (own - other[k]).norm();
                    if gap >= KEEP_OUT_ACTIVATION * separation_m {
                        continue;
                    }
                    // Two predictions on top of each other have no direction between them:
                    // the first of the pair goes up, the second down, so that the two push
                    // apart rather than the same way.
                    let own = if gap > 1e-6 * separation_m {
                        own
                    } else if i < j {
                        other[k] + Vector3::x()
                    } else {
                        other[k] - Vector3::x()
                    };
                    ko.add(k, &own, &other[k], &offset, separation_m);
                }
            }
            ko
        })
        .collect()
}
