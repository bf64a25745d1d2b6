//! The fallback of both MPCs: the last solved plan, applied move by move while solves fail.

use crate::controller::SolveStatus;
use geokeep_model::linear::InputVector;
use nalgebra::DVector;

/// The last solved plan of an MPC and the periods since it was solved: a step whose solve
/// fails applies the plan's next move instead (shared by the QP and the MILP MPC).
#[derive(Debug, Clone, Default)]
pub(crate) struct LastPlan {
    plan: Option<DVector<f64>>,
    age: usize,
    fallbacks: u64,
}

impl LastPlan {
    /// A new plan, solved this period.
    pub fn accept(&mut self, plan: DVector<f64>) {
        self.plan = Some(plan);
        self.age = 0;
    }

    /// The plan, if any, and the periods since it was solved.
    pub fn get(&self) -> Option<(&DVector<f64>, usize)> {
        self.plan.as_ref().map(|p| (p, self.age))
    }

    /// Falls back one more period: the index of the plan's next move when it has one within
    /// a horizon of `n` steps (counted as a fallback), else `None`.
    pub fn fall_back(&mut self, n: usize) -> Option<usize> {
        let next = self.age + 1;
        (self.plan.is_some() && next < n).then(|| {
            self.age = next;
            self.fallbacks += 1;
            next
        })
    }

    /// Steps that fell back.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks
    }

    /// The command of a step of an MPC with a horizon of `n` steps whose search ended with
    /// `status`: the first move of `solved`, the plan it found (which becomes the last plan),
    /// with that status; without one, the last plan's next move ([`SolveStatus::Fallback`]);
    /// without that, zero input with the status. `plan_move(plan, k)` is move `k` of a plan.
    pub fn command(
        &mut self,
        solved: Option<&DVector<f64>>,
        n: usize,
        status: SolveStatus,
        plan_move: impl Fn(&DVector<f64>, usize) -> InputVector,
    ) -> (InputVector, SolveStatus) {
        if let Some(plan) = solved {
            self.accept(plan.clone());
            return (plan_move(plan, 0), status);
        }
        match (self.fall_back(n), self.get()) {
            (Some(next), Some((plan, _))) => (plan_move(plan, next), SolveStatus::Fallback),
            _ => (InputVector::zeros(), status),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_plan_falls_back_through_its_moves_and_restarts_on_a_new_plan() {
        let mut p = LastPlan::default();
        assert_eq!(p.fall_back(3), None, "no plan, no fallback");
        p.accept(DVector::from_element(6, 1.0));
        assert_eq!(p.fall_back(3), Some(1));
        assert_eq!(p.get().map(|(_, age)| age), Some(1));
        assert_eq!(p.fall_back(3), Some(2));
        // Move 3 is past a horizon of 3: nothing left to apply, not counted.
        assert_eq!(p.fall_back(3), None);
        assert_eq!(p.fallbacks(), 2);
        p.accept(DVector::from_element(6, 2.0));
        assert_eq!(p.get().map(|(x, age)| (x[0], age)), Some((2.0, 0)));
        assert_eq!(p.fall_back(3), Some(1));
        assert_eq!(p.fallbacks(), 3);
    }
}
