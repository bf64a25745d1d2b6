//! geokeep-qp: dense convex QP back-ends and a branch and bound over them, for the MPCs of
//! geokeep (`docs/architecture.md` §6). The crate depends on no other geokeep crate.
//!
//! Every back-end solves
//!
//! ```text
//! min ½ xᵀ H x + fᵀ x   s.t.   lb ≤ x ≤ ub,   bl ≤ A x ≤ bu   [, ‖(G x + h)[1..]‖₂ ≤ (G x + h)[0]]
//! ```
//!
//! with H symmetric positive definite. A bound whose magnitude is at least [`INFINITY`]
//! (1e30) or that is ±∞ means "no bound"; `bl[i] = bu[i]` is an equality row.
//!
//! A [`QpProblem`] is the fixed part (H, A, cones) and one [`QpData`], the part that changes
//! between solves (f and the bounds). The MPC sets a back-end up once for fixed H and A (each
//! back-end's typed `new(problem, settings)`) and then calls [`QpSolver::solve`] once per
//! control period with new [`QpData`]. [`QpSolver`] is object-safe: the MPC holds a
//! `Box<dyn QpSolver>`. Back-ends:
//!
//! - [`ActiveSetSolver`]: a project-written warm-started dual active-set solver, the default
//!   and the fast one (no cones). Beyond [`QpSolver`] it offers what a branch and bound over it
//!   needs: the final working set, solves warm-started from a given working set, a time limit,
//!   an objective cutoff and the dual objective as a lower bound;
//! - [`ClarabelSolver`]: the interior-point solver Clarabel on the sparse form, the reference
//!   and the only one that accepts second-order cones;
//! - [`HighsQpSolver`]: HiGHS's QP solver, a peer for the benchmarks (cold, rebuilt per solve);
//! - [`SoftBoundSolver`]: the active set on a QP with soft bounds (slack pairs), solving the
//!   slack-free QP first and the soft one only when the hard answer is not the soft optimum;
//!   the MPC's default.
//!
//! [`bnb::BranchAndBound`] searches a QP with exclusive sets (at most one group of variables
//! of each set nonzero) over the active set, for the MILP MPC.
//!
//! Infeasibility, iteration and time limits and numerical failures are outcomes ([`QpStatus`]),
//! not errors; [`QpError`] is for malformed input.

use std::fmt;
use std::time::Duration;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub mod active_set;
pub mod bnb;
pub mod clarabel;
pub mod highs_qp;
mod kernels;
pub mod riccati;
pub mod soft;
#[doc(hidden)]
pub mod testing;

pub use active_set::{ActiveSetSettings, ActiveSetSolver, WorkingSet};
pub use clarabel::{ClarabelSettings, ClarabelSolver};
pub use highs_qp::HighsQpSolver;
pub use riccati::{RiccatiSettings, RiccatiSolver, StageData, StageQp};
pub use soft::{soft_pairs, SoftBoundSolver, SoftPair};

/// Bounds of at least this magnitude mean "no bound".
pub const INFINITY: f64 = 1e30;

/// `true` when `v` as a lower bound means "no bound".
#[inline]
pub(crate) fn no_lower(v: f64) -> bool {
    v <= -INFINITY
}

/// `true` when `v` as an upper bound means "no bound".
#[inline]
pub(crate) fn no_upper(v: f64) -> bool {
    v >= INFINITY
}

/// A second-order cone constraint `‖(G x + h)[1..]‖₂ ≤ (G x + h)[0]` with `G` of size k×n.
///
/// The MPC uses it for the exact magnitude limit ‖u_i‖₂ ≤ f_max (first row of G zero, h₀ = f_max,
/// the other rows selecting the components of u_i).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawSoc", into = "RawSoc")]
pub struct SocConstraint {
    /// k×n, k ≥ 1.
    pub g: DMatrix<f64>,
    /// k entries.
    pub h: DVector<f64>,
}

