//! The physics: every integration test of this package in one test binary (one link
//! instead of one per file), each file a module.

mod common;

mod attitude_loop;
mod earth_of_date;
mod ephemeris;
mod exponential_integrator;
mod geometry;
mod integrator_accuracy;
mod j2;
mod linear;
mod lunisolar;
mod truth_invariants;
