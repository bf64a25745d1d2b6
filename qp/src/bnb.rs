//! Branch and bound over the warm-started dual active-set QP ([`ActiveSetSolver`]) for a
//! convex QP with exclusive sets: in each set, at most one group of variables may be nonzero
//! (a special ordered set of type 1 whose members are groups of nonnegative variables). The
//! MILP MPC's one-thruster-at-a-time plan is the case it was written for: one set per binary
//! step, one group per thruster (its two input components).
//!
//! **Relaxation.** The caller's QP is the relaxation: the exclusive sets are left out of it or
//! replaced by valid rows (the MILP MPC keeps each step's convex hull in its rows), so the
//! binaries never appear as variables. A node fixes, for some of the sets, which group may be
//! nonzero (the other groups' variables get the bounds `0 ≤ x ≤ 0`), and the node's QP is the
//! relaxed QP with those bounds. A node whose solution has at most one active group in every
//! set is feasible (an incumbent candidate); otherwise the first set with two or more active
//! groups is branched. A group is active when its largest variable exceeds
//! [`BnbSettings::on_tol`].
//!
//! **G children, not G + 1.** A set of G groups has G + 1 choices (all off, or one of the
//! groups), but "off" is contained in every "group i only" child (its variables may be zero
//! there), so G children cover the choices and the tree has at most `G^S` leaves over S sets.
//!
//! **Search.** Depth first, the child whose group is most active in the parent's relaxed
//! solution first (a dive to a good incumbent), each child warm-started from its parent's final
//! working set and multipliers ([`ActiveSetSolver::solve_from`]; the parent's dual point stays
//! dual feasible after the bound change, as in DAQP's `bnb`). The objective cutoff of the
//! active-set solver ends a child's solve as soon as its dual objective proves that it cannot
//! beat the incumbent by the relative gap. A node is pruned when its bound (the parent's
//! optimal value) cannot.
//!
//! **Incumbent.** Before the root, the assignment guessed by the caller (for the MPC, the
//! previous plan shifted by one step, each binary step's dominant thruster, or off) is solved
//! as one QP; its solution is an incumbent from the start.
//!
//! **Rules on the assignment.** [`BranchAndBound::solve_with`] takes an optional
//! [`AssignmentRules`]: a cost and feasibility rules on the sequence of the sets' choices,
//! beside the QP (for the MPC, a price per ignition and dwell limits). With rules a choice
//! `Only(i)` *commits* group i (it counts as chosen for the rules even where its variables end
//! at zero) and `Off` commits none, so `Off` is a choice of its own and a branched set has
//! G + 1 children. A node's bound is its QP objective plus the rules' lower bound over the
//! completions of its fixed choices ([`AssignmentRules::bound`]; a node whose fixed choices
//! already break a rule is pruned). A node whose QP solution is one-at-a-time gives the
//! candidate assignment that takes each set's fixed choice, or in a free set its active group
//! (or `Off`); its exact rule cost ([`AssignmentRules::cost`]) makes an incumbent. The node
//! is closed when that cost meets the node's rule bound; otherwise a free set is branched (the
//! first one with an active group, or the first free one), so every leaf is complete and the
//! search is exact. Root choices (sets fixed from the start) may be given too.
//!
//! **Limits.** A node limit (deterministic) and a wall-clock time limit end the search with
//! the best incumbent, the best bound and the gap at stop. Objectives and gaps are measured on
//! the full cost: the QP objective plus a constant `offset` the caller's QP leaves out (for the
//! condensed MPC, the cost of the free response), which makes the cost non-negative and the
//! relative gap meaningful.

use crate::{ActiveSetSettings, ActiveSetSolver, QpData, QpError, QpProblem, QpStatus, WorkingSet};
use nalgebra::DVector;
use std::time::{Duration, Instant};