/// The data of a QP that change between solves: the linear term and the bounds.
///
/// A bound whose magnitude is at least [`INFINITY`] or that is ±∞ means "no bound";
/// `bl[i] = bu[i]` (`lb[i] = ub[i]`) is an equality row (a fixed variable).
#[derive(Debug, Clone, PartialEq)]
pub struct QpData {
    /// Linear term, n entries.
    pub f: DVector<f64>,
    /// Lower bounds on x, n entries.
    pub lb: DVector<f64>,
    /// Upper bounds on x, n entries.
    pub ub: DVector<f64>,
    /// Lower bounds on A x, m entries.
    pub bl: DVector<f64>,
    /// Upper bounds on A x, m entries.
    pub bu: DVector<f64>,
}

impl QpData {
    /// Linear term `f`, unbounded variables and `m` unbounded rows.
    pub fn unbounded(f: DVector<f64>, m: usize) -> Self {
        let n = f.len();
        QpData {
            f,
            lb: DVector::from_element(n, f64::NEG_INFINITY),
            ub: DVector::from_element(n, f64::INFINITY),
            bl: DVector::from_element(m, f64::NEG_INFINITY),
            bu: DVector::from_element(m, f64::INFINITY),
        }
    }

    /// Number of variables (entries of `f`).
    pub fn n(&self) -> usize {
        self.f.len()
    }

    /// Number of general rows (entries of `bl`).
    pub fn m(&self) -> usize {
        self.bl.len()
    }

    /// Checks the sizes against n variables and m rows, finiteness of `f` (NaN nowhere) and
    /// the order of the bounds. O(n + m), no allocation; every solve runs it.
    pub fn validate(&self, n: usize, m: usize) -> Result<(), QpError> {
        check_dim("f", "entries", n, self.f.len())?;
        check_dim("lb", "entries", n, self.lb.len())?;
        check_dim("ub", "entries", n, self.ub.len())?;
        check_dim("bl", "entries", m, self.bl.len())?;
        check_dim("bu", "entries", m, self.bu.len())?;
        // Fast path (one branch-light pass); the detailed checks name the culprit.
        let pair_ok = |lo: &DVector<f64>, hi: &DVector<f64>| {
            lo.iter().zip(hi.iter()).fold(true, |ok, (&l, &u)| {
                ok & (l <= u) & (l < INFINITY) & (u > -INFINITY)
            })
        };
        let f_ok = self.f.iter().fold(true, |ok, v| ok & v.is_finite());
        if f_ok && pair_ok(&self.lb, &self.ub) && pair_ok(&self.bl, &self.bu) {
            return Ok(());
        }
        check_vector_finite("f", &self.f)?;
        check_bound_pair("lb", "ub", &self.lb, &self.ub)?;
        check_bound_pair("bl", "bu", &self.bl, &self.bu)?;
        Ok(())
    }

    /// The lower and upper bound of constraint `c`: variable `c` for `c < n`, general row
    /// `c − n` otherwise.
    #[inline]
    pub(crate) fn limits(&self, c: usize) -> (f64, f64) {
        let n = self.f.len();
        if c < n {
            (self.lb[c], self.ub[c])
        } else {
            (self.bl[c - n], self.bu[c - n])
        }
    }
}

/// A dense QP `min ½ xᵀHx + fᵀx s.t. lb ≤ x ≤ ub, bl ≤ Ax ≤ bu` and optional cones: the fixed
/// part (H, A, cones) and the per-solve [`QpData`].
///
/// Serialises as `{"H": [[..],..], "f": [..], "lb", "ub", "A": [[..],..], "bl", "bu"}`
/// (matrices as arrays of rows; `"socs"` only when there are cones). JSON has no infinity, so
/// "no bound" is written as ±1e30 and read back as ±1e30, which means the same.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawQp", into = "RawQp")]
pub struct QpProblem {
    /// n×n symmetric positive definite Hessian.
    pub h: DMatrix<f64>,
    /// m×n general constraint rows (m may be 0).
    pub a: DMatrix<f64>,
    /// Second-order cones (only [`ClarabelSolver`] accepts them).
    pub socs: Vec<SocConstraint>,
    /// Linear term and bounds.
    pub data: QpData,
}

impl QpProblem {
    /// A problem without general rows, unbounded variables and no cones.
    pub fn unconstrained(h: DMatrix<f64>, f: DVector<f64>) -> Self {
        let n = f.len();
        QpProblem {
            h,
            a: DMatrix::zeros(0, n),
            socs: Vec::new(),
            data: QpData::unbounded(f, 0),
        }
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.data.n()
    }

