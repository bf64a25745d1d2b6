//! An exact solver for the aggregated slot MILP of [`crate::milp_exact`]: LP-based branch and
//! bound over the slot counts, every node's LP relaxation solved by a dense primal simplex.
//!
//! **Why it is written here.** The problem has four integer slot counts and four continuous
//! on-times, and a simulated year solves it about 10⁴ times. A general MILP solver spends
//! almost all of its time on fixed per-solve work (building the model, presolve, setting up
//! its branch and bound): about 28 ms per period with HiGHS, the long pole of a year with
//! `milp-exact`. The structure below — a box per node, one coupling row, six absolute values —
//! is small enough for a dense tableau of 15 rows, and a whole solve takes tens of
//! microseconds.
//!
//! **The problem.** With `x_i = T_i / L` (on-time in slots), `ρ = t_min / L ∈ [0, 1]`:
//!
//! ```text
//! min  f(x) = Σ_k w_k |Σ_i g_{k,i} x_i − c_k| + ε f_max L Σ_i x_i
//! s.t. ρ n_i ≤ x_i ≤ n_i,   Σ_i n_i ≤ S,   n_i ∈ {0, …, S}
//! ```
//!
//! where `k` runs over the three force and three torque components (`w_k` is 1 or the torque
//! weight), `g_{k,i}` is thruster `i`'s impulse per slot of on-time and `c_k` the commanded
//! impulse.
//!
//! **Relaxation.** A node bounds the counts, `lo_i ≤ n_i ≤ hi_i`. With `n` continuous the
//! cheapest count for a given `x_i` is `m_i = max(lo_i, x_i)`, so the node's relaxation is
//! exactly
//!
//! ```text
//! min f(x)  s.t.  x_i ≥ ρ lo_i,  m_i ≥ x_i,  lo_i ≤ m_i ≤ hi_i,  Σ_i m_i ≤ S,
//! ```
//!
//! an LP in epigraph form (`|r_k| = p_k + q_k`, `p, q ≥ 0`). Shifting `x_i` by `ρ lo_i` and
//! `m_i` by `lo_i` makes every right-hand side non-negative, so the slacks (and one of
//! `p_k`, `q_k` per row) form a feasible starting basis and no phase one is needed. The LP is
//! solved by the primal simplex method on a dense tableau, Dantzig's rule while every pivot
//! strictly decreases the objective and Bland's smallest-index rule from the first degenerate
//! pivot on, which guarantees termination (no cycling). When the counts are fixed
//! (`lo = hi = n`) the relaxation is the exact problem for those counts: the convex
//! piecewise-linear `f` over the box `ρ n_i ≤ x_i ≤ n_i`.
//!
//! **Branch and bound.** Depth first from `0 ≤ n_i ≤ S`, the incumbent starting at the empty
//! schedule. At a node with relaxed optimum `x`:
//! - the node is pruned when its bound `f(x)` is not below the incumbent (relative margin
//!   `1e-12`);
//! - rounding the counts down, `n_i = max(lo_i, ⌊x_i⌋)` with `x_i` clipped to
//!   `[ρ n_i, n_i]`, is always feasible and gives an incumbent candidate;
//! - if the cheapest counts `n_i = max(lo_i, ⌈x_i⌉)` are feasible (`Σ n_i ≤ S`,
//!   `ρ n_i ≤ x_i`), `x` itself is feasible and optimal for the node, which closes it;
//! - otherwise some `x_i > lo_i` is fractional (an infeasible rounding up needs one) and the
//!   node branches on the most fractional one into `n_i ≤ ⌊x_i⌋` and `n_i ≥ ⌈x_i⌉`. Both
//!   children have strictly tighter integer bounds, so the search is finite.
//!
//! The result is the global optimum up to floating-point rounding and the pruning margin
//! (relative `1e-12`); integrality is judged with a tolerance of `1e-9` slot. The search is
//! deterministic: no randomness, a fixed order of nodes and pivots.

use geokeep_model::spacecraft::N_THRUSTERS;
use std::time::Instant;

