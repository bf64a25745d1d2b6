//! The exact magnitude limit ‖u_i‖₂ ≤ f_max of every thruster and step as second-order cones
//! (an option beyond the paper's box, eq. 8–9; Clarabel only).

use geokeep_model::linear::NU;
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_qp::SocConstraint;
use nalgebra::{DMatrix, DVector};

/// One cone per thruster and step over `nv` variables: `‖(u_sin, u_cos)‖₂ ≤ f_max` as
/// `‖(G x + h)[1..]‖₂ ≤ (G x + h)[0]` with G's first row zero and h = (f_max, 0, 0).
pub(crate) fn magnitude_cones(n: usize, nv: usize, f_max: f64) -> Vec<SocConstraint> {
    let mut socs = Vec::with_capacity(n * N_THRUSTERS);
    for k in 0..n {
        for i in 0..N_THRUSTERS {
            let mut g = DMatrix::<f64>::zeros(3, nv);
            g[(1, NU * k + 2 * i)] = 1.0;
            g[(2, NU * k + 2 * i + 1)] = 1.0;
            socs.push(SocConstraint {
                g,
                h: DVector::from_vec(vec![f_max, 0.0, 0.0]),
            });
        }
    }
    socs
}