    /// Number of general rows.
    pub fn m(&self) -> usize {
        self.a.nrows()
    }

    /// ½ xᵀHx + fᵀx.
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        0.5 * x.dot(&(&self.h * x)) + self.data.f.dot(x)
    }

    /// Checks dimensions, finiteness, symmetry of H and the order of the bounds.
    ///
    /// Positive definiteness is checked by the back-ends when they factorise H.
    pub fn validate(&self) -> Result<(), QpError> {
        let n = self.n();
        check_dim("H", "rows", n, self.h.nrows())?;
        check_dim("H", "columns", n, self.h.ncols())?;
        check_dim("A", "columns", n, self.a.ncols())?;
        check_matrix_finite("H", &self.h)?;
        check_matrix_finite("A", &self.a)?;
        check_symmetric(&self.h)?;
        self.data.validate(n, self.a.nrows())?;
        for (k, soc) in self.socs.iter().enumerate() {
            if soc.g.nrows() == 0 {
                return Err(QpError::InvalidCone {
                    index: k,
                    reason: "G has no rows".into(),
                });
            }
            if soc.g.ncols() != n || soc.h.len() != soc.g.nrows() {
                return Err(QpError::InvalidCone {
                    index: k,
                    reason: format!(
                        "G is {}×{} and h has {} entries, expected k×{n} and k",
                        soc.g.nrows(),
                        soc.g.ncols(),
                        soc.h.len()
                    ),
                });
            }
            check_matrix_finite("socs.G", &soc.g)?;
            check_vector_finite("socs.h", &soc.h)?;
        }
        Ok(())
    }
}

/// Outcome of a solve. Each back-end status has its own variant, so that a caller (the MPC's
/// fallback, a branch and bound's pruning) can tell them apart.
///
/// [`ClarabelSolver`] maps Clarabel's `SolverStatus` one to one (named in each variant).
/// [`ActiveSetSolver`] ends with
///
/// - [`Optimal`](Self::Optimal) or [`Inaccurate`](Self::Inaccurate) (the refined solution of
///   the optimal working set misses the tolerances);
/// - [`Infeasible`](Self::Infeasible): the dual is unbounded along a null direction of the
///   working set, or an all-zero row is violated (a proof, not a guess);
/// - [`MaxIterations`](Self::MaxIterations) / [`MaxTime`](Self::MaxTime): the iteration cap
///   or the time limit of its settings was reached;
/// - [`Cutoff`](Self::Cutoff): the dual objective passed the objective cutoff of its settings;
/// - [`NumericalError`](Self::NumericalError): the refinement of the final working set met a
///   non-finite residual.
///
/// It never reports the other variants. After any status but `Optimal` and `Inaccurate`, `x`
/// is the last iterate, which a dual method keeps dual feasible but not primal feasible.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum QpStatus {
    /// Converged to the requested tolerances (Clarabel `Solved`).
    Optimal,
    /// Converged to reduced accuracy; `x` is usable but not certified (Clarabel
    /// `AlmostSolved`).
    Inaccurate,
    /// The constraints admit no point (Clarabel `PrimalInfeasible`).
    Infeasible,
    /// A certificate of infeasibility to reduced accuracy (Clarabel `AlmostPrimalInfeasible`).
    AlmostInfeasible,
    /// A certificate that the objective is unbounded below (Clarabel `DualInfeasible`). With H
    /// positive definite this cannot be true: it marks a numerical breakdown.
    DualInfeasible,
    /// The same to reduced accuracy (Clarabel `AlmostDualInfeasible`).
    AlmostDualInfeasible,
    /// The iteration cap was reached (Clarabel `MaxIterations`).
    MaxIterations,
    /// The time limit was reached (Clarabel `MaxTime`).
    MaxTime,
    /// The back-end failed numerically (Clarabel `NumericalError`).
    NumericalError,
    /// The back-end stopped for lack of progress (Clarabel `InsufficientProgress`).
    InsufficientProgress,
    /// A user callback ended the solve (Clarabel `CallbackTerminated`; the project installs
    /// none).
    Interrupted,
    /// The back-end did not run (Clarabel `Unsolved`).
    Unsolved,
    /// The dual objective, a lower bound on the optimal value, exceeded the objective cutoff
    /// ([`ActiveSetSettings::objective_cutoff`]): the QP has no point below the cutoff (or none
    /// at all). Active set only.
    Cutoff,
}

