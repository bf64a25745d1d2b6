//! The stage-wise QP: its fixed part ([`StageQp`]), its natural per-solve data ([`StageData`])
//! and its condensed twin (module docs of [`super`]).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::checks::{check_dim, check_matrix_finite, check_positive};
use crate::{Entry, QpData, QpError, QpProblem, INFINITY};

/// The fixed part of a stage-wise QP (module docs): dynamics, weights, outputs and input rows,
/// the same at every stage except the state weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageQp {
    /// `A` (n_x × n_x).
    pub a: DMatrix<f64>,
    /// `B` (n_x × n_u).
    pub b: DMatrix<f64>,
    /// `Q_1 … Q_N` (n_x × n_x each, symmetric positive semidefinite; the ½ xᵀQx convention).
    pub q: Vec<DMatrix<f64>>,
    /// `R` of every stage (n_u × n_u, symmetric positive definite; ½ uᵀRu).
    pub r: DMatrix<f64>,
    /// The soft outputs of every step x_1 … x_N: `(state index i_j, half-width w_j)`, with
    /// `y_j = x[i_j] / w_j` (so a bound of ±1 is the window).
    pub outputs: Vec<(usize, f64)>,
    /// `q_s` of every slack (½ q_s s²), > 0.
    pub slack_hessian: f64,
    /// `D` (n_d × n_u): rows on the inputs of every stage (n_d may be 0).
    pub input_rows: DMatrix<f64>,
}

impl StageQp {
    /// Horizon N.
    pub fn horizon(&self) -> usize {
        self.q.len()
    }

