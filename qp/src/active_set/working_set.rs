//! Working sets: the constraints held at one of their bounds, as a caller stores and restores
//! them (a branch and bound keeps one per node).

/// A working set of [`ActiveSetSolver`](super::ActiveSetSolver): the constraints held at one of their bounds, in
/// factorisation order, each with its side and its multiplier. Constraints are numbered as
/// the rows of the solver: variable bound `i` as `i` (0..n), general row `r` as `n + r`.
///
/// Read one with [`ActiveSetSolver::working_set`](super::ActiveSetSolver::working_set) and start a solve from it with
/// [`ActiveSetSolver::solve_from`](super::ActiveSetSolver::solve_from); the multipliers are kept so that the start is the dual
/// point the set ended with. A set built by [`WorkingSet::from_constraints`] starts with zero
/// multipliers (also dual feasible).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorkingSet {
    pub(super) entries: Vec<WorkingEntry>,
}

/// One constraint of a [`WorkingSet`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WorkingEntry {
    pub(super) index: usize,
    pub(super) upper: bool,
    /// Multiplier of the normalised row (the solver's λ).
    pub(super) lam: f64,
}

impl WorkingSet {
    /// The empty working set (a cold start).
    pub fn new() -> Self {
        Self::default()
    }

    /// Constraints `(index, at the upper side)` with zero multipliers.
    pub fn from_constraints(constraints: impl IntoIterator<Item = (usize, bool)>) -> Self {
        WorkingSet {
            entries: constraints
                .into_iter()
                .map(|(index, upper)| WorkingEntry {
                    index,
                    upper,
                    lam: 0.0,
                })
                .collect(),
        }
    }

    /// Number of constraints in the set.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// `true` if the set holds no constraint.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// `(index, at the upper side)` of each constraint, in factorisation order. The side of an
    /// equality row is immaterial.
    pub fn iter(&self) -> impl Iterator<Item = (usize, bool)> + '_ {
        self.entries.iter().map(|e| (e.index, e.upper))
    }

    /// The set with every constraint index `j` replaced by `map(j)`, sides and multipliers
    /// kept; entries mapped to `None` are left out. An MPC's working set shifted by one step
    /// is the start of the next period's QP (the multipliers keep their signs, so it stays
    /// dual feasible).
    pub fn mapped(&self, mut map: impl FnMut(usize) -> Option<usize>) -> WorkingSet {
        WorkingSet {
            entries: self
                .entries
                .iter()
                .filter_map(|e| map(e.index).map(|index| WorkingEntry { index, ..*e }))
                .collect(),
        }
    }

    /// The side of constraint `index` (`Some(true)` upper) if it is in the set.
    pub fn side(&self, index: usize) -> Option<bool> {
        self.entries
            .iter()
            .find(|e| e.index == index)
            .map(|e| e.upper)
    }
}

/// How a solve picks its first working set.
#[derive(Debug, Clone, Copy)]
pub(super) enum Start<'a> {
    /// The previous one if warm starts are on and it is valid, else cold.
    Previous,
    /// The given one.
    From(&'a WorkingSet),
}
