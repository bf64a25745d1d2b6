//! Soft bounds solved hard first: the slack-free QP, and the soft QP only when it is needed.
//!
//! The MPC's soft state bounds (`qp_mpc` module docs) are pairs of rows that share one slack
//! `s ≥ 0` with an exact L1 penalty ρ and a small quadratic weight:
//!
//! ```text
//! a x − s ≤ bu      (the pair's upper row: −1 in the slack's column)
//! a x + s ≥ bl      (the pair's lower row: +1 in the slack's column)
//! objective  … + ρ s + ½ h_s s²
//! ```
//!
//! The slacks double the size of the QP the dual active set works on (for the paper's MPC,
//! 195 variables and 345 constraints instead of 120 and 195) and fill the working set with the
//! bounds `s = 0` that are almost always active. This wrapper therefore first solves the
//! **hard** QP, the slacks removed and each pair merged into one two-sided row
//! `bl ≤ a x ≤ bu`, and keeps its solution when
//!
//! - it is [`QpStatus::Optimal`], and
//! - every pair's multiplier is below the penalty, `|y| < ρ`.
//!
//! Then `(x, s = 0)` with the pair's multiplier on the side it is active on
//! (`y_up = max(y, 0)`, `y_lo = min(y, 0)`) and the slack's bound multiplier
//! `y_s = |y| − ρ < 0` satisfies the soft QP's KKT conditions: stationarity in x is the hard
//! QP's, stationarity in s is `h_s·0 + ρ + y_s − y_up + y_lo = 0`, the slack sits at its active
//! lower bound with a multiplier of the right sign, and the rows are feasible. The soft QP is
//! strictly convex, so this is its unique optimum: the same answer, not an approximation (the
//! exactness of an L1 penalty above the multipliers; Fletcher, *Practical Methods of
//! Optimization*, 2nd ed., Wiley 1987, §14.3). Otherwise — the hard QP is infeasible (a window
//! cannot be kept), or keeping a bound is dearer than ρ — the soft QP is solved as before.
//!
//! The soft QP's answer is always the right one, so the hard QP may be skipped at no cost to
//! the result: after a rejected hard solve the next 1, 2, 4, 8, then 16 solves go to the soft
//! QP directly (doubling while the rejections go on; one accepted hard solve resets it), which
//! bounds the price of stretches where the windows cannot be kept.
//!
//! Each of the two QPs keeps its own warm start. After a hard solve that did not end optimal
//! the next hard solve starts from the last optimal hard working set (still dual feasible for
//! any data) rather than cold. The pairs are found in the structure of H and A at setup
//! ([`soft_pairs`]); a solve whose data break the pattern (a bound on a pair's open side, a
//! slack bound other than `[0, ∞)`, a penalty that is not positive) or whose pair bounds cross
//! (`bl > bu`: the hard QP is infeasible on its face) goes to the soft QP.

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::active_set::{ActiveSetSettings, ActiveSetSolver, WorkingSet};
use crate::bounds::{no_lower, no_upper};
use crate::{QpData, QpError, QpProblem, QpSolution, QpSolver, QpStatus};

/// One soft bound: a slack column and the two rows it relaxes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SoftPair {
    /// The slack's column.
    pub slack: usize,
    /// The row `a x − s ≤ bu`.
    pub upper_row: usize,
    /// The row `a x + s ≥ bl`.
    pub lower_row: usize,
}

/// The soft bounds of `problem`: every column `j` with `lb = 0`, `ub = +∞`, no coupling in H
/// (`H[i, j] = 0` for `i ≠ j`) and exactly two nonzeros in A, −1 in a row without lower bound
/// and +1 in a row without upper bound, the two rows equal outside column `j`. Sorted by
/// slack column.
pub fn soft_pairs(problem: &QpProblem) -> Vec<SoftPair> {
    let (h, a, d) = (&problem.h, &problem.a, &problem.data);
    let mut pairs = Vec::new();
    for j in 0..problem.n() {
        if d.lb[j] != 0.0 || !no_upper(d.ub[j]) {
            continue;
        }
        if (0..problem.n()).any(|i| i != j && (h[(i, j)] != 0.0 || h[(j, i)] != 0.0)) {
            continue;
        }
        let nz: Vec<usize> = (0..problem.m()).filter(|&r| a[(r, j)] != 0.0).collect();
        let [r1, r2] = nz[..] else { continue };
        let (up, lo) = match (a[(r1, j)], a[(r2, j)]) {
            (u, l) if u == -1.0 && l == 1.0 => (r1, r2),
            (l, u) if u == -1.0 && l == 1.0 => (r2, r1),
            _ => continue,
        };
        if !no_lower(d.bl[up]) || !no_upper(d.bu[lo]) {
            continue;
        }
        if (0..problem.n()).any(|c| c != j && a[(up, c)] != a[(lo, c)]) {
            continue;
        }
        pairs.push(SoftPair {
            slack: j,
            upper_row: up,
            lower_row: lo,
        });
    }
    pairs
}