impl QpStatus {
    /// `true` for [`Optimal`](Self::Optimal) and [`Inaccurate`](Self::Inaccurate): `x` is a
    /// solution.
    pub fn is_solved(self) -> bool {
        matches!(self, QpStatus::Optimal | QpStatus::Inaccurate)
    }

    /// `true` for [`Infeasible`](Self::Infeasible) and
    /// [`AlmostInfeasible`](Self::AlmostInfeasible).
    pub fn is_infeasible(self) -> bool {
        matches!(self, QpStatus::Infeasible | QpStatus::AlmostInfeasible)
    }
}

/// Result of [`QpSolver::solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// Primal solution (or last iterate when not [`QpStatus::Optimal`]/[`QpStatus::Inaccurate`]).
    pub x: DVector<f64>,
    /// Multipliers of the simple bounds: positive at an active upper bound, negative at an
    /// active lower bound, so that `H x + f + y_bounds + Aᵀ y_rows (+ cone terms) = 0`.
    pub y_bounds: DVector<f64>,
    /// Multipliers of the general rows, same sign convention as `y_bounds`.
    pub y_rows: DVector<f64>,
    /// ½ xᵀHx + fᵀx at `x`.
    pub objective: f64,
    /// Outcome.
    pub status: QpStatus,
    /// Iterations of the back-end (active-set changes, or interior-point iterations).
    pub iterations: usize,
    /// Wall time of the solve, including the per-solve data preparation.
    pub solve_time: Duration,
}

/// Position of an offending entry in a vector or a matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entry {
    /// `[i]` of a vector.
    Vector(usize),
    /// `[i, j]` of a matrix.
    Matrix(usize, usize),
    /// `[j]` of row `i` of a JSON array of rows.
    Row(usize),
}

impl fmt::Display for Entry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Entry::Vector(i) => write!(f, "[{i}]"),
            Entry::Matrix(i, j) => write!(f, "[{i}, {j}]"),
            Entry::Row(i) => write!(f, " row {i}"),
        }
    }
}