/// The aggregated problem of one period (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct AggregatedProblem {
    /// Per thruster, the force (N, components 0..3) and torque (N m, components 3..6) it
    /// delivers per second of on-time.
    pub per_second: [[f64; 6]; N_THRUSTERS],
    /// The commanded force (N s) and torque (N m s) impulses.
    pub target: [f64; 6],
    /// The weight of each component's absolute mismatch (1 for force, `w` for torque).
    pub weight: [f64; 6],
    /// The cost of on-time `ε f_max` (N s per second).
    pub on_time_cost: f64,
    /// Slots per period `S`.
    pub slots: usize,
    /// Slot length `L` (s).
    pub slot_len: f64,
    /// Minimum on-time of a piece `t_min` (s), at most `L`.
    pub min_on_time: f64,
}

/// An optimal solution.
#[derive(Debug, Clone, PartialEq)]
pub struct AggregatedSolution {
    /// Slots per thruster `n_i`.
    pub counts: [usize; N_THRUSTERS],
    /// Total on-time per thruster `T_i` (s), in `[t_min n_i, L n_i]`.
    pub totals: [f64; N_THRUSTERS],
    /// The objective at the solution (N s).
    pub objective: f64,
    /// Branch-and-bound nodes solved.
    pub nodes: u32,
}

/// What a solve produced.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The search finished.
    Optimal(AggregatedSolution),
    /// The deadline passed before the search finished.
    TimeLimit {
        /// Nodes solved until then.
        nodes: u32,
    },
    /// A node's LP did not finish within its pivot limit (numerical trouble).
    LpFailure,
}

impl AggregatedProblem {
    /// The objective `Σ_k w_k |Σ_i a_{k,i} T_i − c_k| + ε f_max Σ_i T_i` (N s) for on-times
    /// `totals` (s).
    pub fn objective(&self, totals: &[f64; N_THRUSTERS]) -> f64 {
        let mut v = 0.0;
        for k in 0..6 {
            let mut r = -self.target[k];
            for (a, t) in self.per_second.iter().zip(totals) {
                r += a[k] * t;
            }
            v += self.weight[k] * r.abs();
        }
        v + self.on_time_cost * totals.iter().sum::<f64>()
    }

    /// Solves the problem to optimality, or stops at `deadline`.
    pub fn solve(&self, deadline: Option<Instant>) -> Outcome {
        let s = self.slots;
        let rho = if self.slot_len > 0.0 {
            (self.min_on_time / self.slot_len).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let lp = NodeLp::new(self);
        // The empty schedule is feasible.
        let mut best = AggregatedSolution {
            counts: [0; N_THRUSTERS],
            totals: [0.0; N_THRUSTERS],
            objective: self.objective(&[0.0; N_THRUSTERS]),
            nodes: 0,
        };
        let consider = |best: &mut AggregatedSolution, n: [usize; N_THRUSTERS], x: &[f64]| {
            let totals: [f64; N_THRUSTERS] = std::array::from_fn(|i| {
                if n[i] == 0 {
                    0.0
                } else {
                    x[i].clamp(rho * n[i] as f64, n[i] as f64) * self.slot_len
                }
            });
            let v = self.objective(&totals);
            if v < best.objective {
                best.counts = n;
                best.totals = totals;
                best.objective = v;
            }
        };
        let mut stack: Vec<([usize; N_THRUSTERS], [usize; N_THRUSTERS])> =
            vec![([0; N_THRUSTERS], [s; N_THRUSTERS])];
        let mut nodes = 0u32;
        while let Some((lo, hi)) = stack.pop() {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Outcome::TimeLimit { nodes };
            }
            nodes += 1;
            let Some(x) = lp.solve(&lo, &hi, rho) else {
                return Outcome::LpFailure;
            };
            let totals: [f64; N_THRUSTERS] = std::array::from_fn(|i| x[i] * self.slot_len);
            let bound = self.objective(&totals);
            if bound >= best.objective - 1e-12 * best.objective.abs() {
                continue;
            }
            const TOL: f64 = 1e-9;
            let down: [usize; N_THRUSTERS] = std::array::from_fn(|i| {
                ((x[i] + TOL).floor().max(0.0) as usize).clamp(lo[i], hi[i])
            });
            consider(&mut best, down, &x);
            let up: [usize; N_THRUSTERS] = std::array::from_fn(|i| {
                ((x[i] - TOL).ceil().max(0.0) as usize).clamp(lo[i], hi[i])
            });
            let up_feasible = up.iter().sum::<usize>() <= s
                && (0..N_THRUSTERS).all(|i| rho * up[i] as f64 <= x[i] + TOL);
            if up_feasible {
                consider(&mut best, up, &x);
                continue;
            }
            // The most fractional x_i above its lower count bound (first on ties).
            let mut branch: Option<(usize, f64)> = None;
            for i in 0..N_THRUSTERS {
                let frac = x[i] - x[i].floor();
                let dist = frac.min(1.0 - frac);
                if dist > TOL && x[i] > lo[i] as f64 + TOL && branch.is_none_or(|(_, d)| dist > d) {
                    branch = Some((i, dist));
                }
            }
            // Without a candidate the rounding failed by less than the tolerance: the
            // rounded-down candidate above stands for the node.
            let Some((i, _)) = branch else { continue };
            let floor = x[i].floor() as usize;
            let mut up_child = (lo, hi);
            up_child.0[i] = floor + 1;
            let mut down_child = (lo, hi);
            down_child.1[i] = floor;
            if up_child.0[i] <= hi[i] && lo.iter().sum::<usize>() - lo[i] + floor < s {
                stack.push(up_child);
            }
            if down_child.1[i] >= lo[i] {
                stack.push(down_child);
            }
        }
        best.nodes = nodes;
        Outcome::Optimal(best)
    }
}

