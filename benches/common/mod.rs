//! The one criterion configuration shared by every bench.
#![allow(dead_code)]

use criterion::Criterion;
use std::time::Duration;

/// Modest sample counts so that the whole bench suite runs in a few minutes on two cores.
pub fn criterion() -> Criterion {
    Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5))
        .noise_threshold(0.03)
}