/// A set's assignment in a node, or what a solution does in a set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Choice {
    /// Not fixed: the set is relaxed (every group may be nonzero).
    Free,
    /// Every group of the set is zero.
    Off,
    /// Only group `i` of the set may be nonzero.
    Only(usize),
}

/// Groups of variables of which at most one may be nonzero in a feasible point. The variables
/// are nonnegative (bounded below by 0 in the QP), so a group is zero when its largest
/// variable is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExclusiveSet {
    /// The variable indices of each group.
    pub groups: Vec<Vec<usize>>,
}

impl ExclusiveSet {
    /// A set of the given groups of variable indices.
    pub fn new(groups: Vec<Vec<usize>>) -> Self {
        ExclusiveSet { groups }
    }

    /// The largest variable of group `i` in `x`.
    pub fn activity(&self, i: usize, x: &DVector<f64>) -> f64 {
        let g = &self.groups[i];
        g[1..].iter().fold(x[g[0]], |a, &j| a.max(x[j]))
    }

    /// What `x` does in the set: `(Only(i), count)` with the most active group `i` and the
    /// number of groups whose activity exceeds `on_tol`, or `(Off, 0)` when none does.
    pub fn firing(&self, x: &DVector<f64>, on_tol: f64) -> (Choice, usize) {
        let mut count = 0;
        let mut top = (Choice::Off, on_tol);
        for i in 0..self.groups.len() {
            let a = self.activity(i, x);
            if a > on_tol {
                count += 1;
            }
            if a > top.1 {
                top = (Choice::Only(i), a);
            }
        }
        (top.0, count)
    }

    /// Sets every variable of the groups that `choice` forbids to 0 in `x`.
    pub fn zero_forbidden(&self, choice: Choice, x: &mut DVector<f64>) {
        for (i, cols) in self.groups.iter().enumerate() {
            if forbids(choice, i) {
                for &j in cols {
                    x[j] = 0.0;
                }
            }
        }
    }
}

/// The order of choices of equal activity among a set's children: the groups in order, Off
/// last.
fn choice_rank(c: Choice) -> usize {
    match c {
        Choice::Only(i) => i,
        Choice::Off | Choice::Free => usize::MAX,
    }
}

/// Whether `choice` forbids group `i` (a free set forbids none, an off set every group).
fn forbids(choice: Choice, i: usize) -> bool {
    match choice {
        Choice::Free => false,
        Choice::Off => true,
        Choice::Only(k) => k != i,
    }
}

/// A cost and feasibility rules on the sequence of the sets' choices, beside the QP (see the
/// [module documentation](self)). With rules, `Only(i)` commits group i and `Off` commits none.
pub trait AssignmentRules {
    /// A lower bound on [`Self::cost`] over every complete assignment that agrees with
    /// `choices` on its fixed sets ([`Choice::Free`]: any choice), or `None` when the fixed
    /// choices already break a rule. On a complete assignment it must equal `cost`.
    fn bound(&self, choices: &[Choice]) -> Option<f64>;

    /// The cost of a complete assignment (no [`Choice::Free`]), or `None` when it breaks a rule.
    fn cost(&self, choices: &[Choice]) -> Option<f64> {
        self.bound(choices)
    }
}

/// Settings of [`BranchAndBound`].
#[derive(Debug, Clone, PartialEq)]
pub struct BnbSettings {
    /// Stop when `(incumbent − bound) ≤ rel_gap · incumbent` (full cost). 0 proves optimality.
    pub rel_gap: f64,
    /// Stop after this many node QPs (the root included; the incumbent's QP is not a node).
    pub node_limit: usize,
    /// Wall-clock limit of one search.
    pub time_limit: Option<Duration>,
    /// Start the root and the incumbent's QP from the root's working set of the previous search.
    pub warm_start: bool,
    /// A group is active when one of its variables exceeds this.
    pub on_tol: f64,
}