/// A row of the hard QP: a merged pair or a row of the soft QP kept as it is.
#[derive(Debug, Clone, Copy)]
enum HardRow {
    Pair(usize),
    Plain(usize),
}

/// The soft QP solved hard first (see the [module documentation](self)), on two
/// [`ActiveSetSolver`]s.
#[derive(Debug, Clone)]
pub struct SoftBoundSolver {
    n: usize,
    m: usize,
    pairs: Vec<SoftPair>,
    /// Soft-QP columns of the hard QP's variables, in order.
    keep: Vec<usize>,
    /// Rows of the hard QP, in order.
    rows: Vec<HardRow>,
    hard: ActiveSetSolver,
    soft: ActiveSetSolver,
    hard_data: QpData,
    /// The hard solver's working set after its last optimal solve.
    last_good: Option<WorkingSet>,
    /// The last hard solve ended optimal (its own warm start is valid).
    hard_warm: bool,
    warm_start: bool,
    hard_accepted: u64,
    soft_solves: u64,
    /// Soft-QP constraint index → hard-QP constraint index (None for the slacks' bounds).
    soft_to_hard: Vec<Option<usize>>,
    /// Hard-QP constraint index → the soft-QP constraint it stands for.
    hard_to_soft: Vec<usize>,
    /// Hard-QP constraint index → its index at the next solve ([`Self::set_shift`]).
    shift: Option<Vec<Option<usize>>>,
    /// Consecutive rejected hard solves, and solves left that go to the soft QP directly.
    rejections: u32,
    skip_hard: u32,
}

/// The most solves that go to the soft QP directly after rejected hard ones.
const MAX_SKIP: u32 = 16;

impl SoftBoundSolver {
    /// Sets both QPs up for the H and A of `problem` ([`soft_pairs`] finds the soft bounds;
    /// with none, every solve is the soft, i.e. the given, QP). Cones are rejected.
    pub fn new(problem: &QpProblem, settings: ActiveSetSettings) -> Result<Self, QpError> {
        let soft = ActiveSetSolver::new(problem, settings.clone())?;
        let pairs = soft_pairs(problem);
        let (n, m) = (problem.n(), problem.m());
        let mut is_slack = vec![false; n];
        let mut pair_of_row = vec![None; m];
        for (p, pair) in pairs.iter().enumerate() {
            is_slack[pair.slack] = true;
            pair_of_row[pair.upper_row] = Some((p, true));
            pair_of_row[pair.lower_row] = Some((p, false));
        }
        let keep: Vec<usize> = (0..n).filter(|&j| !is_slack[j]).collect();
        let rows: Vec<HardRow> = (0..m)
            .filter_map(|r| match pair_of_row[r] {
                Some((p, true)) => Some(HardRow::Pair(p)),
                Some((_, false)) => None,
                None => Some(HardRow::Plain(r)),
            })
            .collect();
        let (nk, mk) = (keep.len(), rows.len());
        let h = DMatrix::from_fn(nk, nk, |i, j| problem.h[(keep[i], keep[j])]);
        let a = DMatrix::from_fn(mk, nk, |i, j| {
            let r = match rows[i] {
                HardRow::Pair(p) => pairs[p].upper_row,
                HardRow::Plain(r) => r,
            };
            problem.a[(r, keep[j])]
        });
        let mut hard_data = QpData::unbounded(DVector::zeros(nk), mk);
        fill_hard_data(&keep, &rows, &pairs, &problem.data, &mut hard_data);
        let hard_problem = QpProblem {
            h,
            a,
            socs: Vec::new(),
            data: hard_data.clone(),
        };
        let hard = ActiveSetSolver::new(&hard_problem, settings.clone())?;
        let mut soft_to_hard = vec![None; n + m];
        let mut hard_to_soft = Vec::with_capacity(nk + mk);
        for (k, &j) in keep.iter().enumerate() {
            soft_to_hard[j] = Some(k);
            hard_to_soft.push(j);
        }
        for (i, row) in rows.iter().enumerate() {
            match *row {
                HardRow::Plain(r) => {
                    soft_to_hard[n + r] = Some(nk + i);
                    hard_to_soft.push(n + r);
                }
                HardRow::Pair(p) => {
                    soft_to_hard[n + pairs[p].upper_row] = Some(nk + i);
                    soft_to_hard[n + pairs[p].lower_row] = Some(nk + i);
                    hard_to_soft.push(n + pairs[p].upper_row);
                }
            }
        }
        Ok(Self {
            n,
            m,
            pairs,
            keep,
            rows,
            hard,
            soft,
            hard_data,
            last_good: None,
            hard_warm: false,
            warm_start: settings.warm_start,
            hard_accepted: 0,
            soft_solves: 0,
            soft_to_hard,
            hard_to_soft,
            shift: None,
            rejections: 0,
            skip_hard: 0,
        })
    }