/// Malformed QP data. Each variant names the offending field and value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QpError {
    /// A vector or matrix has the wrong size.
    #[error("dimension mismatch: {field} has {found} {what}, expected {expected}")]
    DimensionMismatch {
        field: &'static str,
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// NaN (anywhere) or ±∞ (in H, A, f, cones).
    #[error("{field}{entry} = {value} is not a finite number")]
    NotFinite {
        field: &'static str,
        entry: Entry,
        value: f64,
    },
    /// H is not symmetric.
    #[error("H is not symmetric: H[{i}, {j}] = {hij} but H[{j}, {i}] = {hji}")]
    NotSymmetric {
        i: usize,
        j: usize,
        hij: f64,
        hji: f64,
    },
    /// The Cholesky factorisation of H met a non-positive pivot.
    #[error(
        "H is not positive definite: pivot {pivot} of its Cholesky factorisation is {value:e}"
    )]
    NotPositiveDefinite { pivot: usize, value: f64 },
    /// A lower bound exceeds its upper bound.
    #[error("{lower}[{index}] = {lo} exceeds {upper}[{index}] = {hi}")]
    InconsistentBounds {
        lower: &'static str,
        upper: &'static str,
        index: usize,
        lo: f64,
        hi: f64,
    },
    /// A lower bound of +∞ or an upper bound of −∞.
    #[error("{field}[{index}] = {value} cannot be met by any point")]
    ImpossibleBound {
        field: &'static str,
        index: usize,
        value: f64,
    },
    /// A malformed second-order cone.
    #[error("socs[{index}]: {reason}")]
    InvalidCone { index: usize, reason: String },
    /// The back-end cannot handle second-order cones.
    #[error("the {backend} back-end does not accept second-order cones (socs has {count})")]
    ConesNotSupported { backend: &'static str, count: usize },
    /// A JSON array of rows is ragged.
    #[error("{field} row {row} has {found} entries, expected {expected}")]
    RaggedRows {
        field: &'static str,
        row: usize,
        expected: usize,
        found: usize,
    },
    /// A solver setting is out of range.
    #[error("setting {field} = {value} is invalid: {reason}")]
    InvalidSetting {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// A working set given to start a solve from names a constraint that does not exist or
    /// names one twice.
    #[error("working set entry {position} (constraint {index}): {reason}")]
    InvalidWorkingSet {
        position: usize,
        index: usize,
        reason: &'static str,
    },
    /// The back-end library refused the data.
    #[error("{backend} rejected the problem: {message}")]
    Backend {
        backend: &'static str,
        message: String,
    },
}

/// A QP back-end: set up once for fixed H and A, then solve many times with new [`QpData`].
///
/// Object-safe, so the MPC can hold a `Box<dyn QpSolver>`; each back-end is constructed by its
/// own typed `new(problem, settings)`.
pub trait QpSolver: Send {
    /// Solves with new data (same H and A as at setup). Warm-starts from the previous solve
    /// when the back-end can and warm starts are on.
    fn solve(&mut self, data: &QpData) -> Result<QpSolution, QpError>;

    /// Forgets any warm-start information: the next solve is cold.
    fn reset_warm_start(&mut self);

    /// Short name for logs and reports.
    fn name(&self) -> &'static str;
}

// ---------------------------------------------------------------------------------------------
// Validation helpers shared by the back-ends.

fn check_dim(
    field: &'static str,
    what: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), QpError> {
    if expected == found {
        Ok(())
    } else {
        Err(QpError::DimensionMismatch {
            field,
            what,
            expected,
            found,
        })
    }
}

fn check_matrix_finite(field: &'static str, m: &DMatrix<f64>) -> Result<(), QpError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(QpError::NotFinite {
                    field,
                    entry: Entry::Matrix(i, j),
                    value: v,
                });
            }
        }
    }
    Ok(())
}

fn check_vector_finite(field: &'static str, v: &DVector<f64>) -> Result<(), QpError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(QpError::NotFinite {
            field,
            entry: Entry::Vector(i),
            value: v[i],
        }),
        None => Ok(()),
    }
}

fn check_symmetric(h: &DMatrix<f64>) -> Result<(), QpError> {
    let scale = h.amax().max(f64::MIN_POSITIVE);
    let n = h.nrows();
    for j in 0..n {
        for i in (j + 1)..n {
            let (hij, hji) = (h[(i, j)], h[(j, i)]);
            if (hij - hji).abs() > 1e-10 * scale {
                return Err(QpError::NotSymmetric { i, j, hij, hji });
            }
        }
    }
    Ok(())
}

fn check_bound_pair(
    lower: &'static str,
    upper: &'static str,
    lo: &DVector<f64>,
    hi: &DVector<f64>,
) -> Result<(), QpError> {
    for i in 0..lo.len() {
        let (l, u) = (lo[i], hi[i]);
        if l.is_nan() {
            return Err(QpError::NotFinite {
                field: lower,
                entry: Entry::Vector(i),
                value: l,
            });
        }
        if u.is_nan() {
            return Err(QpError::NotFinite {
                field: upper,
                entry: Entry::Vector(i),
                value: u,
            });
        }
        if no_upper(l) {
            return Err(QpError::ImpossibleBound {
                field: lower,
                index: i,
                value: l,
            });
        }
        if no_lower(u) {
            return Err(QpError::ImpossibleBound {
                field: upper,
                index: i,
                value: u,
            });
        }
        if l > u {
            return Err(QpError::InconsistentBounds {
                lower,
                upper,
                index: i,
                lo: l,
                hi: u,
            });
        }
    }
    Ok(())
}

/// Checks that a tolerance-like setting is finite and positive.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<(), QpError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(QpError::InvalidSetting {
            field,
            value,
            reason: "must be finite and positive",
        })
    }
}

