//! The distances between the satellites of a fleet, on the truth (docs/fleet.md §4).
//!
//! Each satellite's truth is integrated with its own steps (its firings' switch times differ),
//! so every loop carries a [`TruthSampler`] that reads its position at the fleet's common sample
//! times `j · sample_s` by cubic Hermite interpolation between the integration steps around
//! them (the truth's own positions and velocities at both ends;
//! [`geokeep_model::truth::hermite`]). The distance of every pair at every sample
//! is kept ([`Separation`]); the closest approach and the time below the minimum separation
//! are taken over the scored samples.

use geokeep_model::truth::hermite;
use geokeep_model::truth::TruthState;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

use crate::observer::Observer;

/// Positions at the common sample times, read by the fleet after each period.
#[derive(Debug, Default)]
pub struct SampleBuffer {
    /// `(t, r)` of each sample since the fleet last drained the buffer.
    pub samples: Vec<(f64, Vector3<f64>)>,
}

/// An observer of one loop that interpolates its truth at the samples `j · sample_s`.
pub struct TruthSampler {
    sample_s: f64,
    /// The next sample's index.
    next: u64,
    /// The last integration step seen: `(t, r, v)`.
    last: (f64, Vector3<f64>, Vector3<f64>),
    buffer: Arc<Mutex<SampleBuffer>>,
}

impl TruthSampler {
    /// A sampler every `sample_s` from the truth state `x0` at `t0`, writing into `buffer`.
    pub fn new(sample_s: f64, t0: f64, x0: &TruthState, buffer: Arc<Mutex<SampleBuffer>>) -> Self {
        let mut s = Self {
            sample_s,
            next: (t0 / sample_s).ceil() as u64,
            last: (t0, x0.r(), x0.v()),
            buffer,
        };
        s.take(t0, &x0.r(), &x0.v());
        s
    }

    /// Samples every due time up to `t`, the state there being `(r, v)`.
    fn take(&mut self, t: f64, r: &Vector3<f64>, v: &Vector3<f64>) {
        let (t0, r0, v0) = self.last;
        let h = t - t0;
        let mut buf = self.buffer.lock().expect("sample buffer");
        loop {
            let ts = self.next as f64 * self.sample_s;
            if ts > t {
                break;
            }
            let p = if h > 0.0 {
                hermite(&r0, &v0, r, v, h, (ts - t0) / h).0
            } else {
                *r
            };
            buf.samples.push((ts, p));
            self.next += 1;
        }
        drop(buf);
        self.last = (t, *r, *v);
    }
}

impl Observer for TruthSampler {
    fn step(&mut self, t: f64, state: &TruthState) {
        if t > self.last.0 {
            self.take(t, &state.r(), &state.v());
        }
    }
}

/// The closest approach of the scored span.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClosestApproach {
    /// The distance (km).
    pub km: f64,
    /// The pair's names.
    pub pair: [String; 2],
    /// When (s from t = 0).
    pub t_s: f64,
}

/// Every pair's distance at every sample.
#[derive(Debug, Clone, Default)]
pub struct Separation {
    /// The satellites' names.
    pub names: Vec<String>,
    /// The pairs `(i, j)`, `i < j`, in row-major order.
    pub pairs: Vec<(usize, usize)>,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Whether each sample lies in the scored span.
    pub scored: Vec<bool>,
    /// Distances (m), one row of `pairs.len()` per sample.
    pub distance_m: Vec<Vec<f64>>,
    /// The sample interval (s).
    pub sample_s: f64,
}

impl Separation {
    /// An empty record for the satellites `names`.
    pub fn new(names: Vec<String>, sample_s: f64) -> Self {
        let n = names.len();
        let pairs = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .collect();
        Self {
            names,
            pairs,
            sample_s,
            ..Self::default()
        }
    }

    /// Adds the sample at `t` from each satellite's position `r[i]`.
    pub fn push(&mut self, t: f64, scored: bool, r: &[Vector3<f64>]) {
        let row = self
            .pairs
            .iter()
            .map(|&(i, j)| (r[i] - r[j]).norm())
            .collect();
        self.t.push(t);
        self.scored.push(scored);
        self.distance_m.push(row);
    }

    /// The smallest distance over the scored samples, with its pair and time (`None` for a
    /// fleet of one or no scored sample).
    pub fn closest_approach(&self) -> Option<ClosestApproach> {
        let mut best: Option<(f64, usize, f64)> = None;
        for (k, row) in self.distance_m.iter().enumerate() {
            if !self.scored[k] {
                continue;
            }
            for (p, &d) in row.iter().enumerate() {
                if best.is_none_or(|(b, _, _)| d < b) {
                    best = Some((d, p, self.t[k]));
                }
            }
        }
        best.map(|(d, p, t)| {
            let (i, j) = self.pairs[p];
            ClosestApproach {
                km: d / 1e3,
                pair: [self.names[i].clone(), self.names[j].clone()],
                t_s: t,
            }
        })
    }

    /// The scored time any pair spends below `min_m` (s): the scored samples with a pair
    /// below it, each counted for one sample interval.
    pub fn time_below_s(&self, min_m: f64) -> f64 {
        let n = self
            .distance_m
            .iter()
            .zip(&self.scored)
            .filter(|(row, &scored)| scored && row.iter().any(|&d| d < min_m))
            .count();
        n as f64 * self.sample_s
    }

    /// Writes `separation.csv`: `t_s`, `scored` (0/1) and one column `<a>-<b>_km` per pair.
    pub fn write(&self, w: impl std::io::Write) -> Result<(), csv::Error> {
        let mut out = csv::Writer::from_writer(w);
        let mut header = vec!["t_s".to_string(), "scored".to_string()];
        header.extend(
            self.pairs
                .iter()
                .map(|&(i, j)| format!("{}-{}_km", self.names[i], self.names[j])),
        );
        out.write_record(&header)?;
        let mut rec = Vec::with_capacity(header.len());
        for (k, row) in self.distance_m.iter().enumerate() {
            rec.clear();
            rec.push(format!("{}", self.t[k]));
            rec.push(if self.scored[k] { "1" } else { "0" }.to_string());
            rec.extend(row.iter().map(|d| format!("{:.4}", d / 1e3)));
            out.write_record(&rec)?;
        }
        out.flush()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_approach_and_time_below_are_of_the_scored_samples() {
        let mut s = Separation::new(vec!["a".into(), "b".into(), "c".into()], 600.0);
        assert_eq!(s.pairs, vec![(0, 1), (0, 2), (1, 2)]);
        let at = |x: [f64; 3]| x.map(|v| Vector3::new(v, 0.0, 0.0));
        s.push(0.0, false, &at([0.0, 100.0, 9000.0]));
        s.push(600.0, true, &at([0.0, 6000.0, 20000.0]));
        s.push(1200.0, true, &at([0.0, 4000.0, 8000.0]));
        let c = s.closest_approach().unwrap();
        assert_eq!(c.pair, ["a".to_string(), "b".to_string()]);
        assert_eq!((c.km, c.t_s), (4.0, 1200.0));
        assert_eq!(s.time_below_s(5000.0), 600.0);
        assert_eq!(s.time_below_s(3000.0), 0.0);
        let mut csv = Vec::new();
        s.write(&mut csv).unwrap();
        let text = String::from_utf8(csv).unwrap();
        assert!(text.starts_with("t_s,scored,a-b_km,a-c_km,b-c_km\n0,0,0.1000,9.0000,8.9000\n"));
    }
}