    /// Tells the solver how the constraints move from one solve to the next: `map[c]` is the
    /// index at the next solve of the soft QP's constraint `c` (bounds `0..n`, rows `n..n+m`),
    /// None if it has no successor. A receding-horizon MPC shifts by one step (the bound on
    /// u_k becomes the bound on u_{k−1}), and a warm hard solve then starts from the previous
    /// optimal working set shifted so, instead of the same set. The two rows of a soft pair
    /// must go to the two rows of one pair. `None` turns the shift off.
    pub fn set_shift(&mut self, map: Option<&[Option<usize>]>) -> Result<(), QpError> {
        let Some(map) = map else {
            self.shift = None;
            return Ok(());
        };
        let nc = self.n + self.m;
        if map.len() != nc {
            return Err(QpError::DimensionMismatch {
                field: "shift",
                what: "entries (bounds and rows)",
                expected: nc,
                found: map.len(),
            });
        }
        let mut hard = Vec::with_capacity(self.hard_to_soft.len());
        let mut taken = vec![false; self.hard_to_soft.len()];
        for (position, &c) in self.hard_to_soft.iter().enumerate() {
            let target = match map[c] {
                Some(t) if t >= nc => {
                    return Err(QpError::InvalidWorkingSet {
                        position,
                        index: t,
                        reason: "shift to no such constraint",
                    })
                }
                Some(t) => self.soft_to_hard[t],
                None => None,
            };
            if let Some(t) = target {
                if std::mem::replace(&mut taken[t], true) {
                    return Err(QpError::InvalidWorkingSet {
                        position,
                        index: t,
                        reason: "shift sends two constraints to one",
                    });
                }
            }
            hard.push(target);
        }
        self.shift = Some(hard);
        Ok(())
    }

    /// The soft bounds found at setup.
    pub fn pairs(&self) -> &[SoftPair] {
        &self.pairs
    }

    /// Solves whose answer was the hard QP's.
    pub fn hard_accepted(&self) -> u64 {
        self.hard_accepted
    }

    /// Solves that needed the soft QP.
    pub fn soft_solves(&self) -> u64 {
        self.soft_solves
    }

    /// `true` when `data` keeps the pattern of the soft bounds found at setup.
    fn data_fits(&self, data: &QpData) -> bool {
        self.pairs.iter().all(|p| {
            data.lb[p.slack] == 0.0
                && no_upper(data.ub[p.slack])
                && data.f[p.slack] > 0.0
                && no_lower(data.bl[p.upper_row])
                && no_upper(data.bu[p.lower_row])
                // Crossed sides: the merged row is empty, the hard QP infeasible.
                && data.bl[p.lower_row] <= data.bu[p.upper_row]
        })
    }

