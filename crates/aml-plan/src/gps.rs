//! Means-ends analysis, as GPS did it (textbook section 10.5): three kinds of goal, each with
//! its method.
//!
//! - *Transform* state A into one where the goal facts hold: find the differences (goal facts
//!   that do not hold), take the one of highest priority (the goal's order), *reduce* it,
//!   and transform the state that produced again (the second subproblem), until no
//!   difference is left.
//! - *Reduce* a difference (a fact): try the relevant operators, those whose add list holds
//!   the fact, fewest unmet preconditions first; the first whose *apply* succeeds (an OR node).
//! - *Apply* operator Q: transform the state into one where Q's preconditions hold, then
//!   apply Q (an AND node).
//!
//! A reduce goal already being pursued higher up fails (no loops), and so does one deeper
//! than the depth limit; the search gives up after a budget of goals. Like GPS, it commits to
//! the first way a difference is reduced and works on one goal fact at a time: it is neither
//! complete nor optimal (the Sussman anomaly, the textbook's blocks world, gets a detour).

use crate::search::{Outcome, Plan};
use crate::task::{State, Task};

/// How far means-ends analysis may go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GpsLimits {
    /// The deepest nesting of reduce goals.
    pub depth: usize,
    /// The most goals (transform, reduce, apply) pursued in all.
    pub budget: u64,
    /// The most differences one transform goal reduces (each may undo an earlier one).
    pub rounds: usize,
}

impl Default for GpsLimits {
    fn default() -> GpsLimits {
        GpsLimits { depth: 12, budget: 2_000_000, rounds: 64 }
    }
}

struct Gps<'t> {
    task: &'t Task,
    limits: GpsLimits,
    goals: u64,
    /// The reduce goals being pursued, outermost first.
    pursuing: Vec<usize>,
    /// For each fact, the operators that add it.
    relevant: Vec<Vec<usize>>,
}

/// Why a goal failed.
enum Failed {
    /// This way does not work; another may.
    Dead,
    /// The budget is spent: give up altogether.
    Budget,
}

impl Gps<'_> {
    fn count(&mut self) -> Result<(), Failed> {
        self.goals += 1;
        if self.goals > self.limits.budget { Err(Failed::Budget) } else { Ok(()) }
    }

    /// Transform `state` into one where every fact of `wanted` holds.
    fn transform(&mut self, state: &State, wanted: &[usize], plan: &mut Vec<usize>) -> Result<State, Failed> {
        self.count()?;
        let mut state = state.clone();
        for _ in 0..self.limits.rounds {
            let Some(&difference) = wanted.iter().find(|&&f| !Task::holds(&state, f)) else { return Ok(state) };
            state = self.reduce(&state, difference, plan)?;
        }
        Err(Failed::Dead)
    }

    /// Reduce one difference: make `fact` hold.
    fn reduce(&mut self, state: &State, fact: usize, plan: &mut Vec<usize>) -> Result<State, Failed> {
        self.count()?;
        if self.pursuing.contains(&fact) || self.pursuing.len() >= self.limits.depth {
            return Err(Failed::Dead);
        }
        let unmet = |a: usize| self.task.actions[a].pre.iter().filter(|&&f| !Task::holds(state, f)).count();
        let mut operators = self.relevant[fact].clone();
        operators.sort_by_key(|&a| (unmet(a), a));
        self.pursuing.push(fact);
        let mut result = Err(Failed::Dead);
        for a in operators {
            let before = plan.len();
            match self.apply(state, a, plan) {
                Ok(next) => {
                    result = Ok(next);
                    break;
                }
                Err(Failed::Budget) => {
                    result = Err(Failed::Budget);
                    break;
                }
                Err(Failed::Dead) => plan.truncate(before),
            }
        }
        self.pursuing.pop();
        result
    }

    /// Apply operator `a`: first make its preconditions hold.
    fn apply(&mut self, state: &State, a: usize, plan: &mut Vec<usize>) -> Result<State, Failed> {
        self.count()?;
        let pre = self.task.actions[a].pre.clone();
        let ready = self.transform(state, &pre, plan)?;
        if !self.task.applicable(&ready, a) {
            // Its negative preconditions are not goals GPS can reduce.
            return Err(Failed::Dead);
        }
        plan.push(a);
        Ok(self.task.apply(&ready, a))
    }
}

/// Means-ends analysis from the initial state to the goal: a plan, or `GaveUp` when it found
/// none (GPS being incomplete, that proves nothing), or `OutOfMemory` when the budget ran out.
pub fn means_ends(task: &Task, limits: &GpsLimits) -> Outcome {
    if task.unsolvable {
        return Outcome::Unsolvable;
    }
    let mut relevant = vec![Vec::new(); task.facts.len()];
    for (a, action) in task.actions.iter().enumerate() {
        for &f in &action.add {
            relevant[f].push(a);
        }
    }
    let mut gps = Gps { task, limits: *limits, goals: 0, pursuing: Vec::new(), relevant };
    let mut plan = Vec::new();
    match gps.transform(&task.initial_state(), &task.goal, &mut plan) {
        Ok(state) if task.is_goal(&state) => {
            let cost = plan.iter().map(|&a| task.actions[a].cost).sum();
            Outcome::Plan(Plan { actions: plan, cost })
        }
        Ok(_) | Err(Failed::Dead) => Outcome::GaveUp,
        Err(Failed::Budget) => Outcome::OutOfMemory,
    }
}
