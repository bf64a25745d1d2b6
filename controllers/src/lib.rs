//! geokeep-controllers: controllers and the QP solver back-ends they run on.

pub mod controller;
pub mod linear_loop;
pub mod lqr;
pub mod milp_mpc;
pub mod mpc;
pub mod qp_mpc;
pub mod registered;
pub mod registry;
pub mod riccati;
pub mod weights;