    /// The hard QP's solution in the soft QP's layout, if it is the soft QP's optimum.
    fn lift(&self, data: &QpData, hard: &QpSolution) -> Option<QpSolution> {
        if hard.status != QpStatus::Optimal {
            return None;
        }
        let mut y_rows = DVector::zeros(self.m);
        let mut y_bounds = DVector::zeros(self.n);
        for (i, row) in self.rows.iter().enumerate() {
            let y = hard.y_rows[i];
            match *row {
                HardRow::Plain(r) => y_rows[r] = y,
                HardRow::Pair(p) => {
                    let pair = &self.pairs[p];
                    let rho = data.f[pair.slack];
                    // A NaN multiplier is not below ρ either.
                    if y.abs().partial_cmp(&rho) != Some(std::cmp::Ordering::Less) {
                        return None;
                    }
                    y_rows[pair.upper_row] = y.max(0.0);
                    y_rows[pair.lower_row] = y.min(0.0);
                    y_bounds[pair.slack] = y.abs() - rho;
                }
            }
        }
        let mut x = DVector::zeros(self.n);
        for (k, &j) in self.keep.iter().enumerate() {
            x[j] = hard.x[k];
            y_bounds[j] = hard.y_bounds[k];
        }
        Some(QpSolution {
            x,
            y_bounds,
            y_rows,
            objective: hard.objective,
            status: QpStatus::Optimal,
            iterations: hard.iterations,
            solve_time: hard.solve_time,
        })
    }
}

/// The hard QP's data from the soft QP's.
fn fill_hard_data(
    keep: &[usize],
    rows: &[HardRow],
    pairs: &[SoftPair],
    data: &QpData,
    out: &mut QpData,
) {
    for (k, &j) in keep.iter().enumerate() {
        out.f[k] = data.f[j];
        out.lb[k] = data.lb[j];
        out.ub[k] = data.ub[j];
    }
    for (i, row) in rows.iter().enumerate() {
        let (lo, hi) = match *row {
            HardRow::Plain(r) => (data.bl[r], data.bu[r]),
            HardRow::Pair(p) => (data.bl[pairs[p].lower_row], data.bu[pairs[p].upper_row]),
        };
        out.bl[i] = lo;
        out.bu[i] = hi;
    }
}

impl QpSolver for SoftBoundSolver {
    fn solve(&mut self, data: &QpData) -> Result<QpSolution, QpError> {
        let t0 = Instant::now();
        data.validate(self.n, self.m)?;
        let mut hard_iterations = 0;
        let try_hard = self.skip_hard == 0;
        self.skip_hard = self.skip_hard.saturating_sub(1);
        if try_hard && !self.pairs.is_empty() && self.data_fits(data) {
            fill_hard_data(
                &self.keep,
                &self.rows,
                &self.pairs,
                data,
                &mut self.hard_data,
            );
            // The hard data are valid: they are the validated soft data with each pair's
            // sides merged, and data_fits checked that the merged sides do not cross.
            let sol = match (&self.shift, &self.last_good) {
                (Some(shift), _) if self.warm_start && self.hard_warm => {
                    let start = self.hard.working_set().mapped(|j| shift[j]);
                    self.hard.solve_valid(&self.hard_data, Some(&start))
                }
                (_, Some(start)) if self.warm_start && !self.hard_warm => {
                    self.hard.solve_valid(&self.hard_data, Some(start))
                }
                _ => self.hard.solve_valid(&self.hard_data, None),
            };
            self.hard_warm = sol.status == QpStatus::Optimal;
            if self.hard_warm && self.warm_start {
                let good = self.last_good.get_or_insert_with(WorkingSet::new);
                self.hard.working_set_into(good);
            }
            hard_iterations = sol.iterations;
            if let Some(mut lifted) = self.lift(data, &sol) {
                self.hard_accepted += 1;
                self.rejections = 0;
                lifted.solve_time = t0.elapsed();
                return Ok(lifted);
            }
            // While the windows cannot be kept (a short horizon, a large offset) the hard QP
            // is rejected period after period; skip it for 1, 2, 4, … up to MAX_SKIP solves.
            self.skip_hard = (1u32 << self.rejections.min(4)).min(MAX_SKIP);
            self.rejections += 1;
        }
        self.soft_solves += 1;
        let mut sol = self.soft.solve(data)?;
        sol.iterations += hard_iterations;
        sol.solve_time = t0.elapsed();
        Ok(sol)
    }

    fn reset_warm_start(&mut self) {
        self.hard.reset_warm_start();
        self.soft.reset_warm_start();
        self.last_good = None;
        self.hard_warm = false;
        self.rejections = 0;
        self.skip_hard = 0;
    }

    fn name(&self) -> &'static str {
        "active-set (hard first)"
    }
}
