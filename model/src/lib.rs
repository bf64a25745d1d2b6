//! # geokeep-model
//!
//! The physics of geokeep: constants, frames and time, analytic ephemerides, perturbation
//! models, the spacecraft and its thruster geometry (paper eq. 2–4), the nonlinear truth
//! dynamics (eq. 1a–1d) with the inner-loop attitude controller and disturbance observer
//! (§III-A), and the integrator that honours thruster switch times.

pub mod attitude;
pub mod constants;
pub mod earth_of_date;
pub mod ephemeris;
pub mod error;
pub mod firing;
pub mod forces;
pub mod linear;
pub mod nutation;
pub mod operations;
pub mod precession;
pub mod registry;
pub mod rng;
pub mod rotation;
pub mod spacecraft;
pub mod time;
pub mod truth;