/// How a search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BnbStatus {
    /// The tree was searched to the gap: the incumbent is optimal within `rel_gap`.
    Optimal,
    /// The node limit ended the search.
    NodeLimit,
    /// The time limit ended the search.
    TimeLimit,
    /// The tree was searched and no assignment meets the rules (or every node QP was
    /// infeasible).
    Infeasible,
}

/// The result of one search.
#[derive(Debug, Clone, PartialEq)]
pub struct BnbResult {
    /// The best one-at-a-time solution found, if any.
    pub x: Option<DVector<f64>>,
    /// Its QP objective `½ xᵀHx + fᵀx`, plus the rules' cost of its assignment (+∞ without
    /// one).
    pub objective: f64,
    /// Its choice per set: the most active group, or [`Choice::Off`]; with rules, the
    /// committed assignment (which may commit a group whose variables are zero).
    pub choices: Vec<Choice>,
    /// The rules' cost of that assignment (0 without rules), included in `objective`.
    pub rule_cost: f64,
    /// How the search ended.
    pub status: BnbStatus,
    /// Node QPs solved (the root included).
    pub nodes: usize,
    /// All QPs solved (nodes and the incumbent's QP).
    pub qps: usize,
    /// Node QPs that ended without a solution or a proof (iteration cap, numerical failure);
    /// they are pruned, so a nonzero count weakens the optimality claim.
    pub failed_qps: usize,
    /// Lower bound on the optimal QP objective at stop.
    pub bound: f64,
    /// `(incumbent − bound) / incumbent` on the full cost at stop (∞ without an incumbent).
    pub gap: f64,
}

struct Node {
    choices: Vec<Choice>,
    start: WorkingSet,
    /// Lower bound on the node's optimal full cost (its parent's QP cost plus the node's rule
    /// bound).
    bound: f64,
    /// The rules' lower bound of the node's fixed choices (0 without rules).
    rule_bound: f64,
}

/// The incumbent: full cost, solution, committed assignment and rule cost.
type Incumbent = (f64, DVector<f64>, Option<Vec<Choice>>, f64);

/// A node QP's solution: its full cost (QP objective plus offset), its point and the working
/// set it ended with.
struct NodeSolution {
    x: DVector<f64>,
    cost: f64,
    ws: WorkingSet,
}

enum NodeOutcome {
    Solved(NodeSolution),
    Pruned,
    Failed,
    TimedOut,
}

/// The QPs a search has solved so far.
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    /// Node QPs (the root included).
    nodes: usize,
    /// All QPs (the nodes and the incumbent's QP).
    qps: usize,
    /// Node QPs that ended without a solution or a proof.
    failed: usize,
}

/// What every node of one search shares: the caller's data, the constant of the full cost,
/// the rules on the assignment and the start time.
struct Search<'a> {
    base: &'a QpData,
    offset: f64,
    rules: Option<&'a dyn AssignmentRules>,
    t0: Instant,
}

impl Search<'_> {
    /// The rules' bound of an assignment: 0 without rules, None when it breaks one.
    fn rule_bound(&self, c: &[Choice]) -> Option<f64> {
        self.rules.map_or(Some(0.0), |r| r.bound(c))
    }

    /// The rules' cost of a complete assignment: 0 without rules, None when it breaks one.
    fn rule_cost(&self, c: &[Choice]) -> Option<f64> {
        self.rules.map_or(Some(0.0), |r| r.cost(c))
    }
}

/// Branch and bound over [`ActiveSetSolver`] (see the [module documentation](self)).
#[derive(Debug, Clone)]
pub struct BranchAndBound {
    solver: ActiveSetSolver,
    sets: Vec<ExclusiveSet>,
    settings: BnbSettings,
    root_ws: WorkingSet,
    node: QpData,
}