/// Rows: six mismatch rows, four rows `x_i ≤ m_i`, four rows `m_i ≤ hi_i`, one `Σ m_i ≤ S`.
const NR: usize = 15;
/// Columns: `x'` (4), `z = m − lo` (4), `p` (6), `q` (6), slacks (4 + 4 + 1).
const NC: usize = 29;
const X: usize = 0;
const Z: usize = 4;
const P: usize = 8;
const Q: usize = 14;
const S_LINK: usize = 20;
const S_BOUND: usize = 24;
const S_SUM: usize = 28;
/// Pivot limit of one LP (far above what the 15-row LPs need).
const MAX_PIVOTS: usize = 1000;
/// Smallest pivot element (the constraint matrix is scaled to entries of order one).
const PIVOT_TOL: f64 = 1e-11;

/// The node LP's fixed data: the mismatch rows scaled to unit maximum entry.
struct NodeLp {
    /// `g_{k,i} / G_k`.
    g: [[f64; N_THRUSTERS]; 6],
    /// `c_k / G_k`.
    c: [f64; 6],
    /// Column costs.
    cost: [f64; NC],
    /// Reduced costs below `−cost_tol` are negative.
    cost_tol: f64,
    slots: usize,
}

impl NodeLp {
    fn new(p: &AggregatedProblem) -> Self {
        let mut g = [[0.0; N_THRUSTERS]; 6];
        let mut c = [0.0; 6];
        let mut cost = [0.0; NC];
        for k in 0..6 {
            let row: [f64; N_THRUSTERS] = std::array::from_fn(|i| p.per_second[i][k] * p.slot_len);
            let scale = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scale = if scale > 0.0 { scale } else { 1.0 };
            g[k] = row.map(|v| v / scale);
            c[k] = p.target[k] / scale;
            // p_k, q_k are in units of G_k.
            cost[P + k] = p.weight[k] * scale;
            cost[Q + k] = p.weight[k] * scale;
        }
        for i in 0..N_THRUSTERS {
            cost[X + i] = p.on_time_cost * p.slot_len;
        }
        let cost_scale = cost.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        Self {
            g,
            c,
            cost,
            cost_tol: 1e-12 * cost_scale.max(f64::MIN_POSITIVE),
            slots: p.slots,
        }
    }

