//! The general rows of the condensed QP, top to bottom: the soft state bounds (two rows per
//! bounded output and step, each with its slack), the gimbal-range rows (two per thruster and
//! step), the soft keep-out rows of a coordinated fleet (two per direction and step, each
//! with its slack; [`crate::keep_out`]) and any extra rows of the caller (the MILP MPC's
//! convex-hull rows).

use crate::keep_out::{keep_out_direction, KEEP_OUT_DIRECTIONS};
use geokeep_model::linear::{idx, NU, NX};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_qp::INFINITY;
use nalgebra::{DMatrix, DVector};

/// Extra general rows appended below the soft-bound and gimbal rows of the condensed QP: `rows`
/// (m×nv over the QP's variables, inputs then slacks) with their bounds.
#[derive(Debug, Clone)]
pub(crate) struct ExtraRows {
    pub rows: DMatrix<f64>,
    pub bl: DVector<f64>,
    pub bu: DVector<f64>,
}

/// The rows of the QP with their bounds and the sizes of the blocks.
pub(crate) struct Rows {
    pub a: DMatrix<f64>,
    pub bl: DVector<f64>,
    pub bu: DVector<f64>,
    /// Soft-bound rows (2 per output and step) at the top.
    pub n_soft: usize,
    /// Gimbal-range rows (2 per thruster and step) below them.
    pub n_gimbal: usize,
    /// Keep-out rows (2 per direction and step) below those.
    pub n_keep_out: usize,
}

/// Builds the rows over `nv` variables (NU·N inputs, one slack per output and step, then with
/// `keep_out_m` one slack per keep-out direction and step).
///
/// Soft bound of output `(state si, half-width w)` at step k, with the slack s: the upper row
/// `Γ_{si} U / w − s ≤ 1 − c_{si}/w` and the lower row `Γ_{si} U / w + s ≥ −1 − c_{si}/w`
/// (the bounds are set each step from the free response c, [`super::CondensedQp::update`]).
/// Gimbal range `γ_min ≤ γ_i ≤ γ_max`: `u_sin − tan γ_max u_cos ≤ 0 ≤ u_sin − tan γ_min u_cos`.
/// Keep-out direction `d_m` at step k, in units of the separation `d` (`keep_out_m`): the pair
/// `d_mᵀ Γ_pos U / d − s ≤ +∞` (never binding; it makes the slack a soft pair's,
/// [`geokeep_qp::soft`]) and `d_mᵀ Γ_pos U / d + s ≥ (L − d_mᵀ c_pos)/d`, the bound set each
/// step ([`super::CondensedQp::set_keep_out`]), open until a neighbour sets one.
pub(crate) fn condensed_rows(
    gamma: &DMatrix<f64>,
    outputs: &[(usize, f64)],
    n: usize,
    nv: usize,
    gimbal_limits_deg: Option<[f64; 2]>,
    keep_out_m: Option<f64>,
    extra: Option<ExtraRows>,
) -> Rows {
    let ny = outputs.len();
    let nu_all = NU * n;
    let n_soft = 2 * ny * n;
    let n_gimbal = if gimbal_limits_deg.is_some() {
        2 * N_THRUSTERS * n
    } else {
        0
    };
    let n_keep_out = keep_out_m.map_or(0, |_| 2 * KEEP_OUT_DIRECTIONS * n);
    let n_extra = extra.as_ref().map_or(0, |e| e.rows.nrows());
    let m = n_soft + n_gimbal + n_keep_out + n_extra;
    let mut a = DMatrix::<f64>::zeros(m, nv);
    let mut bl = DVector::<f64>::from_element(m, -INFINITY);
    let mut bu = DVector::<f64>::from_element(m, INFINITY);
    for k in 0..n {
        for (j, (si, w)) in outputs.iter().enumerate() {
            let row = gamma.row(NX * k + si) / *w;
            let s_col = nu_all + ny * k + j;
            let up = 2 * (ny * k + j);
            let lo = up + 1;
            a.view_mut((up, 0), (1, nu_all)).copy_from(&row);
            a.view_mut((lo, 0), (1, nu_all)).copy_from(&row);
            a[(up, s_col)] = -1.0;
            a[(lo, s_col)] = 1.0;
        }
    }
    if let Some([gmin, gmax]) = gimbal_limits_deg {
        let (tmin, tmax) = (gmin.to_radians().tan(), gmax.to_radians().tan());
        for k in 0..n {
            for i in 0..N_THRUSTERS {
                let base = n_soft + 2 * (N_THRUSTERS * k + i);
                let (cs, cc) = (NU * k + 2 * i, NU * k + 2 * i + 1);
                a[(base, cs)] = 1.0;
                a[(base, cc)] = -tmax;
                bu[base] = 0.0;
                a[(base + 1, cs)] = 1.0;
                a[(base + 1, cc)] = -tmin;
                bl[base + 1] = 0.0;
            }
        }
    }
    if let Some(d) = keep_out_m {
        let base = n_soft + n_gimbal;
        let first_slack = nu_all + ny * n;
        for k in 0..n {
            let pos = gamma.rows(NX * k + idx::DR, 3);
            for m in 0..KEEP_OUT_DIRECTIONS {
                let row = keep_out_direction(m).transpose() * pos / d;
                let up = base + 2 * (KEEP_OUT_DIRECTIONS * k + m);
                let s_col = first_slack + KEEP_OUT_DIRECTIONS * k + m;
                a.view_mut((up, 0), (1, nu_all)).copy_from(&row);
                a.view_mut((up + 1, 0), (1, nu_all)).copy_from(&row);
                a[(up, s_col)] = -1.0;
                a[(up + 1, s_col)] = 1.0;
            }
        }
    }
    if let Some(e) = &extra {
        let base = n_soft + n_gimbal + n_keep_out;
        a.view_mut((base, 0), (n_extra, nv)).copy_from(&e.rows);
        bl.rows_mut(base, n_extra).copy_from(&e.bl);
        bu.rows_mut(base, n_extra).copy_from(&e.bu);
    }
    Rows {
        a,
        bl,
        bu,
        n_soft,
        n_gimbal,
        n_keep_out,
    }
}