/// Upper-triangular Cholesky factor R (row-major, n×n, zeros below the diagonal) with
/// H = RᵀR, or the first non-positive pivot.
pub(crate) fn cholesky_upper(h: &DMatrix<f64>) -> Result<Vec<f64>, QpError> {
    let n = h.nrows();
    let mut r = vec![0.0; n * n];
    // Row-major upper triangle of H (use the upper triangle, H is symmetric).
    for i in 0..n {
        for j in i..n {
            r[i * n + j] = h[(i, j)];
        }
    }
    for k in 0..n {
        let mut piv = r[k * n + k];
        for i in 0..k {
            piv -= r[i * n + k] * r[i * n + k];
        }
        // Relative test: a pivot lost to rounding is as bad as a negative one.
        let scale = h[(k, k)].abs().max(f64::MIN_POSITIVE);
        if piv.is_nan() || piv <= 1e-14 * scale {
            return Err(QpError::NotPositiveDefinite {
                pivot: k,
                value: piv,
            });
        }
        let rkk = piv.sqrt();
        r[k * n + k] = rkk;
        for j in (k + 1)..n {
            let mut s = r[k * n + j];
            for i in 0..k {
                s -= r[i * n + k] * r[i * n + j];
            }
            r[k * n + j] = s / rkk;
        }
    }
    Ok(r)
}

// ---------------------------------------------------------------------------------------------
// Serde: matrices as arrays of rows.

fn matrix_to_rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().map(|&v| json_number(v)).collect())
        .collect()
}

fn vector_to_vec(v: &DVector<f64>) -> Vec<f64> {
    v.iter().map(|&x| json_number(x)).collect()
}

/// JSON has no infinity: write "no bound" as ±1e30.
fn json_number(v: f64) -> f64 {
    if v.is_infinite() {
        v.signum() * INFINITY
    } else {
        v
    }
}

fn rows_to_matrix(
    field: &'static str,
    rows: &[Vec<f64>],
    ncols: usize,
) -> Result<DMatrix<f64>, QpError> {
    for (i, r) in rows.iter().enumerate() {
        if r.len() != ncols {
            return Err(QpError::RaggedRows {
                field,
                row: i,
                expected: ncols,
                found: r.len(),
            });
        }
    }
    Ok(DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSoc {
    #[serde(rename = "G")]
    g: Vec<Vec<f64>>,
    h: Vec<f64>,
}

impl TryFrom<RawSoc> for SocConstraint {
    type Error = QpError;
    fn try_from(raw: RawSoc) -> Result<Self, QpError> {
        let ncols = raw.g.first().map_or(0, Vec::len);
        Ok(SocConstraint {
            g: rows_to_matrix("socs.G", &raw.g, ncols)?,
            h: DVector::from_vec(raw.h),
        })
    }
}

impl From<SocConstraint> for RawSoc {
    fn from(s: SocConstraint) -> Self {
        RawSoc {
            g: matrix_to_rows(&s.g),
            h: vector_to_vec(&s.h),
        }
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawQp {
    #[serde(rename = "H")]
    h: Vec<Vec<f64>>,
    f: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    #[serde(rename = "A", default)]
    a: Vec<Vec<f64>>,
    #[serde(default)]
    bl: Vec<f64>,
    #[serde(default)]
    bu: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    socs: Vec<SocConstraint>,
}

impl TryFrom<RawQp> for QpProblem {
    type Error = QpError;
    fn try_from(raw: RawQp) -> Result<Self, QpError> {
        let n = raw.f.len();
        Ok(QpProblem {
            h: rows_to_matrix("H", &raw.h, n)?,
            a: rows_to_matrix("A", &raw.a, n)?,
            socs: raw.socs,
            data: QpData {
                f: DVector::from_vec(raw.f),
                lb: DVector::from_vec(raw.lb),
                ub: DVector::from_vec(raw.ub),
                bl: DVector::from_vec(raw.bl),
                bu: DVector::from_vec(raw.bu),
            },
        })
    }
}

impl From<QpProblem> for RawQp {
    fn from(p: QpProblem) -> Self {
        RawQp {
            h: matrix_to_rows(&p.h),
            f: vector_to_vec(&p.data.f),
            lb: vector_to_vec(&p.data.lb),
            ub: vector_to_vec(&p.data.ub),
            a: matrix_to_rows(&p.a),
            bl: vector_to_vec(&p.data.bl),
            bu: vector_to_vec(&p.data.bu),
            socs: p.socs,
        }
    }
}