    /// The relaxed optimum `x` (slots) of the node `lo ≤ n ≤ hi`; `None` if the pivot limit
    /// is reached.
    fn solve(
        &self,
        lo: &[usize; N_THRUSTERS],
        hi: &[usize; N_THRUSTERS],
        rho: f64,
    ) -> Option<[f64; N_THRUSTERS]> {
        let mut t = [[0.0; NC + 1]; NR];
        let mut basis = [0usize; NR];
        let lof: [f64; N_THRUSTERS] = lo.map(|v| v as f64);
        for k in 0..6 {
            let row = &mut t[k];
            let mut rhs = self.c[k];
            for i in 0..N_THRUSTERS {
                row[X + i] = self.g[k][i];
                rhs -= self.g[k][i] * rho * lof[i];
            }
            row[P + k] = -1.0;
            row[Q + k] = 1.0;
            row[NC] = rhs;
            if rhs < 0.0 {
                row.iter_mut().for_each(|v| *v = -*v);
                basis[k] = P + k;
            } else {
                basis[k] = Q + k;
            }
        }
        for i in 0..N_THRUSTERS {
            let r = 6 + i;
            t[r][X + i] = 1.0;
            t[r][Z + i] = -1.0;
            t[r][S_LINK + i] = 1.0;
            t[r][NC] = lof[i] * (1.0 - rho);
            basis[r] = S_LINK + i;
            let r = 10 + i;
            t[r][Z + i] = 1.0;
            t[r][S_BOUND + i] = 1.0;
            t[r][NC] = (hi[i] - lo[i]) as f64;
            basis[r] = S_BOUND + i;
            t[14][Z + i] = 1.0;
        }
        t[14][S_SUM] = 1.0;
        t[14][NC] = (self.slots - lo.iter().sum::<usize>()) as f64;
        basis[14] = S_SUM;

        // Reduced costs d_j = c_j − Σ_r c_{B_r} t_{r,j}; d[NC] = −objective.
        let mut d = [0.0; NC + 1];
        d[..NC].copy_from_slice(&self.cost);
        for r in 0..NR {
            let cb = self.cost[basis[r]];
            if cb != 0.0 {
                for j in 0..=NC {
                    d[j] -= cb * t[r][j];
                }
            }
        }

        let mut bland = false;
        let mut pivots = 0;
        loop {
            let entering = if bland {
                (0..NC).find(|&j| d[j] < -self.cost_tol)
            } else {
                let (j, v) = (0..NC).fold(
                    (NC, 0.0),
                    |(bj, bv), j| {
                        if d[j] < bv {
                            (j, d[j])
                        } else {
                            (bj, bv)
                        }
                    },
                );
                (v < -self.cost_tol).then_some(j)
            };
            let Some(j) = entering else { break };
            let mut leave: Option<(usize, f64)> = None;
            for r in 0..NR {
                let a = t[r][j];
                if a > PIVOT_TOL {
                    let ratio = t[r][NC].max(0.0) / a;
                    let better = match leave {
                        None => true,
                        Some((br, bq)) => ratio < bq || (ratio == bq && basis[r] < basis[br]),
                    };
                    if better {
                        leave = Some((r, ratio));
                    }
                }
            }
            // Every variable is bounded, so an entering column always has a positive entry.
            let (r, ratio) = leave?;
            if ratio <= 0.0 {
                bland = true;
            }
            pivots += 1;
            if pivots > MAX_PIVOTS {
                return None;
            }
            let inv = 1.0 / t[r][j];
            t[r].iter_mut().for_each(|v| *v *= inv);
            t[r][j] = 1.0;
            let pivot_row = t[r];
            for (rr, row) in t.iter_mut().enumerate() {
                let f = row[j];
                if rr != r && f != 0.0 {
                    for (v, pv) in row.iter_mut().zip(&pivot_row) {
                        *v -= f * pv;
                    }
                    row[j] = 0.0;
                }
            }
            let f = d[j];
            for (v, pv) in d.iter_mut().zip(&pivot_row) {
                *v -= f * pv;
            }
            d[j] = 0.0;
            basis[r] = j;
        }
        let mut x: [f64; N_THRUSTERS] = std::array::from_fn(|i| rho * lof[i]);
        for r in 0..NR {
            if basis[r] < X + N_THRUSTERS {
                x[basis[r] - X] += t[r][NC].max(0.0);
            }
        }
        // The relaxation allows x_i ≤ hi_i only; clip rounding noise.
        for i in 0..N_THRUSTERS {
            x[i] = x[i].min(hi[i] as f64);
        }
        Some(x)
    }
}