    /// n_x.
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }

    /// n_u.
    pub fn nu(&self) -> usize {
        self.b.ncols()
    }

    /// Outputs per step.
    pub fn ny(&self) -> usize {
        self.outputs.len()
    }

    /// Input rows per stage.
    pub fn nd(&self) -> usize {
        self.input_rows.nrows()
    }

    /// Variables of the condensed twin: n_u N inputs and n_y N slacks.
    pub fn n_variables(&self) -> usize {
        (self.nu() + self.ny()) * self.horizon()
    }

    /// General rows of the condensed twin: 2 n_y N soft rows and n_d N input rows.
    pub fn n_rows(&self) -> usize {
        (2 * self.ny() + self.nd()) * self.horizon()
    }

    /// Checks dimensions, finiteness, the output indices and scales and the slack weight.
    pub fn validate(&self) -> Result<(), QpError> {
        let (nx, nu, n) = (self.nx(), self.nu(), self.horizon());
        let dim = |field: &'static str, what: &'static str, expected: usize, found: usize| {
            check_dim(field, what, expected, found)
        };
        if n == 0 {
            return Err(QpError::DimensionMismatch {
                field: "q",
                what: "stage weights (the horizon)",
                expected: 1,
                found: 0,
            });
        }
        dim("A", "columns", nx, self.a.ncols())?;
        dim("B", "rows", nx, self.b.nrows())?;
        dim("R", "rows", nu, self.r.nrows())?;
        dim("R", "columns", nu, self.r.ncols())?;
        dim("input_rows", "columns", nu, self.input_rows.ncols())?;
        check_matrix_finite("A", &self.a)?;
        check_matrix_finite("B", &self.b)?;
        check_matrix_finite("R", &self.r)?;
        check_matrix_finite("input_rows", &self.input_rows)?;
        for q in &self.q {
            dim("Q", "rows", nx, q.nrows())?;
            dim("Q", "columns", nx, q.ncols())?;
            check_matrix_finite("Q", q)?;
        }
        for (j, &(i, w)) in self.outputs.iter().enumerate() {
            if i >= nx {
                return Err(QpError::DimensionMismatch {
                    field: "outputs",
                    what: "as the state index of an output (one past the last state)",
                    expected: nx,
                    found: i,
                });
            }
            if !(w.is_finite() && w > 0.0) {
                return Err(QpError::NotFinite {
                    field: "outputs (half-width)",
                    entry: Entry::Vector(j),
                    value: w,
                });
            }
        }
        check_positive("slack_hessian", self.slack_hessian)
    }

    /// The prediction matrix Γ (n_x N × n_u N) of x_1 … x_N in terms of the inputs: block
    /// (k, j) = A^{k−j} B for j ≤ k.
    pub fn prediction_matrix(&self) -> DMatrix<f64> {
        let (nx, nu, n) = (self.nx(), self.nu(), self.horizon());
        let mut gamma = DMatrix::<f64>::zeros(nx * n, nu * n);
        let mut apow_b = self.b.clone();
        for d in 0..n {
            for j in 0..(n - d) {
                let k = j + d;
                gamma
                    .view_mut((nx * k, nu * j), (nx, nu))
                    .copy_from(&apow_b);
            }
            apow_b = &self.a * apow_b;
        }
        gamma
    }

    /// The condensed twin (module docs) with zero linear term and the bounds of `data` — for
    /// checks and for the dense back-ends; the structured solver never forms it. With
    /// `data = None`: inputs and rows unbounded, slacks ≥ 0.
    pub fn condensed(&self, data: Option<QpData>) -> QpProblem {
        let (nx, nu, ny, nd, n) = (self.nx(), self.nu(), self.ny(), self.nd(), self.horizon());
        let gamma = self.prediction_matrix();
        let nv = self.n_variables();
        let nu_all = nu * n;
        let mut h = DMatrix::<f64>::zeros(nv, nv);
        let mut qbar_gamma = DMatrix::<f64>::zeros(nx * n, nu_all);
        for k in 0..n {
            let blk = &self.q[k] * gamma.rows(nx * k, nx);
            qbar_gamma.rows_mut(nx * k, nx).copy_from(&blk);
        }
        let huu = gamma.transpose() * qbar_gamma;
        h.view_mut((0, 0), (nu_all, nu_all)).copy_from(&huu);
        for k in 0..n {
            let mut blk = h.view_mut((nu * k, nu * k), (nu, nu));
            blk += &self.r;
        }
        for i in nu_all..nv {
            h[(i, i)] = self.slack_hessian;
        }
        let h = (&h + h.transpose()) * 0.5;
        let m = self.n_rows();
        let mut a = DMatrix::<f64>::zeros(m, nv);
        for k in 0..n {
            for (j, &(si, w)) in self.outputs.iter().enumerate() {
                let row = gamma.row(nx * k + si) / w;
                let up = 2 * (ny * k + j);
                let s_col = nu_all + ny * k + j;
                a.view_mut((up, 0), (1, nu_all)).copy_from(&row);
                a.view_mut((up + 1, 0), (1, nu_all)).copy_from(&row);
                a[(up, s_col)] = -1.0;
                a[(up + 1, s_col)] = 1.0;
            }
            for r in 0..nd {
                let row = 2 * ny * n + nd * k + r;
                for i in 0..nu {
                    a[(row, nu * k + i)] = self.input_rows[(r, i)];
                }
            }
        }
        let data = data.unwrap_or_else(|| {
            let mut d = QpData::unbounded(DVector::zeros(nv), m);
            for i in nu_all..nv {
                d.lb[i] = 0.0;
            }
            d
        });
        QpProblem {
            h,
            a,
            socs: Vec::new(),
            data,
        }
    }

    /// Checks that `data` has the layout of the condensed twin: sizes, slacks in `[lb, +∞)`,
    /// soft rows one-sided (the upper row without a lower bound and the lower row without an
    /// upper bound).
    pub(crate) fn check_layout(&self, data: &QpData) -> Result<(), QpError> {
        let (nu, ny, n) = (self.nu(), self.ny(), self.horizon());
        data.validate(self.n_variables(), self.n_rows())?;
        for i in (nu * n)..self.n_variables() {
            if data.ub[i] < INFINITY {
                return Err(QpError::Backend {
                    backend: "riccati",
                    message: format!(
                        "ub[{i}] = {} bounds a slack from above; the stage-wise form needs +inf",
                        data.ub[i]
                    ),
                });
            }
        }
        for r in 0..(ny * n) {
            let (up, lo) = (2 * r, 2 * r + 1);
            if data.bl[up] > -INFINITY || data.bu[lo] < INFINITY {
                return Err(QpError::Backend {
                    backend: "riccati",
                    message: format!(
                        "soft rows {up} and {lo} must be one-sided (bl[{up}] = {}, bu[{lo}] = {})",
                        data.bl[up], data.bu[lo]
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The natural stage-wise data (module docs of [`super`]): the initial state, the forcing
/// `c_0 … c_{N−1}` and the state linear terms `q_1 … q_N` (flat, n_x N each), and the linear
/// term and bounds of `z` and of the rows in the layout of the condensed twin.
#[derive(Debug, Clone, PartialEq)]
pub struct StageData {
    /// x_0 (n_x).
    pub x0: DVector<f64>,
    /// c_0 … c_{N−1} (n_x N).
    pub forcing: DVector<f64>,
    /// q_1 … q_N (n_x N).
    pub q_lin: DVector<f64>,
    /// f, lb, ub of `z` and bl, bu of the soft and input rows.
    pub qp: QpData,
}
