//! # geokeep-model
//!
//! The physics of geokeep: constants, frames and time, analytic ephemerides, perturbation
//! models, the spacecraft and its thruster geometry (paper eq. 2–4), the nonlinear truth
//! dynamics (eq. 1a–1d) with the inner-loop attitude controller and disturbance observer
//! (§III-A), and the integrator that honours thruster switch times.
//!
//! # Example
//!
//! The paper's spacecraft: its derived geometry has the nominal gimbal angle γ̄ = 40.14°, the
//! cant angles |δ_i| = 18.43° and the north-south station-keeping factor
//! 1/(cos δ cos γ̄) = 1.3789 of §III-D, and every nominal thrust line passes through the centre
//! of mass; the station is at the geostationary radius r̄ = (μ/ω_E²)^{1/3} ≈ 42 164.17 km.
//!
//! ```
//! use geokeep_model::constants::geo_radius;
//! use geokeep_model::spacecraft::{Geometry, SpacecraftConfig, N_THRUSTERS};
//!
//! let g = Geometry::new(&SpacecraftConfig::default());
//! for i in 0..N_THRUSTERS {
//!     assert!((g.gamma_nominal[i].to_degrees() - 40.14).abs() < 0.01);
//!     assert!((g.cant[i].to_degrees().abs() - 18.43).abs() < 0.01);
//!     assert!((g.nssk_factor(i) - 1.3789).abs() < 1e-4);
//!     // Zero torque at the nominal angle, for the full thrust f_max.
//!     assert!(g.torque(i, g.f_max, g.gamma_nominal[i]).norm() < 1e-15);
//! }
//! assert!((geo_radius() - 42_164.17e3).abs() < 10.0);
//! ```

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