impl BranchAndBound {
    /// Sets up the active-set solver for `problem` (the relaxed QP) with its exclusive sets.
    pub fn new(
        problem: &QpProblem,
        sets: Vec<ExclusiveSet>,
        settings: BnbSettings,
    ) -> Result<Self, QpError> {
        let solver = ActiveSetSolver::new(
            problem,
            ActiveSetSettings {
                warm_start: false,
                ..ActiveSetSettings::default()
            },
        )?;
        Ok(Self {
            solver,
            sets,
            settings,
            root_ws: WorkingSet::new(),
            node: problem.data.clone(),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &BnbSettings {
        &self.settings
    }

    /// Forgets the root's working set of the previous search.
    pub fn reset_warm_start(&mut self) {
        self.root_ws = WorkingSet::new();
    }

    /// The exclusive sets.
    pub fn sets(&self) -> &[ExclusiveSet] {
        &self.sets
    }

    /// What `x` does in set `k`: the most active group (or [`Choice::Off`]) and how many
    /// groups are active.
    pub fn firing(&self, x: &DVector<f64>, k: usize) -> (Choice, usize) {
        self.sets[k].firing(x, self.settings.on_tol)
    }

    /// Searches the problem with the data `base`; `offset` is the constant of the full cost,
    /// `guess` a complete assignment of the sets to try first as an incumbent.
    pub fn solve(
        &mut self,
        base: &QpData,
        offset: f64,
        guess: Option<&[Choice]>,
    ) -> Result<BnbResult, QpError> {
        self.solve_with(base, offset, guess, None, None)
    }

    /// [`Self::solve`] with rules on the assignment (their cost is part of the full cost) and
    /// `root` choices fixed in every node (`None`: all sets free). A guess that breaks the
    /// rules or disagrees with the root choices is dropped. Without rules and root choices it
    /// is [`Self::solve`].
    pub fn solve_with(
        &mut self,
        base: &QpData,
        offset: f64,
        guess: Option<&[Choice]>,
        rules: Option<&dyn AssignmentRules>,
        root: Option<&[Choice]>,
    ) -> Result<BnbResult, QpError> {
        let search = Search {
            base,
            offset,
            rules,
            t0: Instant::now(),
        };
        let nb = self.sets.len();
        let mut best: Option<Incumbent> = None;
        let mut tally = Tally::default();
        let root_start = if self.settings.warm_start {
            self.root_ws.clone()
        } else {
            WorkingSet::new()
        };
        let root_choices = match root.filter(|r| r.len() == nb) {
            Some(r) => r.to_vec(),
            None => vec![Choice::Free; nb],
        };

        let guess = guess.filter(|g| {
            g.len() == nb
                && g.iter()
                    .zip(&root_choices)
                    .all(|(c, r)| *r == Choice::Free || c == r)
        });
        if let Some(g) = guess {
            if let Some(rc) = search.rule_cost(g) {
                tally.qps += 1;
                match self.solve_node(&search, g, &root_start, None)? {
                    NodeOutcome::Solved(sol) => {
                        best = Some((sol.cost + rc, sol.x, rules.map(|_| g.to_vec()), rc))
                    }
                    NodeOutcome::TimedOut => {
                        let status = BnbStatus::TimeLimit;
                        return Ok(self.finish(best, offset, f64::NEG_INFINITY, status, tally));
                    }
                    NodeOutcome::Pruned | NodeOutcome::Failed => {}
                }
            }
        }

        let mut stack = Vec::new();
        if let Some(rb) = search.rule_bound(&root_choices) {
            stack.push(Node {
                choices: root_choices,
                start: root_start,
                bound: f64::NEG_INFINITY,
                rule_bound: rb,
            });
        }
        let mut first = true;
        while let Some(node) = stack.pop() {
            let threshold = best
                .as_ref()
                .map(|(c, ..)| c - self.settings.rel_gap * c.abs());
            if threshold.is_some_and(|t| node.bound >= t) {
                continue;
            }
            if tally.nodes >= self.settings.node_limit {
                let bound = open_bound(&stack, node.bound);
                return Ok(self.finish(best, offset, bound, BnbStatus::NodeLimit, tally));
            }
            tally.nodes += 1;
            tally.qps += 1;
            let cutoff = threshold.map(|t| t - node.rule_bound);
            match self.solve_node(&search, &node.choices, &node.start, cutoff)? {
                NodeOutcome::TimedOut => {
                    let bound = open_bound(&stack, node.bound);
                    return Ok(self.finish(best, offset, bound, BnbStatus::TimeLimit, tally));
                }
                NodeOutcome::Pruned => {}
                NodeOutcome::Failed => tally.failed += 1,
                NodeOutcome::Solved(sol) => {
                    if first {
                        self.root_ws = sol.ws.clone();
                    }
                    if let Some(k) = self.branch_on(&search, &node, &sol, threshold, &mut best) {
                        self.push_children(&search, &mut stack, &node, k, &sol);
                    }
                }
            }
            first = false;
        }
        let bound = best.as_ref().map_or(f64::INFINITY, |(c, ..)| *c);
        let status = if best.is_some() {
            BnbStatus::Optimal
        } else {
            BnbStatus::Infeasible
        };
        Ok(self.finish(best, offset, bound, status, tally))
    }

    /// The set to branch on after `node`'s QP solution `sol`, or `None` when the node is
    /// closed: it cannot beat the incumbent (`threshold`), or it is one-at-a-time and its
    /// candidate assignment (an incumbent if it is the best) meets the node's rule bound.
    fn branch_on(
        &self,
        search: &Search,
        node: &Node,
        sol: &NodeSolution,
        threshold: Option<f64>,
        best: &mut Option<Incumbent>,
    ) -> Option<usize> {
        let nb = self.sets.len();
        let (x, cost, rb) = (&sol.x, sol.cost, node.rule_bound);
        let lower = cost + rb;
        let split = (0..nb).find(|&k| node.choices[k] == Choice::Free && self.firing(x, k).1 > 1);
        if threshold.is_some_and(|t| lower >= t) {
            // The cutoff did not trigger inside the solve, but the node cannot win.
            None
        } else if split.is_some() {
            split
        } else if let Some(rules) = search.rules {
            // One-at-a-time: the candidate takes the fixed choices and, in the free
            // sets, the active group or Off.
            let candidate: Vec<Choice> = (0..nb)
                .map(|k| match node.choices[k] {
                    Choice::Free => self.firing(x, k).0,
                    c => c,
                })
                .collect();
            let rc = rules.cost(&candidate);
            if let Some(rc) = rc {
                if best.as_ref().is_none_or(|(c, ..)| cost + rc < *c) {
                    *best = Some((cost + rc, x.clone(), Some(candidate), rc));
                }
            }
            let closed = rc.is_some_and(|rc| rc <= rb + 1e-12 * rb.abs());
            if closed {
                None
            } else {
                // Branch on the first free set the candidate fires in, or the
                // first free set.
                let free = |k: &usize| node.choices[*k] == Choice::Free;
                (0..nb)
                    .filter(free)
                    .find(|&k| self.firing(x, k).1 > 0)
                    .or_else(|| (0..nb).find(free))
            }
        } else {
            *best = Some((cost, x.clone(), None, 0.0));
            None
        }
    }

    /// Pushes the children of `node` that branch set `k`, each starting from the working set
    /// of `sol`, so that the most active group is popped first.
    fn push_children(
        &self,
        search: &Search,
        stack: &mut Vec<Node>,
        node: &Node,
        k: usize,
        sol: &NodeSolution,
    ) {
        let set = &self.sets[k];
        let mut order: Vec<(f64, Choice)> = (0..set.groups.len())
            .map(|i| (set.activity(i, &sol.x), Choice::Only(i)))
            .collect();
        if search.rules.is_some() {
            // Off is a choice of its own with rules; tried after the groups
            // that are active, before the inactive ones.
            order.push((self.settings.on_tol, Choice::Off));
        }
        // Most active first after the pop: push in increasing activity.
        order.sort_by(|a, b| {
            a.0.total_cmp(&b.0)
                .then(choice_rank(b.1).cmp(&choice_rank(a.1)))
        });
        for &(_, c) in &order {
            let mut choices = node.choices.clone();
            choices[k] = c;
            let Some(child_rb) = search.rule_bound(&choices) else {
                continue;
            };
            stack.push(Node {
                choices,
                start: sol.ws.clone(),
                bound: sol.cost + child_rb,
                rule_bound: child_rb,
            });
        }
    }

    fn finish(
        &self,
        best: Option<Incumbent>,
        offset: f64,
        bound: f64,
        status: BnbStatus,
        tally: Tally,
    ) -> BnbResult {
        let (objective, x, choices, rule_cost, gap) = match best {
            Some((cost, x, committed, rc)) => {
                let bound = bound.min(cost);
                let gap = if cost > 0.0 {
                    (cost - bound) / cost
                } else {
                    0.0
                };
                let choices = committed.unwrap_or_else(|| {
                    (0..self.sets.len()).map(|k| self.firing(&x, k).0).collect()
                });
                (cost - offset, Some(x), choices, rc, gap)
            }
            None => (f64::INFINITY, None, Vec::new(), 0.0, f64::INFINITY),
        };
        BnbResult {
            x,
            objective,
            choices,
            rule_cost,
            status,
            nodes: tally.nodes,
            qps: tally.qps,
            failed_qps: tally.failed,
            bound: bound - offset,
            gap,
        }
    }

    /// Solves the node QP of `choices` from `start`, stopped at the objective `threshold`
    /// (full cost) and at the search's time limit.
    fn solve_node(
        &mut self,
        search: &Search,
        choices: &[Choice],
        start: &WorkingSet,
        threshold: Option<f64>,
    ) -> Result<NodeOutcome, QpError> {
        let offset = search.offset;
        let remaining = match self.settings.time_limit {
            Some(limit) => match limit.checked_sub(search.t0.elapsed()) {
                Some(r) if !r.is_zero() => Some(r),
                _ => return Ok(NodeOutcome::TimedOut),
            },
            None => None,
        };
        self.solver.set_time_limit(remaining)?;
        self.solver
            .set_objective_cutoff(threshold.map(|t| t - offset))?;
        apply_choices(&mut self.node, search.base, &self.sets, choices);
        let sol = self.solver.solve_from(&self.node, start)?;
        Ok(match sol.status {
            s if s.is_solved() => NodeOutcome::Solved(NodeSolution {
                cost: sol.objective + offset,
                x: sol.x,
                ws: self.solver.working_set(),
            }),
            QpStatus::Cutoff | QpStatus::Infeasible | QpStatus::AlmostInfeasible => {
                NodeOutcome::Pruned
            }
            QpStatus::MaxTime => NodeOutcome::TimedOut,
            _ => NodeOutcome::Failed,
        })
    }
}

/// The smallest bound among the open nodes and `current`.
fn open_bound(stack: &[Node], current: f64) -> f64 {
    stack.iter().map(|n| n.bound).fold(current, f64::min)
}

/// `node` = `base` with the variables that `choices` forbids bounded to zero.
pub fn apply_choices(node: &mut QpData, base: &QpData, sets: &[ExclusiveSet], choices: &[Choice]) {
    node.f.copy_from(&base.f);
    node.lb.copy_from(&base.lb);
    node.ub.copy_from(&base.ub);
    node.bl.copy_from(&base.bl);
    node.bu.copy_from(&base.bu);
    for (set, &c) in sets.iter().zip(choices) {
        if c == Choice::Free {
            continue;
        }
        for (i, cols) in set.groups.iter().enumerate() {
            if forbids(c, i) {
                for &j in cols {
                    node.lb[j] = 0.0;
                    node.ub[j] = 0.0;
                }
            }
        }
    }
}
