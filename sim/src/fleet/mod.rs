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
//! and, with one satellite firing at a time, its firing slot ([`FiringSlot`]).

pub mod separation;
pub mod slot;
pub mod target;

pub use separation::{ClosestApproach, Separation, TruthSampler};
pub use slot::FiringSlot;
pub use target::RelativeTarget;

use crate::error::SimulationError;
use crate::output::RunOutput;
use crate::ClosedLoop;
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
}

/// What a fleet run leaves: each satellite's output, in the fleet's order, and the distances.
#[derive(Debug, Clone)]
pub struct FleetOutput {
    /// The satellites' names.
    pub names: Vec<String>,
    /// Each satellite's run.
    pub members: Vec<RunOutput>,
    /// Every pair's distance on the truth.
    pub separation: Separation,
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
            separation: Separation::new(names, sample_s),
        };
        fleet.record();
        Ok(fleet)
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
        }
    }
}
