//! What is fixed at setup: the stage-wise QP, its sizes and its matrices in the column-major
//! layout of the kernels.

use nalgebra::DMatrix;

use super::StageQp;

/// The stage-wise QP the solver was set up for, read by every solve.
#[derive(Debug, Clone)]
pub(super) struct Problem {
    /// The QP as given (its outputs, input rows and slack weight are read as they are).
    pub(super) stage: StageQp,
    /// n_x, n_u, n_y (outputs per step), n_d (input rows per stage) and the horizon N.
    pub(super) nx: usize,
    pub(super) nu: usize,
    pub(super) ny: usize,
    pub(super) nd: usize,
    pub(super) n: usize,
    /// A, B, Q_1 … Q_N and R, column-major.
    pub(super) a: Vec<f64>,
    pub(super) b: Vec<f64>,
    pub(super) q: Vec<Vec<f64>>,
    pub(super) r: Vec<f64>,
}

fn column_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.as_slice().to_vec()
}

impl Problem {
    /// The fixed data of `stage` (already validated).
    pub(super) fn new(stage: &StageQp) -> Self {
        Problem {
            nx: stage.nx(),
            nu: stage.nu(),
            ny: stage.ny(),
            nd: stage.nd(),
            n: stage.horizon(),
            a: column_major(&stage.a),
            b: column_major(&stage.b),
            q: stage.q.iter().map(column_major).collect(),
            r: column_major(&stage.r),
            stage: stage.clone(),
        }
    }
}
